"""The table task (ToolGraspTable-v0): the table, the arm, rest poses, phases and judgement."""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from hand_env import Clamp, Gun, Stick, ToolGraspEnv
from hand_env.registration import TABLE_ENV_ID, TABLE_MAX_EPISODE_STEPS
from hand_env.sim.arena import TABLE_CENTRE, TABLE_TOP
from hand_env.sim.arm import ARM_SERVO, WristController, home_wrist_rotation
from hand_env.sim.observation import features_from_observation
from hand_env.sim.rest import rest_pose
from hand_env.tasks import (
    TABLE_OBSERVATION_STRUCTURE,
    EnvConfig,
    TableConfig,
    TableTask,
    TaskConfigError,
)
from hand_env.tasks import table as table_task
from hand_env.tools import tool_split
from policies.baselines.centre_grasp import CentreGraspPolicy
from tests.conftest import count_steps

HAMMER = Stick(variant="hammer", radius=0.014, length=0.3)


def table_env(*tools: object, **kwargs: object) -> ToolGraspEnv:
    return ToolGraspEnv(task="table", tools=list(tools) or "paper", **kwargs)  # type: ignore[arg-type]


def still(env: ToolGraspEnv) -> np.ndarray:
    """No wrist motion, the fingers held at the flat start posture."""
    fingers = env.codec.joints_to_action(env.world.hand.flat_posture)
    return np.concatenate([np.zeros(6, np.float32), fingers])


def test_registration_and_spaces() -> None:
    env = gym.make(TABLE_ENV_ID, tools="test")
    assert isinstance(env.unwrapped, ToolGraspEnv) and env.unwrapped.config.task == "table"
    assert isinstance(env.unwrapped.task, TableTask)
    assert env.spec is not None and env.spec.max_episode_steps == TABLE_MAX_EPISODE_STEPS
    assert env.unwrapped.task.length == TABLE_MAX_EPISODE_STEPS
    assert env.action_space.shape == (27,)
    assert env.observation_space.shape == (TABLE_OBSERVATION_STRUCTURE["phase_progress"].stop,)


def test_tools_lie_still_in_their_rest_poses_at_random_yaws_and_places() -> None:
    env = table_env(*tool_split("test")[:18])
    s = env.observation_structure
    yaws, places = [], []
    for seed in range(18):
        obs, info = env.reset(seed=seed)
        start = obs[s["tool_table_pos"]].copy()
        places.append(start[:2])
        quat = obs[s["tool_table_quat"]].astype(np.float64)
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, quat / np.linalg.norm(quat))
        yaws.append(math.atan2(mat[3], mat[0]))  # the tool x axis' heading
        assert info["lift"] == pytest.approx(0.0, abs=1e-3)
        for _ in range(25):
            obs, _, terminated, _, info = env.step(still(env))
            assert not terminated
        moved = float(np.linalg.norm(obs[s["tool_table_pos"]] - start))
        assert moved < 0.002, f"{env.tool!r} moved {moved:.4f} m lying on the table"
        assert info["contacts"].sum() == 0  # the hand starts clear of the tool
    assert np.ptp(yaws) > math.radians(200)  # yaws spread round the circle
    assert np.ptp(np.array(places), axis=0).min() > 0.04


def test_rest_poses_are_the_tools_own() -> None:
    env = table_env(Clamp(), Gun(), HAMMER)
    for tool in (Clamp(), Gun(), HAMMER):
        env.reset(seed=0, options={"tool": tool})
        pose = rest_pose(env.world)
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, np.array(pose.quat))
        rot = mat.reshape(3, 3)
        if isinstance(tool, Clamp):  # flat: the hinge axis (y) within 20 deg of vertical
            assert abs(rot[2, 1]) > math.cos(math.radians(20))
        else:  # on its side / along the table: its z axis vertical, its x axis level
            assert abs(rot[2, 2]) > math.cos(math.radians(5))
            assert abs(rot[2, 0]) < math.sin(math.radians(5))
        assert 0.0 < pose.height < 0.05


