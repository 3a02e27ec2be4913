"""d2f.pusht — the simulated Push-T domain (paper Sec. III-C "Simulated Push-T Domain", appendix
"Particle Dynamics Model" and "Push-T Planning Details").

Particles of the scene from four fused cameras, the contact-making push primitive, dynamics models
behind one interface (heuristic, pose, particle), random-transition collection, and the
random-shooting planner that follows the T's 3D object flow. Import explicitly:
``from d2f import pusht``. Importing it does not import torch; the learned models do.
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
