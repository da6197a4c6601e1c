"""What every ToolGrasp policy is: SB3's ``predict``, and ``reset`` between episodes.

A policy maps one observation to one action, as Stable-Baselines3's models do, so that an SB3
agent, the planner, the BPNN and the baselines are evaluated by the same loop
(:func:`policies.benchmark.evaluation.evaluate`), which calls ``reset`` before each episode
and passes ``episode_start`` on its first step. :class:`PolicyBase` holds the parts the
project's own policies share.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

__all__ = ["Policy", "PolicyBase"]


class Policy(Protocol):
    """``predict(observation, state, episode_start, deterministic) -> (action, state)`` and
    ``reset()``."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...

    def reset(self) -> None: ...


class PolicyBase:
    """The shared parts of the project's policies: SB3's ``predict``, which tells
    :meth:`compute_action` whether the observation opens an episode; a ``reset`` that forgets
    nothing (a policy with per-episode state overrides it)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The action for ``observation`` (a batch where the policy takes batches), and no
        recurrent state. The project's policies are deterministic; ``deterministic`` is
        accepted for SB3 compatibility."""
        obs = np.asarray(observation)
        return self.compute_action(obs, self.episode_begins(obs, episode_start)), None

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        """The action for ``observation``; ``first``: it opens an episode."""
        raise NotImplementedError

    def reset(self) -> None:
        """Forget the current episode (the evaluator calls it before each one)."""

    @staticmethod
    def episode_begins(observation: np.ndarray, episode_start: Any = None) -> bool:
        """Whether ``observation`` opens an episode: ``episode_start`` where the caller gives
        it (SB3's convention), else the observation's phase progress (its last value, in
        every env's layout) at 0, which only a reset's observation has."""
        if episode_start is not None:
            return bool(np.any(episode_start))
        return float(np.asarray(observation).reshape(-1)[-1]) == 0.0