def test_the_arm_moves_the_wrist_in_the_world_frame_with_bounded_steps() -> None:
    env = table_env(HAMMER)
    obs, _ = env.reset(seed=1)
    s = env.observation_structure
    start = obs[s["wrist_pos"]].copy()
    action = still(env)
    action[0] = 1.0  # +x at full speed
    for _ in range(10):
        obs, *_ = env.step(action)
    for _ in range(15):
        obs, *_ = env.step(still(env))
    moved = obs[s["wrist_pos"]] - start
    step = env.config.wrist_speed * env.dt
    assert moved[0] == pytest.approx(10 * step, abs=0.004)
    assert abs(moved[1]) < 0.004 and abs(moved[2]) < 0.004


def test_a_wrist_turn_is_about_the_world_axis() -> None:
    env = table_env(HAMMER)
    obs, _ = env.reset(seed=3)
    s = env.observation_structure

    def heading(o: np.ndarray) -> tuple[float, float]:
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, o[s["wrist_quat"]].astype(np.float64))
        rot = mat.reshape(3, 3)
        return math.atan2(rot[1, 1], rot[0, 1]), rot[2, 2]  # the distal axis' heading; tilt

    start, tilt = heading(obs)
    action = still(env)
    action[5] = 1.0  # about world z, at full speed
    for _ in range(5):
        obs, *_ = env.step(action)
    for _ in range(20):
        obs, *_ = env.step(still(env))
    turned, tilt_after = heading(obs)
    expected = 5 * env.config.wrist_turn_speed * env.dt
    assert (turned - start + math.pi) % (2 * math.pi) - math.pi == pytest.approx(expected, abs=0.03)
    assert tilt_after == pytest.approx(tilt, abs=0.01)  # the palm's normal stays as it was


def test_the_hand_pushes_on_the_table_with_finite_force_and_no_deep_penetration() -> None:
    env = table_env(HAMMER)
    env.reset(seed=2)
    action = still(env)
    action[2] = -1.0  # down, as hard as the arm goes
    m, d = env.model, env.data
    table = env.world.table_geom
    deepest, largest = 0.0, 0.0
    for _ in range(60):
        env.step(action)
        for i in range(d.ncon):
            c = d.contact[i]
            if table in (c.geom1, c.geom2):
                deepest = max(deepest, -float(c.dist))
        force = np.zeros(6)
        total = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            if table in (c.geom1, c.geom2) and m.geom_bodyid[c.geom1 + c.geom2 - table] != 0:
                mujoco.mj_contactForce(m, d, i, force)
                total += float(force[0])
        largest = max(largest, total)
    assert env.controller.wrist.target[2] == pytest.approx(ARM_SERVO.position_range[2][0])
    assert 1.0 < largest < 2.0 * ARM_SERVO.force_limit  # it pushes, as an arm could
    assert deepest < 0.005


def test_a_wrist_turn_composes_with_the_target_in_the_world_frame() -> None:
    home = home_wrist_rotation()
    controller = WristController(max_step=0.01, max_turn=0.1)

    def rotation(axis_angle: np.ndarray) -> np.ndarray:
        quat, mat = np.zeros(4), np.zeros(9)
        angle = float(np.linalg.norm(axis_angle))
        mujoco.mju_axisAngle2Quat(quat, axis_angle / angle, angle)
        mujoco.mju_quat2Mat(mat, quat)
        return mat.reshape(3, 3)

    def hinges(yaw: float, pitch: float, roll: float) -> np.ndarray:
        # the arm's hinges in turn: about the wrist's z (palmar), x (radial), y (distal)
        return (
            rotation(yaw * np.eye(3)[2])
            @ rotation(pitch * np.eye(3)[0])
            @ rotation(roll * np.eye(3)[1])
        )

    rng = np.random.default_rng(0)
    for _ in range(100):
        start = np.concatenate(
            [rng.uniform(-0.1, 0.1, 3), rng.uniform([-2.5, -0.8, -1.2], [2.5, 0.8, 1.2])]
        )
        controller.reset(start)
        action = rng.uniform(-1.0, 1.0, 6)
        got = controller.command(action, commit=False)
        np.testing.assert_allclose(got[:3], start[:3] + 0.01 * action[:3])
        expected = rotation(0.1 * action[3:]) @ home @ hinges(*start[3:])
        np.testing.assert_allclose(home @ hinges(*got[3:]), expected, atol=1e-9)
        assert abs(got[3] - start[3]) < 0.5  # the yaw never jumps a full circle
        np.testing.assert_array_equal(controller.target, start)  # commit=False keeps it


