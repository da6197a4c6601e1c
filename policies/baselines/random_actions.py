"""Uniform random actions (the floor every benchmark table starts from)."""

from __future__ import annotations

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

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        n = () if observation.ndim == 1 else (len(observation),)
        return self._rng.uniform(-1.0, 1.0, (*n, self.action_dim)).astype(np.float32)
