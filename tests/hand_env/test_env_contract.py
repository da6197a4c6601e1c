"""The contract every registered id meets, in every action mode, through ``gym.make``.

In the manner of Gymnasium's ``tests/envs/test_envs.py``: both env checkers (Gymnasium's and
Stable-Baselines3's), determinism (the same seed and actions give the same episode, another
seed another start), pickling (a pickled env goes on identically), and bad input refused with
a message naming what was expected.
"""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import hand_env  # noqa: F401  (registers the ids)
from hand_env.registration import ENV_IDS
from hand_env.tasks import ACTION_MODES

CASES = [(env_id, mode) for env_id in ENV_IDS for mode in ACTION_MODES]
IDS = [f"{env_id}-{mode}" for env_id, mode in CASES]


def make(env_id: str, mode: str) -> gym.Env:
    return gym.make(env_id, action_mode=mode, tools="test")


def episode(env: gym.Env, seed: int, steps: int = 40) -> list[tuple]:
    """The first ``steps`` transitions of a seeded episode under seeded uniform actions."""
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    trace: list[tuple] = [(obs, info["target_state"], info["tool_kind"])]
    for _ in range(steps):
        action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward, terminated, truncated, info["is_success"]))
        if terminated or truncated:
            break
    return trace


def assert_same(a: list[tuple], b: list[tuple]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize(("env_id", "mode"), CASES, ids=IDS)
def test_both_env_checkers_pass(env_id: str, mode: str) -> None:
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = make(env_id, mode)
    assert env.spec is not None and env.spec.max_episode_steps == env.unwrapped.task.length
    gym_check(env.unwrapped, skip_render_check=True)
    sb3_check(make(env_id, mode), warn=True)


@pytest.mark.parametrize(("env_id", "mode"), CASES, ids=IDS)
def test_the_same_seed_and_actions_give_the_same_episode(env_id: str, mode: str) -> None:
    assert_same(episode(make(env_id, mode), seed=3), episode(make(env_id, mode), seed=3))
    first = make(env_id, mode).reset(seed=1)[0]
    assert not np.array_equal(first, make(env_id, mode).reset(seed=2)[0])


@pytest.mark.parametrize(("env_id", "mode"), CASES, ids=IDS)
def test_a_pickled_env_goes_on_identically(env_id: str, mode: str) -> None:
    env = gym.make(env_id, action_mode=mode, tools="test", pulse_time=0.16).unwrapped
    env.reset(seed=5)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.config == env.config
    rng = np.random.default_rng(0)
    a, b = env.reset(), clone.reset()  # the pickled random state draws the same episode
    np.testing.assert_array_equal(a[0], b[0])
    for _ in range(20):
        action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
        x, y = env.step(action), clone.step(action)
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1:4] == y[1:4]


@pytest.mark.parametrize(("env_id", "mode"), CASES, ids=IDS)
def test_bad_input_is_refused_naming_what_was_expected(env_id: str, mode: str) -> None:
    env = make(env_id, mode).unwrapped
    shape = env.action_space.shape
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        env.step(np.zeros(shape, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=rf"action has shape \(5,\): expected \({shape[0]},\)"):
        env.step(np.zeros(5, np.float32))
    with pytest.raises(ValueError, match="action has non-finite values at indices"):
        env.step(np.full(shape, np.nan, np.float32))
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'frameskip'.*frame_skip"):
        gym.make(env_id, frameskip=4)
