"""What every ToolGrasp policy is: an SB3-style ``predict``.

A policy maps one observation to one action, as Stable-Baselines3's models do, so that an SB3
agent, the planner, the BPNN and the baselines are evaluated by the same loop
(:func:`policies.benchmark.evaluation.evaluate`).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

__all__ = ["Policy"]


class Policy(Protocol):
    """``predict(observation, state, episode_start, deterministic) -> (action, state)``."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...
