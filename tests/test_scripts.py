"""The training scripts run end to end on tiny budgets, in subprocesses (as a user runs them)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.test_bpnn import synthetic

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT)


def test_finetune_sb3_trains_evaluates_checkpoints_and_resumes(tmp_path: Path) -> None:
    from policies.bpnn import BPNNPolicy

    features, gestures, tips = synthetic()
    BPNNPolicy.fit(features, gestures, tips)[0].save(tmp_path / "bpnn.pt")
    out = tmp_path / "run"
    common = [
        "--bpnn",
        str(tmp_path / "bpnn.pt"),
        "--out",
        str(out),
        "--eval-every",
        "128",
        "--eval-episodes",
        "1",
        "--checkpoint-every",
        "128",
        "--no-progress",
        "--no-tensorboard",
    ]
    script = str(ROOT / "scripts" / "finetune_sb3.py")
    result = run(script, "--mode", "residual", "--steps", "256", *common)
    assert result.returncode == 0, result.stderr[-2000:]
    config = json.loads((out / "config.json").read_text())
    assert config["mode"] == "residual" and config["steps"] == 256
    assert (out / "model.zip").is_file() and (out / "checkpoints" / "latest.zip").is_file()
    with np.load(out / "eval" / "evaluations.npz") as evaluations:
        assert len(evaluations["timesteps"]) >= 1 and "successes" in evaluations
    result = run(script, "--mode", "residual", "--steps", "512", *common)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "resuming from" in result.stdout
    assert json.loads((out / "summary.json").read_text())["steps"] >= 512


def test_finetune_sb3_refuses_residual_without_a_bpnn(tmp_path: Path) -> None:
    result = run(
        str(ROOT / "scripts" / "finetune_sb3.py"),
        "--mode",
        "residual",
        "--steps",
        "100",
        "--out",
        str(tmp_path / "r"),
    )
    assert result.returncode != 0 and "needs --bpnn CHECKPOINT" in result.stderr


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


@pytest.mark.slow
def test_benchmark_runs_end_to_end_on_a_tiny_budget(tmp_path: Path) -> None:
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
        "--steps",
        "1000",
        "--episodes-per-tool",
        "2",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads((tmp_path / "results" / "benchmark.json").read_text())
    for policy in ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo"):
        for split, tools in (("test", 5), ("ood", 3), ("paper", 5)):
            entry = report["policies"][policy][split]["all"]
            assert set(entry) >= {"success_rate", "ci95", "episodes"}
            assert entry["episodes"] == 2 * tools
    for name in ("benchmark.md", "success_per_kind.png", "learning_curves.png", "bpnn.pt"):
        assert (tmp_path / "results" / name).is_file()
