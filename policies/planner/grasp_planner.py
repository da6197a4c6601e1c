"""The grasp planner that builds the knowledge base: gesture templates refined in simulation.

For a tool the planner

1. picks the gesture from the tool's features (:func:`policies.planner.gestures.gesture_for`);
2. lays out fingertip targets by the gesture's template: each contact finger touches the
   grasped part's envelope circle (the smallest circle around its cross-section, computed
   from the generated geometry at the state the operation aims for: clamps shut, triggers
   pulled) at an angle around the part's axis and a position along it, the target pressed
   ``press`` metres inside so that the position servos squeeze; fingers without contact curl
   into the palm; on guns the index (and, for the two-finger trigger, the middle finger)
   sits on the trigger, pressed past its travel. Targets on the envelope circle, the
   quantity the network reads, rather than on the exact outline, make the knowledge base a
   function the network can learn: a square bar and a round handle of one envelope radius
   get the same targets, and the squeeze closes the gap on the bar's flat faces;
3. refines the template's five parameters by the cross-entropy method, scoring each
   candidate by full episodes of ToolGrasp-v0 in joint mode with the IK's joint targets held
   constant (held through release and perturb, least displacement, operation done), less a
   small penalty for straying from the template's defaults;
4. validates the successful candidates, the least changed first (the template itself
   whenever it works), on further presentation seeds; the first that passes is the plan, and
   when none does the search goes on.

The presentations of steps 3 and 4 alternate between the tool and its
:func:`feature_siblings` (tools of the same three features that differ in what the features
do not say: a square bar for a round one, a plate of another thickness), and the template is
laid out on whichever of them sits nearest the palm. A plan is then one that grasps every
tool the network will see with these features, and the knowledge base is a function of the
features: on our test split the round bars' own plans held square bars in 8 % of episodes,
the square bars' plans held every kind of stick-style tool in 93-100 %.

Angles around the part's axis (``phi``, in the tool frame's y-z plane) are measured from the
distal direction (+y) toward the far side (+z, away from the palm): 0 distal, pi/2 far side,
pi proximal.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from hand_env.control.ik import FingertipIK
from hand_env.env import ToolGraspEnv
from hand_env.sim.hand import FINGERS, HandIndex, load_hand_model
from hand_env.tasks import commanded_states, default_target_state
from hand_env.tools.base import (
    ToolFeatures,
    ToolSpec,
    ToolSpecError,
    ToolType,
    grip_section,
    palm_side_extent,
)
from hand_env.tools.clamp import Clamp
from hand_env.tools.geometry import smallest_enclosing_circle
from hand_env.tools.gun import TRIGGER_BLADE_HALF_DEPTH, Gun
from hand_env.tools.shapes import Box, Cylinder, Plate
from hand_env.tools.splits import CLAMP_SIZE_X, CLAMP_SIZE_Y, PLATE_THICKNESS
from hand_env.tools.stick import SWITCH_ANGLE, Stick
from policies.planner.gestures import Gesture, gesture_for
from policies.planner.servo import TriggerServo

__all__ = [
    "PARAMETERS",
    "PLANNING_SEEDS",
    "FeatureSiblings",
    "Plan",
    "PlannerPolicy",
    "Teacher",
    "TeacherConfig",
    "can_still_succeed",
    "template_defaults",
    "template_targets",
]

PARAMETERS = ("finger_angle", "thumb_angle", "press", "thumb_x", "finger_spread")
"""The template parameters the search refines: contact angle of the fingers and of the thumb
around the part's axis (rad), press depth into the surface (m), thumb position along the
axis (m, tool frame), and a scale on the fingers' positions along the axis."""

PLANNING_SEEDS = 10**12
"""The planner's presentation seeds start here (see TeacherConfig)."""
PAD_OFFSET = 0.006  # (m) from a fingertip site to its pad surface
TRIGGER_EXTRA = 0.02  # (m) how far past full travel the trigger finger is aimed
_NATURAL_X = {"index": 0.021, "middle": 0.004, "ring": -0.012, "little": -0.022}
"""Fingers' positions along the part's axis (m, tool frame) when straight: their MCP x."""


