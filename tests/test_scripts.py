"""The training scripts run end to end on tiny budgets, in subprocesses (as a user runs them)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.policies.test_bpnn import synthetic

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT)


@pytest.mark.integration
def test_finetune_sb3_trains_evaluates_checkpoints_and_resumes(tmp_path: Path) -> None:
    from policies.bpnn.network import BPNNPolicy

    features, gestures, tips = synthetic()
    BPNNPolicy.fit(features, gestures, tips)[0].save(tmp_path / "bpnn.pt")
    out = tmp_path / "run"
    common = [
        "--bpnn",
        str(tmp_path / "bpnn.pt"),
        "--out",
        str(out),
        "--eval-every",
        "512",
        "--eval-episodes",
        "1",
        "--checkpoint-every",
        "512",
        "--no-progress",
        "--no-tensorboard",
    ]
    script = str(ROOT / "scripts" / "finetune_sb3.py")
    result = run(script, "--mode", "residual", "--steps", "1024", *common)  # one rollout
    assert result.returncode == 0, result.stderr[-2000:]
    config = json.loads((out / "config.json").read_text())
    assert config["mode"] == "residual" and config["steps"] == 1024
    assert (out / "model.zip").is_file() and (out / "checkpoints" / "latest.zip").is_file()
    with np.load(out / "eval" / "evaluations.npz") as evaluations:
        # before the first step, then on the schedule; each evaluated model kept
        assert evaluations["timesteps"].tolist() == [0, 512, 1024] and "successes" in evaluations
        first_results = evaluations["results"].copy()
    assert sorted(p.name for p in (out / "eval" / "models").iterdir()) == [
        "0.zip",
        "1024.zip",
        "512.zip",
    ]
    kept = json.loads((out / "summary.json").read_text())["best_model"]
    assert (out / "best_model.zip").read_bytes() == (
        out / "eval" / "models" / f"{kept['steps']}.zip"
    ).read_bytes()
    monitor = out / "monitor" / "env0.monitor.csv"
    first_episodes = monitor.read_text().splitlines()

    # other settings, or fewer steps than the run has trained: refused, the run untouched
    refused = run(script, "--mode", "residual", "--steps", "2048", "--seed", "1", *common)
    assert refused.returncode != 0 and "seed 0 -> 1" in refused.stderr
    refused = run(script, "--mode", "residual", "--steps", "512", *common)
    assert refused.returncode != 0 and "more than the 512 steps asked for" in refused.stderr
    assert json.loads((out / "config.json").read_text())["steps"] == 1024

    # as if the run had gone on to evaluate at 1536 and died before its next checkpoint:
    # the resumed run drops that evaluation and makes its own
    with np.load(out / "eval" / "evaluations.npz") as evaluations:
        logged = {key: evaluations[key] for key in evaluations.files}
    np.savez(
        out / "eval" / "evaluations.npz",
        timesteps=[0, 512, 1024, 1536],
        results=np.vstack([logged["results"], [[-999.0]]]),
        ep_lengths=np.vstack([logged["ep_lengths"], [[1]]]),
        successes=np.vstack([logged["successes"], [[True]]]),
    )

    # a larger --steps extends the run and keeps what it logged
    result = run(script, "--mode", "residual", "--steps", "2048", *common)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "resuming from" in result.stdout
    assert json.loads((out / "summary.json").read_text())["steps"] == 2048
    with np.load(out / "eval" / "evaluations.npz") as evaluations:
        assert evaluations["timesteps"].tolist() == [0, 512, 1024, 1536, 2048]
        np.testing.assert_array_equal(evaluations["results"][:3], first_results)
        assert evaluations["results"][3, 0] != -999.0
    assert monitor.read_text().splitlines()[: len(first_episodes)] == first_episodes
    assert len(monitor.read_text().splitlines()) > len(first_episodes)


@pytest.mark.integration
def test_finetune_sb3_sac_resumes_with_its_replay_buffer(tmp_path: Path) -> None:
    from policies.bpnn.network import BPNNPolicy

    features, gestures, tips = synthetic()
    BPNNPolicy.fit(features, gestures, tips)[0].save(tmp_path / "bpnn.pt")
    out = tmp_path / "sac"
    common = ["--mode", "residual", "--algo", "sac", "--bpnn", str(tmp_path / "bpnn.pt")]
    common += ["--out", str(out), "--eval-every", "1000", "--checkpoint-every", "1000"]
    common += ["--no-progress", "--no-tensorboard"]
    script = str(ROOT / "scripts" / "finetune_sb3.py")
    result = run(script, "--steps", "150", *common)
    assert result.returncode == 0, result.stderr[-2000:]
    assert (out / "checkpoints" / "latest_replay_buffer.pkl").is_file()
    result = run(script, "--steps", "200", *common)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "replay buffer: 150 transitions restored" in result.stdout
    assert json.loads((out / "summary.json").read_text())["steps"] == 200


def test_finetune_sb3_refuses_residual_without_a_bpnn(tmp_path: Path) -> None:
    script = str(ROOT / "scripts" / "finetune_sb3.py")
    common = ["--mode", "residual", "--steps", "100", "--out", str(tmp_path / "r")]
    result = run(script, *common)
    assert result.returncode != 0 and "residual mode needs a BPNN checkpoint" in result.stderr
    (tmp_path / "bad.pt").write_text("not a checkpoint")
    result = run(script, *common, "--bpnn", str(tmp_path / "bad.pt"))
    assert result.returncode != 0
    last_line = result.stderr.strip().splitlines()[-1]  # the message, no traceback
    assert last_line.startswith("finetune_sb3.py: error: bpnn (--bpnn): ")
    assert "not a readable BPNN checkpoint" in result.stderr
    assert not (tmp_path / "r" / "config.json").exists()


def test_evaluate_script_prints_tables(tmp_path: Path) -> None:
    result = run(
        str(ROOT / "scripts" / "evaluate.py"),
        "--splits",
        "paper",
        "--policies",
        "scripted",
        "--json",
        str(tmp_path / "e.json"),
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "| all |" in result.stdout
    report = json.loads((tmp_path / "e.json").read_text())
    assert report["scripted"]["paper"]["all"]["episodes"] == 5
    assert report["provenance"]["command"][0] == "evaluate.py"
    assert "--policies" in report["provenance"]["command"]
    # the use task: one row per use condition and the mean over the conditions
    result = run(
        str(ROOT / "scripts" / "evaluate.py"),
        "--task",
        "use",
        "--splits",
        "paper",
        "--policies",
        "scripted",
        "--episodes-per-tool",
        "2",
        "--json",
        str(tmp_path / "u.json"),
    )
    assert result.returncode == 0, result.stderr[-2000:]
    use = json.loads((tmp_path / "u.json").read_text())["scripted"]["paper"]
    headline = ("all", "mean_over_conditions", "mean_over_conditions_ci95")
    conditions = {k for k in use if k not in headline}
    assert conditions <= {"clamp shut", "clamp half", "clamp open", "hold"} and "hold" in conditions
    assert use["all"]["episodes"] == 10
    rates = [use[c]["success_rate"] for c in conditions]
    assert use["mean_over_conditions"] == pytest.approx(sum(rates) / len(rates))
    lo, hi = use["mean_over_conditions_ci95"]
    assert 0.0 <= lo <= use["mean_over_conditions"] <= hi <= 1.0


def test_evaluate_script_runs_the_table_task_and_refuses_what_it_lacks(tmp_path: Path) -> None:
    args = ["--task", "table", "--splits", "paper", "--n", "2"]
    result = run(
        str(ROOT / "scripts" / "evaluate.py"),
        *args,
        "--policies",
        "random",
        "scripted",
        "--json",
        str(tmp_path / "t.json"),
    )
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads((tmp_path / "t.json").read_text())
    assert report["random"]["paper"]["all"]["episodes"] == 2
    assert report["random"]["paper"]["all"]["success_rate"] == 0.0
    assert "mean_over_conditions" in report["scripted"]["paper"]
    refused = run(str(ROOT / "scripts" / "evaluate.py"), *args, "--policies", "bpnn")
    assert refused.returncode != 0 and "needs --bpnn CHECKPOINT and --head" in refused.stderr
    refused = run(str(ROOT / "scripts" / "evaluate.py"), *args, "--policies", "ppo")
    assert refused.returncode != 0 and "needs --agent MODEL_ZIP" in refused.stderr
    from stable_baselines3 import PPO

    from hand_env import ToolGraspEnv

    fingertip = PPO("MlpPolicy", ToolGraspEnv(task="table", tools="paper", action_mode="fingertip"))
    fingertip.save(tmp_path / "fingertip.zip")  # untrained: acts on 6 + 15 values, not 6 + 21
    agent = ["--policies", "ppo", "--agent", str(tmp_path / "fingertip.zip")]
    refused = run(str(ROOT / "scripts" / "evaluate.py"), *args, *agent)
    assert refused.returncode != 0 and "acts on actions of shape (21,)" in refused.stderr
    in_hand = ["--splits", "paper", "--n", "1", "--policies"]
    refused = run(str(ROOT / "scripts" / "evaluate.py"), *in_hand, "bpnn+ppo")
    assert refused.returncode != 0 and "bpnn+ppo needs --bpnn CHECKPOINT" in refused.stderr
    # an agent of ToolGrasp-v0 is evaluated there like any other policy
    PPO("MlpPolicy", ToolGraspEnv(tools="paper", action_mode="fingertip")).save(
        tmp_path / "in_hand.zip"
    )
    report_path = tmp_path / "in_hand.json"
    agent = ["ppo", "--agent", str(tmp_path / "in_hand.zip"), "--json", str(report_path)]
    result = run(str(ROOT / "scripts" / "evaluate.py"), *in_hand, *agent)
    assert result.returncode == 0, result.stderr[-2000:]
    assert json.loads(report_path.read_text())["ppo"]["paper"]["all"]["episodes"] == 1


@pytest.mark.slow
def test_make_table_head_plans_and_writes_a_head(tmp_path: Path) -> None:
    from policies.bpnn.table import WristHead

    out = tmp_path / "head.json"
    result = run(
        str(ROOT / "scripts" / "make_table_head.py"),
        "--split",
        "paper",
        "--n",
        "1",
        "--workers",
        "1",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr[-2000:]
    head = WristHead.load(out)
    assert sum(head.plans.values()) >= 1


@pytest.mark.slow
def test_benchmark_runs_both_envs_end_to_end_on_a_tiny_budget(tmp_path: Path) -> None:
    result = run(
        str(ROOT / "scripts" / "benchmark.py"),
        "--out",
        str(tmp_path / "results"),
        "--data",
        str(tmp_path / "data"),
        "--train-tools",
        "9",
        "--test-tools",
        "5",
        "--ood-tools",
        "3",
        "--head-tools",
        "3",
        "--steps",
        "1000",
        "--episodes-per-tool",
        "2",
        "--table-episodes-per-tool",
        "1",
        "--seeds",
        "2",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads((tmp_path / "results" / "benchmark.json").read_text())
    assert set(report["envs"]) == {"ToolGrasp-v0", "ToolGraspTable-v1"}  # both, by id
    for env_id, task, per_tool in (("ToolGrasp-v0", "use", 2), ("ToolGraspTable-v1", "table", 1)):
        part = report["envs"][env_id]
        assert part["task"] == task and part["episodes_per_tool"] == per_tool
        for policy in ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo"):
            # the learned policies' episodes pooled over their training seeds
            seeds = 2 if policy in ("bpnn", "bpnn+ppo", "ppo") else 1
            for split, tools in (("test", 5), ("ood", 3), ("paper", 5)):
                entry = part["policies"][policy][split]["all"]
                assert set(entry) >= {"success_rate", "ci95", "episodes"}
                assert entry["episodes"] == seeds * per_tool * tools, (env_id, policy, split)
        # every condition of every split is reported, the headline their mean
        for policy, per_split in part["conditions"].items():
            for split, entry in per_split.items():
                groups = {k: v for k, v in entry["groups"].items() if k != "all"}
                rates = [g["success_rate"] for g in groups.values()]
                assert entry["mean_over_conditions"] == pytest.approx(sum(rates) / len(rates))
                lo, hi = entry["mean_over_conditions_ci95"]
                assert lo <= entry["mean_over_conditions"] <= hi
                total = part["policies"][policy][split]["all"]["episodes"]
                assert sum(g["episodes"] for g in groups.values()) == total
        assert set(part["seeds"]) == {"bpnn", "bpnn+ppo", "ppo"}
        for policy, per_split in part["seeds"].items():
            spread = per_split["test"]
            assert spread["seeds"] == [0, 1] and len(spread["success_rate"]) == 2
            assert spread["min"] <= spread["mean"] <= spread["max"]
            assert ("kept_steps" in spread) == (policy != "bpnn")  # agents keep a model
    head = report["envs"]["ToolGraspTable-v1"]["wrist_head"]
    assert head["plans"] >= 3 and 1 <= head["succeeded"] <= head["plans"]
    assert report["provenance"]["seeds"]["rl"] == [0, 1]
    stages = set(report["provenance"]["stage_seconds"])
    assert stages >= {"knowledge base", "BPNN", "wrist head", "RL agents", "evaluation"}
    runs = tmp_path / "results" / "runs"
    for folder, task, modes in (
        (runs, "use", {"bpnn_ppo": "residual", "ppo": "fingertip"}),
        (runs / "table", "table", {"bpnn_ppo": "residual", "ppo": "joint"}),
    ):
        for agent, mode in modes.items():
            for seed in (0, 1):
                config = json.loads((folder / agent / f"seed{seed}" / "config.json").read_text())
                assert (config["task"], config["mode"]) == (task, mode)
                assert (folder / agent / f"seed{seed}" / "best_model.zip").is_file()
                if agent == "bpnn_ppo":  # the residual of seed s fine-tunes the BPNN of seed s
                    wanted = "bpnn.pt" if seed == 0 else f"bpnn_seed{seed}.pt"
                    assert Path(config["bpnn"]).name == wanted
    names = ["benchmark.md", "bpnn.pt", "bpnn_seed1.pt", "table_head.json"]
    plots = ("success_per_kind", "learning_curves")
    names += [f"{prefix}{plot}.png" for prefix in ("", "table_") for plot in plots]
    for name in names:
        assert (tmp_path / "results" / name).is_file(), name
    # two initializations: two networks
    first, second = (tmp_path / "results" / n for n in ("bpnn.pt", "bpnn_seed1.pt"))
    assert first.read_bytes() != second.read_bytes()
    markdown = (tmp_path / "results" / "benchmark.md").read_text()
    assert "## ToolGrasp-v0" in markdown and "## ToolGraspTable-v1" in markdown
    # the saved head was built from 3 tools: a run that would build it from 4 does not reuse it
    again = run(
        str(ROOT / "scripts" / "benchmark.py"),
        *("--out", str(tmp_path / "results"), "--data", str(tmp_path / "data")),
        *("--train-tools", "9", "--test-tools", "5", "--ood-tools", "3", "--steps", "1000"),
        *("--head-tools", "4", "--use-saved"),
    )
    assert again.returncode != 0 and "'tools': 3" in again.stderr and "'tools': 4" in again.stderr


@pytest.mark.integration
def test_benchmark_trains_and_reports_sac_beside_ppo_under_their_own_names(
    tmp_path: Path,
) -> None:
    out = tmp_path / "results"
    result = run(
        str(ROOT / "scripts" / "benchmark.py"),
        *("--out", str(out), "--data", str(tmp_path / "data"), "--no-table"),
        *("--algos", "ppo", "sac", "--steps", "1000", "--seeds", "1"),
        *("--train-tools", "9", "--test-tools", "5", "--ood-tools", "3"),
        *("--episodes-per-tool", "1"),
    )
    assert result.returncode == 0, result.stderr[-3000:]
    part = json.loads((out / "benchmark.json").read_text())["envs"]["ToolGrasp-v0"]
    agents = ["bpnn+ppo", "ppo", "bpnn+sac", "sac"]
    assert list(part["policies"]) == ["random", "scripted", "planner", "bpnn", *agents]
    for name in agents:
        assert part["policies"][name]["test"]["all"]["episodes"] == 5
        assert "kept_steps" in part["seeds"][name]["test"]
    runs = out / "runs"
    for folder, mode, algo in (
        ("bpnn_sac", "residual", "sac"),
        ("sac", "fingertip", "sac"),
        ("bpnn_ppo", "residual", "ppo"),
    ):
        config = json.loads((runs / folder / "seed0" / "config.json").read_text())
        assert (config["mode"], config["algo"]) == (mode, algo)
    from stable_baselines3 import SAC

    # before its first step the SAC residual's deterministic action is zero: the BPNN alone
    untrained = SAC.load(runs / "bpnn_sac" / "seed0" / "eval" / "models" / "0.zip", device="cpu")
    layer = untrained.actor.mu
    assert not layer.weight.detach().any() and not layer.bias.detach().any()
    assert "| bpnn+sac |" in (out / "benchmark.md").read_text()


def test_benchmark_refuses_the_table_with_the_hold_task() -> None:
    result = run(str(ROOT / "scripts" / "benchmark.py"), "--task", "hold", "--table")
    assert result.returncode == 2 and "the table task is a use task" in result.stderr


def test_soak_counts_steps_and_reports_no_problem(tmp_path: Path) -> None:
    out = tmp_path / "soak.json"
    result = run(
        str(ROOT / "scripts" / "dev" / "soak.py"),
        "--steps",
        "300",
        "--workers",
        "1",
        "--json",
        str(out),
    )
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads(out.read_text())
    assert report["total"]["steps"] >= 300 and report["total"]["episodes"] >= 4
    assert report["total"]["crashes"] == report["total"]["warnings"] == 0
    assert "| split train |" in result.stdout
    assert not (ROOT / "MUJOCO_LOG.TXT").exists()


@pytest.mark.parametrize("contacts", [[], ["--speculative"]], ids=["plain", "speculative"])
def test_table_soak_names_what_made_its_deepest_table_contact(
    tmp_path: Path, contacts: list[str]
) -> None:
    out = tmp_path / "soak.json"
    result = run(
        str(ROOT / "scripts" / "dev" / "soak.py"),
        "--task",
        "table",
        "--steps",
        "400",
        "--workers",
        "1",
        "--json",
        str(out),
        *contacts,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    (row,) = json.loads(out.read_text())["rows"]
    assert row["deepest_mm"] > 0.0  # random arm motions put the hand or the tool on the table
    geom, _, speed = row["deepest_contact"].partition("moving into the table at ")
    assert geom.split(" ")[0].startswith(("rh_", "tool/")) and speed.endswith(" m/s")
    assert f"deepest table contact: {row['deepest_mm']:.2f} mm" in result.stdout


def test_the_table_soak_judges_the_depth_at_every_physics_step(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("soak", ROOT / "scripts" / "dev" / "soak.py")
    assert spec is not None and spec.loader is not None
    soak = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(soak)
    env = soak.make_env("table", "train")
    depths: list[float] = []
    measure = soak.table_depth

    def counted(e: object) -> tuple[float, int]:
        depth, which = measure(e)
        depths.append(depth)
        return depth, which

    monkeypatch.setattr(soak, "table_depth", counted)
    env.reset(seed=3)
    with soak._PhysicsStepDepths(env) as probe:
        probe.take()
        action = -np.ones(env.action_space.shape, np.float32)  # down onto the table
        for _ in range(15):
            depths.clear()
            env.step(action)
            deepest, _ = probe.take()
            # one judgement per physics step of the control step, and one of its end state
            assert len(depths) == env.frame_skip + 1 and deepest == max(depths)
    assert max(depths) > 0.0  # the hand or the tool is on the table
    with soak._PhysicsStepDepths(env) as probe:  # the callback is gone after the block
        pass
    depths.clear()
    env.step(action)
    assert depths == []

    def broken(e: object) -> tuple[float, int]:
        raise RuntimeError("a depth that cannot be read")

    monkeypatch.setattr(soak, "table_depth", broken)  # a failure inside the callback
    with soak._PhysicsStepDepths(env) as probe:
        env.step(action)  # MuJoCo itself sees nothing wrong
        with pytest.raises(RuntimeError, match="a depth that cannot be read"):
            probe.take()  # raised as itself, not as MuJoCo's "Python exception raised"
    env.close()


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_record_writes_an_episode_with_its_overlay(tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"episode{suffix}"
    result = run(
        str(ROOT / "scripts" / "record.py"),
        "--policy",
        "scripted",
        "--tool",
        "gun",
        "--target-state",
        "0",
        "--width",
        "160",
        "--height",
        "120",
        "--frame-step",
        "3",
        "--out",
        str(out),
    )
    if "could not create an OpenGL context" in result.stderr:
        pytest.skip("no OpenGL here: the picture cannot be rendered")
    assert result.returncode == 0, result.stderr[-2000:]
    assert "31 frames" in result.stdout and "trigger carry success False" in result.stdout
    assert out.stat().st_size > 1000 and not list(tmp_path.glob("*.tmp*"))
    if suffix == ".gif":
        from PIL import Image

        with Image.open(out) as gif:
            assert gif.size == (160, 120) and gif.n_frames > 10  # (the writer may merge)


def test_record_appends_further_episodes(tmp_path: Path) -> None:
    out = tmp_path / "two.gif"
    args = ["--policy", "scripted", "--tool", "gun", "--target-state", "0", "--then", "gun=1"]
    size = ["--width", "80", "--height", "60", "--frame-step", "6", "--out", str(out)]
    result = run(str(ROOT / "scripts" / "record.py"), *args, *size)
    if "could not create an OpenGL context" in result.stderr:
        pytest.skip("no OpenGL here: the picture cannot be rendered")
    assert result.returncode == 0, result.stderr[-2000:]
    # two episodes of 91 frames (the reset's and 90 steps), every sixth kept
    assert "31 frames" in result.stdout
    assert "trigger carry success False; trigger full success True" in result.stdout
    bad = run(str(ROOT / "scripts" / "record.py"), *args[:6], "--then", "gun", *size)
    assert bad.returncode == 2 and "--then 'gun': expected TOOL=STATE" in bad.stderr


def test_record_refuses_bad_arguments(tmp_path: Path) -> None:
    script = str(ROOT / "scripts" / "record.py")
    result = run(script, "--policy", "bpnn", "--out", str(tmp_path / "x.mp4"))
    assert result.returncode == 2 and "--policy bpnn needs --bpnn CHECKPOINT" in result.stderr
    result = run(
        script, "--policy", "scripted", "--tool", "spoon", "--out", str(tmp_path / "x.gif")
    )
    assert result.returncode == 2 and "--tool 'spoon'" in result.stderr
    result = run(script, "--policy", "scripted", "--out", str(tmp_path / "x.avi"))
    assert result.returncode == 2 and "expected a .mp4 or .gif path" in result.stderr


def test_gymnasiums_record_video_works_with_the_video_extra(tmp_path: Path) -> None:
    import gymnasium as gym
    from gymnasium.wrappers import RecordVideo

    import hand_env  # noqa: F401

    env = RecordVideo(
        gym.make("ToolGrasp-v0", tools="paper", render_mode="rgb_array", width=96, height=72),
        str(tmp_path / "videos"),  # a folder of its own (RecordVideo warns on one that exists)
        episode_trigger=lambda episode: True,
    )
    try:
        env.reset(seed=0)
    except RuntimeError as err:
        if "OpenGL" in str(err):
            pytest.skip(str(err))
        raise
    done = False
    while not done:
        *_, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    assert [p.suffix for p in (tmp_path / "videos").iterdir()] == [".mp4"]


def test_the_paper_change_measure_counts_the_joints_that_open_the_papers_way() -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "reproduce", ROOT / "scripts" / "reproduce_paper.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    closed = np.array(module.PAPER_TABLES["clamp closed 0.9 deg"])
    opened = np.array(module.PAPER_TABLES["clamp open 21 deg"])
    assert module.change_agreement(closed, opened)[:2] == (11, 11)  # the paper itself
    assert module.change_agreement(closed, closed)[:2] == (0, 11)  # a grasp that never opens
    half = closed + (opened - closed) / 2  # half the paper's change: still a third or more
    assert module.change_agreement(closed, half)[:2] == (11, 11)
    assert module.change_agreement(closed, closed - (opened - closed))[:2] == (0, 11)


def test_probe_defaults_tells_a_commanded_clamps_default_from_the_hold_tasks(
    tmp_path: Path,
) -> None:
    out = tmp_path / "probe.json"
    script = str(ROOT / "scripts" / "dev" / "probe_defaults.py")
    result = run(
        script, "--gesture", "clamp_wrap", "--params", "default", "hold", "--tools", "40",
        "--workers", "1", "--json", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    counts = json.loads(out.read_text())["counts"]
    clamps = {
        name: [c for group, c in groups.items() if " clamp " in group]
        for name, groups in counts.items()
    }
    held = {name: sum(c.get("held", 0) for c in cs) for name, cs in clamps.items()}
    total = sum(sum(c.values()) for c in clamps["hold"])
    assert total >= 4 and held["hold"] == 0 < held["default"], counts
    bad = run(script, "--gesture", "clamp_wrap", "--params", "1,2")
    assert bad.returncode == 2 and "expected 'default', 'hold' or 5" in bad.stderr


def test_headline_coverage_reads_a_run_and_refuses_a_file_without_conditions(
    tmp_path: Path,
) -> None:
    script = str(ROOT / "scripts" / "dev" / "headline_coverage.py")
    report = str(ROOT / "docs" / "benchmark.json")
    result = run(
        script, "--report", report, "--policies", "planner", "--rates", "1", "--runs", "50"
    )
    assert result.returncode == 0, result.stderr[-2000:]
    rows = [line for line in result.stdout.splitlines() if line.startswith("| ")][1:]
    assert [row.split(" | ")[0] for row in rows] == ["| planner's rates", "| every condition at 1"]
    # every condition held always: every draw is the same, and its interval holds the mean 1
    assert rows[1].split(" | ")[2] == "100.0%"
    hold_only = tmp_path / "hold.json"
    hold_only.write_text(json.dumps({"envs": {"ToolGrasp-v0": {"policies": {}}}}))
    refused = run(script, "--report", str(hold_only))
    assert refused.returncode == 2 and "no per-condition results of ToolGrasp-v0" in refused.stderr


@pytest.mark.integration
def test_the_residual_ablation_trains_every_variant_and_writes_its_table(tmp_path: Path) -> None:
    from policies.bpnn.network import BPNNPolicy

    BPNNPolicy.fit(*synthetic())[0].save(tmp_path / "bpnn.pt")
    out = tmp_path / "ablation"
    script = str(ROOT / "scripts" / "dev" / "ablate_residual.py")
    common = ["--bpnn", str(tmp_path / "bpnn.pt"), "--steps", "1024", "--seeds", "0"]
    result = run(script, *common, "--out", str(out), "--no-test")
    assert result.returncode == 0, result.stderr[-2000:]
    rows = json.loads((out / "ablation.json").read_text())["rows"]
    assert [r["variant"] for r in rows][:2] == ["default", "zero last layer"]
    assert rows[-1]["variant"] == "all" and rows[-1]["changes"]["critic_warmup_steps"] == 256
    assert all(len(r["train_eval_kept"]) == 1 for r in rows)
    assert "| default |" in result.stdout
    missing = run(script, "--bpnn", str(tmp_path / "none.pt"), "--out", str(out))
    assert missing.returncode != 0 and "no such file (a BPNN checkpoint)" in missing.stderr


@pytest.mark.integration
def test_standing_tools_plans_a_gun_lying_and_standing(tmp_path: Path) -> None:
    script = str(ROOT / "scripts" / "dev" / "standing_tools.py")
    out = tmp_path / "rows.json"
    args = ("--kinds", "gun", "--commands", "1", "--tools", "1", "--episodes", "1")
    result = run(script, *args, "--workers", "1", "--json", str(out))
    assert result.returncode == 0, result.stderr[-2000:]
    assert "trigger full" in result.stdout and "guns standing: 1 of 1" in result.stdout
    rows = json.loads(out.read_text())["rows"]
    assert [(r["rest_pose"], r["episodes"]) for r in rows] == [("lying", 1), ("standing", 1)]
    bad = run(script, "--kinds", "hammer")
    assert bad.returncode == 2 and "expected gun and/or clamp" in bad.stderr


@pytest.mark.integration
def test_standing_tools_runs_the_bpnn_with_a_head_of_side_rows(tmp_path: Path) -> None:
    import numpy as np

    from policies.bpnn.table import WristHead

    script = str(ROOT / "scripts" / "dev" / "standing_tools.py")
    side = np.array([[-0.2, 0.0, 0.0, 0.01, 0.3, 0.6, 0.12]])
    head = WristHead.fit(np.array([1]), np.array([[0.8, 0.0, 0.0, 0.0, 0.5, 0.6]]), {}, [1], side)
    path = head.save(tmp_path / "head.json")
    out = tmp_path / "rows.json"
    args = ("--kinds", "clamp", "--commands", "0", "--tools", "1", "--episodes", "1")
    result = run(
        script, *args, "--workers", "1", "--policy", "bpnn", "--head", str(path), "--json", str(out)
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "clamp shut" in result.stdout and "clamps standing: 1 of 1" in result.stdout
    rows = json.loads(out.read_text())["rows"]
    assert [(r["rest_pose"], r["episodes"]) for r in rows] == [("lying", 1), ("standing", 1)]
    bad = run(script, "--policy", "bpnn")
    assert bad.returncode == 2 and "--policy bpnn needs --head" in bad.stderr


@pytest.mark.integration
def test_table_rest_poses_reports_each_condition_by_pose() -> None:
    script = str(ROOT / "scripts" / "dev" / "table_rest_poses.py")
    result = run(script, "--policy", "scripted", "--splits", "paper")
    assert result.returncode == 0, result.stderr[-2000:]
    lines = result.stdout.splitlines()
    assert lines[0].startswith("paper: ") and "pooled" in lines[0]
    cells = [line.split() for line in lines[1:-1]]
    assert cells and all(c[-2] in ("lying", "standing") and "/" in c[-1] for c in cells)
    assert any(c[0] == "clamp" for c in cells) and any(c[0] == "hold" for c in cells)
    bad = run(script, "--rest-poses", "upright")
    assert bad.returncode == 2 and "expected a non-empty tuple of distinct names" in bad.stderr
