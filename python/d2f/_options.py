"""Options structs from keywords: one rule for every C++ options object the Python face fills."""

from __future__ import annotations

from typing import Any


def make_options(cls, overrides: dict[str, Any], where: str):
    """``cls()`` with each keyword set as an attribute of the same name (the C++ field name); enum
    fields also take a member's name (``algorithm="slsqp"``). Unknown names raise ValueError."""
    opts = cls()
    for key, value in overrides.items():
        if key.startswith("_") or not hasattr(opts, key):
            fields = sorted(k for k in dir(opts) if not k.startswith("_"))
            raise ValueError(f"unknown {where} option {key!r}; known options: {', '.join(fields)}")
        if isinstance(value, str):
            enum = type(getattr(opts, key))
            members = getattr(enum, "__members__", None)
            if members is None or value not in members:
                raise ValueError(f"{where} option {key}={value!r} is not one of {list(members or {})}")
            value = members[value]
        setattr(opts, key, value)
    return opts
