"""The clients people train with open every registered id by name: TorchRL's ``GymEnv`` (with
its ``check_env_specs``), Gymnasium's vector envs and SB3's vectorised envs."""

from __future__ import annotations

import numpy as np
import pytest

import hand_env  # noqa: F401  (registers the ids)
from hand_env.registration import ENV_IDS

CASES = [(env_id, mode) for env_id in ENV_IDS for mode in ("joint", "fingertip")]


@pytest.mark.integration
@pytest.mark.parametrize(("env_id", "mode"), CASES)
def test_torchrl_opens_every_id_by_name_and_its_specs_check(env_id: str, mode: str) -> None:
    pytest.importorskip("torchrl", reason="the torchrl extra (pip install '.[torchrl]')")
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(env_id, action_mode=mode, tools="paper")
    check_env_specs(env)
    rollout = env.rollout(5)
    size = 97 if ENV_IDS[env_id].get("task") == "table" else 82
    assert tuple(rollout["observation"].shape) == (5, size)


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_gymnasium_and_sb3_vector_envs_step_every_id(env_id: str) -> None:
    import gymnasium as gym
    from stable_baselines3.common.env_util import make_vec_env

    vector = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync", tools="paper")
    obs, _ = vector.reset(seed=0)
    obs, reward, terminated, truncated, _ = vector.step(vector.action_space.sample())
    assert obs.shape[0] == 2 and reward.shape == (2,) and np.all(np.isfinite(obs))
    vector.close()
    sb3 = make_vec_env(env_id, n_envs=2, seed=0, env_kwargs={"tools": "paper"})
    obs = sb3.reset()
    obs, reward, done, _ = sb3.step(np.stack([sb3.action_space.sample() for _ in range(2)]))
    assert obs.shape[0] == 2 and reward.shape == (2,)
    sb3.close()
