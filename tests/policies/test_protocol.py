"""``toolgrasp-eval``: the benchmark's protocol on a named policy, an SB3 model or a factory."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest

from policies.baselines.fist import ScriptedClosePolicy
from policies.benchmark.protocol import Protocol, evaluate_protocol, load_policy, main


def make_fist(env: gym.Env) -> ScriptedClosePolicy:
    """A factory as ``--policy module:factory`` names it."""
    return ScriptedClosePolicy(env.unwrapped.joint_names)


def test_a_factory_is_evaluated_under_the_protocol_into_a_row(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "row.json"
    ref = f"{__name__}:make_fist"
    argv = ["--policy", ref, "--name", "fist", "--splits", "paper", "--episodes-per-tool", "1"]
    assert main([*argv, "--json", str(out)]) == 0
    row = json.loads(out.read_text())["envs"]["ToolGrasp-v0"]
    paper = row["conditions"]["fist"]["paper"]
    assert row["policies"]["fist"]["paper"]["all"]["episodes"] == 5
    assert (
        0.0 <= paper["mean_over_conditions"] <= 1.0 and len(paper["mean_over_conditions_ci95"]) == 2
    )
    assert "ToolGrasp-v0 paper: | fist | **" in capsys.readouterr().out


def test_the_protocol_is_the_benchmarks_and_its_named_policies_come_from_the_registry() -> None:
    protocol = Protocol("ToolGrasp-v0", ("paper",), 1)
    policy, env = load_policy("scripted", protocol)
    row = evaluate_protocol(policy, env, protocol, "scripted")
    assert row["policies"]["scripted"]["paper"]["all"]["episodes"] == 5
    assert Protocol("ToolGraspTable-v1").presentations == 3 == Protocol().presentations
    # a policy the registry builds acts in the env of the protocol's id, its keywords fixed
    _, table = load_policy("scripted", Protocol("ToolGraspTable-v1", ("paper",)))
    assert table.unwrapped.config.rest_poses == ("standing",)


def test_bad_references_are_refused_naming_what_was_expected(tmp_path: Path) -> None:
    with pytest.raises(SystemExit):
        main(["--policy", "juggler", "--splits", "paper"])
    with pytest.raises(ValueError, match="splits \\['train'\\]: expected any of"):
        Protocol(splits=("train",))
    with pytest.raises(Exception, match="no such file"):
        load_policy(str(tmp_path / "missing.zip"), Protocol())
    with pytest.raises(Exception, match="has no attribute"):
        load_policy(f"{__name__}:no_such_factory", Protocol())


@pytest.mark.integration
def test_an_sb3_sac_model_writes_a_valid_row(tmp_path: Path) -> None:
    from stable_baselines3 import SAC

    env: Any = gym.make("ToolGrasp-v0", action_mode="fingertip", tools="paper")
    model = SAC("MlpPolicy", env, learning_starts=200, batch_size=64, seed=0, device="cpu")
    model.learn(2000)
    model.save(tmp_path / "sac.zip")
    script = shutil.which("toolgrasp-eval")
    assert script is not None, "the toolgrasp-eval console script is not installed"
    out = tmp_path / "sac.json"
    result = subprocess.run(
        [script, "--policy", str(tmp_path / "sac.zip"), "--name", "sac", "--splits", "paper",
         "--episodes-per-tool", "1", "--json", str(out)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    row = json.loads(out.read_text())["envs"]["ToolGrasp-v0"]
    assert row["policies"]["sac"]["paper"]["all"]["episodes"] == 5


def test_a_residual_runs_agent_acts_on_the_network_its_run_names(tmp_path: Path) -> None:
    import dataclasses

    import numpy as np
    from stable_baselines3 import SAC

    from policies.bpnn.network import BPNNPolicy
    from policies.rl.residual import BPNNResidualWrapper
    from policies.rl.training import RunConfig
    from tests.policies.test_bpnn import synthetic

    bpnn = BPNNPolicy.fit(*synthetic())[0]
    bpnn.save(tmp_path / "bpnn.pt")
    run = tmp_path / "run"
    (run / "eval" / "models").mkdir(parents=True)
    config = RunConfig(algo="sac", bpnn=str(tmp_path / "bpnn.pt"), residual_scale=0.1)
    (run / "config.json").write_text(json.dumps(dataclasses.asdict(config)))
    wrapped = BPNNResidualWrapper(gym.make("ToolGrasp-v0", action_mode="fingertip"), bpnn)
    agent = SAC("MlpPolicy", wrapped, seed=0, device="cpu", buffer_size=100)
    agent.save(run / "eval" / "models" / "0.zip")  # an evaluated model, two folders down

    policy, env = load_policy(str(run / "eval" / "models" / "0.zip"), Protocol())
    assert isinstance(env, BPNNResidualWrapper) and env.scale == 0.1
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs, deterministic=True)
    assert np.asarray(action).shape == (15,)
    with pytest.raises(Exception, match="a residual run's agent on the 'use' task"):
        load_policy(str(run / "eval" / "models" / "0.zip"), Protocol("ToolGraspTable-v0"))
