"""Shipped baselines load by name for the env id they were made on, and nothing else."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

import policies.shipped as shipped
from policies.bpnn.network import BPNNPolicy
from tests.policies.test_bpnn import synthetic


@pytest.fixture
def shipped_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A shipped folder holding one synthetic BPNN for ToolGrasp-v0, seed 0."""
    features, gestures, tips = synthetic()
    BPNNPolicy.fit(features, gestures, tips)[0].save(tmp_path / "bpnn.pt")
    data = (tmp_path / "bpnn.pt").read_bytes()
    entry = {
        "kind": "bpnn",
        "env_id": "ToolGrasp-v0",
        "seed": 0,
        "file": "bpnn.pt",
        "sha256": hashlib.sha256(data).hexdigest(),
        "bytes": len(data),
    }
    (tmp_path / "manifest.json").write_text(json.dumps({"files": [entry]}))
    monkeypatch.setattr(shipped, "SHIPPED", tmp_path)
    shipped.manifest.cache_clear()
    yield tmp_path
    shipped.manifest.cache_clear()


def test_a_shipped_bpnn_loads_by_name_and_acts_in_its_env(shipped_dir: Path) -> None:
    policy, env = shipped.load_baseline("bpnn", "ToolGrasp-v0", seed=0)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert env.action_space.contains(np.asarray(action, np.float32))


def test_another_version_seed_or_a_changed_file_is_refused(shipped_dir: Path) -> None:
    with pytest.raises(shipped.BaselineError, match="no shipped 'bpnn' for ToolGrasp-v0 seed 3"):
        shipped.load_baseline("bpnn", "ToolGrasp-v0", seed=3)
    with pytest.raises(shipped.BaselineError, match="expected one of"):
        shipped.load_baseline("bpnn", "ToolGrasp-v1")
    with pytest.raises(shipped.BaselineError, match="baseline 'planner': expected one of"):
        shipped.load_baseline("planner")
    (shipped_dir / "bpnn.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(shipped.BaselineError, match="differs from the manifest"):
        shipped.baseline_file("bpnn")


def test_a_file_of_another_version_of_the_id_is_refused_naming_the_version(
    shipped_dir: Path,
) -> None:
    manifest = json.loads((shipped_dir / "manifest.json").read_text())
    manifest["files"][0]["env_id"] = "ToolGrasp-v1"
    (shipped_dir / "manifest.json").write_text(json.dumps(manifest))
    shipped.manifest.cache_clear()
    with pytest.raises(shipped.BaselineError, match=r"were made on \['ToolGrasp-v1'\]"):
        shipped.baseline_file("bpnn", "ToolGrasp-v0")


def test_the_shipped_baselines_reproduce_their_quick_check() -> None:
    """The shipped networks and agents, loaded and evaluated here, give the successes and
    returns the run that made them recorded (``toolgrasp-eval --quick``)."""
    shipped.manifest.cache_clear()
    got = shipped.quick_check()
    assert set(got) == set(shipped.manifest()["quick"])
    assert shipped.compare_quick(got) == []
