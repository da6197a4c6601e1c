"""FingertipIK: Jacobians, reachable targets, limits, unreachable targets, errors; the env's
fingertip action mode."""

from __future__ import annotations

import numpy as np
import pytest

from hand_env import Cylinder, ToolGraspEnv
from hand_env.control.ik import FingertipIK, IKConfig, IKError
from hand_env.sim.hand import FINGERS, load_hand_model
from hand_env.sim.scene import build_world


@pytest.fixture(scope="module")
def ik() -> FingertipIK:
    return FingertipIK(load_hand_model())


def random_configs(ik: FingertipIK, n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(ik.lower, ik.upper, size=(n, ik.lower.size))


@pytest.mark.parametrize("world", [False, True], ids=["hand", "world"])
def test_jacobian_matches_finite_differences(world: bool) -> None:
    model = build_world(Cylinder()).model if world else load_hand_model()
    ik = FingertipIK(model)
    for q in random_configs(ik, 5, seed=1):
        jac = ik.jacobian(q)
        assert jac.shape == (15, 21)
        eps = 1e-6
        numeric = np.zeros_like(jac)
        for j in range(21):
            dq = np.zeros(21)
            dq[j] = eps
            numeric[:, j] = (ik.fingertips(q + dq) - ik.fingertips(q - dq)).reshape(-1) / (2 * eps)
        # away from limits (fingertips() clips to them), central differences are exact to
        # O(eps^2); near a limit only the in-range side counts, so compare where both are in
        inside = (q - eps > ik.lower) & (q + eps < ik.upper)
        np.testing.assert_allclose(jac[:, inside], numeric[:, inside], atol=1e-7)


def test_fingertips_are_in_the_wrist_frame() -> None:
    env = ToolGraspEnv(tools=[Cylinder()])
    env.reset(seed=0)
    ik = FingertipIK(env.model)
    q = env.data.qpos[env.world.hand.qpos_adr]
    np.testing.assert_allclose(ik.fingertips(q), env.fingertip_positions(), atol=1e-9)
    assert ik.site_names == tuple(f"rh_{f}_tip" for f in FINGERS)


def test_random_reachable_targets_are_reached(ik: FingertipIK) -> None:
    configs = random_configs(ik, 500, seed=0)
    errors, iterations = [], []
    for q in configs:
        result = ik.solve(ik.fingertips(q))  # from the default (relaxed) posture
        errors.append(result.error.max())
        iterations.append(result.iterations)
        assert np.all(result.qpos >= ik.lower) and np.all(result.qpos <= ik.upper)
        assert result.converged == (result.error.max() <= 1e-3)
    errors_arr = np.array(errors)
    assert np.mean(errors_arr <= 1e-3) >= 0.99
    assert np.median(iterations) <= 10


def test_result_reports_true_errors(ik: FingertipIK) -> None:
    q = random_configs(ik, 1, seed=3)[0]
    targets = ik.fingertips(q)
    result = ik.solve(targets)
    np.testing.assert_allclose(
        np.linalg.norm(ik.fingertips(result.qpos) - targets, axis=1), result.error, atol=1e-12
    )


def test_unreachable_targets_give_the_closest_pose_without_nan(ik: FingertipIK) -> None:
    far = ik.fingertips(ik.relaxed) + np.array([0.0, 0.3, 0.0])  # 30 cm beyond the fingers
    result = ik.solve(far, max_iters=50)
    assert not result.converged
    assert np.all(np.isfinite(result.qpos)) and np.all(np.isfinite(result.error))
    assert np.all(result.qpos >= ik.lower) and np.all(result.qpos <= ik.upper)
    # the fingers stretch toward the targets: straight (flexions near 0) and closer than before
    start_error = np.linalg.norm(ik.fingertips(ik.relaxed) - far, axis=1)
    assert np.all(result.error < start_error)
    behind = far - np.array([0.0, 0.6, 0.0])  # behind the wrist
    result = ik.solve(behind, max_iters=30)
    assert np.all(np.isfinite(result.qpos))


def test_track_is_warm_started_and_reduces_the_error(ik: FingertipIK) -> None:
    q_goal = random_configs(ik, 1, seed=7)[0]
    targets = ik.fingertips(q_goal)
    q = ik.relaxed.copy()
    start = np.linalg.norm(ik.fingertips(q) - targets, axis=1).max()
    for _ in range(3):
        q = ik.track(targets, q)
        assert np.all(q >= ik.lower) and np.all(q <= ik.upper)
    assert np.linalg.norm(ik.fingertips(q) - targets, axis=1).max() < 0.2 * start


def test_errors_are_clear(ik: FingertipIK) -> None:
    with pytest.raises(IKError, match=r"takes a compiled mujoco.MjModel, got str"):
        FingertipIK("assets/hand/hand.xml")  # type: ignore[arg-type]
    with pytest.raises(IKError, match=r"targets have shape \(4, 3\): expected \(5, 3\)"):
        ik.solve(np.zeros((4, 3)))
    bad = ik.fingertips(ik.relaxed)
    bad[2, 1] = np.nan
    with pytest.raises(IKError, match=r"not finite for \['middle'\]"):
        ik.solve(bad)
    bad[2, 1] = np.inf
    with pytest.raises(IKError, match="not finite"):
        ik.track(bad, ik.relaxed)
    good = ik.fingertips(ik.relaxed)
    with pytest.raises(IKError, match=r"qpos has shape \(3,\)"):
        ik.solve(good, qpos=np.zeros(3))
    with pytest.raises(IKError, match="tol = -1"):
        ik.solve(good, tol=-1)
    with pytest.raises(IKError, match="max_iters = 0"):
        ik.solve(good, max_iters=0)
    with pytest.raises(IKError, match="IKConfig.damping = -1"):
        IKConfig(damping=-1)
    with pytest.raises(IKError, match="IKConfig.stall_iterations = 0: expected an integer >= 1"):
        IKConfig(stall_iterations=0)
    with pytest.raises(IKError, match="IKConfig.restarts = -1: expected an integer >= 0"):
        IKConfig(restarts=-1)


def test_workspace_boxes_hold_the_fingertips(ik: FingertipIK) -> None:
    box = ik.workspace(samples=512, seed=1)
    assert box.shape == (5, 2, 3) and np.all(box[:, 0] < box[:, 1])
    for q in random_configs(ik, 50, seed=9):
        tips = ik.fingertips(q)
        assert np.all(tips >= box[:, 0] - 0.01) and np.all(tips <= box[:, 1] + 0.01)


def test_fingertip_action_mode() -> None:
    env = ToolGraspEnv(action_mode="fingertip", tools=[Cylinder(radius=0.012)])
    assert env.action_space.shape == (15,)
    env.reset(seed=0)
    targets = env.fingertip_positions()
    action = env.targets_to_action(targets)
    np.testing.assert_allclose(env.action_to_targets(action), targets, atol=1e-6)
    # the commanded joint angles put the fingertips on the (reachable) targets
    ctrl = env.action_to_ctrl(action)
    np.testing.assert_allclose(FingertipIK(load_hand_model()).fingertips(ctrl), targets, atol=1e-3)
    np.testing.assert_array_equal(ctrl, env.action_to_ctrl(action))  # nothing changed
    obs, reward, terminated, truncated, info = env.step(action)
    assert env.observation_space.contains(obs)
    with pytest.raises(ValueError, match=r"expected \(15,\) normalized fingertip targets"):
        env.step(np.zeros(21))
    with pytest.raises(ValueError, match=r"expected finite \(5, 3\) fingertip positions"):
        env.targets_to_action(np.zeros((5, 2)))


def test_fingertip_mode_reaches_targets_in_free_space() -> None:
    env = ToolGraspEnv(action_mode="fingertip", tools=[Cylinder(radius=0.006, length=0.05)])
    env.reset(seed=0)
    ik = FingertipIK(load_hand_model())
    # a slightly flexed hand, fingertips well clear of the small tool
    q = ik.lower + 0.15 * (ik.upper - ik.lower)
    targets = ik.fingertips(q)
    action = env.targets_to_action(targets)
    for _ in range(20):
        env.step(action)
    error = np.linalg.norm(env.fingertip_positions() - targets, axis=1)
    assert error.max() < 0.01, error


def test_joint_mode_targets_go_through_the_ik() -> None:
    env = ToolGraspEnv(tools=[Cylinder()])
    env.reset(seed=0)
    ik = FingertipIK(load_hand_model())
    q = random_configs(ik, 1, seed=2)[0]
    targets = ik.fingertips(q)
    action = env.targets_to_action(targets)
    assert action.shape == (21,)
    np.testing.assert_allclose(env.action_to_targets(action), targets, atol=1.5e-3)


def test_held_fingertip_targets_act_like_the_planners_joint_targets() -> None:
    """A plan's fingertip targets in fingertip mode and its joint targets
    (``solve_command``) in joint mode command the same joints all episode, also when some
    targets are out of reach and the solve does not converge."""
    tool = Cylinder(radius=0.015)
    tip_env = ToolGraspEnv(action_mode="fingertip", tools=[tool])
    joint_env = ToolGraspEnv(action_mode="joint", tools=[tool])
    tip_env.reset(seed=3)
    joint_env.reset(seed=3)
    ik = FingertipIK(load_hand_model())
    closed = ik.lower + 0.8 * (ik.upper - ik.lower)  # curled into the cylinder
    tip_action = np.clip(tip_env.targets_to_action(ik.fingertips(closed)), -1.0, 1.0)
    tip_action[3:6] = 1.0  # the index aimed at its workspace box's far corner
    targets = tip_env.action_to_targets(tip_action)  # what the box can command
    assert not ik.solve_command(targets).converged
    joint_action = joint_env.targets_to_action(targets)
    for _ in range(30):
        tip_env.step(tip_action)
        joint_env.step(joint_action)
        np.testing.assert_allclose(
            tip_env.data.ctrl, joint_env.data.ctrl, atol=2e-5 * np.pi
        )  # float32 rounding of the joint action only
    np.testing.assert_allclose(tip_env.data.qpos, joint_env.data.qpos, atol=1e-4)


def test_track_moves_toward_reachable_targets_and_holds_out_of_reach_ones(ik: FingertipIK) -> None:
    q0 = ik.lower + 0.3 * (ik.upper - ik.lower)
    near = ik.fingertips(ik.lower + 0.35 * (ik.upper - ik.lower))
    q1 = ik.track(near, q0, iterations=3)
    assert np.linalg.norm(ik.fingertips(q1) - near) < np.linalg.norm(ik.fingertips(q0) - near)
    # at the full solve of out-of-reach targets, tracking them (or a 0.05 mm nudge of them)
    # leaves the command where it is
    far = ik.fingertips(q0)
    far[1] += [0.0, 0.06, 0.0]
    held = ik.solve_command(far)
    assert not held.converged
    np.testing.assert_array_equal(ik.track(far, held.qpos, iterations=5), held.qpos)
    np.testing.assert_array_equal(ik.track(far + 5e-5, held.qpos), held.qpos)


def test_track_reuses_its_kinematics_without_changing_the_commands() -> None:
    """The fingertip controller's path (track_unchecked, fed its own output) skips the
    forward kinematics it already has; the commands must be those of the public track, which
    recomputes them, also after another call has used the IK's data in between."""
    model = load_hand_model()
    cached, plain = FingertipIK(model), FingertipIK(model)
    rng = np.random.default_rng(4)
    q_cached = q_plain = cached.solve_command(cached.fingertips(cached.relaxed)).qpos
    goal = cached.fingertips(cached.relaxed)
    hits = 0
    for step in range(60):
        goal = goal + rng.normal(0.0, 0.004, goal.shape)  # (m) a wandering target
        hits += q_cached is cached._kinematics_at
        q_next = cached.track_unchecked(goal, q_cached, 1)
        assert (q_next is q_cached) == np.array_equal(q_next, q_cached)
        q_cached = q_next
        q_plain = plain.track(goal, q_plain, 1)
        np.testing.assert_array_equal(q_cached, q_plain)
        if step % 10 == 5:
            cached.fingertips(cached.lower)  # other kinematics in the IK's data
    assert hits > 20
    assert plain.track(goal, q_plain, 1).flags.writeable  # the public result is the caller's


def test_tracking_step_equals_the_general_step_to_the_bit(ik: FingertipIK) -> None:
    """Tracking's lean step (``_track_update``) must compute what the general one
    (``_update`` without limit passes) computes, also with joints resting on their limits
    and pushed outward (pinned) or inward."""
    rng = np.random.default_rng(7)
    pinned_cases = 0
    for case in range(200):
        q = rng.uniform(ik.lower, ik.upper)
        at_limit = rng.random(q.shape) < 0.3
        q[at_limit] = np.where(rng.random(q.shape) < 0.5, ik.lower, ik.upper)[at_limit]
        targets = ik.fingertips(rng.uniform(ik.lower, ik.upper))
        err = targets - ik.fingertips(q)
        err_sq = np.einsum("ij,ij->i", err, err)
        general = ik._update(q, err, err_sq, ik.jacobian(q).copy(), passes=0)
        b = ik.jacobian(q).T @ err.reshape(-1)
        pinned_cases += bool(np.any(((q <= ik.lower) & (b < 0)) | ((q >= ik.upper) & (b > 0))))
        lean = ik._track_update(q, err, err_sq, ik.jacobian(q).copy())
        np.testing.assert_array_equal(lean, general, err_msg=f"case {case}")
    assert pinned_cases > 150
