"""d2f.tasks — the paper's tasks end to end: grasp selection, and (as they land) the offline dreamer,
the run and eval commands. Import explicitly: ``from d2f import tasks``."""

from d2f.tasks.grasp_selection import GraspChoice, select_grasp

__all__ = ["GraspChoice", "select_grasp"]
