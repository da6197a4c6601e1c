"""The BPNN: architecture, the paper's training rule, the robustness verdicts, checkpoints."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from hand_env import ToolGraspEnv
from hand_env.tasks import OBSERVATION_STRUCTURE
from policies.bpnn.network import BPNN, BPNNError, BPNNPolicy, TrainConfig, train_network
from policies.planner.knowledge_base import FORMAT_VERSION, GraspDataset

ROOT = Path(__file__).resolve().parents[2]


def synthetic(n: int = 60, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features, gestures and fingertips with a smooth, learnable relation."""
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.01, 0.022, n)
    features = np.stack([np.full(n, 2.0), np.zeros(n), radius], axis=1)
    gestures = np.where(radius < 0.017, 7, 6)
    base = np.array(
        [
            [0.02, 0.09, 0.05],
            [0.02, 0.11, 0.05],
            [0.0, 0.12, 0.05],
            [-0.016, 0.11, 0.05],
            [-0.026, 0.1, 0.05],
        ]
    )
    tips = base[None] + (radius[:, None, None] - 0.016) * np.array([0.0, 0.5, 1.0])
    return features, gestures, tips


@pytest.fixture(scope="module")
def policy() -> BPNNPolicy:
    features, gestures, tips = synthetic()
    trained, result_m, result_f = BPNNPolicy.fit(features, gestures, tips)
    assert result_m.converged and result_f.converged
    return trained


def test_architecture(policy: BPNNPolicy) -> None:
    m, f = policy.membership, policy.fingertip
    assert (m.hidden.in_features, m.hidden.out_features, m.output.out_features) == (3, 10, 18)
    assert (f.hidden.in_features, f.hidden.out_features, f.output.out_features) == (3, 10, 15)
    x = torch.zeros(1, 3, dtype=torch.float64)
    h = torch.sigmoid(m.hidden(x))
    torch.testing.assert_close(m(x), m.output(h))  # log-sigmoid hidden, linear output


def test_training_rule_converges_and_rejects_bad_steps() -> None:
    torch.manual_seed(0)
    net = BPNN(3, 10, 2).double()
    x = torch.linspace(-1, 1, 40, dtype=torch.float64).reshape(-1, 1).repeat(1, 3)
    y = torch.cat([torch.sin(x[:, :1]), 0.5 * x[:, :1]], dim=1)
    result = train_network(net, x, y, TrainConfig())
    assert result.converged and result.iterations < 5000
    assert all(e < 0.01 for e in result.history[-5:])  # E < 0.01 five times running
    ratios = np.array(result.history[1:]) / np.array(result.history[:-1])
    assert ratios.max() <= 1.04 + 1e-12  # a step growing E by more than 4 % is rejected


def test_failure_after_the_iteration_limit() -> None:
    features, gestures, tips = synthetic()
    _, result_m, _ = BPNNPolicy.fit(features, gestures, tips, TrainConfig(max_iters=3))
    assert not result_m.converged and result_m.iterations == 3


def test_adam_option_is_judged_by_the_same_rule() -> None:
    features, gestures, tips = synthetic()
    _, result_m, result_f = BPNNPolicy.fit(features, gestures, tips, TrainConfig(optimizer="adam"))
    assert result_m.converged and result_f.converged
    with pytest.raises(BPNNError, match="optimizer = 'sgd'"):
        TrainConfig(optimizer="sgd")


def test_plan_says_when_the_features_leave_the_training_ranges(policy: BPNNPolicy) -> None:
    # trained on stick-style tools of radius 10-22 mm only
    assert policy.plan(np.array([2.0, 0.0, 0.021])).in_training_range
    assert policy.plan(np.array([2.0, 0.0, 0.0225])).in_training_range  # within the margin
    assert not policy.plan(np.array([2.0, 0.0, 0.03])).in_training_range  # a larger bar
    assert not policy.plan(np.array([2.0, 0.0, 0.005])).in_training_range
    assert not policy.plan(np.array([3.0, 0.0, 0.015])).in_training_range  # no gun trained
    inside = policy.in_training_range(np.array([[2.0, 0.0, 0.015], [1.0, 0.0, 0.015]]))
    assert inside.tolist() == [True, False]


def test_plan_and_the_robustness_rules(policy: BPNNPolicy) -> None:
    plan = policy.plan(np.array([2.0, 0.0, 0.012]))
    assert plan.gesture == 7 and plan.verdict == "ok" and plan.in_training_range
    assert plan.fingertips.shape == (5, 3) and plan.memberships.shape == (17,)
    # force the rules: all memberships low, then two equal maxima
    with torch.no_grad():
        saved = policy.membership.output.bias.clone()
        weight = policy.membership.output.weight.clone()
        policy.membership.output.weight.zero_()
        policy.membership.output.bias.fill_(0.3)
        policy.sync_weights()
        assert policy.plan(np.array([2.0, 0.0, 0.012])).verdict == "no style"
        policy.membership.output.bias.fill_(0.9)
        policy.sync_weights()
        assert policy.plan(np.array([2.0, 0.0, 0.012])).verdict == "ambiguous"
        policy.membership.output.bias.copy_(saved)
        policy.membership.output.weight.copy_(weight)
        policy.sync_weights()
    with pytest.raises(BPNNError, match="expected 3 finite numbers"):
        policy.plan(np.array([2.0, np.nan, 0.01]))


