"""Every tool the API accepts simulates stably: property tests over each class's bounds.

Hypothesis draws tools from each class's ``BOUNDS`` and ``CHOICES`` (the cross-field rules
refuse some draws, which are then discarded). Every drawn tool must compile, have finite
features inside their documented ranges, and run a whole episode under random actions and
under the close-all policy with no MuJoCo warning and no non-finite state. The fast suite draws
a few dozen tools per class; ``pytest -m slow`` draws 1000 per class and runs every corner of
every class's bounds (:func:`hand_env.tools.space.bound_corners`).
"""

from __future__ import annotations

import math
import warnings
from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from hand_env import PhysicsWarning, ToolGraspEnv
from hand_env.tools import KINDS, Gun, ToolSpec, ToolSpecError, ToolType, tool_split
from hand_env.tools.base import ENVELOPE_RADIUS_MAX, PHYSICS_TIMESTEP, compiled_tool
from hand_env.tools.space import bound_corners, sample_tool
from policies.baselines.fist import closed_hand_action

CLASSES = list(KINDS.values())
_FAST = settings(
    max_examples=24,
    deadline=None,
    derandomize=True,  # the same draws on every run: CI is reproducible
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
_SLOW = settings(_FAST, max_examples=1000)


@st.composite
def tools(draw: st.DrawFn, cls: type[ToolSpec]) -> ToolSpec:
    """A tool of ``cls`` with every numeric field inside its bounds (ends included) and every
    choice field at one of its values; draws a cross-field rule refuses are rejected."""
    choices = {name: draw(st.sampled_from(c)) for name, c in cls.CHOICES.items()}
    kwargs: dict[str, object] = {
        name: draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False))
        for name, (lo, hi) in cls.bounds_for(choices).items()
    }
    kwargs.update(choices)
    try:
        return cls(**kwargs)  # type: ignore[arg-type]
    except ToolSpecError:
        reject()


@cache
def _env(task: str = "hold") -> ToolGraspEnv:
    # one env per task for every tool: a reset with options["tool"] loads it into its world
    return ToolGraspEnv(tools="paper", task=task)


def check_features(tool: ToolSpec) -> None:
    compiled_tool(tool)  # compiles
    f = tool.features()
    assert f.tool_type in tuple(ToolType)
    assert math.isfinite(f.open_state) and 0.0 <= f.open_state <= 1.0
    assert math.isfinite(f.envelope_radius) and 0.0 < f.envelope_radius <= ENVELOPE_RADIUS_MAX


def unstable_episodes(tool: ToolSpec, seed: int) -> list[str]:
    """Runs one episode under the close-all policy (hold task) and one under random actions
    (use task: commanded states and use loads); returns what went wrong in each (empty when
    both ran clean)."""
    close_all = closed_hand_action(_env().joint_names)
    rng = np.random.default_rng(seed)
    problems = []
    for policy, task in (("close-all", "hold"), ("random", "use")):
        env = _env(task)
        with warnings.catch_warnings():
            warnings.simplefilter("error", PhysicsWarning)  # a PhysicsWarning fails the check
            try:
                obs, _ = env.reset(seed=seed, options={"tool": tool})
                done, step = False, 0
                while not done:
                    action = (
                        close_all if policy == "close-all" else rng.uniform(-1, 1, 21)
                    ).astype(np.float32)
                    obs, _, terminated, truncated, info = env.step(action)
                    done, step = terminated or truncated, step + 1
                    state_ok = np.all(np.isfinite(env.data.qpos)) and np.all(
                        np.isfinite(env.data.qvel)
                    )
                    if not (state_ok and np.all(np.isfinite(obs))):
                        problems.append(f"{policy}: non-finite state at step {step}")
                        break
            except PhysicsWarning as warning:
                problems.append(f"{policy} ({task} task): {warning}")
    return problems


def check_drawn_tools(cls: type[ToolSpec], profile: settings) -> None:
    @profile
    @given(tool=tools(cls), seed=st.integers(0, 2**31 - 1))
    def check(tool: ToolSpec, seed: int) -> None:
        check_features(tool)
        assert unstable_episodes(tool, seed) == []

    check()


@pytest.mark.parametrize("cls", CLASSES, ids=list(KINDS))
def test_drawn_tools_compile_and_simulate_stably(cls: type[ToolSpec]) -> None:
    check_drawn_tools(cls, _FAST)


@pytest.mark.slow
@pytest.mark.parametrize("cls", CLASSES, ids=list(KINDS))
def test_many_drawn_tools_simulate_stably(cls: type[ToolSpec]) -> None:
    check_drawn_tools(cls, _SLOW)


@pytest.mark.slow
@pytest.mark.parametrize("cls", CLASSES, ids=list(KINDS))
def test_every_corner_of_the_bounds_simulates_stably(cls: type[ToolSpec]) -> None:
    corners = list(bound_corners(cls))
    assert corners, f"{cls.__name__}: no corner of its bounds passes its own rules"
    failures = {}
    for i, tool in enumerate(corners):
        check_features(tool)
        problems = unstable_episodes(tool, seed=i)
        if problems:
            failures[repr(tool)] = problems
    assert not failures, f"{len(failures)} of {len(corners)} corners unstable: {failures}"


def test_the_stiffest_trigger_simulates_stably() -> None:
    """The corner that used to blow up: 20 N over 3 mm (6.7 kN/m) on a light trigger."""
    stiffest = Gun(
        grip_depth=0.09,
        grip_width=0.06,
        grip_length=0.16,
        barrel_length=0.3,
        barrel_angle=2.18,
        trigger=1.0,
        trigger_travel=0.003,
        trigger_force=20.0,
    )
    assert unstable_episodes(stiffest, seed=0) == []


def test_the_tools_are_sized_for_the_worlds_physics_step() -> None:
    assert _env().model.opt.timestep == PHYSICS_TIMESTEP


def test_soft_triggers_keep_their_mass_and_stiff_ones_get_enough() -> None:
    from hand_env.tools.base import SPRING_OMEGA_DT_MAX

    split_guns = [t for s in ("train", "test", "ood") for t in tool_split(s) if isinstance(t, Gun)]
    for tool in (Gun(), *split_guns, *bound_corners(Gun)):
        model = compiled_tool(tool)
        slide = model.joint("tool/trigger_slide")
        stiffness = float(slide.stiffness[0])
        armature = float(model.dof_armature[slide.dofadr[0]])
        omega_dt = math.sqrt(stiffness / armature) * PHYSICS_TIMESTEP
        assert omega_dt <= SPRING_OMEGA_DT_MAX + 1e-9
        if tool in split_guns:  # the splits' triggers (2-5 N over 5-12 mm) keep their 10 g
            assert armature == 0.01


def test_sampled_tools_lie_inside_their_bounds() -> None:
    rng = np.random.default_rng(0)
    for cls in CLASSES:
        for _ in range(20):
            tool = sample_tool(cls, rng)
            choices = {name: getattr(tool, name) for name in cls.CHOICES}
            for name, (lo, hi) in cls.bounds_for(choices).items():
                assert lo <= getattr(tool, name) <= hi
            for name, choices in cls.CHOICES.items():
                assert getattr(tool, name) in choices