def test_phases_and_observation_follow_the_table_schedule() -> None:
    env = table_env(HAMMER)
    obs, info = env.reset(seed=0)
    s = env.observation_structure
    assert info["phase"] == "grasp" and obs[s["phase"]].tolist() == [1, 0, 0, 0, 0]
    seen = []
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(still(env))
        seen.append(info["phase"])
        done = terminated or truncated
    # never lifted: the tool counts as dropped on the first step of the hold phase
    assert terminated and seen[-1] == "hold" and info["reward_drop"] < 0
    assert seen.count("grasp") == 75 and seen.count("lift") == 25
    assert (
        features_from_observation(obs, TABLE_OBSERVATION_STRUCTURE)[0] == 1.0 + 1.0
    )  # a stick (type 2)


def test_reward_is_the_sum_of_its_terms_and_reaching_pays() -> None:
    env = table_env(HAMMER, Gun())
    policy = CentreGraspPolicy.for_env(env)
    obs, info = env.reset(seed=4)
    first_reach = info["reach_distance"]
    keys = [k for k in info if k.startswith("reward_")]
    assert {"reward_reach", "reward_lift"} <= set(keys)
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        assert reward == pytest.approx(sum(info[k] for k in keys))
        done = terminated or truncated
        if info["phase"] == "grasp" and info["reach_distance"] < 0.5 * first_reach:
            assert info["reward_reach"] > 0.05
            break
    else:
        raise AssertionError("the centre grasp never came near the tool")


def test_bad_input_is_refused_clearly() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'close_time'"):
        ToolGraspEnv(task="table", close_time=1.0)
    with pytest.raises(TypeError, match="the 'table' task takes it"):
        ToolGraspEnv(task="use", lift_height=0.1)
    with pytest.raises(TaskConfigError, match="lift_height = 0.5"):
        ToolGraspEnv(task="table", lift_height=0.5)
    with pytest.raises(TaskConfigError, match="wrist_speed = -1"):
        ToolGraspEnv(task="table", wrist_speed=-1)
    env = table_env(Clamp())
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected \(27,\) normalized wrist motion"):
        env.step(np.zeros(21))
    with pytest.raises(ValueError, match="target_state"):
        env.reset(options={"tool": Clamp(), "target_state": 1.5})
    with pytest.raises(ValueError, match="no commanded state"):
        env.reset(options={"tool": HAMMER, "target_state": 0.5})
    with pytest.raises(ValueError, match="ToolGraspTable-v0 observation"):
        CentreGraspPolicy.for_env(env).act(np.zeros(82))
    with pytest.raises(ValueError, match="expected a ToolGraspTable-v0 env in joint mode"):
        CentreGraspPolicy.for_env(ToolGraspEnv(tools=[Clamp()]))


def test_the_task_card_names_every_table_keyword() -> None:
    doc = table_task.__doc__ or ""
    own = set(TableConfig.field_names()) - set(EnvConfig.field_names())
    missing = [name for name in sorted(own) if f"``{name}``" not in doc]
    assert not missing, f"hand_env.tasks.table's docstring does not document {missing}"
    assert f"{TABLE_TOP * 100:.0f} cm" in doc


