"""A residual on the BPNN's action, as a Gymnasium wrapper for SB3 agents.

In ``ToolGrasp-v0`` the wrapped env must be in ``action_mode="fingertip"``. At each reset the
BPNN plans the tool from the observation's features; every step the agent's action ``r`` in
[-1, 1]^15 is scaled by ``scale`` and added to that plan:

    env action = clip(bpnn_action + scale * r, -1, 1)

in the env's fingertip units (each coordinate normalized to its finger's workspace box, so
``scale = 0.2`` lets the agent move a fingertip target by up to a tenth of its box). With
``r = 0`` the wrapped env behaves exactly as the BPNN alone. The BPNN may come with its
trigger servo (a :class:`~policies.planner.servo.ServoedPolicy`, as the benchmark runs it): its
action then changes from step to step, so it is asked again after each step. With
``include_base_action`` (the default) the BPNN's action is appended to the observation.

In ``ToolGraspTable-v0`` (joint mode) the policy is a
:class:`~policies.bpnn.table.BPNNTablePolicy`: its action (the wrist's motion, then the
fingers' joint targets) changes every step, so it is asked again after each step, and the
residual, of the same 27 values, is added to it in the same way.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from policies.bpnn.network import BPNNPolicy
from policies.bpnn.table import BPNNTablePolicy
from policies.planner.servo import ServoedPolicy

__all__ = ["BPNNResidualWrapper", "ResidualPenalty"]


class BPNNResidualWrapper(gym.Wrapper):
    """Residual actions on top of the BPNN's plan (see the module docstring).

    Args:
        env: ToolGrasp-v0 in fingertip mode, or ToolGraspTable-v0 in joint mode (possibly
            wrapped, e.g. by a TimeLimit).
        policy: the trained BPNN (ToolGrasp-v0; alone or with its trigger servo), or the
            BPNN's table policy.
        scale: residual scale in fingertip units (> 0).
        include_base_action: append the BPNN's 15-value action to the observation.
    """

    def __init__(
        self,
        env: gym.Env,
        policy: BPNNPolicy | ServoedPolicy | BPNNTablePolicy,
        scale: float = 0.2,
        include_base_action: bool = True,
    ) -> None:
        super().__init__(env)
        from hand_env.env import ToolGraspEnv

        config = getattr(env.unwrapped, "config", None)
        on_table = isinstance(env.unwrapped, ToolGraspEnv) and env.unwrapped.config.task == "table"
        wanted = "joint" if on_table else "fingertip"
        if config is None or getattr(config, "action_mode", None) != wanted:
            raise ValueError(
                "BPNNResidualWrapper needs ToolGrasp-v0 with action_mode='fingertip' or "
                f"ToolGraspTable-v0 with action_mode='joint', got {env.unwrapped!r}"
            )
        in_hand = isinstance(policy, BPNNPolicy) or (
            isinstance(policy, ServoedPolicy) and isinstance(policy.policy, BPNNPolicy)
        )
        if (on_table and not isinstance(policy, BPNNTablePolicy)) or (not on_table and not in_hand):
            raise ValueError(
                f"policy {type(policy).__name__} on {type(env.unwrapped).__name__}: expected "
                "a BPNNPolicy (alone or in a ServoedPolicy) on ToolGrasp-v0 and a "
                "BPNNTablePolicy on ToolGraspTable-v0"
            )
        # the table policy's action and a servoed one move every step
        self._per_step = not isinstance(policy, BPNNPolicy)
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale = {scale!r}: expected a positive number")
        self.policy = policy
        self.scale = float(scale)
        self.include_base_action = include_base_action
        n = int(np.prod(env.action_space.shape or (0,)))
        self.action_space = spaces.Box(-1.0, 1.0, (n,), dtype=np.float32)
        if include_base_action:
            inner = env.observation_space
            assert isinstance(inner, spaces.Box)
            self.observation_space = spaces.Box(
                np.concatenate([inner.low, -np.ones(n, np.float32)]),
                np.concatenate([inner.high, np.ones(n, np.float32)]),
                dtype=np.float32,
            )
        self._base = np.zeros(n, dtype=np.float32)

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        if not self.include_base_action:
            return obs
        return np.concatenate([obs, self._base]).astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._base = self.policy.predict(obs)[0]
        info["bpnn_action"] = self._base.copy()
        return self._observe(obs), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        residual = np.asarray(action, dtype=np.float64)
        if residual.shape != self._base.shape or not np.all(np.isfinite(residual)):
            raise ValueError(
                f"residual action of shape {residual.shape} with values {residual.tolist()}: "
                f"expected {self._base.shape} finite values in [-1, 1]"
            )
        combined = np.clip(
            self._base + self.scale * np.clip(residual, -1.0, 1.0), -1.0, 1.0
        ).astype(np.float32)
        obs, reward, terminated, truncated, info = self.env.step(combined)
        if self._per_step:
            self._base = self.policy.predict(obs)[0]
        return self._observe(obs), float(reward), terminated, truncated, info


class ResidualPenalty(gym.Wrapper):
    """A training reward less ``weight`` times the residual action's mean square (each value
    clipped to [-1, 1]), over a :class:`BPNNResidualWrapper`: moving off the BPNN's action
    then has to pay for itself. The info's ``residual_penalty`` is what was taken off."""

    def __init__(self, env: gym.Env, weight: float) -> None:
        super().__init__(env)
        if not (np.isfinite(weight) and weight >= 0):
            raise ValueError(f"weight = {weight!r}: expected a number >= 0")
        self.weight = float(weight)

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        residual = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        penalty = self.weight * float(np.mean(residual**2))
        info["residual_penalty"] = penalty
        return obs, float(reward) - penalty, terminated, truncated, info