@dataclass(frozen=True)
class TeacherConfig:
    """Search settings. Attributes:
    population: candidates per CEM iteration (the mean is always one of them).
    elites: candidates the next distribution is fitted to.
    iterations: CEM iterations at most.
    search_seeds: presentation seeds every candidate is scored on (mean score; success on
        all of them).
    validation_seeds: further seeds the best candidate must also pass.
    seed: base seed of the search.
    command_population, command_iterations: the same, for a tool under a use-task command (a
        clamp's opening, a trigger's, a switch's), whose state must also stay within its
        tolerance: a longer search (measured on 4 test tools per condition, plans then held
        on 3 fresh presentations each: clamp half 7 -> 10 of 12, trigger half 3 -> 6;
        validating on 4 presentations instead of 2 changed nothing, 42 against 41 of 60).
    siblings: spread the presentations over the tool and its :func:`feature_siblings`, and
        lay the template out on the one nearest the palm, so that the knowledge base is a
        function of the features (what the network can learn).
    servo: score the use task's candidates as the benchmark executes them, through the
        trigger servo (:class:`~policies.planner.servo.TriggerServo`, which acts on guns commanded
        to a pull only). On every third training gun, plans validated at half travel: 9 of 9 against
        4 of 9 without it; at full travel 7 of 9 either way.
    stop_at_failure: end a scoring episode at the first step after which it cannot succeed
        (the pose left its tolerance, the tool dropped, or, in the use task, the state or a
        gate failed after the close phase) and grade it on the steps run. Three in four
        scoring episodes fail, on average halfway through: on 57 plans of 12 training
        clamps and guns under their knowledge-base commands, stopping ran 53 % fewer physics
        steps, and 44 of the plans validated against 39 with every episode run to its end.

    The presentation seeds of a plan with base seed ``b`` are ``PLANNING_SEEDS + 10 * b + k``
    (k = 0, 1, ...): far from the small seeds evaluations use, so that a plan is never
    evaluated on a presentation it was chosen on."""

    population: int = 8
    elites: int = 3
    iterations: int = 4
    search_seeds: int = 2
    validation_seeds: int = 2
    seed: int = 0
    command_population: int = 12
    command_iterations: int = 10
    siblings: bool = True
    servo: bool = True
    stop_at_failure: bool = True

    def __post_init__(self) -> None:
        if self.search_seeds < 1 or self.validation_seeds < 0:
            raise ValueError(
                f"TeacherConfig search_seeds = {self.search_seeds}, validation_seeds = "
                f"{self.validation_seeds}: expected >= 1 and >= 0"
            )
        if self.command_population < 2 or self.command_iterations < 1:
            raise ValueError(
                f"TeacherConfig command_population = {self.command_population}, "
                f"command_iterations = {self.command_iterations}: expected >= 2 and >= 1"
            )
        if self.search_seeds + self.validation_seeds > 10:
            raise ValueError("TeacherConfig: at most 10 presentation seeds per plan")


@dataclass(frozen=True)
class Plan:
    """A planned grasp.

    Attributes:
        gesture: the gesture class.
        fingertips: (5, 3) fingertip targets (m, wrist frame), thumb first.
        joint_targets: (21,) the IK's joint angles for them (rad).
        action: (21,) the env's normalized joint action for ``joint_targets``.
        params: the template parameters (PARAMETERS order).
        score: the best candidate's score.
        success: the best candidate succeeded on every search and validation presentation
            (the tool and its feature siblings).
        episodes: simulated episodes spent.
        seconds: wall time of the plan.
        notes: what the plan could not take into account, and why (a feature sibling
            outside the tool space, say).
    """

    gesture: Gesture
    fingertips: np.ndarray
    joint_targets: np.ndarray
    action: np.ndarray
    params: np.ndarray
    score: float
    success: bool
    episodes: int
    seconds: float
    notes: tuple[str, ...] = ()


CLOSED_CLAMP_STATE = 0.2
"""Clamps opened less than this fraction count as closed: their features are a plate's."""


@dataclass(frozen=True)
class FeatureSiblings:
    """The feature siblings of a tool (:func:`feature_siblings`): ``tools``, those the API
    accepts, and ``skipped``, why each of the others is not a tool (a box whose round
    sibling would be wider than any cylinder, say): no such tool is ever presented, so a plan
    need not grasp it."""

    tools: tuple[ToolSpec, ...]
    skipped: tuple[str, ...] = ()


def feature_siblings(tool: ToolSpec) -> FeatureSiblings:
    """Tools the network's three features cannot tell from ``tool``, which a plan for it must
    grasp as well: for a stick-style tool the other section of its envelope radius (a
    square bar for a round one, a round bar for a square one: a bar held face-on sits closer
    to the palm than a round one of the same envelope), for a plate one of the same envelope
    radius at the other end of the thickness range (the square one, if no plate of that
    thickness is so narrow; and, when a shut clamp of the splits' sizes can have its envelope
    radius, that clamp), for a closed clamp (open state below
    ``CLOSED_CLAMP_STATE``) a plate of its envelope radius and mid thickness. Open clamps and
    guns have none (their state and size are in the features). Length and density are the
    tool's (a clamp's plate: its handle length). A sibling outside the tool space (its
    class's bounds and rules) is skipped, with the reason."""
    radius = tool.features().envelope_radius
    length = float(getattr(tool, "length", 0.14))
    density = float(tool.density)
    wanted: list[tuple[type[ToolSpec], dict[str, float]]] = []
    extra: list[ToolSpec] = []
    skipped: list[str] = []
    if isinstance(tool, Clamp):
        if tool.features().open_state >= CLOSED_CLAMP_STATE:
            return FeatureSiblings(())
        thickness = min(sum(PLATE_THICKNESS) / 2, radius)
        width = math.sqrt(4 * radius * radius - thickness * thickness)
        wanted.append(
            (Plate, {"width": width, "thickness": thickness, "length": tool.handle_length})
        )
    elif isinstance(tool, Plate):
        thin, thick = PLATE_THICKNESS
        other = thin if tool.thickness > (thin + thick) / 2 else thick
        width = math.sqrt(max(4 * radius * radius - other * other, other * other))
        wanted.append((Plate, {"width": width, "thickness": other, "length": length}))
        clamp = _closed_clamp_of_radius(radius, length, density)
        extra = [clamp] if clamp is not None else []
    elif tool.tool_type == ToolType.STICK:
        if isinstance(tool, Box):
            wanted.append((Cylinder, {"radius": radius, "length": length}))
        else:
            wanted.append((Box, {"side": radius * math.sqrt(2.0), "length": length}))
    tools: list[ToolSpec] = []
    for cls, fields in wanted:
        try:
            tools.append(cls(**fields, density=density))
        except ToolSpecError as err:
            skipped.append(f"feature sibling {cls.__name__} skipped: {err}")
    return FeatureSiblings(tuple(tools + extra), tuple(skipped))


