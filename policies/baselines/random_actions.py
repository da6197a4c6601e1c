"""Uniform random actions (the floor every benchmark table starts from)."""

from __future__ import annotations

from typing import Any

import numpy as np

from policies.base import PolicyBase

__all__ = ["RandomPolicy"]


class RandomPolicy(PolicyBase):
    """Uniform actions in [-1, 1]^n from a seeded generator, with an SB3-like ``predict``; the
    generator runs on across episodes (``reset`` keeps it), so a run of episodes is seeded
    once."""

    def __init__(self, action_dim: int, seed: int = 0) -> None:
        if action_dim < 1:
            raise ValueError(f"action_dim = {action_dim}: expected a positive integer")
        self.action_dim = action_dim
        self._rng = np.random.default_rng(seed)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        obs = np.asarray(observation)
        shape = (self.action_dim,) if obs.ndim == 1 else (obs.shape[0], self.action_dim)
        return self._rng.uniform(-1.0, 1.0, shape).astype(np.float32), None
