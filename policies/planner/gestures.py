"""The 17 gesture classes, the paper's six human modes, and the rule from tool features to a
gesture.

The set follows the grasp taxonomy (Cutkosky 1989, Feix et al. 2016) adapted to what the
paper's network can see: a tool's style, its open/closed state and its envelope radius R.
Gestures that need more than those three inputs (a bar carried from above, a flat key, a ball
or knob) cannot be told apart by the network, so their slots go to cases the features do
separate, and each of the six human modes keeps at least one class:

- the hook (lift) takes bars too thick to wrap (stick style, R >= 30 mm), carried on the
  four flexed fingers without the thumb;
- the lateral pinch takes very thin sticks (R 4-6 mm), held against the side of the index;
- the power sphere takes sticks the fingers can no longer close around (24 <= R < 30 mm),
  grasped with the fingers spread.

(A first version gave the hook to the widest-open clamps; in simulation the thumbless hook
could not hold them through the perturbation pulses while the distal-type grasp could, so
open clamps of any size from 16 mm on are distal type.)

The use task (``task="use"``) commands a state, which the features carry as the open state,
and two commands need grasps of their own (gestures 16 and 17, both the paper's strong grasp):
a gun carried with its trigger at rest is wrapped by the thumb and three fingers while the
index lies straight along the frame, off the trigger (the taxonomy's index finger extension);
a stick with a state of 1 (only a flashlight switched on has one) is wrapped with the thumb on
its switch. In the use task, then, a gun commanded below 0.25 is carried, and a stick at
0.5 or more is switched on; the hold task keeps the original 15.

Thresholds are in millimetres of envelope radius; "open" means open_state >= 0.3 (a clamp
opened by 9 deg or more, a trigger pulled by 30 % or more).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from hand_env.sim.hand import FINGERS
from hand_env.tasks import CARRY_BELOW, TASK_NAMES
from hand_env.tools.base import ToolFeatures, ToolType

__all__ = [
    "GESTURES",
    "OPEN_THRESHOLD",
    "Gesture",
    "HumanMode",
    "gesture_for",
]

OPEN_THRESHOLD = 0.3


class HumanMode(enum.Enum):
    """The paper's six operation modes of the human hand (section 2.2, Fig. 4)."""

    STRONG_GRASP = "strong grasp"
    PINCHING = "pinching"
    LIFT = "lift"
    TRIPOD_PINCH = "tripod pinch"
    SPHERE_GRASP = "sphere grasp"
    LATERAL_PINCH = "lateral pinch"


@dataclass(frozen=True)
class Gesture:
    """One gesture class.

    Attributes:
        number: 1..15 (the network's output order is number - 1).
        name: short name.
        style: the tool style it serves.
        mode: the human mode it belongs to.
        taxonomy: the closest grasp in the taxonomies.
        contacts: fingers meant to touch the tool, and whether the palm does.
        description: when it applies.
    """

    number: int
    name: str
    style: ToolType
    mode: HumanMode
    taxonomy: str
    contacts: tuple[str, ...]
    palm: bool
    description: str

    @property
    def index(self) -> int:
        return self.number - 1