def _closed_clamp_of_radius(radius: float, length: float, density: float) -> Clamp | None:
    """A shut clamp (mid handle depth) whose envelope radius is ``radius``, found by bisection
    on the handle width within the splits' clamp sizes (and at most a quarter of its handle's
    length, the clamp's own rule); None when no such clamp exists."""
    shortest, longest = Clamp.BOUNDS["handle_length"]
    handle_length = min(max(length, shortest), longest)
    lo, hi = CLAMP_SIZE_X[0], min(CLAMP_SIZE_X[1], handle_length / 4)

    def make(size_x: float) -> Clamp:
        return Clamp(
            size_x=size_x,
            size_y=sum(CLAMP_SIZE_Y) / 2,
            open_angle=0.0,
            handle_length=handle_length,
            density=density,
        )

    if hi < lo:
        return None
    if not make(lo).features().envelope_radius <= radius <= make(hi).features().envelope_radius:
        return None
    for _ in range(30):  # the radius grows with the width
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if make(mid).features().envelope_radius < radius else (lo, mid)
    return make((lo + hi) / 2)


def _target_state_tool(tool: ToolSpec) -> ToolSpec:
    """The tool as the operation leaves it: clamps shut, triggers pulled."""
    if isinstance(tool, Clamp):
        return dataclasses.replace(tool, open_angle=0.0)
    if isinstance(tool, Gun):
        return dataclasses.replace(tool, trigger=1.0)
    return tool


class _Geometry:
    """What the template needs to know about one tool, in the tool frame (m)."""

    def __init__(self, tool: ToolSpec, clearance: float, command: float | None = None) -> None:
        # the hold task lays the template out where the operation leaves the tool (clamps
        # shut); a commanded state (the use task) is where the tool must stay
        self.command = command
        laid_out = _target_state_tool(tool) if command is None else tool
        section = grip_section(laid_out)
        self.centre, self.radius = smallest_enclosing_circle(section)
        # the tool frame sits palm_side_extent + clearance above the grasp site (palm normal)
        self.lift = palm_side_extent(tool) + clearance
        self.tool = tool
        # an open clamp's moving handle slopes away from the palm toward its far end: the
        # fingers on it follow its face at their own x, not the section's circle at x = 0
        self.handle_slope = math.tan(laid_out.open_angle) if isinstance(laid_out, Clamp) else 0.0

    def surface(self, phi: float, x: float, press: float, moving: bool = False) -> np.ndarray:
        """A fingertip site target at angle phi on the envelope circle (what the network's
        envelope-radius input describes), pressed by ``press``; ``moving``: on a clamp's
        moving handle, shifted with its slope to the target's x."""
        rho = self.radius + PAD_OFFSET - press
        y, z = self.centre
        if moving:
            z -= x * self.handle_slope
        return np.array([x, y + rho * math.cos(phi), z + rho * math.sin(phi)])

    def trigger(self, x_offset: float, press: float) -> np.ndarray:
        """A site target on the trigger's front face: pushed past its full travel, or, under
        a command below 1, at the commanded travel (pressed by ``press``)."""
        gun = self.tool
        assert isinstance(gun, Gun)
        x, y, z = gun.trigger_position()
        front = y + TRIGGER_BLADE_HALF_DEPTH  # released blade's front face
        if self.command is None or self.command >= 1.0:
            travel = gun.trigger_travel + TRIGGER_EXTRA
        else:  # aimed past the commanded travel by what the finger needs to hold the spring
            travel = self.command * gun.trigger_travel + self.command * TRIGGER_EXTRA / 2
        y = front + PAD_OFFSET - travel - press
        return np.array([x + x_offset, y, z])

    def switch(self, press: float) -> np.ndarray:
        """A site target on a flashlight switch's top, aimed past its full travel as far as a
        pulled trigger's (the thumb's servo needs the distance to hold the spring)."""
        light = self.tool
        assert isinstance(light, Stick)
        top = np.array(light.switch_position())
        normal = np.array([0.0, math.sin(SWITCH_ANGLE), math.cos(SWITCH_ANGLE)])
        return top + normal * (PAD_OFFSET - light.switch_travel - TRIGGER_EXTRA - press)