def test_the_motion_executor_runs_its_phases_from_the_observation() -> None:
    from policies.planner.table_planner import MotionExecutor, TableGrasp

    env = table_env(HAMMER)
    executor = MotionExecutor(env)
    grasp = TableGrasp(
        wrist_pos=np.array([0.0, -0.06, -0.08]),
        wrist_rot=np.eye(3),
        finger_action=closed_hand_action_for(env),
        close_at=0.6,
        lift_fingers=0.9 * closed_hand_action_for(env),
    )
    obs, _ = env.reset(seed=0)
    s = env.observation_structure
    start_z = float(obs[s["wrist_pos"]][2])
    heights = []
    for t in range(env.task.length):
        action = executor.act(obs, grasp)
        if t < 40:  # pregrasp and approach: the hand flat and open
            np.testing.assert_array_equal(action[6:], executor.flat)
        if t >= 50:  # closed; from the lift on (the observation of step 75), the lift fingers
            expected = grasp.lift_fingers if t > 75 else grasp.finger_action
            np.testing.assert_array_equal(action[6:], expected)
        if t > 100:  # hold, pulses, operate (the observation of step t - 1): the wrist still
            assert not action[:6].any()
        obs, _, terminated, truncated, _ = env.step(action)
        heights.append(float(obs[s["wrist_pos"]][2]))
        if terminated or truncated:
            break
    # down to the grasp (its tool-frame z points down), then up through the lift phase
    assert min(heights[:75]) < start_z - 0.05
    assert heights[99] > heights[74] + 0.1
    with pytest.raises(ValueError, match="joint mode"):
        MotionExecutor(table_env(HAMMER, action_mode="fingertip"))


def test_a_straight_wrist_action_keeps_the_direction_of_a_long_move() -> None:
    from policies.planner.table_planner import MotionExecutor

    env = table_env(HAMMER)
    executor = MotionExecutor(env)
    obs, _ = env.reset(seed=0)
    s = env.observation_structure
    now = obs[s["wrist_pos"]].astype(np.float64)
    rot = np.eye(3)
    goal = now + np.array([0.3, 0.1, 0.0])  # (m) many steps away, mostly along x
    clipped = executor.wrist_action(obs, goal, rot)
    straight = executor.wrist_action(obs, goal, rot, straight=True)
    np.testing.assert_allclose(clipped[:3], [1.0, 1.0, 0.0])  # each axis clipped: 45 deg off
    np.testing.assert_allclose(straight[:3], [1.0, 1.0 / 3.0, 0.0])  # the goal's direction
    assert np.abs(straight).max() <= 1.0
    near = now + np.array([0.002, -0.001, 0.0])  # within a step: the same either way
    np.testing.assert_allclose(
        executor.wrist_action(obs, near, rot)[:3],
        executor.wrist_action(obs, near, rot, straight=True)[:3],
    )


def closed_hand_action_for(env: ToolGraspEnv) -> np.ndarray:
    from policies.baselines.fist import closed_hand_action

    return closed_hand_action(env.joint_names)


def test_the_table_planner_searches_on_its_own_seeds_and_plans_once_per_command() -> None:
    from policies.planner.table_planner import (
        TABLE_PLANNING_SEEDS,
        TablePlanner,
        TablePlannerConfig,
        TablePlannerPolicy,
    )

    config = TablePlannerConfig(population=2, elites=1, iterations=1, search_seeds=1)
    planner = TablePlanner(config)
    seen: list[int] = []
    score = planner.score

    def spy(tool, command, grasp, seed, rest_pose="lying"):  # type: ignore[no-untyped-def]
        seen.append(seed)
        return score(tool, command, grasp, seed, rest_pose)

    planner.score = spy  # type: ignore[method-assign]
    plan = planner.plan(Gun(), target_state=1.0)
    assert plan.episodes == len(seen) >= 1
    assert all(s >= TABLE_PLANNING_SEEDS for s in seen)
    assert plan.grasp.finger_action.shape == (21,)
    with pytest.raises(ValueError, match="expected a command exactly for tools"):
        planner.plan(HAMMER, target_state=0.5)
    with pytest.raises(ValueError, match="expected a command exactly for tools"):
        planner.plan(Gun())

    env = table_env(Gun())
    policy = TablePlannerPolicy(planner, env)
    for seed in (1, 2):
        obs, _ = env.reset(seed=seed, options={"tool": Gun(), "target_state": 0.5})
        for _ in range(3):
            obs, *_ = env.step(policy.predict(obs)[0])
    assert len(policy.plans) == 1 and len(policy.episode_plan_seconds) == 2


