"""Gymnasium registration of the ToolGrasp environments."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

__all__ = [
    "ENV_ID",
    "ENV_IDS",
    "HOLD_ENV_ID",
    "MAX_EPISODE_STEPS",
    "TABLE_ENV_ID",
    "TABLE_MAX_EPISODE_STEPS",
    "TABLE_V1_ENV_ID",
    "VERSION_HISTORY",
    "id_keywords",
    "register_envs",
]

ENV_ID = "ToolGrasp-v0"
HOLD_ENV_ID = "ToolGraspHold-v0"
TABLE_ENV_ID = "ToolGraspTable-v0"
TABLE_V1_ENV_ID = "ToolGraspTable-v1"
MAX_EPISODE_STEPS = 90
"""Control steps of the default schedule: close 25 + release 10 + perturb 30 + operate 25."""
TABLE_MAX_EPISODE_STEPS = 180
"""Control steps of the table task's default schedule: grasp 75 + lift 25 + hold 25 +
perturb 30 + operate 25."""

ENV_IDS: dict[str, dict[str, Any]] = {
    ENV_ID: {},  # the default task (use)
    HOLD_ENV_ID: {"task": "hold"},
    TABLE_ENV_ID: {"task": "table"},
    TABLE_V1_ENV_ID: {"task": "table", "rest_poses": ("standing",)},
}
"""Each registered id and the keywords it fixes."""
_MAX_STEPS = {TABLE_ENV_ID: TABLE_MAX_EPISODE_STEPS, TABLE_V1_ENV_ID: TABLE_MAX_EPISODE_STEPS}

_TABLE_HISTORY = (
    "v0 (ToolGrasp 1.0.0): the table task, every tool lying; before 1.0.0 it changed "
    "behaviour without a new version (CHANGELOG.md says when and how)",
    "v1 (ToolGrasp 1.1.0): every gun and clamp that stays up stands (a gun on its grip's "
    "end, a clamp on its handles' ends), so that a hand can take it as it is held to be used; "
    "every other tool lies, its episodes those of v0",
)
VERSION_HISTORY: dict[str, tuple[str, ...]] = {
    ENV_ID: (
        "v0 (ToolGrasp 1.0.0): the use task (commanded states, use loads, contact gates); "
        "before 1.0.0 the id meant the hold task, and changed behaviour without a new version "
        "(CHANGELOG.md says when and how)",
    ),
    HOLD_ENV_ID: ("v0 (ToolGrasp 1.0.0): the hold task, the default of ToolGrasp 0.1.0",),
    TABLE_ENV_ID: _TABLE_HISTORY,
    TABLE_V1_ENV_ID: _TABLE_HISTORY,
}
"""Each registered id's versions, oldest first: what each version is."""


def id_keywords(env_id: str) -> dict[str, Any]:
    """The keywords registered ``env_id`` fixes beyond its task (``ToolGraspTable-v1``: its
    ``rest_poses``), for code that builds the id's env by its task; ``ValueError`` for an id
    that is not ToolGrasp's."""
    if env_id not in ENV_IDS:
        raise ValueError(f"env id {env_id!r}: expected one of {list(ENV_IDS)}")
    return {k: v for k, v in ENV_IDS[env_id].items() if k != "task"}


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` (idempotent)."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="hand_env.env:ToolGraspEnv",
            max_episode_steps=_MAX_STEPS.get(env_id, MAX_EPISODE_STEPS),
            kwargs=dict(kwargs),
        )