_DEFAULTS = {
    # template family -> (finger_angle, thumb_angle, press, thumb_x, finger_spread)
    "wrap": (1.75, 0.5, 0.006, 0.035, 1.0),
    "open_clamp": (1.85, 0.15, 0.01, 0.03, 1.2),
    "gun": (1.75, 1.2, 0.006, 0.03, 1.0),
    "pinch": (1.6, 2.4, 0.004, 0.02, 1.0),
    "hook": (1.75, 0.0, 0.008, 0.03, 1.0),
}
"""The defaults were chosen on the training tools, each held with the default (no search) on
four presentations spread over the tool and its feature siblings, counting the tools held on
all four. The wrap's thumb low on the near side (0.5 rad from distal) and further along the
axis held 31 of 31 clamp_wrap tools (the gun's default: 16), 66 of 67 stick_large_wrap (0) and
88 of 93 stick_medium_wrap (12); an open clamp's handles, spread apart, take the thumb lower
still and the fingers further apart, deeper (clamp_distal: 14 of 15; the wrap's 7, the gun's
3); on guns the higher thumb held 10 of 23 (the wrap's: 8). A default that holds most of its
gesture's tools keeps the search away from them, so the plans vary smoothly with the features,
which is what the network learns: with these defaults the planner held all 240 training
tools (98.3 % before), and the BPNN's success on unseen test presentations rose from 93.0 to
98.7 % (with TrainConfig's fingertip goal)."""
_DEFAULTS["carry"] = _DEFAULTS["gun"]  # a carried gun is planned only under a command
_STD = np.array([0.35, 0.5, 0.003, 0.012, 0.15])
_LOW = np.array([0.0, -0.8, 0.0, -0.02, 0.6])
_HIGH = np.array([3.0, 3.3, 0.015, 0.06, 1.3])


def _family(gesture: Gesture) -> str:
    if gesture.name == "stick_hook":
        return "hook"
    if gesture.name == "gun_carry":  # the gun's wrap, the index straight along the frame
        return "carry"
    if set(gesture.contacts) != set(FINGERS):
        return "pinch"
    if gesture.name == "clamp_distal":
        return "open_clamp"
    return "gun" if gesture.style == ToolType.GUN else "wrap"


_COMMANDED_DEFAULTS = {
    # template family -> (finger_angle, thumb_angle, press, thumb_x, finger_spread)
    "carry": (0.904, 0.749, 0.003, 0.007, 1.099),
    "gun": (0.976, 0.965, 0.009, 0.032, 1.3),
    "open_clamp": (1.609, 0.537, 0.009, 0.028, 1.253),  # thumb_x: _OPEN_CLAMP_THUMB_X
}
"""Defaults for plans under a use-task command, chosen as ``_DEFAULTS`` were: each candidate
(the current default, and the parameters of every successful plan of the family's gesture
in the use task's knowledge base) held with no search on four presentations of each training
tool under each command of the condition, counting the tool-commands held on all four. A
carried gun (the index straight along the frame, command 0): 20 of 27 (the gun default: 3);
a pulled trigger (0.5 and 1): 18 of 54 (11); a clamp held open by the distal grip (openings
0.4 to 1): 32 of 108 (5). The hold task keeps ``_DEFAULTS``."""


_USE_STICK_WRAP_DEFAULT = (1.75, 0.5, 0.006, 0.020, 1.0)
"""The use task's default for a stick-style wrap (``stick_large_wrap``, ``stick_medium_wrap``;
PARAMETERS order): the wrap's, with the thumb 15 mm nearer the fingers along the axis (x 20
mm instead of 35), off where a flashlight's switch sits (x 45 mm, 30 deg from the far side).
The network cannot tell a flashlight commanded off from a handle or a square bar of its
radius, so their plans must be one grasp, and one that a few millimetres of regression error
do not turn into a press. Measured on the 160 training tools planned with these gestures (26
boxes, 26 cylinders, 27 each of handles, hammers, screwdrivers and flashlights commanded off),
each held with no search on two presentations, one with the template's targets and one with
Gaussian noise of 2 mm on every target coordinate: the wrap's default held 265 of the 320
(flashlights 13 of 54: the switch pressed; screwdrivers 44, boxes 50, hammers 52), this one
289 (flashlights 54; boxes 26: they turn in the grasp, and the search moves their plans
away from the default). The thumb at 25-35 mm, 0.3-0.9 rad around the tube, held 239-284
(the switch pressed, or boxes turning). Pressed 12 mm in instead of 6, the default held all
320 (315 with 4 mm of noise), but in the README's benchmark run the network trained on those
plans fell from 63.6 % to 39.2 % over the ood conditions (65.4 % against 64.4 % on test): its
deeper squeeze, extrapolated beyond the training radii, no longer held the ood tools.
``scripts/dev/probe_defaults.py --gesture stick_medium_wrap stick_large_wrap --params default
hold`` repeats the measurement with noise drawn otherwise: 283 and 265 held (flashlights 54
and 14, boxes 25 and 49 of 52)."""