def test_a_palm_down_grasp_puts_the_grasp_site_over_the_centre_of_mass_at_any_yaw() -> None:
    from hand_env.sim.readouts import quat_to_matrix
    from policies.planner.grasp_planner import Plan
    from policies.planner.table_planner import TablePlanner, TablePlannerConfig

    planner = TablePlanner(TablePlannerConfig(population=2, elites=1, iterations=1))
    hand_plan = Plan(
        None, np.zeros((5, 3)), np.zeros(21), np.zeros(21), np.zeros(5), 0.0, True, 0, 0.0
    )  # type: ignore[arg-type]
    env = planner.env
    s = env.observation_structure
    for seed in range(4):
        obs, _ = env.reset(seed=seed, options={"tool": HAMMER})
        rest = rest_pose(env.world)
        grasp = planner.grasp_of(rest, hand_plan, np.array([0.7, 0.0, 0.0, 0.01, 1.0, 0.6]))
        tool_rot = quat_to_matrix(obs[s["tool_table_quat"]])
        wrist_rot = tool_rot @ grasp.wrist_rot
        wrist_pos = obs[s["tool_table_pos"]] + tool_rot @ grasp.wrist_pos
        site = wrist_pos + wrist_rot @ planner.site
        com = env.data.xipos[env.world.tool_body] - np.array([*TABLE_CENTRE, TABLE_TOP])
        np.testing.assert_allclose(site[:2], com[:2], atol=1e-4)
        assert site[2] == pytest.approx(rest.top + 0.01, abs=1e-4)
        np.testing.assert_allclose(wrist_rot[:, 2], [0.0, 0.0, -1.0], atol=1e-6)  # palm down
        np.testing.assert_allclose(grasp.finger_action, planner.fist)  # squeeze 1: the fist


def test_the_dm_env_door_opens_on_the_table() -> None:
    from hand_env import suite

    env = suite.load("table", task_kwargs={"random": 0}, environment_kwargs={"tools": "paper"})
    timestep = env.reset()
    assert "wrist_pos" in timestep.observation and env.action_spec().shape == (27,)
    timestep = env.step(np.zeros(27, np.float32))
    assert timestep.reward is not None


def test_the_table_planner_ends_a_scoring_episode_once_it_cannot_succeed() -> None:
    import dataclasses

    from policies.planner.table_planner import TABLE_PLANNING_SEEDS, TablePlanner

    planner = TablePlanner()
    env = planner.env
    steps = count_steps(env)
    light = Stick(variant="flashlight", radius=0.016, length=0.16)
    plan = planner.plan(light, target_state=0.0)  # lifts it, the switch left off
    assert plan.success
    # commanded on, the same grasp lifts it and holds it to the end, but the switch is off
    # from the hold phase on: it cannot succeed
    lengths, scores = [], []
    for stop in (False, True):
        planner.config = dataclasses.replace(planner.config, stop_at_failure=stop)
        steps.clear()
        scores.append(planner.score(light, 1.0, plan.grasp, seed=TABLE_PLANNING_SEEDS))
        lengths.append(len(steps))
    hold_start = env.task.schedule.hold_start
    assert lengths == [env.task.length, hold_start + 1]
    (full, full_ok), (stopped, stopped_ok) = scores
    assert not full_ok and not stopped_ok
    # the score counts the lifted steps run: the full episode's every step after the stop
    # too (the tool was held up to the end)
    unrun = env.task.length - (hold_start + 1)
    assert full - stopped == pytest.approx(unrun / env.task.length)


def test_a_gun_or_clamp_can_be_presented_standing() -> None:
    from hand_env.sim.readouts import quat_to_matrix
    from hand_env.sim.rest import allowed_rest_poses

    gun, clamp = Gun(), Clamp(size_x=0.01, size_y=0.014, handle_length=0.12)
    env = table_env(gun, clamp, HAMMER)
    s = env.observation_structure
    for tool in (gun, clamp):
        obs, info = env.reset(seed=3, options={"tool": tool, "rest_pose": "standing"})
        assert info["rest_pose"] == "standing"
        assert allowed_rest_poses(env.world) == ("lying", "standing")
        long_axis = quat_to_matrix(obs[s["tool_table_quat"]])[:, 0]  # grip / handles (x)
        assert long_axis[2] > math.cos(math.radians(25.0))
        for _ in range(10):
            obs, _, terminated, truncated, info = env.step(still(env))
        assert not (terminated or truncated) and info["rest_pose"] == "standing"
        assert quat_to_matrix(obs[s["tool_table_quat"]])[2, 0] > math.cos(math.radians(25.0))
        _, info = env.reset(seed=3, options={"tool": tool})
        assert info["rest_pose"] == "lying"


