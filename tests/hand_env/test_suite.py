"""The dm_env interface: dm_env's own conformance tests, and the same episodes as Gymnasium's."""

from __future__ import annotations

import unittest

import dm_env
import numpy as np
import pytest
from dm_env import test_utils

from hand_env import ToolGraspEnv, suite


class HoldTaskConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self) -> dm_env.Environment:
        return suite.load("hold", {"random": 0}, {"tools": "paper"})


class UseTaskConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self) -> dm_env.Environment:
        return suite.load("use", {"random": 0}, {"tools": "test", "action_mode": "fingertip"})


@pytest.mark.parametrize("task", ["hold", "use"])
def test_same_seed_and_actions_same_trajectory_through_both_interfaces(task: str) -> None:
    dm = suite.load(task, {"random": 7}, {"tools": "test"})
    gym_env = ToolGraspEnv(task=task, tools="test")
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (2 * gym_env.schedule.length + 5, 21)).astype(np.float32)
    first = dm.reset()
    obs, _ = gym_env.reset(seed=7)
    np.testing.assert_array_equal(np.concatenate(list(first.observation.values())), obs)
    episodes = 0
    for a in actions:
        step = dm.step(a)
        if step.first():  # the dm_env episode ended the step before: a new one began
            obs, _ = gym_env.reset()
            episodes += 1
        else:
            obs, reward, terminated, truncated, _ = gym_env.step(a)
            assert step.reward == reward
            assert step.last() == (terminated or truncated)
            assert step.discount == (0.0 if terminated else 1.0)
        np.testing.assert_array_equal(np.concatenate(list(step.observation.values())), obs)
    assert episodes >= 1


def test_specs_name_the_slices_and_bad_names_are_refused() -> None:
    env = suite.load("use")
    spec = env.observation_spec()
    assert list(spec)[:3] == ["qpos", "qvel", "fingertips"] and spec["target_state"].shape == (1,)
    assert env.action_spec().shape == (21,) and env.action_spec().maximum.max() == 1.0
    with pytest.raises(ValueError, match="task_name = 'juggle'"):
        suite.load("juggle")
    with pytest.raises(ValueError, match=r"unknown task_kwargs \['time_limit'\]"):
        suite.load("use", {"time_limit": 3})
