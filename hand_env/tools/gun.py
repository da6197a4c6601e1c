"""Gun-style tools: a pistol grip with a barrel and a spring-loaded trigger."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco

from hand_env.tools.base import METAL_RGBA, ToolSpec, ToolType, add_sprung_slide

__all__ = ["TRIGGER_BLADE_HALF_DEPTH", "TRIGGER_GAP", "Gun"]

TRIGGER_GAP = 0.035  # (m) grip front face to the released blade's centre
TRIGGER_BLADE_HALF_DEPTH = 0.004  # (m) half the blade's thickness along the pull
TRIGGER_ARMATURE = 0.01  # (kg) the trigger mechanism's reflected mass, at least

_BOX = mujoco.mjtGeom.mjGEOM_BOX
_CYL = mujoco.mjtGeom.mjGEOM_CYLINDER


@dataclass(frozen=True)
class Gun(ToolSpec):
    """A pistol grip (drill, glue gun) held with the index finger on the trigger.

    Layout (tool frame): the grip runs along x (bottom at -x, top at +x, the top on the
    radial side of the hand, above the index finger); its cross-section is ``grip_depth``
    front to back (along y, the front facing distally) by ``grip_width`` (along z). The barrel
    leaves the top of the grip toward +y, at ``barrel_angle`` from the grip. The trigger sits
    in front of the grip, 25 mm below its top (``trigger_position``), on a slide joint along
    -y: 0 released .. 1
    pulled through ``trigger_travel``, pushed back by a spring that needs ``trigger_force``
    to hold it fully pulled. The slide's armature (the mechanism's reflected mass, at least
    10 g) grows with the spring's stiffness so that the trigger simulates stably at the 4 ms
    physics step over the whole of ``BOUNDS`` (:func:`~hand_env.tools.base.spring_armature`).

    Attributes:
        grip_depth: front-to-back size of the grip (m).
        grip_width: side-to-side size of the grip (m).
        grip_length: length of the grip (m).
        barrel_length: length of the barrel (m).
        barrel_angle: angle between grip and barrel (rad), 100-110 deg in real tools.
        trigger: initial trigger state, 0 released .. 1 pulled.
        trigger_travel: trigger stroke (m).
        trigger_force: spring force at full travel (N).
    """

    grip_depth: float = 0.045  # (m)
    grip_width: float = 0.030  # (m)
    grip_length: float = 0.10  # (m)
    barrel_length: float = 0.15  # (m)
    barrel_angle: float = math.radians(105.0)  # (rad)
    trigger: float = 0.0
    trigger_travel: float = 0.012  # (m)
    trigger_force: float = 4.0  # (N)
    density: float = 600.0  # (kg/m^3) a hollow plastic housing

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "grip_depth": (0.02, 0.09),
        "grip_width": (0.015, 0.06),
        "grip_length": (0.06, 0.16),
        "barrel_length": (0.05, 0.30),
        "barrel_angle": (math.radians(90.0), math.radians(125.0)),
        "trigger": (0.0, 1.0),
        "trigger_travel": (0.003, 0.03),
        "trigger_force": (0.5, 20.0),
    }
    tool_type: ClassVar[ToolType] = ToolType.GUN
    kind: ClassVar[str] = "gun"

    def open_state(self) -> float:
        return self.trigger

    def state_qpos(self) -> float:
        return self.trigger * self.trigger_travel

    def part_geoms(self) -> dict[str, tuple[str, ...]]:
        return {"trigger": ("tool/trigger_blade",)}

    def trigger_position(self) -> tuple[float, float, float]:
        """Centre (m, tool frame) of the released trigger blade: 25 mm below the top of the
        grip, 35 mm in front of it (where the curled index finger pulls it, like the trigger of a
        glue gun), offset toward the index finger by 0.3 x grip_width."""
        return (
            self.grip_length / 2 - 0.025,
            self.grip_depth / 2 + TRIGGER_GAP,
            0.3 * self.grip_width,
        )

    def build(self, body: Any) -> None:
        half_len, hd, hw = self.grip_length / 2, self.grip_depth / 2, self.grip_width / 2
        self._geom(body, "tool/grip", _BOX, (half_len, hd, hw))
        # barrel: from the top of the grip, tilted by (barrel_angle - 90 deg) toward +x
        tilt = self.barrel_angle - math.pi / 2
        radius = 0.6 * hw
        top = half_len - radius
        end = (
            top + self.barrel_length * math.sin(tilt),
            -hd / 2 + self.barrel_length * math.cos(tilt),
            0.0,
        )
        self._geom(
            body,
            "tool/barrel",
            _CYL,
            (radius, self.barrel_length / 2),
            fromto=(top, -hd / 2, 0.0, *end),
        )
        self._geom(
            body,
            "tool/nozzle",
            _CYL,
            (0.4 * radius, 0.01),
            fromto=(*end, end[0] + 0.02 * math.sin(tilt), end[1] + 0.02 * math.cos(tilt), 0.0),
            rgba=METAL_RGBA,
        )
        # the trigger, on a spring-loaded slide in front of the grip
        trigger_pos = self.trigger_position()
        body.add_site(name="tool/trigger_rest", pos=list(trigger_pos))
        trigger = body.add_body(name="tool/trigger", pos=list(trigger_pos))
        # a stalk from the grip's front face to the trigger (the guard's role)
        self._geom(
            body,
            "tool/trigger_stalk",
            _BOX,
            (0.004, TRIGGER_GAP / 2, 0.2 * hw),
            (trigger_pos[0] + 0.016, hd + TRIGGER_GAP / 2, trigger_pos[2]),
        )
        # stiff triggers (up to 20 N over 3 mm: 6.7 kN/m) get the reflected mass that keeps
        # the spring stable at 4 ms; every trigger up to 1.1 kN/m keeps 10 g
        add_sprung_slide(
            trigger,
            "tool/trigger_slide",
            [0.0, -1.0, 0.0],
            self.trigger_travel,
            self.trigger_force,
            damping=0.5,
            min_armature=TRIGGER_ARMATURE,
        )
        self._geom(
            trigger,
            "tool/trigger_blade",
            _BOX,
            (0.008, TRIGGER_BLADE_HALF_DEPTH, 0.3 * hw),
            rgba=METAL_RGBA,
        )
