"""`ActorPolicy`: a trained SAC policy's deterministic action, in numpy, from the actor's weights alone.

SAC's deterministic action is tanh(μ(MLP(obs))) (stable-baselines3's ``SACPolicy`` with
``deterministic=True``; the door's action space is [−1, 1]⁷, so no rescaling follows). What a policy
folder ships is that network: ``actor.npz`` (the ReLU MLP's layers and μ, float32, ≈ 0.3 MB for
2 × 256) beside ``policy.json`` — not SB3's ``policy.zip`` (≈ 3.5 MB: two critics, their targets
and every optimiser state, needed only to go on training). Evaluating with it needs neither torch
nor stable-baselines3, and an embedded controller can run the same arithmetic.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["ActorPolicy", "actor_arrays", "export_actor", "shipped", "shipped_policies", "write_actor"]

ACTOR_FILE = "actor.npz"
_FORMAT = "d2f.rl.actor/1"
_SHIPPED = Path(__file__).resolve().parent / "policies"  # <embodiment>_<reward>/: actor.npz, policy.json, …


def shipped_policies() -> list[tuple[str, str]]:
    """The (embodiment, reward) pairs whose trained policy ships with d2f (``d2f/rl/policies``: the
    actor, the training sidecar with its exact command, the training log, the reference flow and the
    100-door evaluation)."""
    if not _SHIPPED.is_dir():
        return []
    return sorted(tuple(json.loads((d / "policy.json").read_text())[k] for k in ("embodiment", "reward"))
                  for d in _SHIPPED.iterdir() if (d / "policy.json").is_file() and (d / ACTOR_FILE).is_file())


def shipped(embodiment: str, reward: str) -> Path:
    """The folder of the shipped policy for ``embodiment`` and ``reward``; ValueError naming those
    that ship when it is not one of them."""
    d = _SHIPPED / f"{embodiment}_{reward}"
    if not (d / ACTOR_FILE).is_file():
        have = ", ".join(f"{e}/{r}" for e, r in shipped_policies()) or "none"
        raise ValueError(f"no shipped policy for {embodiment}/{reward} (shipped: {have}); train one with d2f rl train")
    return d


def actor_arrays(model) -> dict[str, np.ndarray]:
    """The arrays of an ``actor.npz`` for SB3 SAC ``model``'s actor (its ``latent_pi`` Linear/ReLU
    stack and ``mu``, float32), a copy. ValueError when the actor is not that shape (another
    algorithm, a feature extractor that is not a plain flatten)."""
    import torch.nn as nn

    actor = model.actor
    layers = [m for m in actor.latent_pi if isinstance(m, nn.Linear)]
    if not all(isinstance(m, (nn.Linear, nn.ReLU)) for m in actor.latent_pi) or not isinstance(actor.mu, nn.Linear):
        raise ValueError("expected an SB3 SAC actor: latent_pi of Linear and ReLU layers, mu a Linear layer")
    if getattr(actor, "use_sde", False):
        raise ValueError("a gSDE actor is not supported (its deterministic action is not tanh(mu))")
    arrays = {"format": np.array(_FORMAT), "layers": np.array(len(layers))}
    for i, m in enumerate(layers + [actor.mu]):
        arrays[f"W{i}"] = m.weight.detach().cpu().numpy().astype(np.float32).copy()
        arrays[f"b{i}"] = m.bias.detach().cpu().numpy().astype(np.float32).copy()
    return arrays


def write_actor(arrays: dict[str, np.ndarray], path: str | Path) -> None:
    """Writes `actor_arrays`' ``arrays`` to ``path`` atomically (no half-written file)."""
    from d2f._atomic import atomic_path

    with atomic_path(Path(path)) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)


def export_actor(model, path: str | Path) -> None:
    """Writes SB3 SAC ``model``'s actor to ``path`` atomically (`actor_arrays`, `write_actor`)."""
    write_actor(actor_arrays(model), path)


class ActorPolicy:
    """The deterministic policy of an ``actor.npz``: ``predict(obs)`` → (action, None), as SB3's
    ``predict(obs, deterministic=True)``."""

    def __init__(self, weights: list[tuple[np.ndarray, np.ndarray]]):
        self.weights = weights
        self.observation_dim = int(weights[0][0].shape[1])
        self.action_dim = int(weights[-1][0].shape[0])

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> "ActorPolicy":
        """The policy of `actor_arrays`' ``arrays`` (float64 arithmetic, as `load`)."""
        n = int(arrays["layers"])
        return cls([(np.asarray(arrays[f"W{i}"], np.float64), np.asarray(arrays[f"b{i}"], np.float64)) for i in range(n + 1)])

    @classmethod
    def load(cls, path: str | Path) -> "ActorPolicy":
        """ValueError (naming the file) when it is not an actor file."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                if str(z["format"]) != _FORMAT:
                    raise ValueError(f"{path}: not a d2f actor file (format {str(z['format'])!r})")
                weights = cls.from_arrays(z).weights
        except (OSError, KeyError, EOFError, ValueError) as e:
            if str(e).startswith(f"{path}:"):
                raise
            raise ValueError(f"{path}: not a d2f actor file ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
        for (W, b), (W2, _) in zip(weights, weights[1:]):
            if W.shape[0] != b.shape[0] or W2.shape[1] != W.shape[0]:
                raise ValueError(f"{path}: the layers' shapes do not chain")
        return cls(weights)

    def predict(self, obs, deterministic: bool = True):
        x = np.asarray(obs, dtype=np.float64).reshape(-1)
        if x.shape[0] != self.observation_dim:
            raise ValueError(f"expected an observation of {self.observation_dim} values, got {x.shape[0]}")
        for W, b in self.weights[:-1]:
            x = np.maximum(W @ x + b, 0.0)
        W, b = self.weights[-1]
        return np.tanh(W @ x + b).astype(np.float32), None
