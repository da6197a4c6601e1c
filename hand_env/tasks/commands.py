"""What a tool's use commands: its kind of command, the use conditions, each episode's command
and the benchmark's balanced commands (the use and table tasks share them).

| tool | command (target state) | use condition |
|---|---|---|
| clamp | an opening from shut (0) to its widest (1 = 30 deg) | shut / half / open (thirds) |
| gun | the trigger at 0 (carry), 0.5 or 1 | trigger carry / half / full |
| flashlight | the switch off (0) or on (1) | switch off / on |
| screwdriver, hammer | | twist, strike |
| others | | hold |
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hand_env.tools.base import ToolFeatures, ToolSpec
from hand_env.tools.clamp import CLAMP_MAX_OPEN, Clamp
from hand_env.tools.gun import Gun
from hand_env.tools.stick import Stick

__all__ = [
    "CARRY_BELOW",
    "SWITCH_TARGETS",
    "TRIGGER_TARGETS",
    "USE_CONDITIONS",
    "balanced_commands",
    "choose_command",
    "commanded_states",
    "is_operable",
    "presented_for_use",
    "use_condition",
    "use_features",
]

TRIGGER_TARGETS = (0.0, 0.5, 1.0)
"""A gun's commanded trigger states: carry, half, full."""
CARRY_BELOW = 0.25
"""A gun commanded below this is carried: the trigger finger off the trigger."""
SWITCH_TARGETS = (0.0, 1.0)
"""A flashlight's commanded switch states: off, on."""
USE_CONDITIONS = (
    "clamp shut",
    "clamp half",
    "clamp open",
    "trigger carry",
    "trigger half",
    "trigger full",
    "switch off",
    "switch on",
    "twist",
    "strike",
    "hold",
)
"""The benchmark's use conditions (:func:`use_condition`), in the order it reports them."""
_CONDITIONS_OF = {"opening": 3, "trigger": len(TRIGGER_TARGETS), "switch": len(SWITCH_TARGETS)}
"""How many use conditions each kind of command (commanded_states' values but "") has: a
clamp's opening in thirds (use_condition), a gun's and a flashlight's targets."""


def is_operable(tool: ToolSpec) -> bool:
    """Clamps and guns have an operation; everything else is only held."""
    return tool.kind in ("clamp", "gun")


def commanded_states(tool: ToolSpec) -> str:
    """What ``target_state`` commands for ``tool``: ``"opening"`` (clamps, any value in
    [0, 1]), ``"trigger"`` (guns, any value in [0, 1]), ``"switch"`` (flashlights, 0 or 1) or
    ``""`` (no commanded state)."""
    if isinstance(tool, Clamp):
        return "opening"
    if isinstance(tool, Gun):
        return "trigger"
    if isinstance(tool, Stick) and tool.variant == "flashlight":
        return "switch"
    return ""


def use_condition(tool: ToolSpec, target_state: float) -> str:
    """The benchmark's use condition of an episode: ``clamp shut`` / ``half`` / ``open``
    (thirds of the opening), ``trigger carry`` / ``half`` / ``full``, ``switch off`` / ``on``,
    ``twist``, ``strike``, or ``hold`` (everything else)."""
    states = commanded_states(tool)
    if states == "opening":
        return "clamp " + (
            "shut" if target_state < 1 / 3 else "half" if target_state < 2 / 3 else "open"
        )
    if states == "trigger":
        label = "carry" if target_state < CARRY_BELOW else "half" if target_state < 0.75 else "full"
        return "trigger " + label
    if states == "switch":
        return "switch " + ("on" if target_state >= 0.5 else "off")
    if isinstance(tool, Stick) and tool.variant == "screwdriver":
        return "twist"
    if isinstance(tool, Stick) and tool.variant == "hammer":
        return "strike"
    return "hold"


def choose_command(tool: ToolSpec, requested: float | None, rng: np.random.Generator) -> float:
    """The episode's command: ``requested`` when given (refused for a tool without a commanded
    state, and for a switch other than 0 or 1), else drawn: a clamp's opening uniformly, a
    trigger's and a switch's targets each equally often; 0 for a tool without one."""
    states = commanded_states(tool)
    if requested is not None:
        if not states:
            raise ValueError(
                f"options['target_state'] = {requested!r}: {type(tool).__name__} "
                f"({tool.topology}) has no commanded state in the use task; only clamps "
                "(opening), guns (trigger) and flashlights (switch) have one"
            )
        if states == "switch" and requested not in SWITCH_TARGETS:
            raise ValueError(
                f"options['target_state'] = {requested!r}: a flashlight's switch is "
                "commanded off (0) or on (1)"
            )
        return requested
    if states == "opening":
        return float(rng.uniform(0.0, 1.0))
    if states == "trigger":
        return TRIGGER_TARGETS[int(rng.integers(len(TRIGGER_TARGETS)))]
    if states == "switch":
        return SWITCH_TARGETS[int(rng.integers(len(SWITCH_TARGETS)))]
    return 0.0


def balanced_commands(
    tool: ToolSpec, ordinal: int, presentations: int, seed: int
) -> list[float | None]:
    """Commands balanced over the use conditions of the split's tools of one kind of command:
    their presentations, counted in split order (presentation k of the tool of ``ordinal`` is
    number ``ordinal * presentations + k``), fall in runs of as many as the kind has
    conditions (a clamp's and a gun's 3, a flashlight's 2), and each run holds each condition
    once, in an order drawn from ``seed``, the kind and the run. With 3 presentations a gun is
    carried, half and fully pulled; with one, three guns in a row are. A clamp's opening is
    drawn uniformly within its condition's third of the range. A tool without a commanded
    state gets None (nothing to command)."""
    states = commanded_states(tool)
    if not states:
        return [None] * presentations
    if ordinal < 0 or presentations < 0:
        raise ValueError(
            f"ordinal = {ordinal}, presentations = {presentations}: expected >= 0 each"
        )
    n = _CONDITIONS_OF[states]
    kind = list(_CONDITIONS_OF).index(states)
    commands: list[float | None] = []
    for k in range(presentations):
        run, slot = divmod(ordinal * presentations + k, n)
        rng = np.random.default_rng([seed, kind, run])
        condition = int(rng.permutation(n)[slot])
        if states == "opening":  # thirds: shut, half, open (use_condition)
            commands.append((condition + float(rng.uniform(0.0, 1.0, n)[slot])) / 3.0)
        elif states == "trigger":
            commands.append(TRIGGER_TARGETS[condition])
        else:
            commands.append(SWITCH_TARGETS[condition])
    return commands


def presented_for_use(tool: ToolSpec, target_state: float, clamp_spring_torque: float) -> ToolSpec:
    """The tool as a use episode presents it: a clamp at its commanded opening, with its own
    return spring or one of ``clamp_spring_torque`` (N m); a gun's trigger released."""
    if isinstance(tool, Clamp):
        spring = tool.spring_torque or clamp_spring_torque
        return dataclasses.replace(
            tool, open_angle=target_state * CLAMP_MAX_OPEN, spring_torque=spring
        )
    if isinstance(tool, Gun):
        return dataclasses.replace(tool, trigger=0.0)
    return tool


def use_features(presented: ToolSpec, target_state: float) -> ToolFeatures:
    """The BPNN features of a use episode: the presented tool's, the command as its open
    state."""
    return dataclasses.replace(presented.features(), open_state=target_state)
