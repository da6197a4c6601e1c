"""The trigger servo: it holds commanded triggers the open-loop grasp lets go, acts on guns
commanded to a pull only, and is refused clearly where it cannot act."""

from __future__ import annotations

import numpy as np
import pytest

from hand_env import Cylinder, Gun, ToolGraspEnv, tool_split
from hand_env.sim.hand import HandIndex, load_hand_model
from hand_env.tasks import OBSERVATION_STRUCTURE as S
from policies.bpnn.network import BPNNPolicy
from policies.planner.grasp_planner import Teacher
from policies.planner.servo import ServoConfig, ServoedPolicy, TriggerServo
from policies.rl.residual import BPNNResidualWrapper
from tests.policies.test_bpnn import synthetic


def gun_observation(
    target: float, state: float, phase: int = 3, progress: float = 0.5
) -> np.ndarray:
    obs = np.zeros(S["phase_progress"].stop, dtype=np.float32)
    obs[S["tool_type"].start + 2] = 1.0  # a gun (type 3)
    obs[S["target_state"]] = target
    obs[S["tool_state"]] = state
    obs[S["phase"].start + phase] = 1.0
    obs[S["phase_progress"]] = progress
    return obs


def test_the_servo_holds_half_pulled_triggers_the_open_loop_grasp_lets_go() -> None:
    """The template grasp of the 7 test guns at half travel (no search), two presentations
    each, held open-loop and through the servo: the servo keeps every episode the grasp held
    and wins at least four more."""
    env = ToolGraspEnv(tools="paper")
    teacher = Teacher(env=ToolGraspEnv(tools="paper"))
    servo = TriggerServo.for_env(env)
    guns = [t for t in tool_split("test") if isinstance(t, Gun)]
    held = {False: set(), True: set()}
    for i, gun in enumerate(guns):
        q = teacher.ik.solve_command(teacher.targets(gun, target_state=0.5)).qpos
        plan = env.codec.joints_to_action(q)
        for seed in range(2):
            for use_servo in (False, True):
                obs, _ = env.reset(seed=seed, options={"tool": gun, "target_state": 0.5})
                servo.reset()
                while True:
                    action = servo.correct(obs, plan) if use_servo else plan
                    obs, _, terminated, truncated, info = env.step(action)
                    if terminated or truncated:
                        break
                if info["is_success"]:
                    held[use_servo].add((i, seed))
    assert held[False] <= held[True]
    assert len(held[True]) >= len(held[False]) + 4


def test_the_index_bends_while_the_trigger_lags_and_straightens_while_it_leads() -> None:
    env = ToolGraspEnv(tools="paper")
    servo = TriggerServo.for_env(env, ServoConfig(gain=0.1, limit=0.3))
    names = env.joint_names
    index = np.array([n.startswith("rh_index_") and not n.endswith("_abd") for n in names])
    plan = np.zeros(21, dtype=np.float32)
    lagging = servo.correct(gun_observation(target=1.0, state=0.5), plan)
    assert np.all(lagging[index] > 0) and np.all(lagging[~index] == 0)
    for _ in range(20):  # the correction stays within its limit
        bent = servo.correct(gun_observation(target=1.0, state=0.0), plan)
    open_hand = env.codec.joints_to_action(HandIndex(load_hand_model()).open_posture)
    np.testing.assert_allclose(bent[index], 0.3 * (1.0 - open_hand[index]), rtol=1e-5)
    servo.reset()
    leading = servo.correct(gun_observation(target=0.5, state=1.0), plan)
    assert np.all(leading[index] < 0)
    servo.reset()  # early in the close phase it waits; a carried gun it leaves alone
    early = gun_observation(target=1.0, state=0.0, phase=0, progress=0.2)
    np.testing.assert_array_equal(servo.correct(early, plan), plan)
    carried = gun_observation(target=0.0, state=0.6)
    np.testing.assert_array_equal(servo.correct(carried, plan), plan)


