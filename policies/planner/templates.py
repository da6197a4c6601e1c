"""Grasp templates: where each finger of a gesture touches a tool, given five parameters.

A template lays out fingertip targets for a gesture: each contact finger touches the grasped
part's envelope circle (the smallest circle around its cross-section, computed from the
generated geometry at the state the operation aims for: clamps shut, triggers pulled) at an
angle around the part's axis and a position along it, the target pressed ``press`` metres
inside so that the position servos squeeze; fingers without contact curl into the palm; on
guns the index (and, for the two-finger trigger, the middle finger) sits on the trigger,
pressed past its travel. Targets on the envelope circle, the quantity the network reads,
rather than on the exact outline, make the knowledge base a function the network can learn:
a square bar and a round handle of one envelope radius get the same targets, and the squeeze
closes the gap on the bar's flat faces.

Angles around the part's axis (``phi``, in the tool frame's y-z plane) are measured from the
distal direction (+y) toward the far side (+z, away from the palm): 0 distal, pi/2 far side,
pi proximal.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hand_env.sim.hand import FINGERS
from hand_env.tools.base import ToolSpec, ToolType, grip_section, palm_side_extent
from hand_env.tools.clamp import Clamp
from hand_env.tools.geometry import smallest_enclosing_circle
from hand_env.tools.gun import TRIGGER_BLADE_HALF_DEPTH, Gun
from hand_env.tools.stick import SWITCH_ANGLE, Stick
from policies.planner.gestures import Gesture

__all__ = [
    "PARAMETERS",
    "PARAMETER_HIGH",
    "PARAMETER_LOW",
    "SEARCH_STD",
    "USE_VARIANTS",
    "TemplateGeometry",
    "template_defaults",
    "template_targets",
    "use_variant",
]

PARAMETERS = ("finger_angle", "thumb_angle", "press", "thumb_x", "finger_spread")
"""The template parameters the search refines: contact angle of the fingers and of the thumb
around the part's axis (rad), press depth into the surface (m), thumb position along the
axis (m, tool frame), and a scale on the fingers' positions along the axis."""

PAD_OFFSET = 0.006  # (m) from a fingertip site to its pad surface
TRIGGER_EXTRA = 0.02  # (m) how far past full travel the trigger finger is aimed
_NATURAL_X = {"index": 0.021, "middle": 0.004, "ring": -0.012, "little": -0.022}
"""Fingers' positions along the part's axis (m, tool frame) when straight: their MCP x."""


def _target_state_tool(tool: ToolSpec) -> ToolSpec:
    """The tool as the operation leaves it: clamps shut, triggers pulled."""
    if isinstance(tool, Clamp):
        return dataclasses.replace(tool, open_angle=0.0)
    if isinstance(tool, Gun):
        return dataclasses.replace(tool, trigger=1.0)
    return tool


class TemplateGeometry:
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
"""Each template family's default parameters (PARAMETERS order), chosen on the training
tools as the values that hold most of the family's tools with no search
(``docs/notes/planner_defaults.md``): a default that holds most tools keeps the search away
from them, so the plans vary smoothly with the features."""
_DEFAULTS["carry"] = _DEFAULTS["gun"]  # a carried gun is planned only under a command
SEARCH_STD = np.array([0.35, 0.5, 0.003, 0.012, 0.15])
PARAMETER_LOW = np.array([0.0, -0.8, 0.0, -0.02, 0.6])
PARAMETER_HIGH = np.array([3.0, 3.3, 0.015, 0.06, 1.3])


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
"""Defaults for plans under a use-task command (a carried gun, a pulled trigger, a clamp held
open by the distal grip), chosen as ``_DEFAULTS`` were; the hold task keeps ``_DEFAULTS``."""


_USE_STICK_WRAP_DEFAULT = (1.75, 0.5, 0.006, 0.020, 1.0)
"""The use task's default for a stick-style wrap (``stick_large_wrap``, ``stick_medium_wrap``;
PARAMETERS order): the wrap's, with the thumb 15 mm nearer the fingers along the axis (x 20
mm instead of 35), off where a flashlight's switch sits (x 45 mm, 30 deg from the far side).
The network cannot tell a flashlight commanded off from a handle or a square bar of its
radius, so their plans must be one grasp, and one that a few millimetres of regression error
do not turn into a press."""


_USE_STICK_WRAPS = ("stick_large_wrap", "stick_medium_wrap")


_COMMANDED_CLAMP_DEFAULTS = {
    # gesture -> (finger_angle, thumb_angle, press, thumb_x, finger_spread)
    "clamp_wrap": (1.75, 0.2, 0.009, 0.015, 1.0),
    "clamp_tripod": (1.6, 2.4, 0.010, 0.02, 1.0),
}
"""Defaults of the gestures that hold a clamp shut or nearly (openings 0 and 0.2) under a
command: ``clamp_wrap`` with the thumb low on the near handle, 15 mm along it, pressed 9 mm
in; ``clamp_tripod`` pressed 10 mm in (the spring opens a clamp squeezed less)."""

_OPEN_CLAMP_THUMB_X = (0.015, 0.026)
"""(m, m per unit of opening) the open clamp's default thumb position along the handle under a
command: ``0.015 + 0.026 * max(0, opening - 0.5)``, 15 mm up to half open and 28 mm at the
widest."""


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
    geometry: TemplateGeometry,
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
