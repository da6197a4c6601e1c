"""The residual wrapper: zero residual is the BPNN alone; the wrapped env passes checkers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from hand_env import Cylinder, ToolGraspEnv
from hand_env.control.controllers import FingertipController
from policies.bpnn.network import BPNNPolicy
from policies.rl.residual import BPNNResidualWrapper, ResidualPenalty
from tests.policies.test_bpnn import synthetic


@pytest.fixture(scope="module")
def bpnn() -> BPNNPolicy:
    features, gestures, tips = synthetic()
    return BPNNPolicy.fit(features, gestures, tips)[0]


def test_zero_residual_is_the_bpnn_alone(bpnn: BPNNPolicy) -> None:
    plain = ToolGraspEnv(tools=[Cylinder(radius=0.014)], action_mode="fingertip")
    wrapped = BPNNResidualWrapper(
        ToolGraspEnv(tools=[Cylinder(radius=0.014)], action_mode="fingertip"), bpnn
    )
    obs_a, _ = plain.reset(seed=3)
    obs_b, info = wrapped.reset(seed=3)
    np.testing.assert_array_equal(obs_b[:82], obs_a)
    np.testing.assert_array_equal(obs_b[82:], info["bpnn_action"])
    zero = np.zeros(15, dtype=np.float32)
    while True:
        action, _ = bpnn.predict(obs_a)
        obs_a, r_a, term_a, trunc_a, _ = plain.step(action)
        obs_b, r_b, term_b, trunc_b, _ = wrapped.step(zero)
        np.testing.assert_array_equal(obs_b[:82], obs_a)
        assert r_a == r_b and term_a == term_b and trunc_a == trunc_b
        if term_a or trunc_a:
            break


def test_residual_moves_the_targets_by_its_scale(bpnn: BPNNPolicy) -> None:
    env = ToolGraspEnv(tools=[Cylinder(radius=0.014)], action_mode="fingertip")
    wrapped = BPNNResidualWrapper(env, bpnn, scale=0.1)
    obs, info = wrapped.reset(seed=0)
    base = info["bpnn_action"]
    wrapped.step(np.ones(15, dtype=np.float32))
    expected = env.action_to_targets(np.clip(base + 0.1, -1, 1))
    assert isinstance(env.controller, FingertipController)
    np.testing.assert_allclose(env.controller.targets, expected, atol=1e-6)


def test_wrapper_contract(bpnn: BPNNPolicy) -> None:
    from stable_baselines3.common.env_checker import check_env

    wrapped = BPNNResidualWrapper(
        gym.make("hand_env:ToolGrasp-v0", action_mode="fingertip", tools="paper"), bpnn
    )
    check_env(wrapped)
    assert wrapped.observation_space.shape == (97,)
    with pytest.raises(ValueError, match="needs ToolGrasp-v0 with action_mode='fingertip'"):
        BPNNResidualWrapper(ToolGraspEnv(tools="paper"), bpnn)
    with pytest.raises(ValueError, match="scale = 0"):
        BPNNResidualWrapper(ToolGraspEnv(tools="paper", action_mode="fingertip"), bpnn, 0.0)
    wrapped.reset(seed=0)
    with pytest.raises(ValueError, match="residual action of shape"):
        wrapped.step(np.zeros(3))


def test_the_penalty_takes_the_residuals_mean_square_off_the_reward(bpnn: BPNNPolicy) -> None:
    def make() -> BPNNResidualWrapper:
        return BPNNResidualWrapper(
            ToolGraspEnv(tools=[Cylinder(radius=0.014)], action_mode="fingertip"), bpnn
        )

    plain, penalized = make(), ResidualPenalty(make(), weight=0.5)
    plain.reset(seed=1)
    penalized.reset(seed=1)
    residual = np.linspace(-2.0, 1.0, 15).astype(np.float32)  # clipped to [-1, 1] as it acts
    _, reward, *_ = plain.step(residual)
    _, penalized_reward, *_, info = penalized.step(residual)
    expected = 0.5 * float(np.mean(np.clip(residual, -1.0, 1.0) ** 2))
    assert info["residual_penalty"] == pytest.approx(expected)
    assert penalized_reward == pytest.approx(reward - expected)
    with pytest.raises(ValueError, match="weight = -1.0: expected a number >= 0"):
        ResidualPenalty(make(), weight=-1.0)