def test_the_servo_leaves_tools_without_a_trigger_alone() -> None:
    env = ToolGraspEnv(tools=[Cylinder(radius=0.014)], action_mode="fingertip")
    servo = TriggerServo.for_env(env)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    for _ in range(40):
        action = rng.uniform(-1, 1, 15).astype(np.float32)
        np.testing.assert_array_equal(servo.correct(obs, action), action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs, _ = env.reset()


def test_a_servoed_bpnn_under_a_zero_residual_is_the_servoed_bpnn_alone() -> None:
    features, gestures, tips = synthetic()
    bpnn = BPNNPolicy.fit(features, gestures, tips)[0]
    gun = tool_split("test")[[isinstance(t, Gun) for t in tool_split("test")].index(True)]
    plain = ToolGraspEnv(tools=[gun], action_mode="fingertip")
    alone = ServoedPolicy.for_env(bpnn, plain)
    inner = ToolGraspEnv(tools=[gun], action_mode="fingertip")
    wrapped = BPNNResidualWrapper(inner, ServoedPolicy.for_env(bpnn, inner))
    options = {"target_state": 0.5}
    obs_a, _ = plain.reset(seed=1, options=options)
    obs_b, _ = wrapped.reset(seed=1, options=options)
    zero = np.zeros(15, dtype=np.float32)
    moved = False
    while True:
        action, _ = alone.predict(obs_a)
        moved = moved or not np.array_equal(action, bpnn.predict(obs_a)[0])
        obs_a, r_a, term_a, trunc_a, _ = plain.step(action)
        obs_b, r_b, term_b, trunc_b, _ = wrapped.step(zero)
        np.testing.assert_array_equal(obs_b[:82], obs_a)
        assert r_a == r_b and term_a == term_b and trunc_a == trunc_b
        if term_a or trunc_a:
            break
    assert moved  # the servo acted: the wrapper asked the servoed BPNN every step


def test_misuse_is_refused_clearly() -> None:
    for bad, says in (
        ({"gain": -0.1}, "ServoConfig gain = -0.1: expected a finite number >= 0"),
        ({"limit": 2.0}, r"ServoConfig limit = 2.0: expected a number in \[0, 1.0\]"),
        ({"start": float("nan")}, "ServoConfig start = nan"),
    ):
        with pytest.raises(ValueError, match=says):
            ServoConfig(**bad)
    with pytest.raises(ValueError, match="the trigger servo acts in ToolGrasp-v0"):
        TriggerServo.for_env(ToolGraspEnv(task="table", tools="paper"))
    servo = TriggerServo.for_env(ToolGraspEnv(tools="paper"))
    with pytest.raises(ValueError, match=r"observation of shape \(10,\)"):
        servo.correct(np.zeros(10), np.zeros(21))
    with pytest.raises(ValueError, match=r"action of shape \(15,\): expected \(21,\)"):
        servo.correct(gun_observation(1.0, 0.0), np.zeros(15))
    policy = ServoedPolicy(None, servo)
    with pytest.raises(ValueError, match="one observation at a time"):
        policy.predict(np.zeros((2, S["phase_progress"].stop)))


def test_the_table_servo_bends_only_the_index_of_the_fingers_part() -> None:
    from hand_env.tasks import TABLE_OBSERVATION_STRUCTURE as T

    env = ToolGraspEnv(task="table", tools="paper")
    servo = TriggerServo.for_table(env, ServoConfig(gain=0.1, limit=0.3, start=0.5))
    obs = np.zeros(T["phase_progress"].stop)
    obs[T["tool_type"].start + 2] = 1.0  # a gun
    obs[T["phase"].start + 1] = 1.0  # lifting
    obs[T["target_state"].start] = 1.0  # commanded full, released: the trigger lags
    action = np.zeros(27, np.float32)
    corrected = servo.correct(obs, action)
    index = [6 + env.joint_names.index(n) for n in ("rh_index_mcp", "rh_index_pip")]
    assert np.all(corrected[:6] == 0.0) and np.all(corrected[index] > 0.0)
    others = np.delete(np.arange(27), [6 + 6, 6 + 7, 6 + 8])
    assert np.all(corrected[others] == 0.0)
    with pytest.raises(ValueError, match="observation of shape"):
        servo.correct(np.zeros(82), action)
    with pytest.raises(ValueError, match="acts in ToolGraspTable-v0 in joint mode"):
        TriggerServo.for_table(ToolGraspEnv(tools="paper"))


def test_the_table_clamp_servo_squeezes_while_the_clamp_is_open_wider_than_commanded() -> None:
    from hand_env.tasks import TABLE_OBSERVATION_STRUCTURE as T
    from policies.planner.servo import ClampServo

    env = ToolGraspEnv(task="table", tools="paper")
    clamp_servo = ClampServo.for_table(env, ServoConfig(gain=0.1, limit=0.3, start=0.5))
    trigger_servo = TriggerServo.for_table(env, ServoConfig(gain=0.1, limit=0.3, start=0.5))
    obs = np.zeros(T["phase_progress"].stop)
    obs[T["tool_type"].start] = 1.0  # a clamp
    obs[T["phase"].start + 1] = 1.0  # lifting
    obs[T["target_state"].start], obs[T["tool_state"].start] = 0.0, 1.0  # shut, open wide
    action = np.zeros(27, np.float32)
    assert np.all(trigger_servo.correct(obs, action) == 0.0)  # a clamp: not the trigger's
    squeezed = clamp_servo.correct(obs, action)
    flexion = [6 + i for i, n in enumerate(env.joint_names) if not n.endswith("_abd")]
    abduction = [6 + i for i, n in enumerate(env.joint_names) if n.endswith("_abd")]
    assert np.all(squeezed[:6] == 0.0) and np.all(squeezed[abduction] == 0.0)
    assert np.count_nonzero(squeezed[flexion]) >= 12
    obs[T["tool_state"].start] = -1.0  # shut tighter than commanded for a while: it eases
    for _ in range(10):
        eased = clamp_servo.correct(obs, action)
    assert np.all(eased[flexion] * squeezed[flexion] <= 0.0)


def test_the_clamp_servo_is_refused_in_the_hand() -> None:
    from policies.planner.servo import ClampServo

    with pytest.raises(ValueError, match="acts on the table alone"):
        ClampServo.for_env(ToolGraspEnv(tools="paper"))