_USE_STICK_WRAPS = ("stick_large_wrap", "stick_medium_wrap")


_COMMANDED_CLAMP_DEFAULTS = {
    # gesture -> (finger_angle, thumb_angle, press, thumb_x, finger_spread)
    "clamp_wrap": (1.75, 0.2, 0.009, 0.015, 1.0),
    "clamp_tripod": (1.6, 2.4, 0.010, 0.02, 1.0),
}
"""Defaults of the gestures that hold a clamp shut or nearly (openings 0 and 0.2) under a
command. Measured on the training tool-commands of each gesture at these openings, each held
with no search on two presentations, one with the template's targets and one with 2 mm of
Gaussian noise on every target coordinate:

- ``clamp_wrap`` (36 tool-commands): the thumb low on the near handle (0.2 rad from distal),
  15 mm along it instead of 35, pressed 9 mm in: 52 of the 72 held (48 with 4 mm of noise);
  the wrap's default 0 (the clamp's spring opened it: the fingers squeezed too little);
  thumb 10-15 mm along, 0.1-0.3 rad, 8-10 mm in 49-56; 20-25 mm along 28-46; the wrap's
  thumb position pressed 12 mm in at most 14;
- ``clamp_tripod`` (16): the pinch's default pressed 10 mm in instead of 4: 17 of 32 (15 with
  4 mm of noise), the pinch's default 2; 13 or 16 mm in 15, 7 mm 14, the thumb 25 mm along at
  most 4. Nearly all of them at opening 0: at 0.2 at most 2 of 10 with any default.

``scripts/dev/probe_defaults.py --gesture clamp_wrap clamp_tripod --params default hold``
repeats the measurement with noise drawn otherwise: the wrap 50 and 0 of 72 clamp
presentations held, the tripod 17 and 0 of 32."""

_OPEN_CLAMP_THUMB_X = (0.015, 0.026)
"""(m, m per unit of opening) the open clamp's default thumb position along the handle under a
command: ``0.015 + 0.026 * max(0, opening - 0.5)``, 15 mm up to half open and 28 mm (the
previous default for all openings) at the widest. Measured as ``_COMMANDED_CLAMP_DEFAULTS``
were, on the 104 training tool-commands of ``clamp_distal`` (openings 0.4-1), thumb at 15, 22
or 28 mm, pressed 6, 9 or 12 mm in: pressed 9 mm in, the best thumb position grew with the
opening (0.4: 15 mm, 35 of 46 held; 0.6: 15 mm, 33 of 54; 0.8: 22 mm, 39 of 54; 1: 28 mm,
26 of 54); the previous default, 28 mm at every opening, held 91 of the 208.
``scripts/dev/probe_defaults.py --gesture clamp_distal --params default
1.609,0.537,0.009,0.028,1.253`` repeats it with noise drawn otherwise: 125 and 87."""


def template_defaults(
    gesture: Gesture, command: float | None = None, use_task: bool = False
) -> np.ndarray:
    """The template's default parameters (PARAMETERS order) for a gesture; ``command``: the
    use task's commanded state of the plan (a clamp's opening, a trigger's, a switch's; None
    for none); ``use_task``: for a plan in the use task (a stick-style wrap keeps its thumb off
    a switch, :data:`_USE_STICK_WRAP_DEFAULT`)."""
    family = _family(gesture)
    if use_task and gesture.name in _USE_STICK_WRAPS:
        return np.array(_USE_STICK_WRAP_DEFAULT)
    if command is None:
        return np.array(_DEFAULTS[family])
    if gesture.name in _COMMANDED_CLAMP_DEFAULTS:
        return np.array(_COMMANDED_CLAMP_DEFAULTS[gesture.name])
    params = np.array(_COMMANDED_DEFAULTS.get(family, _DEFAULTS[family]))
    if family == "open_clamp":  # the thumb's place along the handle follows the opening
        base, slope = _OPEN_CLAMP_THUMB_X
        params[3] = base + slope * max(0.0, command - 0.5)
    return params


USE_VARIANTS = ("", "carry", "switch_on")
"""How the use task's command changes a template: ``carry`` keeps the trigger finger off the
trigger (it rests straight, along the frame), ``switch_on`` puts the thumb on the switch."""


_VARIANTS = {"gun_carry": "carry", "stick_switch_wrap": "switch_on"}


