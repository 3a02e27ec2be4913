"""d2f.pusht — the simulated Push-T domain (paper Sec. III-C "Simulated Push-T Domain", appendix
"Particle Dynamics Model" and "Push-T Planning Details").

Particles of the scene from four fused cameras, the contact-making push primitive, dynamics models
behind one interface (heuristic, pose, particle), random-transition collection, and the
random-shooting planner that follows the T's 3D object flow. Import explicitly:
``from d2f import pusht``. Importing it does not import torch; the learned models do.

Reproduce the shipped checkpoints (``d2f/pusht/checkpoints/*.pt``, each with a .json sidecar holding
its command, seed and the data's command) and the ablation (`python/d2f/pusht/RESULTS.md`):

    d2f pusht collect --n 500 --seed 1000          # -> build/pusht/transitions.npz
    d2f pusht train --model pose --seed 0          # the paper's pose model
    d2f pusht train --model pose-block --seed 0    # ours: the push in the block's frame
    d2f pusht train --model particle --seed 0 --epochs N
    d2f eval --task push_t --dynamics particle pose pose-block heuristic --trials 100 --out build/pusht/eval

The evaluation's flow is extracted from the Push-T dream (`d2f.pusht.dream`) and its observation is
rendered (the T's pose registered to the four cameras' points) or tracked (the flow's points tracked
through every push, `d2f.pusht.track`). The pipeline reads only the cameras' RGB-D and calibration:
the T is segmented from RGB-D (`d2f.pusht.segment`) and the replanning stops on the planner's own
estimate; the simulator is the dreamer's, the judge's and data collection's only (`d2f.sim.oracle`).
``--oracle`` keeps the simulator's shortcuts as a named upper bound (see `d2f.pusht.eval`).
"""

from d2f.pusht.shape import TShape, pose2d, pose_from_2d
from d2f.pusht.particles import FEATURES, Particles, observe_particles, push_features
from d2f.pusht.pushes import Push, sample_pushes

__all__ = [
    "FEATURES",
    "Particles",
    "Push",
    "TShape",
    "observe_particles",
    "pose2d",
    "pose_from_2d",
    "push_features",
    "sample_pushes",
]
