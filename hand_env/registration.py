"""Gymnasium registration of the ToolGrasp environments."""

from __future__ import annotations

import gymnasium as gym

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "register_envs"]

ENV_ID = "ToolGrasp-v0"
MAX_EPISODE_STEPS = 90
"""Control steps of the default schedule: close 25 + release 10 + perturb 30 + operate 25."""


def register_envs() -> None:
    """Register ``ToolGrasp-v0`` (idempotent)."""
    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="hand_env.env:ToolGraspEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