def use_variant(gesture: Gesture) -> str:
    """The template variant of a gesture (``""`` for none): the use task's carried gun and
    switched-on flashlight (:mod:`policies.planner.gestures`, gestures 16 and 17)."""
    return _VARIANTS.get(gesture.name, "")


def template_targets(
    gesture: Gesture,
    geometry: _Geometry,
    params: np.ndarray,
    site: np.ndarray,
    curled_tips: np.ndarray,
    variant: str = "",
    straight_tips: np.ndarray | None = None,
) -> np.ndarray:
    """(5, 3) fingertip targets (m, wrist frame) of a gesture's template.

    Args:
        gesture: the gesture.
        geometry: the tool's cross-section and lift.
        params: the PARAMETERS values.
        site: the grasp site's position in the wrist frame (m).
        curled_tips: (5, 3) fingertips of the curled hand (targets of non-contact fingers).
        variant: one of USE_VARIANTS.
        straight_tips: (5, 3) fingertips of the open hand (the carried gun's index finger).
    """
    if variant not in USE_VARIANTS:
        raise ValueError(f"variant = {variant!r}: expected one of {USE_VARIANTS}")
    finger_angle, thumb_angle, press, thumb_x, spread = params
    tool_to_wrist = site + np.array([0.0, 0.0, geometry.lift])
    targets = curled_tips.copy()
    on_trigger = {
        "gun_trigger_released": ("index",),
        "gun_trigger_pulled": ("index",),
        "gun_two_finger_trigger": ("index", "middle"),
    }.get(gesture.name, ())
    if variant == "carry":
        on_trigger = ()
    for f, finger in enumerate(FINGERS):
        if variant == "carry" and finger == "index":
            assert straight_tips is not None
            targets[f] = straight_tips[f]
            continue
        if finger not in gesture.contacts:
            continue
        if finger in on_trigger:
            point = geometry.trigger(0.0 if finger == "index" else -0.016, press)
        elif finger == "thumb" and variant == "switch_on":
            point = geometry.switch(press)
        elif finger == "thumb":
            point = geometry.surface(thumb_angle, thumb_x, press)
        else:
            x = spread * _NATURAL_X[finger]
            point = geometry.surface(finger_angle, x, press, moving=True)
        targets[f] = tool_to_wrist + point
    return targets


