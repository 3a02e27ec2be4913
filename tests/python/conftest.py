"""Shared fixtures of the Python tests."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import d2f

FIXTURES = Path(__file__).resolve().parents[2].parent / "shared" / "fixtures"


@pytest.fixture(scope="session")
def panda() -> d2f.RobotModel:
    return d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")


@pytest.fixture(scope="session")
def fk_cases() -> dict:
    file = FIXTURES / "franka_panda" / "fk_cases.json"
    if not file.is_file():
        pytest.skip(f"../shared/fixtures is absent ({file}): fixture cases skipped")
    return json.loads(file.read_text())


@pytest.fixture(scope="session")
def fixture_urdf() -> Path:
    file = FIXTURES / "franka_panda" / "panda.urdf"
    if not file.is_file():
        pytest.skip(f"../shared/fixtures is absent ({file}): fixture cases skipped")
    return file
