"""Clamp-style tools: pliers with two handles and jaws on a friction hinge."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco

from hand_env.tools.base import METAL_RGBA, ToolSpec, ToolSpecError, ToolType

__all__ = ["CLAMP_MAX_OPEN", "Clamp"]

CLAMP_MAX_OPEN = math.radians(30.0)
"""Widest jaw opening (rad): the top of the 15-30 deg range of real two-handle tools."""

_BOX = mujoco.mjtGeom.mjGEOM_BOX
_CYL = mujoco.mjtGeom.mjGEOM_CYLINDER


@dataclass(frozen=True)
class Clamp(ToolSpec):
    """Pliers/clamp: a fixed handle (the one against the palm) and a moving handle on a hinge.

    Layout (tool frame): both handles run along x, centred on the grasp plane x = 0; the hinge
    (axis y) is at the radial end x = +handle_length / 2; the jaws extend past it. Each
    handle's cross-section is ``size_x`` (along z, the opening direction) by ``size_y`` (along
    the hinge axis). Closed, the handles touch along the x axis; opening by ``open_angle``
    swings the moving handle away from the palm (+z) and its jaw the other way, as in real
    pliers where handle and opposite jaw are one piece.

    Attributes:
        size_x: handle thickness in the opening plane (m), the paper's "size X".
        size_y: handle width along the hinge axis (m), the paper's "size Y".
        open_angle: initial opening (rad), 0 closed .. CLAMP_MAX_OPEN.
        handle_length: length of each handle from the hinge (m).
        jaw_length: length of the jaws past the hinge (m).
        hinge_friction: dry friction torque of the hinge (N m).
        spring_torque: the return spring's opening torque at shut (N m); it falls linearly to
            half of that at the widest opening, as the leaf or coil spring of spring-loaded
            pliers does. 0: no spring, a plain friction hinge.
    """

    size_x: float = 0.010  # (m)
    size_y: float = 0.014  # (m)
    open_angle: float = 0.0  # (rad)
    handle_length: float = 0.11  # (m)
    jaw_length: float = 0.035  # (m)
    hinge_friction: float = 0.02  # (N m)
    spring_torque: float = 0.0  # (N m)
    density: float = 2500.0  # (kg/m^3) a light alloy with plastic grips

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "size_x": (0.004, 0.025),
        "size_y": (0.004, 0.025),
        "open_angle": (0.0, CLAMP_MAX_OPEN),
        "handle_length": (0.05, 0.20),
        "jaw_length": (0.01, 0.08),
        "hinge_friction": (0.0, 1.0),
        "spring_torque": (0.0, 0.5),
    }
    tool_type: ClassVar[ToolType] = ToolType.CLAMP
    kind: ClassVar[str] = "clamp"

    def _check(self) -> None:
        if self.size_x > self.handle_length / 4:
            raise ToolSpecError(
                f"Clamp.size_x = {self.size_x!r} must be at most handle_length / 4 "
                f"= {self.handle_length / 4:g}"
            )

    def open_state(self) -> float:
        return self.open_angle / CLAMP_MAX_OPEN

    def state_qpos(self) -> float:
        return self.open_angle

    def part_geoms(self) -> dict[str, tuple[str, ...]]:
        return {"fixed_handle": ("tool/grip_fixed",), "moving_handle": ("tool/grip_moving",)}

    def build(self, body: Any) -> None:
        half_l, hx, hy = self.handle_length / 2, self.size_x / 2, self.size_y / 2
        jaw_t = 0.8 * hx  # jaw half-thickness (m)
        # fixed handle (against the palm) and its jaw, which sits above the hinge line
        self._geom(body, "tool/grip_fixed", _BOX, (half_l, hy, hx), (0.0, 0.0, -hx))
        self._geom(
            body,
            "tool/jaw_fixed",
            _BOX,
            (self.jaw_length / 2, 0.9 * hy, jaw_t),
            (half_l + self.jaw_length / 2, 0.0, jaw_t),
            rgba=METAL_RGBA,
        )
        self._geom(
            body,
            "tool/pivot",
            _CYL,
            (0.8 * hx + 0.002, 1.05 * hy),
            (half_l, 0.0, 0.0),
            quat=(math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0),
            rgba=METAL_RGBA,
        )
        moving = body.add_body(name="tool/moving", pos=[half_l, 0.0, 0.0])
        moving.add_joint(
            name="tool/hinge",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 1.0, 0.0],
            range=[0.0, CLAMP_MAX_OPEN],
            frictionloss=self.hinge_friction,
            damping=0.002,
            armature=1e-5,
            # preloaded: the spring's rest angle lies at twice the widest opening
            stiffness=self.spring_torque / (2 * CLAMP_MAX_OPEN),
            springref=2 * CLAMP_MAX_OPEN,
        )
        self._geom(moving, "tool/grip_moving", _BOX, (half_l, hy, hx), (-half_l, 0.0, hx))
        self._geom(
            moving,
            "tool/jaw_moving",
            _BOX,
            (self.jaw_length / 2, 0.9 * hy, jaw_t),
            (self.jaw_length / 2, 0.0, -jaw_t),
            rgba=METAL_RGBA,
        )