def test_a_rest_pose_a_tool_cannot_take_is_refused_clearly() -> None:
    env = table_env(HAMMER)
    with pytest.raises(
        ValueError, match=r"does not stay standing on the table: expected one of \['lying'\]"
    ):
        env.reset(seed=0, options={"tool": HAMMER, "rest_pose": "standing"})
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(still(env))  # a failed reset leaves no episode to step
    with pytest.raises(ValueError, match=r"options\['rest_pose'\] = 'upright': expected one of"):
        env.reset(seed=0, options={"rest_pose": "upright"})
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['rest_pose'\]"):
        ToolGraspEnv(task="use", tools="paper").reset(options={"rest_pose": "lying"})


def test_the_table_planner_takes_a_standing_gun_from_the_side() -> None:
    from policies.planner.table_planner import TablePlanner, TablePlannerConfig, TablePlannerPolicy

    planner = TablePlanner(TablePlannerConfig(population=2, elites=1, iterations=1, search_seeds=1))
    plan = planner.plan(Gun(), target_state=1.0, rest_pose="standing")
    assert plan.grasp.approach == "side" and plan.episodes >= 1
    rest = rest_pose(planner.env.world, "standing")
    assert plan.grasp.clear_height > rest.top
    # the palm's normal (the wrist's z) is horizontal within the searched tilt
    assert abs(plan.grasp.wrist_rot[:, 2] @ np.array([1.0, 0.0, 0.0])) < math.sin(0.46)

    env = table_env(Gun())
    policy = TablePlannerPolicy(planner, env)
    for pose in ("standing", "lying", "lying"):
        obs, _ = env.reset(seed=1, options={"tool": Gun(), "target_state": 1.0, "rest_pose": pose})
        obs, *_ = env.step(policy.predict(obs)[0])
    assert [p.grasp.approach for p in policy.plans] == ["side", "above"]


def test_rest_poses_draws_a_gun_lying_or_standing_and_the_default_never_stands() -> None:
    drawn = table_env(Gun(), HAMMER, rest_poses=("lying", "standing"))
    poses = {
        drawn.reset(seed=seed, options={"tool": Gun(), "target_state": 1.0})[1]["rest_pose"]
        for seed in range(12)
    }
    assert poses == {"lying", "standing"}
    for seed in range(3):  # a hammer cannot stand: it always lies
        _, info = drawn.reset(seed=seed, options={"tool": HAMMER})
        assert info["rest_pose"] == "lying"
    default = table_env(Gun())
    for seed in range(6):
        _, info = default.reset(seed=seed, options={"tool": Gun(), "target_state": 1.0})
        assert info["rest_pose"] == "lying"
    assert TableConfig(rest_poses=["lying", "standing"]).rest_poses == ("lying", "standing")
    for bad in ((), ("lying", "lying"), ("lying", "upright"), "lying"):
        with pytest.raises(TaskConfigError, match="rest_poses = .*: expected a non-empty tuple"):
            TableConfig(rest_poses=bad)  # type: ignore[arg-type]
    with pytest.raises(TaskConfigError, match="speculative_contacts = 1: expected True or"):
        TableConfig(speculative_contacts=1)  # type: ignore[arg-type]


def test_v1_stands_every_gun_and_clamp_that_stays_up_and_lays_the_rest_as_v0() -> None:
    from hand_env.sim.rest import allowed_rest_poses

    v1 = gym.make("ToolGraspTable-v1", tools="test").unwrapped
    v0 = gym.make(TABLE_ENV_ID, tools="test").unwrapped
    assert v1.config.rest_poses == ("standing",) and v0.config.rest_poses == ("lying",)
    for seed in range(8):
        obs1, info1 = v1.reset(seed=seed)
        obs0, info0 = v0.reset(seed=seed)
        assert info1["tool_kind"] == info0["tool_kind"]  # the same tool and command
        stands = "standing" in allowed_rest_poses(v1.world)
        assert info1["rest_pose"] == ("standing" if stands else "lying")
        if not stands:  # the same episode as v0's, draw for draw
            np.testing.assert_array_equal(obs1, obs0)
    _, info = v1.reset(seed=0, options={"tool": Gun(), "target_state": 1.0, "rest_pose": "lying"})
    assert info["rest_pose"] == "lying"


