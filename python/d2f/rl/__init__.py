"""Reinforcement learning with 3D object flow as the reward (paper, "How effective is 3D object flow
as a reward"; appendix "Open Door Reinforcement Learning Details"; issue 15).

- `FlowReward` — the 3D-object-flow reward, for any environment: the reference flow in the object's
  frame in, (current particles, end-effector position) per step in, the reward out.
- `state_reward` — the handcrafted object-state reward (robosuite's Door).
- `ReferenceFlow`, `reference_flow` — P_{1:T}: the door opening by itself, dreamed and extracted with
  `d2f.flow`, in the door frame.
- `DoorEnv` — Open Door as a Gymnasium environment on the Bullet engine (needs d2f[rl]).
- `EMBODIMENTS` — the Franka Panda, Spot Arm (planar floating base) and GR1 (right arm and hand).
- `d2f.rl.scripted` — a hand-written opener for every embodiment (proof each body can open the door).
"""

from d2f.rl.embodiments import EMBODIMENTS, Embodiment, embodiment
from d2f.rl.reference import ReferenceFlow, reference_flow
from d2f.rl.reward import FlowReward, state_reward

__all__ = ["DoorEnv", "EMBODIMENTS", "Embodiment", "FlowReward", "ReferenceFlow", "embodiment", "reference_flow",
           "state_reward"]


def __getattr__(name: str):
    if name == "DoorEnv":  # imports gymnasium (d2f[rl]) only when asked for
        from d2f.rl.env import DoorEnv

        return DoorEnv
    raise AttributeError(f"module 'd2f.rl' has no attribute {name!r}")
