"""d2f.tasks — the paper's tasks end to end: the offline dreamer (``sim`` video generator), grasp
selection, ``run_task`` (``d2f run``) and ``evaluate_tasks`` (``d2f eval``). Import explicitly:
``from d2f import tasks``; the simulator is imported only when a run starts."""

from d2f.tasks.grasp_selection import GraspChoice, select_grasp
from d2f.tasks.specs import TASKS, TaskSpec, task_spec

__all__ = ["GraspChoice", "TASKS", "TaskSpec", "select_grasp", "task_spec"]