class Teacher:
    """Plans grasps for tools by template and search in simulation.

    Args:
        config: search settings.
        env: a ToolGrasp-v0 instance in joint mode to score candidates in (one is made).
    """

    def __init__(self, config: TeacherConfig | None = None, env: ToolGraspEnv | None = None):
        self.config = config or TeacherConfig()
        if self.config.elites > self.config.population or self.config.population < 2:
            raise ValueError(
                f"TeacherConfig population = {self.config.population}, elites = "
                f"{self.config.elites}: expected population >= 2 and elites <= population"
            )
        self.env = env or ToolGraspEnv(tools="paper")
        if self.env.config.action_mode != "joint":
            raise ValueError("the teacher scores candidates in action_mode='joint'")
        model = load_hand_model()
        self.ik = FingertipIK(model)
        hand = HandIndex(model)
        self.site = hand.grasp_site_position  # (m, wrist frame)
        closed = np.where(
            [n.endswith("_abd") for n in hand.joint_names], 0.0, hand.joint_range[:, 1]
        )
        self.curled_tips = self.ik.fingertips(closed)  # fingers without contact curl in
        self.open_posture = hand.open_posture
        self.straight_tips = self.ik.fingertips(hand.open_posture)  # the open hand's
        self.use = self.env.config.task == "use"
        self._servo = TriggerServo.for_env(self.env) if self.use and self.config.servo else None

    def _command(self, tool: ToolSpec, target_state: float | None) -> tuple[ToolSpec, float | None]:
        """The tool as presented and the commanded state (None: the hold task, or a tool
        without a commanded state)."""
        if not self.use or not commanded_states(tool):
            if target_state is not None and self.use:
                raise ValueError(f"{tool!r} has no commanded state in the use task")
            return tool, None
        command = default_target_state(tool) if target_state is None else float(target_state)
        return self.env.task.presented_tool(tool, command), command

    def _features(self, tool: ToolSpec, command: float | None) -> ToolFeatures:
        return tool.features() if command is None else self.env.task.features(tool, command)

    def targets(
        self, tool: ToolSpec, params: np.ndarray | None = None, target_state: float | None = None
    ) -> np.ndarray:
        """The template's (5, 3) targets for ``tool`` (default parameters unless given;
        ``target_state``: the use task's command)."""
        tool, command = self._command(tool, target_state)
        gesture = self.gesture(tool, command)
        layout = self._scored_tools(tool, gesture)[1]
        geometry = _Geometry(layout, self.env.config.clearance, command=command)
        p = template_defaults(gesture, command, self.use) if params is None else params
        return template_targets(
            gesture,
            geometry,
            p,
            self.site,
            self.curled_tips,
            use_variant(gesture),
            self.straight_tips,
        )

    def gesture(self, tool: ToolSpec, command: float | None) -> Gesture:
        """The gesture planned for ``tool`` as presented under ``command``."""
        return gesture_for(self._features(tool, command), self.env.config.task)

    def _scored_tools(
        self, tool: ToolSpec, gesture: Gesture
    ) -> tuple[list[ToolSpec], ToolSpec, tuple[str, ...]]:
        """The tools a plan for ``tool`` is scored on, the one its template is laid out on
        (the nearest the palm), and why any feature sibling was left out. A switched-on
        flashlight has none: no other tool has a stick's features with a state of 1."""
        if use_variant(gesture) == "switch_on" or not self.config.siblings:
            return [tool], tool, ()
        siblings = feature_siblings(tool)
        family = [tool, *siblings.tools]
        return family, min(family, key=palm_side_extent), siblings.skipped

    def _action(self, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = self.ik.solve_command(targets).qpos
        return q, self.env.codec.joints_to_action(q)

    def score(
        self, tool: ToolSpec, seed: int, action: np.ndarray, command: float | None = None
    ) -> tuple[float, bool]:
        """Run one episode holding ``action`` (in the use task, a tool with a commanded state
        under ``command``, 0 when None; through the trigger servo with ``config.servo``);
        (score, success)."""
        env = self.env
        options: dict[str, object] = {"tool": tool}
        if self.use and commanded_states(tool):
            # a tool's own command, or, for a feature sibling of a tool without one (the shut
            # clamp of a plate), the state its features say: 0
            options["target_state"] = 0.0 if command is None else command
        obs, _ = env.reset(seed=seed, options=options)
        servo = self._servo
        if servo is not None:
            servo.reset()
        max_disp = max_rot = max_state_error = 0.0
        stop = self.config.stop_at_failure
        while True:
            step_action = action if servo is None else servo.correct(obs, action)
            obs, _, terminated, truncated, info = env.step(step_action)
            if info["phase"] in ("release", "perturb"):
                max_disp = max(max_disp, info["displacement"])
                max_rot = max(max_rot, info["rotation"])
            if info["phase"] != "close":
                max_state_error = max(max_state_error, info.get("state_error", 0.0))
            if terminated or truncated:
                break
            if stop and not can_still_succeed(info):
                break
        c = env.config
        success = bool(info["is_success"])
        score = (
            10.0 * success
            + 4.0 * info["held"]
            + 2.0 * info["operated"]
            + 2.0 * (not terminated)
            - min(max_disp / c.position_tolerance, 3.0)
            - min(max_rot / c.rotation_tolerance, 3.0)
        )
        if self.use:  # the commanded state and the gates, held from release on; the state's
            # worst error graded, so that the search can tell a near miss from a far one
            tolerance = getattr(env.task, "state_tolerance", 1.0)
            score += 2.0 * info["state_held"] + 2.0 * info["gates_held"]
            score -= min(max_state_error / tolerance, 3.0)
        return score, success

    def plan(
        self, tool: ToolSpec, seed: int | None = None, target_state: float | None = None
    ) -> Plan:
        """Plan a grasp for ``tool`` (seconds of simulation); in a use-task env, for the
        commanded ``target_state`` (default: the hold task's target). A tool the planner
        cannot plan for (one it would derive lies outside the tool space) gets a failed plan
        that holds the hand open, the reason in its ``notes``."""
        t0 = time.perf_counter()
        base_seed = self.config.seed if seed is None else seed
        tool, command = self._command(tool, target_state)
        gesture = self.gesture(tool, command)
        try:
            return self._search(tool, command, gesture, base_seed, t0)
        except ToolSpecError as err:
            return self._unplanned(gesture, f"no plan for {tool!r}: {err}", t0)

    def _unplanned(self, gesture: Gesture, reason: str, t0: float) -> Plan:
        """A failed plan that holds the open hand (the episode runs, and fails)."""
        q = self.open_posture.copy()
        return Plan(
            gesture=gesture,
            fingertips=self.straight_tips.copy(),
            joint_targets=q,
            action=self.env.codec.joints_to_action(q),
            params=template_defaults(gesture, use_task=self.use),
            score=float("-inf"),
            success=False,
            episodes=0,
            seconds=time.perf_counter() - t0,
            notes=(reason,),
        )

    def _search(
        self, tool: ToolSpec, command: float | None, gesture: Gesture, base_seed: int, t0: float
    ) -> Plan:
        """The template laid out and refined by the cross-entropy search (the module's
        steps 2-4)."""
        c = self.config
        rng = np.random.default_rng(base_seed)
        variant = use_variant(gesture)
        scored_on, layout, notes = self._scored_tools(tool, gesture)
        geometry = _Geometry(layout, self.env.config.clearance, command=command)
        # presentation k: one of the scored tools (the tool first) on planning seed k
        shown = [
            (scored_on[k % len(scored_on)], PLANNING_SEEDS + 10 * base_seed + k)
            for k in range(c.search_seeds + c.validation_seeds)
        ]
        default = template_defaults(gesture, command, use_task=self.use)
        mean, std = default.copy(), _STD.copy()
        episodes = 0
        best: tuple[float, bool, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        commanded = command is not None
        iterations = c.command_iterations if commanded else c.iterations
        population = c.command_population if commanded else c.population
        for _ in range(iterations):
            samples = [mean] + [
                np.clip(rng.normal(mean, std), _LOW, _HIGH) for _ in range(population - 1)
            ]
            scored = []
            for p in samples:
                targets = template_targets(
                    gesture, geometry, p, self.site, self.curled_tips, variant, self.straight_tips
                )
                q, action = self._action(targets)
                results = []
                for k in range(c.search_seeds):
                    results.append(self.score(*shown[k], action=action, command=command))
                    episodes += 1
                    if not results[-1][1]:
                        break  # failed on one seed: no need to try the others
                s = float(np.mean([r[0] for r in results])) - 10.0 * (len(results) < c.search_seeds)
                # stay near the template: the knowledge base then varies smoothly with the
                # tool, which is what the network can learn (0.5 per squared sigma)
                deviation = 0.5 * float(np.sum(((p - default) / _STD) ** 2))
                s -= deviation
                ok = all(r[1] for r in results) and len(results) == c.search_seeds
                scored.append((s, ok, p, targets, q, action, deviation))
            # successes first, the least deviation from the template first among them (so
            # the template itself is kept wherever it works), then the rest by score
            scored.sort(key=lambda item: (not item[1], item[6] if item[1] else -item[0]))
            validated = None
            for item in scored:
                if not item[1]:
                    break  # successes are sorted first
                passed = True
                for k in range(c.validation_seeds):
                    _, ok = self.score(*shown[c.search_seeds + k], action=item[5], command=command)
                    episodes += 1
                    passed = passed and ok
                    if not ok:
                        break
                if passed:
                    validated = item
                    break
            if validated is not None:
                best = validated[:6]
                break
            if best is None or scored[0][0] > best[0]:
                best = (scored[0][0], False, *scored[0][2:6])
            elites = np.array([item[2] for item in scored[: c.elites]])
            mean = elites.mean(axis=0)
            std = np.maximum(elites.std(axis=0), 0.1 * _STD)
        assert best is not None
        score, success, params, targets, q, action = best
        return Plan(
            gesture=gesture,
            fingertips=targets,
            joint_targets=q,
            action=action,
            params=np.asarray(params, dtype=float),
            score=float(score),
            success=success,
            episodes=episodes,
            seconds=time.perf_counter() - t0,
            notes=notes,
        )


def can_still_succeed(info: dict[str, object]) -> bool:
    """Whether an episode whose last ``info`` this is can still end in success: its running
    judgements (the pose held; in the use and table tasks, the state and the gates held),
    which the tasks begin to check after the close phase (the table task: from its hold
    phase), have not failed. (A drop ends the episode by itself.)"""
    return (
        bool(info["held"])
        and bool(info.get("state_held", True))
        and bool(info.get("gates_held", True))
    )


class PlannerPolicy:
    """The planner as a policy for evaluation: when the env's tool changes it plans for it
    (privileged access to the ToolSpec, which only the knowledge-base builder has; the plan
    depends on the tool alone, so further episodes of the same tool reuse it) and holds the
    plan's joint action (in the use task, a plan per tool and command). Use it with a
    joint-mode env. ``plans`` lists every plan made, in order; ``episode_plan_seconds`` the
    planning time of the plan each episode held, episode by episode."""

    def __init__(self, teacher: Teacher, env: ToolGraspEnv) -> None:
        self.teacher = teacher
        self.env = env
        self._action: np.ndarray | None = None
        self._planned_for: tuple[ToolSpec, float | None] | None = None
        self.plans: list[Plan] = []
        self.episode_plan_seconds: list[float] = []

    @property
    def last_plan(self) -> Plan | None:
        """The plan made most recently (None before the first)."""
        return self.plans[-1] if self.plans else None

    def predict(
        self,
        observation: np.ndarray,
        state: object = None,
        episode_start: object = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        tool = self.env.tool
        # the use task's command is part of what is planned for (None: the hold task's)
        command = self.env.target_state if self.teacher.use and commanded_states(tool) else None
        if self._action is None or (tool, command) != self._planned_for:
            self._planned_for = (tool, command)
            plan = self.teacher.plan(tool, target_state=command)
            self.plans.append(plan)
            self._action = plan.action
        if float(np.asarray(observation).reshape(-1)[-1]) == 0.0:  # an episode's first step
            self.episode_plan_seconds.append(self.plans[-1].seconds)
        return self._action.copy(), None
