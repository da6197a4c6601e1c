"""ToolGrasp for dm_env users (dm_control, Acme): ``hand_env.suite.load("use")``.

:class:`ToolGraspDmEnv` is a ``dm_env.Environment`` over a :class:`~hand_env.env.ToolGraspEnv`:
the same world, task objects and controllers step underneath, so an episode is the same
through either interface (a test checks it step for step). Observations are an ``OrderedDict``
of the env's named slices (``qpos``, ``fingertips``, ``target_state``, ...), each a bounded
float32 array spec; the action spec is the env's bounded ``[-1, 1]`` box. The discount is 1.0
on every step but a terminal one (the tool dropped: 0.0); an episode that ends by its time
limit (Gymnasium's truncation) ends with discount 1.0, as in dm_control. After a ``LAST`` step,
``step`` starts a new episode, as ``dm_env`` prescribes.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import dm_env
import numpy as np
from dm_env import specs
from gymnasium import spaces

from hand_env.env import ToolGraspEnv
from hand_env.tasks import TASK_NAMES

__all__ = ["TASK_NAMES", "ToolGraspDmEnv", "load"]


class ToolGraspDmEnv(dm_env.Environment):
    """A ``dm_env.Environment`` over ``env``; ``seed`` seeds its first episode (the later ones
    continue the env's generator, as a Gymnasium ``reset()`` without a seed does)."""

    def __init__(self, env: ToolGraspEnv, seed: int | None = None) -> None:
        self.env = env
        self._seed = seed
        self._needs_reset = True
        box = env.observation_space
        assert isinstance(box, spaces.Box)
        self._slices = env.observation_structure
        self._observation_spec = OrderedDict(
            (
                name,
                specs.BoundedArray(
                    (s.stop - s.start,), np.float32, box.low[s], box.high[s], name=name
                ),
            )
            for name, s in self._slices.items()
        )
        space = env.action_space
        assert isinstance(space, spaces.Box)
        self._action_spec = specs.BoundedArray(
            space.shape, np.float32, space.low, space.high, name="action"
        )

    def _observation(self, flat: np.ndarray) -> OrderedDict[str, np.ndarray]:
        return OrderedDict((name, flat[s].copy()) for name, s in self._slices.items())

    def reset(self) -> dm_env.TimeStep:
        obs, _ = self.env.reset(seed=self._seed)
        self._seed = None
        self._needs_reset = False
        return dm_env.restart(self._observation(obs))

    def step(self, action: Any) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        obs, reward, terminated, truncated, _ = self.env.step(np.asarray(action))
        observation = self._observation(obs)
        if terminated:
            self._needs_reset = True
            return dm_env.termination(reward, observation)
        if truncated:
            self._needs_reset = True
            return dm_env.truncation(reward, observation)
        return dm_env.transition(reward, observation)

    def observation_spec(self) -> OrderedDict[str, specs.BoundedArray]:
        return self._observation_spec

    def action_spec(self) -> specs.BoundedArray:
        return self._action_spec

    def close(self) -> None:
        self.env.close()


def load(
    task_name: str,
    task_kwargs: dict[str, Any] | None = None,
    environment_kwargs: dict[str, Any] | None = None,
) -> ToolGraspDmEnv:
    """A ToolGrasp task as a ``dm_env.Environment``, in the dm_control suite's style.

    Args:
        task_name: one of :data:`TASK_NAMES` (``"hold"``, ``"use"``; ``"table"``: over a
            :mod:`hand_env.tasks.table`).
        task_kwargs: ``{"random": seed}`` seeds the first episode (dm_control's key).
        environment_kwargs: any keyword the task's config takes (``tools``, ``action_mode``,
            reward weights, ...: ``hand_env.tasks.TASKS[task_name].config_type``).
    """
    if task_name not in TASK_NAMES:
        raise ValueError(f"task_name = {task_name!r}: expected one of {TASK_NAMES}")
    task_kwargs = dict(task_kwargs or {})
    seed = task_kwargs.pop("random", None)
    if task_kwargs:
        raise ValueError(f"unknown task_kwargs {sorted(task_kwargs)}: expected only 'random'")
    return ToolGraspDmEnv(ToolGraspEnv(task=task_name, **(environment_kwargs or {})), seed)
