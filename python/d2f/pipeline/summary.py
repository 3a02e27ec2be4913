"""The record of one run (``summary.json``): what was asked, what each stage produced, how it ended,
and how the robot perceived — ``perception.oracle`` says whether any simulator truth stood in for
perception (issue 12: every number d2f publishes says so)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["Perception", "RunSummary"]


@dataclass
class Perception:
    """How each input of the plan was perceived (free text per stage; ``oracle``: any simulator truth)."""

    oracle: bool
    localizer: str
    depth: str
    hand: str
    grasp_cloud: str
    obstacles: str
    click: str | None = None
    tracker: str = ""        # the 2D tracker of the flow (d2f.flow.track.make_tracker's name)


@dataclass
class RunSummary:
    """One run. ``success``: the judge's verdict (None when nothing was executed); ``stage``/``reason``:
    where and why it stopped short; ``executed``: whether a robot moved."""

    task: str | None
    title: str
    seed: int | None
    perception: Perception
    options: dict = field(default_factory=dict)
    success: bool | None = False
    executed: bool = False
    metric: float | None = None
    metric_name: str | None = None
    stage: str | None = None
    reason: str | None = None
    judge: str | None = None
    prompt: str | None = None
    warnings: list = field(default_factory=list)
    timings_s: dict = field(default_factory=dict)
    artifacts: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    grasp: dict | None = None
    flow_window: dict | None = None
    plan: dict | None = None
    execution: dict | None = None

    def fail(self, stage: str, reason: str) -> None:
        self.stage, self.reason = stage, reason

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        return {k: v for k, v in d.items() if v is not None or k in ("success", "metric", "metric_name", "stage", "reason")}

    def save(self, path: str | Path) -> None:
        from d2f._json import write_json_atomic

        write_json_atomic(path, self.to_dict())
