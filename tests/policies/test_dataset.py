"""The knowledge-base files: schema, resume after an interruption, bad files."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hand_env.tools import tool_split
from policies.planner.grasp_planner import TeacherConfig
from policies.planner.knowledge_base import (
    CLAMP_COMMANDS,
    FORMAT_VERSION,
    DatasetError,
    GraspDataset,
    build_dataset,
    knowledge_base_commands,
)

ROOT = Path(__file__).resolve().parents[2]


def test_schema_and_resume(tmp_path: Path) -> None:
    out = tmp_path / "paper.npz"
    seen: list[int] = []

    def stop_after_two(done: int, total: int) -> None:
        seen.append(done)
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_dataset(
            "paper", 4, out, workers=1, save_every=1, progress=stop_after_two, task="hold"
        )
    partial = GraspDataset.load(out)
    assert len(partial) == 2  # nothing planned is lost
    data = build_dataset("paper", 4, out, workers=1, task="hold")
    assert len(data) == 4
    assert data["index"].tolist() == [0, 1, 2, 3]  # nothing duplicated, in order
    np.testing.assert_array_equal(data["features"][:2], partial["features"])
    assert data["features"].shape == (4, 3) and data["features"].dtype == np.float32
    assert data["fingertips"].shape == (4, 5, 3)
    assert data["joint_targets"].shape == (4, 21)
    assert data["gesture"].min() >= 1 and data["gesture"].max() <= 15
    assert data["success"].dtype == bool
    assert np.isnan(data["target_state"]).all()  # the hold task commands nothing
    assert data.tools() == tool_split("paper", 4)
    assert data.meta == {
        "format_version": FORMAT_VERSION,
        "task": "hold",
        "split": "paper",
        "n": 4,
        "seed": 0,
        "planner": dataclasses.asdict(TeacherConfig()),
    }
    # a file planned with other planner settings is refused, not extended
    changed = dict(data.meta, planner=dict(data.meta["planner"], stop_at_failure=False))
    GraspDataset(dict(data.arrays), changed).save(out)
    with pytest.raises(DatasetError, match="planner.stop_at_failure: False, here True"):
        build_dataset("paper", 4, out, workers=1, task="hold")


def test_the_use_tasks_knowledge_base_plans_each_command(tmp_path: Path) -> None:
    # paper tools 2 and 3: a plate (no command) and a clamp (six openings)
    out = tmp_path / "use.npz"

    def stop_after_three(done: int, total: int) -> None:
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_dataset("paper", 4, out, save_every=1, progress=stop_after_three, task="use")
    data = build_dataset("paper", 4, out, task="use")
    commands = [knowledge_base_commands(t, "use") for t in tool_split("paper", 4)]
    assert commands[3] == CLAMP_COMMANDS and commands[2] == (None,)
    assert data["index"].tolist() == [0, 1, 2] + [3] * len(CLAMP_COMMANDS)
    np.testing.assert_array_equal(data["target_state"][3:], CLAMP_COMMANDS)
    assert np.isnan(data["target_state"][:3]).all()
    # the network's second input is the command
    np.testing.assert_allclose(data["features"][3:, 1], CLAMP_COMMANDS)
    assert (data["features"][:3, 1] == 0).all()
    assert data["gesture"][3] != data["gesture"][-1]  # a shut clamp and an open one
    assert data.meta["task"] == "use"
    with pytest.raises(DatasetError, match="other settings \\(task: 'use', here 'hold'\\)"):
        build_dataset("paper", 4, out, task="hold")  # the hold task's settings
    with pytest.raises(DatasetError, match="task = 'lift': expected one of"):
        knowledge_base_commands(tool_split("paper", 1)[0], "lift")


def test_bad_files_and_settings(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="no dataset at"):
        GraspDataset.load(tmp_path / "missing.npz")
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not a zip file")
    with pytest.raises(DatasetError, match="not a readable ToolGrasp dataset"):
        GraspDataset.load(broken)
    out = tmp_path / "one.npz"
    build_dataset("paper", 1, out)
    with pytest.raises(DatasetError, match="other settings \\(n: 1, here 2\\)"):
        build_dataset("paper", 2, out)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(out.read_bytes()[:200])
    with pytest.raises(DatasetError, match="not a readable"):
        GraspDataset.load(truncated)
    with pytest.raises(DatasetError, match="workers = 0"):
        build_dataset("paper", 1, tmp_path / "x.npz", workers=0)


def test_script_rejects_bad_arguments(tmp_path: Path) -> None:
    script = str(ROOT / "scripts" / "make_dataset.py")
    result = subprocess.run(
        [sys.executable, script, "--split", "paper", "--out", str(tmp_path / "a.txt")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "expected a path ending in .npz" in result.stderr
    result = subprocess.run(
        [sys.executable, script, "--split", "nope", "--out", str(tmp_path / "a.npz")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "invalid choice: 'nope'" in result.stderr
    result = subprocess.run(
        [sys.executable, script, "--split", "paper", "--out", str(tmp_path / "a.npz")]
        + ["--executor", "ray", "--batch-size", "0"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "--batch-size 0: expected at least 1" in result.stderr


@pytest.mark.slow
def test_a_parallel_build_equals_a_serial_one(tmp_path: Path) -> None:
    parallel = build_dataset("paper", 4, tmp_path / "par.npz", workers=2)
    serial = build_dataset("paper", 4, tmp_path / "ser.npz", workers=1)
    assert parallel["index"].tolist() == [0, 1, 2] + [3] * len(CLAMP_COMMANDS)  # the use task
    for name in serial.arrays:
        if name != "seconds":  # wall times differ from run to run
            np.testing.assert_array_equal(parallel[name], serial[name], err_msg=name)
    stored = GraspDataset.load(tmp_path / "par.npz").meta
    assert stored["split"] == "paper" and stored["n"] == 4 and stored["task"] == "use"