def test_predict_is_batched_like_sb3(policy: BPNNPolicy) -> None:
    env = ToolGraspEnv(tools="paper", action_mode="fingertip")
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs, deterministic=True)
    assert state is None and action.shape == (15,) and action.dtype == np.float32
    assert env.action_space.contains(action)
    batch, _ = policy.predict(np.stack([obs, obs, obs]))
    assert batch.shape == (3, 15)
    np.testing.assert_allclose(batch[1], action)
    # the predicted action is the planned fingertips in the env's box units
    s = OBSERVATION_STRUCTURE
    features = [
        float(obs[s["tool_type"]].argmax() + 1),
        obs[s["open_state"]][0],
        obs[s["envelope_radius"]][0],
    ]
    tips = policy.plan(np.array(features)).fingertips
    np.testing.assert_allclose(
        env.action_to_targets(action),
        np.clip(tips, env.fingertip_workspace[:, 0], env.fingertip_workspace[:, 1]),
        atol=1e-6,
    )


def test_checkpoint_round_trip_and_bad_files(policy: BPNNPolicy, tmp_path: Path) -> None:
    path = tmp_path / "bpnn.pt"
    policy.save(path)
    assert not list(tmp_path.glob("*.tmp"))  # written atomically
    payload = torch.load(path, weights_only=True)
    assert payload["membership_outputs"][-1] == "open_state" and payload["hidden"] == 10
    loaded = BPNNPolicy.load(path)
    f = np.array([2.0, 0.0, 0.015])
    np.testing.assert_allclose(loaded.plan(f).fingertips, policy.plan(f).fingertips)
    np.testing.assert_array_equal(loaded.style_ranges, policy.style_ranges)
    with pytest.raises(BPNNError, match="no BPNN checkpoint"):
        BPNNPolicy.load(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"\x00" * 100)
    with pytest.raises(BPNNError, match="corrupt or truncated"):
        BPNNPolicy.load(tmp_path / "junk.pt")
    (tmp_path / "cut.pt").write_bytes(path.read_bytes()[:300])
    with pytest.raises(BPNNError, match="corrupt or truncated"):
        BPNNPolicy.load(tmp_path / "cut.pt")
    torch.save({"format": "something-else"}, tmp_path / "other.pt")
    with pytest.raises(BPNNError, match="not a ToolGrasp BPNN checkpoint"):
        BPNNPolicy.load(tmp_path / "other.pt")
    del payload["style_ranges"]
    torch.save(payload, tmp_path / "partial.pt")
    with pytest.raises(BPNNError, match="lacks \\['style_ranges'\\]"):
        BPNNPolicy.load(tmp_path / "partial.pt")
    payload["version"] = 99
    torch.save(payload, tmp_path / "future.pt")
    with pytest.raises(BPNNError, match="checkpoint version 99"):
        BPNNPolicy.load(tmp_path / "future.pt")
    payload["version"] = 2  # the 15 gestures before the use task's two
    torch.save(payload, tmp_path / "old.pt")
    with pytest.raises(BPNNError, match="version 2; this ToolGrasp reads version 3 \\(train"):
        BPNNPolicy.load(tmp_path / "old.pt")
    # a network trained for another fingertip workspace would command other positions here
    foreign = torch.load(path, weights_only=True)
    foreign["workspace"] = foreign["workspace"] * 1.1
    torch.save(foreign, tmp_path / "foreign.pt")
    with pytest.raises(BPNNError, match="fingertip workspace .* differs from the env's"):
        BPNNPolicy.load(tmp_path / "foreign.pt")


def test_train_script_fails_clearly(tmp_path: Path) -> None:
    features, gestures, tips = synthetic(20)
    data = GraspDataset.empty(
        {"format_version": FORMAT_VERSION, "task": "hold", "split": "train", "n": 20, "seed": 0}
    )
    for i in range(20):
        data.append(
            {
                "index": i,
                "target_state": np.nan,
                "features": features[i].astype(np.float32),
                "gesture": gestures[i],
                "fingertips": tips[i],
                "joint_targets": np.zeros(21),
                "success": True,
                "score": 1.0,
                "params": np.zeros(5),
                "seconds": 0.1,
                "tools": "{}",
            }
        )
    data.save(tmp_path / "d.npz")
    script = str(ROOT / "scripts" / "train_bpnn.py")
    out = tmp_path / "b.pt"
    result = subprocess.run(
        [
            sys.executable,
            script,
            "--data",
            str(tmp_path / "d.npz"),
            "--out",
            str(out),
            "--max-iters",
            "3",
            "--strict",
        ],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 1 and "convergence rule did not hold" in result.stderr
    assert out.is_file() and "loads like any checkpoint" in result.stderr
    # the 0.6 rule's report on the test and ood tools comes before the verdict
    for split in ("test", "ood"):
        line = next(s for s in result.stdout.splitlines() if s.startswith(f"0.6 rule on {split}"))
        assert "'samples': 60" in line and "'no_style': " in line and "wrong_but_unflagged" in line
    result = subprocess.run(
        [sys.executable, script, "--data", str(tmp_path / "nope.npz"), "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "no dataset at" in result.stderr
