"""The BPNN on the table: the tabulated wrist head and the policy built on it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hand_env import Stick, ToolGraspEnv
from policies.bpnn.network import BPNNPolicy
from policies.bpnn.table import BPNNTablePolicy, HeadError, WristHead, head_source
from tests.policies.test_bpnn import synthetic

HANDLE = Stick(variant="handle", radius=0.015, length=0.14)


def test_the_head_takes_medians_per_gesture_with_the_yaw_round_the_circle() -> None:
    gestures = np.array([6, 6, 6, 7])
    rows = np.array(
        [
            [math.pi - 0.1, 0.01, 0.0, 0.002, 1.0, 0.6],
            [-math.pi + 0.1, 0.03, 0.0, 0.004, 1.0, 0.6],
            [math.pi - 0.05, 0.02, 0.0, 0.003, 0.0, 0.5],
            [0.8, 0.0, 0.01, 0.0, 0.5, 0.7],
        ]
    )
    head = WristHead.fit(gestures, rows)
    six = head.row(6)
    # the yaws straddle +-pi: their median is near pi, not near 0
    assert math.cos(six[0] - math.pi) > math.cos(0.11)
    np.testing.assert_allclose(six[1:], [0.02, 0.0, 0.003, 1.0, 0.6])
    np.testing.assert_allclose(head.row(7), rows[3])
    np.testing.assert_allclose(head.row(12)[1:], np.median(rows, axis=0)[1:])  # no plans: all
    assert head.plans == {6: 3, 7: 1}
    with pytest.raises(HeadError, match=r"expected \(n,\) and \(n, 6\)"):
        WristHead.fit(np.array([]), np.zeros((0, 6)))


def test_a_saved_head_loads_with_its_source_and_an_old_one_is_refused(tmp_path: Path) -> None:
    source = head_source("train", 40)
    assert source["tools"] == 40 and source["planner"]["population"] >= 1
    head = WristHead.fit(np.array([6]), np.array([[0.5, 0.0, 0.0, 0.002, 1.0, 0.6]]), source)
    path = head.save(tmp_path / "head.json")
    loaded = WristHead.load(path)
    assert loaded == head and loaded.source == head_source("train", 40) != head_source("train", 3)
    v1 = head_source("train", 40, {"rest_poses": ("standing",)})
    assert v1["env"] == {"rest_poses": ["standing"]} and v1 != source  # the env it is for
    data = json.loads(path.read_text())
    data["version"] = 1
    path.write_text(json.dumps(data))
    with pytest.raises(HeadError, match=r"version 1; this ToolGrasp reads versions \[2, 3\]"):
        WristHead.load(path)
    (tmp_path / "junk.json").write_text("[1, 2]")
    with pytest.raises(HeadError, match="not a ToolGrasp wrist head"):
        WristHead.load(tmp_path / "junk.json")


SIDE_ROW = [-0.2, 0.004, -0.006, 0.01, 0.3, 0.6, 0.12]


def test_side_rows_round_trip_and_a_version_2_head_has_none(tmp_path: Path) -> None:
    rows = np.array([[0.5, 0.0, 0.0, 0.002, 1.0, 0.6]])
    side = np.array([SIDE_ROW, [-0.1, 0.0, 0.0, 0.02, 0.5, 0.7, 0.1]])
    head = WristHead.fit(np.array([6]), rows, {}, np.array([9, 9]), side)
    np.testing.assert_allclose(head.side_row(9), np.median(side, axis=0))
    np.testing.assert_allclose(head.side_row(4), np.median(side, axis=0))  # no plans: all
    assert head.side_plans == {9: 2}
    loaded = WristHead.load(head.save(tmp_path / "head.json"))
    assert loaded == head
    data = json.loads((tmp_path / "head.json").read_text())
    data["version"] = 2
    for key in ("side_columns", "side_rows", "side_fallback", "side_plans"):
        del data[key]
    (tmp_path / "old.json").write_text(json.dumps(data))
    old = WristHead.load(tmp_path / "old.json")
    assert old.side_row(9) is None and old.row(6).tolist() == rows[0].tolist()
    with pytest.raises(HeadError, match=r"expected \(n,\) and \(n, 7\)"):
        WristHead.fit(np.array([6]), rows, {}, np.array([9]), side[:, :6])


def test_the_policy_takes_a_standing_tool_from_the_side_with_side_rows() -> None:
    from hand_env import Gun

    features, gestures, tips = synthetic()
    bpnn = BPNNPolicy.fit(features, gestures, tips)[0]
    rows = np.array([[0.7, 0.0, 0.0, 0.004, 1.0, 0.6]] * 2)
    side = WristHead.fit(np.array([6, 7]), rows, {}, np.array([6, 7]), np.array([SIDE_ROW] * 2))
    flat = WristHead.fit(np.array([6, 7]), rows)
    env = ToolGraspEnv(task="table", tools=[Gun()])
    s = env.observation_structure
    obs, _ = env.reset(seed=0, options={"rest_pose": "standing", "target_state": 1.0})
    grasp = BPNNTablePolicy(bpnn, side, env).grasp_for(obs)
    tilt, site_x, site_y, depth, _, close_at, clear = SIDE_ROW
    assert grasp.approach == "side" and grasp.close_at == close_at
    c, si = math.cos(tilt), math.sin(tilt)
    np.testing.assert_allclose(grasp.wrist_rot, [[c, 0, si], [0, 1, 0], [-si, 0, c]], atol=1e-12)
    policy = BPNNTablePolicy(bpnn, side, env)
    site = grasp.wrist_pos + grasp.wrist_rot @ policy.site  # (m, tool frame)
    radius = float(obs[s["envelope_radius"]][0])
    np.testing.assert_allclose(site, [site_x, site_y, -(radius + depth)], atol=1e-12)
    origin_z = float(obs[s["tool_table_pos"]][2])
    assert grasp.clear_height == pytest.approx(origin_z + clear)
    # without side rows, and for the gun lying, the palm comes down
    assert BPNNTablePolicy(bpnn, flat, env).grasp_for(obs).approach == "above"
    obs, _ = env.reset(seed=0, options={"target_state": 1.0})
    lying = BPNNTablePolicy(bpnn, side, env).grasp_for(obs)
    assert lying.approach == "above"
    # only a stick is squeezed with the fist once lifted: the fist would pull a gun's trigger
    assert grasp.lift_fingers is None and lying.lift_fingers is None


def test_the_policy_puts_the_palm_down_over_the_tool_from_the_observation_alone() -> None:
    features, gestures, tips = synthetic()
    bpnn = BPNNPolicy.fit(features, gestures, tips)[0]
    yaw, height = 0.7, 0.004
    head = WristHead.fit(np.array([6, 7]), np.array([[yaw, 0.0, 0.0, height, 1.0, 0.6]] * 2))
    env = ToolGraspEnv(task="table", tools=[HANDLE])
    policy = BPNNTablePolicy(bpnn, head, env)
    s = env.observation_structure
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        grasp = policy.grasp_for(obs)
        tool_rot = np.zeros(9)
        q = obs[s["tool_table_quat"]].astype(np.float64)
        mujoco.mju_quat2Mat(tool_rot, q / np.linalg.norm(q))
        rot = tool_rot.reshape(3, 3)
        wrist_rot = rot @ grasp.wrist_rot
        site = obs[s["tool_table_pos"]] + rot @ grasp.wrist_pos + wrist_rot @ policy.site
        np.testing.assert_allclose(wrist_rot[:, 2], [0.0, 0.0, -1.0], atol=1e-6)
        assert grasp.lift_fingers is not None  # a stick: the fist from the lift on
        np.testing.assert_array_equal(grasp.lift_fingers, policy.fist.astype(np.float32))
        np.testing.assert_allclose(site[:2], obs[s["tool_table_pos"]][:2], atol=1e-5)
        radius = obs[s["envelope_radius"]][0]
        assert site[2] - obs[s["tool_table_pos"]][2] == pytest.approx(radius + height, abs=1e-5)
        # the hand's x axis is turned by the head's yaw from the tool's heading
        heading = math.atan2(rot[1, 0], rot[0, 0])
        hand_y = wrist_rot[:2, 1]
        assert math.cos(math.atan2(hand_y[1], hand_y[0]) - heading - yaw) > 0.9999
        done = False
        while not done:
            obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
            done = terminated or truncated


def _policy_and_head(tmp_path: Path) -> tuple[BPNNPolicy, Path, Path]:
    features, gestures, tips = synthetic()
    bpnn = BPNNPolicy.fit(features, gestures, tips)[0]
    bpnn_path = tmp_path / "bpnn.pt"
    bpnn.save(bpnn_path)
    head = WristHead.fit(np.array([6, 7]), np.array([[2.36, 0.0, 0.0, 0.0, 1.0, 0.6]] * 2))
    return bpnn, bpnn_path, head.save(tmp_path / "head.json")


def test_a_zero_residual_on_the_table_is_the_bpnn_table_policy_alone(tmp_path: Path) -> None:
    from hand_env import Gun
    from policies.rl.residual import BPNNResidualWrapper

    bpnn, _, head_path = _policy_and_head(tmp_path)
    head = WristHead.load(head_path)
    alone_env = ToolGraspEnv(task="table", tools=[HANDLE])
    alone = BPNNTablePolicy(bpnn, head, alone_env)
    wrapped_env = ToolGraspEnv(task="table", tools=[HANDLE])
    wrapped = BPNNResidualWrapper(wrapped_env, BPNNTablePolicy(bpnn, head, wrapped_env), 0.2)
    a_obs, _ = alone_env.reset(seed=3)
    w_obs, _ = wrapped.reset(seed=3)
    for _ in range(120):
        a_obs, a_reward, *_ = alone_env.step(alone.predict(a_obs)[0])
        w_obs, w_reward, *_ = wrapped.step(np.zeros(27, np.float32))
        np.testing.assert_array_equal(a_obs, w_obs[: len(a_obs)])
        assert a_reward == w_reward
    expected = r"expected a BPNNPolicy \(alone or in a ServoedPolicy\) on ToolGrasp-v0"
    with pytest.raises(ValueError, match=expected):
        BPNNResidualWrapper(ToolGraspEnv(task="table", tools=[Gun()]), bpnn, 0.2)


@pytest.mark.integration
def test_the_table_residual_trains_and_needs_its_head(tmp_path: Path) -> None:
    from policies.rl.training import RunConfig, TrainingError, train

    _, bpnn_path, head_path = _policy_and_head(tmp_path)
    settings = dict(
        task="table",
        mode="residual",
        bpnn=str(bpnn_path),
        steps=256,
        eval_every=256,
        eval_episodes=1,
        checkpoint_every=256,
        progress_bar=False,
        tensorboard=False,
    )
    with pytest.raises(TrainingError, match="needs the BPNN's wrist head"):
        train(RunConfig(**settings, out=str(tmp_path / "no_head")))  # type: ignore[arg-type]
    assert not (tmp_path / "no_head").exists()
    summary = train(
        RunConfig(**settings, head=str(head_path), out=str(tmp_path / "run"))  # type: ignore[arg-type]
    )
    assert summary["steps"] >= 256
    assert (tmp_path / "run" / "model.zip").is_file()