def test_speculative_contacts_stop_a_light_plate_flung_at_the_table() -> None:
    """With ``speculative_contacts`` a 30 g plate driven flat at the table at 3 m/s (12 mm a
    physics step) stops within 5 mm of where the table's contacts act; without, the step's
    travel takes it deeper. The rest pose, found without them, is the same either way."""
    from hand_env import Plate

    plate = Plate(density=700.0, width=0.028, thickness=0.0095, length=0.16)
    deepest, first = {}, {}
    for speculative in (False, True):
        env = ToolGraspEnv(task="table", tools=[plate], speculative_contacts=speculative)
        first[speculative], _ = env.reset(seed=0)
        flag = env.model.opt.enableflags & int(mujoco.mjtEnableBit.mjENBL_SPECULATIVE)
        assert bool(flag) == speculative
        m, d, world = env.model, env.data, env.world
        d.qpos[world.tool_qpos + 2] += 0.005  # clear of the table's margin: no contact yet
        d.qvel[world.tool_dof : world.tool_dof + 6] = [0.0, 0.0, -3.0, 0.0, 0.0, 0.0]
        d.eq_active[world.support_eq] = 0
        depth = 0.0
        for _ in range(10):
            mujoco.mj_step(m, d)
            for contact in d.contact[: d.ncon]:
                if world.table_geom in (contact.geom1, contact.geom2):
                    depth = max(depth, float(contact.includemargin - contact.dist))
        deepest[speculative] = depth
    np.testing.assert_array_equal(first[False], first[True])
    assert deepest[False] > 0.005 > deepest[True], deepest  # (m, past the table's margin)


def test_the_table_planner_plans_in_an_env_of_the_evaluated_envs_keywords() -> None:
    from policies.planner.table_planner import TablePlanner, planning_env

    evaluated = ToolGraspEnv(
        task="table", tools="test", lift_height=0.12, speculative_contacts=True
    )
    planner = TablePlanner.for_env(evaluated)
    c = planner.env.config
    assert isinstance(c, TableConfig) and c.lift_height == 0.12 and c.speculative_contacts
    assert c.action_mode == "joint" and c.tools == "paper"
    with pytest.raises(ValueError, match="the table planner plans the table task"):
        planning_env(EnvConfig())


def test_the_table_planners_coarse_pass_moves_the_site_along_the_tools_axis() -> None:
    from policies.planner.table_planner import ALONG_AXIS, TablePlanner, TablePlannerConfig

    config = TablePlannerConfig(
        population=1, elites=1, iterations=1, search_seeds=1, validation_seeds=0
    )
    planner = TablePlanner(config)
    made = []
    grasp_of = planner.grasp_of

    def spy(rest, plan, params):  # type: ignore[no-untyped-def]
        grasp = grasp_of(rest, plan, params)
        made.append((np.array(params), grasp))
        return grasp

    planner.grasp_of = spy  # type: ignore[method-assign]
    planner.plan(HAMMER)
    env = planner.env
    com = env.model.body_ipos[env.world.tool_body]  # (m, tool frame)
    distance, (dz, squeeze, close_at) = config.along_axis, ALONG_AXIS
    along = []
    for params, grasp in made[:33]:  # the coarse pass: 8 yaws x 2 squeezes, in-hand, 16 more
        if params[3] != dz or params[4] != squeeze or params[5] != close_at:
            continue
        site = grasp.wrist_pos + grasp.wrist_rot @ planner.site  # (m, tool frame)
        offset = site - com
        along.append((round(float(offset[0]), 3), round(float(params[0]), 4)))  # (mm)
        assert offset[1] == pytest.approx(0.0, abs=1e-6)  # on the axis (the tool's x)
    assert set(along) == {
        (sign * distance, round(k * math.pi / 4.0, 4)) for sign in (1.0, -1.0) for k in range(8)
    }
    with pytest.raises(ValueError, match=r"along_axis = 0.1: expected a distance in \[0, 0.04\]"):
        TablePlannerConfig(along_axis=0.1)