_ALL = FINGERS
GESTURES: tuple[Gesture, ...] = (
    Gesture(
        1,
        "clamp_wrap",
        ToolType.CLAMP,
        HumanMode.STRONG_GRASP,
        "medium wrap",
        _ALL,
        True,
        "clamp style, closed, R >= 14 mm: all fingers around both handles",
    ),
    Gesture(
        2,
        "clamp_distal",
        ToolType.CLAMP,
        HumanMode.STRONG_GRASP,
        "distal type",
        _ALL,
        True,
        "clamp style, open, R >= 16 mm: thumb and palm on one handle, fingers on the other",
    ),
    Gesture(
        3,
        "clamp_tip_pinch",
        ToolType.CLAMP,
        HumanMode.PINCHING,
        "tip pinch",
        ("thumb", "index"),
        True,
        "clamp style, closed, R < 9 mm",
    ),
    Gesture(
        4,
        "clamp_palmar_pinch",
        ToolType.CLAMP,
        HumanMode.PINCHING,
        "palmar pinch",
        ("thumb", "index", "middle"),
        True,
        "clamp style, open, R < 16 mm",
    ),
    Gesture(
        5,
        "clamp_tripod",
        ToolType.CLAMP,
        HumanMode.TRIPOD_PINCH,
        "tripod variation",
        ("thumb", "index", "middle"),
        True,
        "clamp style, closed, 9 <= R < 14 mm",
    ),
    Gesture(
        6,
        "stick_large_wrap",
        ToolType.STICK,
        HumanMode.STRONG_GRASP,
        "large diameter",
        _ALL,
        True,
        "stick style, 17 <= R < 24 mm",
    ),
    Gesture(
        7,
        "stick_medium_wrap",
        ToolType.STICK,
        HumanMode.STRONG_GRASP,
        "medium wrap",
        _ALL,
        True,
        "stick style, 10 <= R < 17 mm: thumb over the index",
    ),
    Gesture(
        8,
        "stick_tripod",
        ToolType.STICK,
        HumanMode.TRIPOD_PINCH,
        "writing tripod",
        ("thumb", "index", "middle"),
        True,
        "stick style, 6 <= R < 10 mm",
    ),
    Gesture(
        9,
        "stick_tip_pinch",
        ToolType.STICK,
        HumanMode.PINCHING,
        "tip pinch",
        ("thumb", "index"),
        True,
        "stick style, R < 4 mm",
    ),
    Gesture(
        10,
        "stick_hook",
        ToolType.STICK,
        HumanMode.LIFT,
        "fixed hook",
        ("index", "middle", "ring", "little"),
        True,
        "stick style, R >= 30 mm: the four fingers hook the bar, no thumb",
    ),
    Gesture(
        11,
        "stick_lateral_pinch",
        ToolType.STICK,
        HumanMode.LATERAL_PINCH,
        "lateral pinch",
        ("thumb", "index"),
        True,
        "stick style, 4 <= R < 6 mm: thumb pad against the index",
    ),
    Gesture(
        12,
        "stick_power_sphere",
        ToolType.STICK,
        HumanMode.SPHERE_GRASP,
        "power sphere",
        _ALL,
        True,
        "stick style, 24 <= R < 30 mm: fingers spread",
    ),
    Gesture(
        13,
        "gun_trigger_released",
        ToolType.GUN,
        HumanMode.STRONG_GRASP,
        "medium wrap, index on trigger",
        _ALL,
        True,
        "gun style, R >= 25 mm, released",
    ),
    Gesture(
        14,
        "gun_trigger_pulled",
        ToolType.GUN,
        HumanMode.STRONG_GRASP,
        "medium wrap, index flexed",
        _ALL,
        True,
        "gun style, R >= 25 mm, pulled",
    ),
    Gesture(
        15,
        "gun_two_finger_trigger",
        ToolType.GUN,
        HumanMode.STRONG_GRASP,
        "wrap, index and middle on trigger",
        _ALL,
        True,
        "gun style, R < 25 mm",
    ),
    Gesture(
        16,
        "gun_carry",
        ToolType.GUN,
        HumanMode.STRONG_GRASP,
        "index finger extension",
        ("thumb", "middle", "ring", "little"),
        True,
        "use task, gun style carried (commanded below 0.25): the index straight along the frame",
    ),
    Gesture(
        17,
        "stick_switch_wrap",
        ToolType.STICK,
        HumanMode.STRONG_GRASP,
        "medium wrap, thumb on the switch",
        _ALL,
        True,
        "use task, stick style at a state of 0.5 or more (a flashlight switched on)",
    ),
)
"""The classes by number - 1."""


def gesture_for(features: ToolFeatures, task: str = "use") -> Gesture:
    """The gesture for a tool's features (the rule the knowledge base is built with); in the
    ``use`` and ``table`` tasks the open state is the commanded state (see the module
    docstring)."""
    if task not in TASK_NAMES:
        raise ValueError(f"task = {task!r}: expected one of {TASK_NAMES}")
    r_mm = 1000.0 * features.envelope_radius
    is_open = features.open_state >= OPEN_THRESHOLD
    number: int
    if task != "hold":  # the use task's commands (the table task's too)
        if features.tool_type == ToolType.GUN and features.open_state < CARRY_BELOW:
            return GESTURES[15]
        if features.tool_type == ToolType.STICK and features.open_state >= 0.5:
            return GESTURES[16]
    if features.tool_type == ToolType.CLAMP:
        if is_open:
            number = 4 if r_mm < 16 else 2
        else:
            number = 3 if r_mm < 9 else 5 if r_mm < 14 else 1
    elif features.tool_type == ToolType.STICK:
        if r_mm < 4:
            number = 9
        elif r_mm < 6:
            number = 11
        elif r_mm < 10:
            number = 8
        elif r_mm < 17:
            number = 7
        elif r_mm < 24:
            number = 6
        elif r_mm < 30:
            number = 12
        else:
            number = 10
    else:
        number = 15 if r_mm < 25 else 14 if is_open else 13
    return GESTURES[number - 1]
