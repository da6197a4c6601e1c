"""The paper's simple shapes: a long cylinder, a square box and a plate."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco

from hand_env.tools.base import ToolSpec, ToolSpecError, ToolType, x_axis_fromto

__all__ = ["Box", "Cylinder", "Plate"]


@dataclass(frozen=True)
class Cylinder(ToolSpec):
    """A long cylinder along x (a flashlight body, a handle). Counts as stick style.

    Attributes:
        radius: (m). length: (m).
    """

    radius: float = 0.016  # (m)
    length: float = 0.14  # (m)

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "radius": (0.002, 0.04),
        "length": (0.03, 0.40),
    }
    tool_type: ClassVar[ToolType] = ToolType.STICK
    kind: ClassVar[str] = "cylinder"

    def build(self, body: Any) -> None:
        self._geom(
            body,
            "tool/grip",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.length / 2),
            fromto=x_axis_fromto(-self.length / 2, self.length / 2),
        )


@dataclass(frozen=True)
class Box(ToolSpec):
    """A bar of square cross-section (``side`` x ``side``) along x. Counts as stick style.

    Attributes:
        side: edge of the square section (m). length: (m).
    """

    side: float = 0.03  # (m)
    length: float = 0.14  # (m)

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "side": (0.004, 0.08),
        "length": (0.03, 0.40),
    }
    tool_type: ClassVar[ToolType] = ToolType.STICK
    kind: ClassVar[str] = "box"

    def build(self, body: Any) -> None:
        half = self.side / 2
        self._geom(body, "tool/grip", mujoco.mjtGeom.mjGEOM_BOX, (self.length / 2, half, half))


@dataclass(frozen=True)
class Plate(ToolSpec):
    """A flat plate along x: ``width`` along y, ``thickness`` along z (against the palm).

    Counts as clamp style, closed: like the closed handles of a clamp it is held between flat
    faces, and the BPNN then tells it apart from round sticks of the same envelope.

    Attributes:
        width: (m). thickness: (m). length: (m).
    """

    width: float = 0.05  # (m)
    thickness: float = 0.012  # (m)
    length: float = 0.14  # (m)

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "width": (0.01, 0.12),
        "thickness": (0.002, 0.04),
        "length": (0.03, 0.40),
    }
    tool_type: ClassVar[ToolType] = ToolType.CLAMP
    kind: ClassVar[str] = "plate"

    def _check(self) -> None:
        if self.thickness > self.width:
            raise ToolSpecError(
                f"Plate.thickness = {self.thickness!r} must not exceed width = {self.width!r}"
            )

    def build(self, body: Any) -> None:
        self._geom(
            body,
            "tool/grip",
            mujoco.mjtGeom.mjGEOM_BOX,
            (self.length / 2, self.width / 2, self.thickness / 2),
        )
