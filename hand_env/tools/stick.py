"""Stick-style tools: plain handles, flashlights, screwdrivers and hammers."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco

from hand_env.tools.base import (
    METAL_RGBA,
    ToolSpec,
    ToolSpecError,
    ToolType,
    x_axis_fromto,
)

__all__ = ["STICK_VARIANTS", "Stick"]

STICK_VARIANTS = ("handle", "flashlight", "screwdriver", "hammer")

_CYL = mujoco.mjtGeom.mjGEOM_CYLINDER
_CAP = mujoco.mjtGeom.mjGEOM_CAPSULE
_BOX = mujoco.mjtGeom.mjGEOM_BOX


@dataclass(frozen=True)
class Stick(ToolSpec):
    """A round handle grasped across the palm, with a variant-specific head.

    The grasped cylinder runs along the tool x axis, centred on x = 0 except for the hammer,
    which is held a third of its length from the end of the handle. What lies beyond the
    handle sits on the radial (+x) side:

    - ``handle``: the handle alone (a broom stick, a tool handle);
    - ``flashlight``: a tube with a wider head (1.25 x radius, a fifth of the length);
    - ``screwdriver``: a handle with a steel shaft of ``shaft_length`` (radius 0.25 x handle);
    - ``hammer``: a long handle with a steel head across it (along y) at the far end.

    Attributes:
        variant: one of STICK_VARIANTS.
        radius: radius of the grasped cylinder (m).
        length: length of the handle (m); for a hammer, the whole handle.
        shaft_length: screwdriver shaft (m), ignored by the other variants.
        head_density: density of metal heads and shafts (kg/m^3).
    """

    variant: str = "handle"
    radius: float = 0.016  # (m)
    length: float = 0.14  # (m)
    shaft_length: float = 0.10  # (m)
    head_density: float = 7800.0  # (kg/m^3)
    density: float = 700.0  # (kg/m^3)

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "radius": (0.002, 0.04),
        "length": (0.05, 0.40),
        "shaft_length": (0.02, 0.20),
        "head_density": (100.0, 9000.0),
    }
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"variant": STICK_VARIANTS}
    tool_type: ClassVar[ToolType] = ToolType.STICK
    kind: ClassVar[str] = "stick"

    def _check(self) -> None:
        if self.variant not in STICK_VARIANTS:
            raise ToolSpecError(f"Stick.variant = {self.variant!r} is not one of {STICK_VARIANTS}")
        if self.length < 4 * self.radius:
            raise ToolSpecError(
                f"Stick.length = {self.length!r} must be at least 4 x radius = {4 * self.radius:g}"
            )

    @property
    def topology(self) -> str:
        return f"stick/{self.variant}"

    def build(self, body: Any) -> None:
        r, half = self.radius, self.length / 2
        if self.variant == "hammer":
            x0, x1 = -self.length / 3, 2 * self.length / 3
        else:
            x0, x1 = -half, half
        self._geom(body, "tool/grip", _CYL, (r, half), fromto=x_axis_fromto(x0, x1))
        if self.variant == "flashlight":
            head_len = self.length / 5
            self._geom(
                body,
                "tool/head",
                _CYL,
                (1.25 * r, head_len / 2),
                fromto=x_axis_fromto(x1, x1 + head_len),
                rgba=METAL_RGBA,
            )
        elif self.variant == "screwdriver":
            self._geom(
                body,
                "tool/shaft",
                _CAP,
                (0.25 * r, self.shaft_length / 2),
                fromto=x_axis_fromto(x1, x1 + self.shaft_length),
                density=self.head_density,
                rgba=METAL_RGBA,
            )
        elif self.variant == "hammer":
            head_half = (1.2 * r, max(0.045, 3.5 * r), 1.1 * r)  # (x, y, z half sizes, m)
            self._geom(
                body,
                "tool/head",
                _BOX,
                head_half,
                (x1 + head_half[0], 0.0, 0.0),
                density=self.head_density,
                rgba=METAL_RGBA,
            )
