"""The simulation grasp planner."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hand_env import Box, Clamp, Cylinder, Gun, Plate, Stick, ToolGraspEnv, ToolSpec
from hand_env.control.ik import FingertipIK
from hand_env.tools import tool_split
from policies.benchmark.evaluation import evaluate
from policies.planner.gestures import GESTURES
from policies.planner.grasp_planner import PLANNING_SEEDS, Teacher, TeacherConfig
from policies.planner.policy import PlannerPolicy
from policies.planner.siblings import feature_siblings
from policies.planner.templates import PARAMETER_HIGH, PARAMETER_LOW, PARAMETERS, template_defaults
from tests.conftest import count_steps


@pytest.fixture(scope="module")
def teacher() -> Teacher:
    return Teacher(env=ToolGraspEnv(tools="paper", task="hold"))  # the hold task's planner


def test_template_targets_press_into_the_surface() -> None:
    teacher = Teacher(TeacherConfig(siblings=False))  # laid out on the cylinder itself
    tool = Cylinder(radius=0.015)
    targets = teacher.targets(tool)
    assert targets.shape == (5, 3)
    # contact fingers sit a pad radius minus the press depth off the cylinder's axis
    axis = teacher.site + np.array([0.0, 0.0, 0.015 + teacher.env.config.clearance])
    dist = np.linalg.norm((targets - axis)[:, 1:], axis=1)
    # (the hull is a 64-gon: between its corners it lies up to 0.12 % inside the circle)
    np.testing.assert_allclose(dist, 0.015 + 0.006 - 0.006, atol=2e-5)


@pytest.mark.parametrize(
    "tool",
    [
        Cylinder(radius=0.015),
        Box(side=0.03),
        Stick(variant="hammer", radius=0.014, length=0.3),
        Plate(width=0.04, thickness=0.007),
        Plate(width=0.03, thickness=0.015),
    ],
    ids=["cylinder", "box", "hammer", "thin plate", "thick plate"],
)
def test_feature_siblings_share_the_features(tool: ToolSpec) -> None:
    siblings = feature_siblings(tool).tools
    for sibling in siblings:
        np.testing.assert_allclose(
            sibling.features().as_array(), tool.features().as_array(), atol=2e-4
        )  # (m: a cylinder's section is a 64-gon)
    sibling = siblings[0]
    if isinstance(tool, Plate):
        assert isinstance(sibling, Plate) and abs(sibling.thickness - tool.thickness) > 0.004
        # a plate as narrow as a shut clamp has the clamp as a sibling too
        narrow = tool.features().envelope_radius < 0.017
        assert [type(s) for s in siblings[1:]] == ([Clamp] if narrow else [])
    else:
        assert len(siblings) == 1
        assert isinstance(sibling, Cylinder if isinstance(tool, Box) else Box)


def test_closed_clamps_have_a_plate_sibling_open_clamps_and_guns_none() -> None:
    closed = Clamp(open_angle=math.radians(2.0))
    (plate,) = feature_siblings(closed).tools
    assert isinstance(plate, Plate)
    assert plate.features().envelope_radius == pytest.approx(closed.features().envelope_radius)
    assert feature_siblings(Clamp(open_angle=math.radians(20.0))).tools == ()
    assert feature_siblings(Gun()).tools == ()


def test_round_and_square_bars_of_one_envelope_get_one_template(teacher: Teacher) -> None:
    round_bar = Cylinder(radius=0.014)
    square_bar = Box(side=0.014 * math.sqrt(2))
    np.testing.assert_allclose(
        teacher.targets(round_bar), teacher.targets(square_bar), atol=3e-4
    )  # both laid out on the square bar, the one nearer the palm


def test_every_gesture_has_a_template_default_inside_the_search_bounds() -> None:
    for gesture in GESTURES:
        for command, use_task in (
            (None, False),
            (None, True),
            (0.0, True),
            (0.5, True),
            (1.0, True),
        ):
            default = template_defaults(gesture, command, use_task)
            assert default.shape == (len(PARAMETERS),)
            assert np.all(default >= PARAMETER_LOW) and np.all(default <= PARAMETER_HIGH), (
                gesture.name
            )
    by_name = {g.name: template_defaults(g) for g in GESTURES}
    assert not np.allclose(by_name["clamp_distal"], by_name["clamp_wrap"])  # own family
    assert np.allclose(by_name["gun_trigger_released"], by_name["gun_two_finger_trigger"])
    # under a command, a carried gun (the index along the frame) has a default of its own,
    # and a plan for a held tool (no command) keeps the hold task's
    carry = next(g for g in GESTURES if g.name == "gun_carry")
    pulled = next(g for g in GESTURES if g.name == "gun_trigger_pulled")
    assert not np.allclose(template_defaults(carry, 0.0), template_defaults(pulled, 1.0))
    wrap = next(g for g in GESTURES if g.name == "stick_medium_wrap")
    np.testing.assert_array_equal(template_defaults(wrap, 0.0), template_defaults(wrap))
    # an open clamp's thumb moves along the handle as the commanded opening grows
    distal = next(g for g in GESTURES if g.name == "clamp_distal")
    thumb_x = [template_defaults(distal, c, True)[3] for c in (0.4, 0.5, 0.8, 1.0)]
    assert thumb_x[0] == thumb_x[1] < thumb_x[2] < thumb_x[3] == pytest.approx(0.028)


@pytest.mark.parametrize(
    ("radius", "length", "gesture"),
    [(0.014, 0.13, "stick_medium_wrap"), (0.018, 0.16, "stick_large_wrap")],
)
def test_the_use_tasks_stick_wrap_keeps_the_thumb_off_a_switch(
    radius: float, length: float, gesture: str
) -> None:
    """In the use task a stick-style wrap's default holds a flashlight commanded off without
    pressing its switch, where the hold task's default (thumb further along the tube)
    presses it; a handle of the same features gets the same targets."""
    teacher = Teacher(env=ToolGraspEnv(tools="paper", task="use"))
    light = Stick(variant="flashlight", radius=radius, length=length)
    wrap = teacher.gesture(*teacher.presentation_of(light, 0.0))
    assert wrap.name == gesture
    held = {}
    for task, default in (
        ("use", template_defaults(wrap, 0.0, use_task=True)),
        ("hold", template_defaults(wrap)),
    ):
        _, action = teacher.joint_action(teacher.targets(light, default, target_state=0.0))
        presented, command = teacher.presentation_of(light, 0.0)
        held[task] = teacher.score(presented, PLANNING_SEEDS, action, command)[1]
    assert held == {"use": True, "hold": False}
    handle = Stick(variant="handle", radius=radius, length=length)
    np.testing.assert_allclose(
        teacher.targets(handle), teacher.targets(light, target_state=0.0), atol=1e-9
    )


@pytest.mark.parametrize(
    ("clamp", "opening", "gesture"),
    [(Clamp(size_x=0.014, size_y=0.016), 0.2, "clamp_wrap"), (Clamp(), 0.0, "clamp_tripod")],
)
def test_a_commanded_clamp_is_squeezed_enough_to_hold_its_opening(
    clamp: Clamp, opening: float, gesture: str
) -> None:
    """The use task's defaults for a clamp held shut or nearly hold the opening against the
    clamp's spring; the hold task's defaults of these gestures let the spring open it."""
    teacher = Teacher(env=ToolGraspEnv(tools="paper", task="use"))
    presented, command = teacher.presentation_of(clamp, opening)
    grasp = teacher.gesture(presented, command)
    assert grasp.name == gesture
    held = []
    for default in (template_defaults(grasp, command, use_task=True), template_defaults(grasp)):
        _, action = teacher.joint_action(teacher.targets(clamp, default, target_state=command))
        held.append(teacher.score(presented, PLANNING_SEEDS, action, command)[1])
    assert held == [True, False]


def test_config_is_checked() -> None:
    with pytest.raises(ValueError, match="elites <= population"):
        Teacher(TeacherConfig(population=2, elites=3))


@pytest.mark.parametrize(
    "tool",
    [Cylinder(radius=0.015), Clamp(open_angle=math.radians(18)), Gun()],
    ids=["cylinder", "open clamp", "gun"],
)
def test_planner_succeeds(teacher: Teacher, tool: ToolSpec) -> None:
    # a gun's trigger pull is the most presentation-sensitive operation: its search succeeds
    # for about half of the base seeds (the knowledge base's gun rate), so it gets four
    plans = (teacher.plan(tool, seed=s) for s in range(4 if isinstance(tool, Gun) else 1))
    plan = next((p for p in plans if p.success), None)
    assert plan is not None, tool
    assert plan.params.shape == (len(PARAMETERS),)
    assert plan.episodes >= 4  # two search seeds and two validation seeds at least
    ik = FingertipIK(teacher.ik.model)
    np.testing.assert_allclose(ik.fingertips(plan.joint_targets), plan.fingertips, atol=0.02)
    assert np.all(plan.action >= -1) and np.all(plan.action <= 1)


@pytest.mark.slow
@pytest.mark.parametrize(
    "tool",
    [
        Stick(variant="handle", radius=0.014),
        Stick(variant="flashlight", radius=0.018),
        Stick(variant="screwdriver", radius=0.016, length=0.1),
        Stick(variant="hammer", radius=0.013, length=0.3),
        Box(side=0.025),
        Plate(),
        Clamp(),
        Cylinder(radius=0.02),
    ],
    ids=lambda t: t.topology,
)
def test_planner_succeeds_on_every_kind(teacher: Teacher, tool: ToolSpec) -> None:
    assert teacher.plan(tool, seed=1).success


def test_planner_policy_plans_once_per_tool(teacher: Teacher) -> None:
    tools = [Cylinder(radius=0.012), Cylinder(radius=0.02)]
    env = ToolGraspEnv(tools="paper", task="hold")  # the teacher scores in its own env
    policy = PlannerPolicy(teacher, env)
    results = evaluate(policy, env, tools, seed=0, episodes_per_tool=2)
    assert len(results) == 4
    assert [p.fingertips.tolist() for p in policy.plans] == [
        teacher.plan(t).fingertips.tolist() for t in tools
    ]


def test_planner_policy_reuses_the_plan_of_a_command_it_comes_back_to() -> None:
    env = ToolGraspEnv(tools="paper", task="use")
    policy = PlannerPolicy(Teacher(env=env), env)
    flashlight = Stick(variant="flashlight")
    for command in (1.0, 0.0, 1.0):
        obs, _ = env.reset(seed=0, options={"tool": flashlight, "target_state": command})
        action, _ = policy.predict(obs, episode_start=True)
        assert np.array_equal(action, policy.plans[-1 if command == 0.0 else 0].action)
    assert len(policy.plans) == 2  # switched on, then off; on again reuses the first
    on, off, on_again = policy.episode_plan_seconds
    assert on_again == on != off


def test_the_use_tasks_planner_carries_a_gun_with_the_trigger_finger_off() -> None:
    from hand_env.tasks import UseTask

    env = ToolGraspEnv(tools="paper", task="use")
    assert isinstance(env.task, UseTask)
    teacher = Teacher(env=env)
    gun = tool_split("test")[14]
    assert isinstance(gun, Gun)
    for command, condition in ((0.0, "trigger carry"), (1.0, "trigger full")):
        plan = teacher.plan(gun, target_state=command)
        assert plan.success, condition
        env.reset(seed=0, options={"tool": gun, "target_state": command})
        while True:
            *_, terminated, truncated, info = env.step(plan.action)
            if terminated or truncated:
                break
        assert info["use_condition"] == condition and info["is_success"]
        trigger = dict(zip(env.readouts.part_names, env.readouts.part_contacts(), strict=True))
        index_on_trigger = bool(trigger["trigger"][1])
        assert index_on_trigger == (command > 0), condition
    with pytest.raises(ValueError, match="has no commanded state"):
        teacher.plan(Cylinder(), target_state=0.5)


def test_the_use_task_commands_choose_the_gesture_and_its_variant() -> None:
    from policies.planner.templates import use_variant

    use = Teacher(env=ToolGraspEnv(tools="paper", task="use"))
    hold = Teacher(env=ToolGraspEnv(tools="paper", task="hold"))
    light = Stick(variant="flashlight")
    cases = [
        (hold, Gun(), None, "gun_trigger_released", ""),  # the hold task: the original 15
        (use, Gun(), 0.0, "gun_carry", "carry"),
        (use, Gun(), 0.5, "gun_trigger_pulled", ""),
        (use, light, 1.0, "stick_switch_wrap", "switch_on"),
        (use, light, 0.0, "stick_medium_wrap", ""),
    ]
    for teacher, tool, command, name, variant in cases:
        gesture = teacher.gesture(tool, command)
        assert (gesture.name, use_variant(gesture)) == (name, variant), (tool, command)


def test_a_scoring_episode_ends_once_it_cannot_succeed() -> None:
    from policies.baselines.fist import closed_hand_action

    env = ToolGraspEnv(tools="paper", task="use")
    steps = count_steps(env)
    stopping = Teacher(env=env)
    running = Teacher(TeacherConfig(stop_at_failure=False), env=env)
    clamp, command = Clamp(open_angle=math.radians(20.0)), 0.6
    fist = closed_hand_action(env.joint_names)  # squeezes the half-open clamp shut
    scores = []
    for teacher in (running, stopping):
        steps.clear()
        scores.append(teacher.score(clamp, 0, fist, command))
        scores.append((len(steps),))
    (_, full_ok), (full,), (_, stopped_ok), (stopped,) = scores
    assert not full_ok and not stopped_ok
    assert stopped < full // 2 < full == env.task.length
    # a success runs to the end either way, and scores the same: the plan's first
    # presentation (planning seed 0 of base seed 0) is one it succeeded on
    plan = running.plan(Gun(), target_state=1.0)
    assert plan.success
    full_score = running.score(Gun(), PLANNING_SEEDS, plan.action, 1.0)
    assert full_score[1]
    assert stopping.score(Gun(), PLANNING_SEEDS, plan.action, 1.0) == full_score


def test_the_planner_scores_commanded_triggers_through_the_servo() -> None:
    """Scoring a gun's template grasp at half travel: through the trigger servo (the default,
    as the benchmark executes plans) it holds episodes the open-loop score fails."""
    guns = [t for t in tool_split("test") if isinstance(t, Gun)]
    held = {}
    for servo in (True, False):
        teacher = Teacher(TeacherConfig(servo=servo), env=ToolGraspEnv(tools="paper"))
        wins = 0
        for gun in guns:
            _, action = teacher.joint_action(teacher.targets(gun, target_state=0.5))
            wins += teacher.score(gun, seed=1, action=action, command=0.5)[1]
        held[servo] = wins
    assert held[True] >= held[False] + 3, held  # 7 of 7 against 3
