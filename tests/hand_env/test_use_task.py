"""The use task: commanded states, use loads and contact gates (task="use")."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import hand_env.tools.stick as stick_module
from hand_env import Clamp, Cylinder, Gun, Stick, ToolGraspEnv
from hand_env.registration import ENV_ID
from hand_env.tasks import TASKS, TRIGGER_TARGETS, HoldConfig, UseConfig, UseTask, use_condition
from hand_env.tools import CLAMP_MAX_OPEN, tool_split
from policies.baselines.fist import ScriptedClosePolicy, closed_hand_action
from policies.benchmark.evaluation import evaluate
from policies.planner.grasp_planner import Teacher
from tests.hand_env.test_env import run_episode

FLASHLIGHT = Stick(variant="flashlight")


def use_env(*tools: object, **kwargs: object) -> ToolGraspEnv:
    return ToolGraspEnv(tools=list(tools) or "paper", task="use", **kwargs)  # type: ignore[arg-type]


def fist(env: ToolGraspEnv) -> np.ndarray:
    return closed_hand_action(env.joint_names)


def test_the_default_id_is_the_use_task() -> None:
    env = gym.make(ENV_ID, task="use", tools="test")
    assert isinstance(env.unwrapped.task, UseTask)


def test_commands_are_sampled_per_tool_and_observed() -> None:
    env = use_env(Clamp(), Gun(), FLASHLIGHT, Cylinder())
    seen: dict[str, set[float]] = {"clamp": set(), "gun": set(), "stick/flashlight": set()}
    for seed in range(60):
        obs, info = env.reset(seed=seed)
        target = info["target_state"]
        s = env.observation_structure
        assert obs[s["target_state"]][0] == pytest.approx(target)
        assert obs[s["open_state"]][0] == pytest.approx(target)  # the BPNN's second input
        assert info["tool_features"][1] == pytest.approx(target)
        kind = info["tool_kind"]
        if kind == "clamp":
            # presented at the commanded opening
            assert info["tool_state"] == pytest.approx(target, abs=1e-6)
            assert env.tool.open_angle == pytest.approx(target * CLAMP_MAX_OPEN)
        elif kind == "cylinder":
            assert target == 0.0 and info["use_condition"] == "hold"
        if kind in seen:
            seen[kind].add(round(target, 3))
    assert seen["gun"] == set(TRIGGER_TARGETS) and seen["stick/flashlight"] == {0.0, 1.0}
    assert len(seen["clamp"]) > 5 and min(seen["clamp"]) < 0.3 and max(seen["clamp"]) > 0.7
    _, info = env.reset(seed=0, options={"tool": Clamp(), "target_state": 0.7})
    assert info["target_state"] == 0.7 and info["use_condition"] == "clamp open"


def test_bad_commands_are_refused() -> None:
    env = use_env(Cylinder(), FLASHLIGHT)
    with pytest.raises(ValueError, match="Cylinder .* has no commanded state"):
        env.reset(seed=0, options={"tool": Cylinder(), "target_state": 0.5})
    with pytest.raises(ValueError, match=r"switch is commanded off \(0\) or on \(1\)"):
        env.reset(seed=0, options={"tool": FLASHLIGHT, "target_state": 0.3})
    with pytest.raises(ValueError, match=r"expected a number in \[0, 1\]"):
        env.reset(seed=0, options={"tool": FLASHLIGHT, "target_state": 1.5})


def test_the_reward_is_the_sum_of_its_terms() -> None:
    env = use_env(Clamp(), Gun(), FLASHLIGHT)
    env.reset(seed=0)
    terms = ("contact", "stability", "operation", "gate", "success", "drop")
    for _ in range(60):
        _, reward, terminated, truncated, info = env.step(fist(env))
        assert reward == pytest.approx(sum(info[f"reward_{t}"] for t in terms))
        if terminated or truncated:
            break


def test_a_fist_fails_where_the_tool_needs_another_grasp() -> None:
    env = use_env(Clamp(), Gun(), FLASHLIGHT)
    a = fist(env)
    for tool, target in ((Gun(), 0.0), (Gun(), 0.5), (Clamp(), 0.5), (FLASHLIGHT, 1.0)):
        info = run_episode(env, a, tool=tool, target_state=target)
        assert not info["is_success"] and not info["state_held"], (tool, target)
    # ... and holds where a fist is the right grasp
    for tool, target in ((Gun(), 1.0), (Clamp(), 0.0), (FLASHLIGHT, 0.0)):
        info = run_episode(env, a, tool=tool, target_state=target)
        assert info["is_success"], (tool, target, info["gates"])
    assert run_episode(env, a, tool=Gun(), target_state=1.0)["gates"] == {"index_on_trigger": True}
    assert run_episode(env, a, tool=Clamp(), target_state=0.0)["gates"] == {"opposition": True}


def test_the_use_task_presents_clamps_with_a_return_spring() -> None:
    import mujoco

    from hand_env.tools.base import compiled_tool

    model = compiled_tool(Clamp(spring_torque=0.2))
    data = mujoco.MjData(model)
    hinge = model.jnt_dofadr[model.joint("tool/hinge").id]
    for opening, torque in ((0.0, 0.2), (CLAMP_MAX_OPEN, 0.1)):  # opening torque (N m)
        data.qpos[model.jnt_qposadr[model.joint("tool/hinge").id]] = opening
        mujoco.mj_forward(model, data)
        assert data.qfrc_spring[hinge] == pytest.approx(torque)
    use = use_env(Clamp())
    use.reset(seed=0, options={"tool": Clamp(), "target_state": 0.4})
    assert use.tool.spring_torque == use.config.clamp_spring_torque == 0.25
    assert use.model.jnt_stiffness[use.model.joint("tool/hinge").id] > 0
    use.reset(seed=0, options={"tool": Clamp(spring_torque=0.1), "target_state": 0.4})
    assert use.tool.spring_torque == 0.1  # a clamp's own spring is kept, in the same world
    hinge_id = use.model.joint("tool/hinge").id
    assert use.model.jnt_stiffness[hinge_id] == pytest.approx(0.1 / (2 * CLAMP_MAX_OPEN))
    hold = ToolGraspEnv(tools=[Clamp()], task="hold")
    hold.reset(seed=0)
    assert hold.model.jnt_stiffness[hold.model.joint("tool/hinge").id] == 0.0


def test_a_switch_pressed_by_the_palm_does_not_count(monkeypatch: pytest.MonkeyPatch) -> None:
    # a switch facing the palm's centre: the fist's palm presses it, the thumb never does
    monkeypatch.setattr(stick_module, "SWITCH_ANGLE", math.pi)
    monkeypatch.setattr(stick_module, "SWITCH_RADIAL", 0.01)
    monkeypatch.setattr(stick_module, "SWITCH_BOSS", 0.0)  # (no housing between tube and palm)
    facing_palm = Stick(variant="flashlight", length=0.1431)  # a spec of its own (no cache)
    env = use_env(facing_palm)
    info = run_episode(env, fist(env), target_state=1.0)
    assert info["tool_state"] > 0.9  # pressed ...
    assert info["gates"]["thumb_on_switch"] is False  # ... but not by the thumb
    assert not info["is_success"] and not info["gates_held"]


def test_a_thumb_on_the_hammers_head_fails_its_gate() -> None:
    hammer = Stick(variant="hammer", length=0.06, radius=0.015)
    env = use_env(hammer)
    a = fist(env)
    assert run_episode(env, a)["is_success"]  # the fist keeps off the head
    env.reset(seed=0)
    m, d = env.model, env.data
    wrist = m.body("rh_wrist").id
    head = d.geom_xpos[m.geom("tool/head").id]
    tips = env.action_to_targets(a)
    tips[0] = d.xmat[wrist].reshape(3, 3).T @ (head - d.xpos[wrist])  # thumb onto the head
    info = run_episode(env, env.targets_to_action(tips))
    assert info["gates"]["head_free"] is False and not info["is_success"]


def test_the_use_loads_act_in_the_operate_phase() -> None:
    screwdriver = Stick(variant="screwdriver")
    hammer = Stick(variant="hammer")
    env = use_env(screwdriver, hammer)
    sched = env.schedule
    for tool, condition in ((screwdriver, "twist"), (hammer, "strike")):
        _, info = env.reset(seed=0, options={"tool": tool})
        assert info["use_condition"] == condition
        a = fist(env)
        loads = []
        for _ in range(sched.length):
            env.step(a)
            loads.append(env.data.xfrc_applied[env.world.tool_body].copy())
        rot = env.data.xmat[env.world.tool_body].reshape(3, 3)
        use = loads[sched.operate_start :]
        task = env.task
        assert isinstance(task, UseTask)
        if condition == "twist":
            torque = env.config.twist_force * screwdriver.radius  # (N m)
            assert task.load_size == pytest.approx(torque) and torque == pytest.approx(0.2)
            first, last = use[0][3:] @ rot[:, 0], use[-1][3:] @ rot[:, 0]
            assert first == pytest.approx(torque, rel=0.05)
            assert last == pytest.approx(-torque, rel=0.05)
        else:
            head = env.model.geom("tool/head").id
            head_mass = float(env.model.geom_size[head].prod()) * 8 * hammer.head_density
            assert task.load_size == pytest.approx(head_mass * env.config.strike_speed)
            assert np.linalg.norm(use[0][:3]) == pytest.approx(task.load_size / env.dt)
            assert all(not np.any(f) for f in use[1:])


def test_the_support_yields_so_that_the_grasp_carries_the_tool_at_release() -> None:
    """Over the close phase's last 0.2 s the support's weld softens tenfold in time constant
    and is restored for the next episode; a fist on a gun then barely moves at release,
    where with the support letting go at once it drops by millimetres."""
    from hand_env.sim.arena import SUPPORT_TIMECONST

    first_release_displacement = {}
    for yield_time in (0.0, None):
        env = use_env(Gun(), support_yield_time=yield_time)
        world = env.world
        env.reset(seed=0, options={"target_state": 1.0})
        timeconsts = []
        while True:
            *_, info = env.step(fist(env))
            timeconsts.append(float(env.model.eq_solref[world.support_eq, 0]))
            if info["phase"] == "release":
                first_release_displacement[yield_time] = info["displacement"]
                break
        close = env.task.schedule.close
        if yield_time is None:  # five control steps of 40 ms, growing to 10x
            expected = [SUPPORT_TIMECONST * 10 ** (k / 5) for k in range(1, 6)]
            np.testing.assert_allclose(timeconsts[close - 5 : close], expected)
            assert timeconsts[: close - 5] == [SUPPORT_TIMECONST] * (close - 5)
        else:
            assert timeconsts[:close] == [SUPPORT_TIMECONST] * close
        assert timeconsts[close] == SUPPORT_TIMECONST  # restored as the weld goes off
    assert first_release_displacement[0.0] > 1e-3  # (m)
    assert first_release_displacement[None] < 0.25 * first_release_displacement[0.0]


def test_the_support_yield_is_configurable_and_checked() -> None:
    from hand_env.tasks import HoldConfig, TaskConfigError, UseConfig

    assert UseConfig().support_yield_time is None
    hold = ToolGraspEnv(tools=[Gun()], task="hold", support_yield_time=0.2)
    assert sum(t > 0 for t in hold.task.support.timeconst) == 5  # the hold task honours it
    assert not any(ToolGraspEnv(tools=[Gun()], task="hold").task.support.timeconst)
    for bad, says in (
        (-0.1, r"support_yield_time = -0.1: expected None or a time in \[0, close_time"),
        (2.0, r"support_yield_time = 2.0: expected None or a time in \[0, close_time = 1.0\]"),
        (float("nan"), "support_yield_time = nan"),
        ("0.2", "support_yield_time = '0.2'"),
    ):
        with pytest.raises(TaskConfigError, match=says):
            UseConfig(support_yield_time=bad)  # type: ignore[arg-type]
        with pytest.raises(TaskConfigError, match=says):
            HoldConfig(support_yield_time=bad)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="unexpected keyword argument 'support_yield_time'"):
        ToolGraspEnv(task="table", support_yield_time=0.1)


def test_use_conditions() -> None:
    assert use_condition(Clamp(), 0.1) == "clamp shut"
    assert use_condition(Clamp(), 0.5) == "clamp half"
    assert use_condition(Clamp(), 0.7) == "clamp open"  # the paper's 21 deg
    assert [use_condition(Gun(), t) for t in TRIGGER_TARGETS] == [
        "trigger carry",
        "trigger half",
        "trigger full",
    ]
    assert use_condition(FLASHLIGHT, 1.0) == "switch on"
    assert use_condition(Stick(variant="screwdriver"), 0.0) == "twist"
    assert use_condition(Cylinder(), 0.0) == "hold"


def test_evaluation_commands_cover_each_use_condition_once_per_run() -> None:
    task = UseTask(UseConfig(), 0.04)
    for tool, conditions in (
        (Gun(), {"trigger carry", "trigger half", "trigger full"}),
        (Clamp(), {"clamp shut", "clamp half", "clamp open"}),
        (FLASHLIGHT, {"switch off", "switch on"}),
    ):
        n = len(conditions)
        for presentations in (1, 3):  # one per tool (the table) or three (ToolGrasp-v0)
            labels = [
                use_condition(tool, float(c))  # type: ignore[arg-type]
                for ordinal in range(2 * n)
                for c in task.evaluation_commands(tool, ordinal, presentations, seed=7)
            ]
            runs = [set(labels[j : j + n]) for j in range(0, len(labels) - n + 1, n)]
            assert runs == [conditions] * len(runs), (tool, presentations, labels)
    orders = {tuple(task.evaluation_commands(Gun(), o, 3, seed=0)) for o in range(10)}
    assert len(orders) > 1  # an order drawn per run
    openings = [c for o in range(20) for c in task.evaluation_commands(Clamp(), o, 3, seed=0)]
    assert len({round(float(c), 6) for c in openings}) == 60  # type: ignore[arg-type]
    assert task.evaluation_commands(Cylinder(), 0, 3, seed=0) == [None, None, None]
    hold = TASKS["hold"](HoldConfig(), 0.04)
    assert hold.evaluation_commands(Gun(), 0, 3, seed=0) == [None, None, None]  # the default
    with pytest.raises(ValueError, match="ordinal = -1"):
        task.evaluation_commands(Gun(), -1, 3, seed=0)


def test_the_evaluation_commands_each_episode_through_the_task() -> None:
    env = ToolGraspEnv()
    policy = ScriptedClosePolicy(env.joint_names)
    results = evaluate(policy, env, [Gun(), Clamp(), Cylinder()], episodes_per_tool=3)
    assert {r.use_condition for r in results[:3]} == {
        "trigger carry",
        "trigger half",
        "trigger full",
    }
    assert {r.use_condition for r in results[3:6]} == {"clamp shut", "clamp half", "clamp open"}
    assert {r.use_condition for r in results[6:]} == {"hold"}


def _switched_on_by_template(lights: list[Stick]) -> list[bool]:
    """Each light commanded on, held with the teacher's template switch grasp (no search)."""
    env = ToolGraspEnv(tools=lights)
    teacher = Teacher(env=ToolGraspEnv(tools=lights))
    held = []
    for light in lights:
        q = teacher.ik.solve_command(teacher.targets(light, target_state=1.0)).qpos
        info = run_episode(env, env.codec.joints_to_action(q), target_state=1.0, tool=light)
        held.append(bool(info["is_success"]))
    return held


def test_the_switch_housing_brings_the_switch_under_the_wrapped_thumb(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # the test's flashlights, one presentation each: on its housing the thumb presses the
    # switch of lights whose bare switch it cannot reach (its proximal phalanx meets the tube)
    lights = [t for t in tool_split("test") if isinstance(t, Stick) and t.variant == "flashlight"]
    with_housing = _switched_on_by_template(lights)
    monkeypatch.setattr(stick_module, "SWITCH_BOSS", 0.0)
    # the same sizes as new specs, so that no world built with the housing is reused
    bare = [Stick(**{**vars(t), "length": t.length + 1e-6}) for t in lights]
    without = _switched_on_by_template(bare)
    print(f"switched on: {sum(with_housing)} with the housing, {sum(without)} without")
    assert sum(with_housing) >= sum(without) + 2
