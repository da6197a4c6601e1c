"""policies.rl.training: run settings are checked up front, and resuming is refused with the
difference named when the settings do not match the saved run."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from policies.rl.training import RunConfig, TrainingError, best_evaluation, check_resumable, train


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("mode", "joints", "RunConfig.mode = 'joints': expected one of"),
        ("algo", "td3", "RunConfig.algo = 'td3': expected one of"),
        ("steps", 0, "RunConfig.steps = 0: expected a positive integer"),
        ("n_envs", 1.5, "RunConfig.n_envs = 1.5: expected a positive integer"),
        ("eval_every", -1, "RunConfig.eval_every = -1"),
        ("residual_scale", 0.0, "RunConfig.residual_scale = 0.0: expected a positive number"),
        ("torch_threads", 0, "RunConfig.torch_threads = 0"),
        ("eval_tools", "validation", "RunConfig.eval_tools = 'validation': expected a split"),
        ("gamma", 1.5, "RunConfig.gamma = 1.5: expected a number in (0, 1]"),
        ("residual_penalty", -0.1, "RunConfig.residual_penalty = -0.1: expected a number >= 0"),
        ("critic_warmup_steps", -5, "RunConfig.critic_warmup_steps = -5: expected an integer"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(field: str, value: object, message: str) -> None:
    with pytest.raises(TrainingError, match=message.replace("(", r"\(").replace(".", r"\.")):
        RunConfig(**{field: value})  # type: ignore[arg-type]


def test_settings_that_do_not_fit_the_mode_or_algorithm_are_refused() -> None:
    with pytest.raises(TrainingError, match="the penalty is on a residual's size"):
        RunConfig(mode="fingertip", residual_penalty=0.1)
    with pytest.raises(TrainingError, match="the warm-up holds PPO's actor"):
        RunConfig(algo="sac", critic_warmup_steps=1000)
    assert RunConfig(task="table", env_id="ToolGraspTable-v1").env_id == "ToolGraspTable-v1"
    for env_id, task in (("ToolGraspTable-v1", "use"), ("ToolGrasp-v0", "table"), ("X-v0", "use")):
        with pytest.raises(TrainingError, match=f"RunConfig.env_id = '{env_id}' with task"):
            RunConfig(task=task, env_id=env_id)


def test_residual_runs_need_a_readable_bpnn_before_any_env_starts(tmp_path: Path) -> None:
    with pytest.raises(TrainingError, match="residual mode needs a BPNN checkpoint"):
        train(RunConfig(mode="residual", out=str(tmp_path / "a")))
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(TrainingError, match="not a readable BPNN checkpoint"):
        train(RunConfig(mode="residual", bpnn=str(tmp_path / "bad.pt"), out=str(tmp_path / "b")))
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_resuming_allows_only_the_resumable_settings_to_change() -> None:
    saved = dataclasses.asdict(RunConfig(mode="joint", steps=10_000, seed=3))
    # more steps, other logging and checkpoint cadence: a resume
    check_resumable(saved, RunConfig(mode="joint", steps=20_000, seed=3, eval_every=500), 10_240)
    with pytest.raises(TrainingError, match="seed 3 -> 4"):
        check_resumable(saved, RunConfig(mode="joint", steps=20_000, seed=4), 10_240)
    with pytest.raises(TrainingError, match="mode 'joint' -> 'fingertip'"):
        check_resumable(saved, RunConfig(mode="fingertip", steps=20_000, seed=3), 10_240)
    # fewer steps than the run has trained and was planned for: refused
    with pytest.raises(TrainingError, match="more than the 5000 steps asked for"):
        check_resumable(saved, RunConfig(mode="joint", steps=5_000, seed=3), 10_240)
    # a run interrupted at 4096 of 10000 steps may be resumed to a shorter total
    check_resumable(saved, RunConfig(mode="joint", steps=6_000, seed=3), 4_096)


def test_a_run_saved_before_a_setting_existed_resumes_at_its_default() -> None:
    saved = dataclasses.asdict(RunConfig(mode="joint", steps=10_000))
    del saved["normalize_reward"], saved["gamma"]
    check_resumable(saved, RunConfig(mode="joint", steps=20_000), 10_240)
    with pytest.raises(TrainingError, match="normalize_reward False -> True"):
        check_resumable(saved, RunConfig(mode="joint", steps=20_000, normalize_reward=True), 10)


def test_the_model_kept_is_the_evaluated_one_of_highest_success_then_return(
    tmp_path: Path,
) -> None:
    evaluations = tmp_path / "eval"
    (evaluations / "models").mkdir(parents=True)
    returns = np.array([[5.0] * 4, [1.0] * 4, [3.0] * 4, [9.0] * 4, [3.0] * 4])
    np.savez(
        evaluations / "evaluations.npz",
        timesteps=[0, 512, 1024, 1536, 2048],
        results=returns,
        ep_lengths=np.ones((5, 4)),
        successes=[[1, 1, 0, 0], [1, 1, 1, 0], [1, 1, 1, 0], [1, 0, 0, 0], [1, 1, 1, 0]],
    )
    with pytest.raises(TrainingError, match="no evaluated model"):
        best_evaluation(tmp_path)
    for step in (0, 512, 1024, 1536, 2048):
        (evaluations / "models" / f"{step}.zip").write_bytes(b"model")
    # 512, 1024 and 2048 succeed equally often: 1024 and 2048 return more, 1024 is earlier
    assert best_evaluation(tmp_path) == (evaluations / "models" / "1024.zip", 1024, 0.75)
    (evaluations / "models" / "1024.zip").unlink()  # an evaluation whose model was not saved
    assert best_evaluation(tmp_path)[1:] == (2048, 0.75)


@pytest.mark.integration
def test_the_warm_up_holds_the_actor_and_the_reward_normalizer_resumes(tmp_path: Path) -> None:
    import pickle

    import torch
    from stable_baselines3 import PPO

    from policies.bpnn.network import BPNNPolicy
    from tests.policies.test_bpnn import synthetic

    BPNNPolicy.fit(*synthetic())[0].save(tmp_path / "bpnn.pt")
    out = tmp_path / "run"
    settings = {
        "mode": "residual",
        "bpnn": str(tmp_path / "bpnn.pt"),
        "out": str(out),
        "eval_every": 1024,
        "eval_episodes": 1,
        "checkpoint_every": 1024,
        "progress_bar": False,
        "tensorboard": False,
        "critic_warmup_steps": 1024,
        "normalize_reward": True,
        "residual_penalty": 0.1,
    }

    def weights(path: Path) -> dict[str, torch.Tensor]:
        return PPO.load(path, device="cpu").policy.state_dict()

    train(RunConfig(steps=1024, **settings))  # type: ignore[arg-type]  # one rollout, warm-up
    start, warmed = weights(out / "eval" / "models" / "0.zip"), weights(out / "model.zip")
    actor = [k for k in start if k.startswith(("mlp_extractor.policy_net", "action_net"))]
    critic = [k for k in start if k.startswith(("mlp_extractor.value_net", "value_net"))]
    assert actor and critic
    assert all(torch.equal(start[k], warmed[k]) for k in [*actor, "log_std"])
    assert not all(torch.equal(start[k], warmed[k]) for k in critic)
    normalizer = out / "checkpoints" / "latest_vecnormalize.pkl"
    assert normalizer.is_file()

    train(RunConfig(steps=2048, **settings))  # type: ignore[arg-type]  # resumed, past the warm-up
    assert not all(torch.equal(warmed[k], weights(out / "model.zip")[k]) for k in actor)
    with normalizer.open("rb") as f:  # its statistics went on from the checkpoint's
        assert pickle.load(f).ret_rms.count > 1.5 * 1024


def test_a_zeroed_action_layer_acts_zero_for_ppo_and_sac() -> None:
    import gymnasium as gym
    from stable_baselines3 import PPO, SAC

    from policies.rl.training import zero_action_layer

    env = gym.make("ToolGrasp-v0", action_mode="fingertip", tools="paper")
    obs, _ = env.reset(seed=0)
    for model in (
        PPO("MlpPolicy", env, device="cpu", seed=0),
        SAC("MlpPolicy", env, device="cpu", seed=0, buffer_size=100),
    ):
        before, _ = model.predict(obs, deterministic=True)
        zero_action_layer(model)
        after, _ = model.predict(obs, deterministic=True)
        assert np.any(before != 0) and np.all(after == 0), type(model).__name__
