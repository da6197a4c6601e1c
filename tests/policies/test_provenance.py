"""Provenance: every results file says which code, packages, machine and command made it."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np

from policies.benchmark.provenance import git_state, markdown_footer, provenance

ROOT = Path(__file__).resolve().parents[2]


def test_the_record_names_the_commit_packages_machine_and_command() -> None:
    record = provenance({"seed": 3}, started=time.time() - 2.0, stage_seconds={"a": 1.0})
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    if head:  # a git checkout (CI's clean clone is one)
        assert record["git"]["commit"] == head
        assert isinstance(record["git"]["dirty"], bool)
    assert record["packages"]["numpy"] == np.__version__
    assert record["packages"]["mujoco"] is not None
    assert record["machine"]["cpu_count"] >= 1 and record["machine"]["cpu"]
    assert record["command"] and record["seeds"] == {"seed": 3}
    assert 2.0 <= record["wall_s"] < 60.0 and record["stage_seconds"] == {"a": 1.0}
    footer = markdown_footer(record)
    assert f"`{record['git']['commit'] or 'unknown'}`" in footer and "seeds {'seed': 3}" in footer


def test_a_dirty_tree_and_no_repository_are_told_apart(tmp_path: Path) -> None:
    assert git_state(tmp_path) == {"commit": None, "dirty": None, "repository": None}
    repo = tmp_path / "repo"
    repo.mkdir()

    def git(*args: str) -> None:
        subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True)

    git("init", "-q")
    (repo / "a.txt").write_text("1")
    git("add", "a.txt")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "one")
    clean = git_state(repo)
    assert clean["commit"] and clean["dirty"] is False
    (repo / "a.txt").write_text("2")
    assert git_state(repo) == clean | {"dirty": True}
