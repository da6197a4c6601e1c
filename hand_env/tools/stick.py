"""Stick-style tools: plain handles, flashlights, screwdrivers and hammers."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco

from hand_env.tools.base import (
    METAL_RGBA,
    ToolSpec,
    ToolSpecError,
    ToolType,
    add_sprung_slide,
    x_axis_fromto,
)

__all__ = ["FLASHLIGHT_HEAD_X", "STICK_VARIANTS", "SWITCH_ANGLE", "Stick"]

STICK_VARIANTS = ("handle", "flashlight", "screwdriver", "hammer")

_CYL = mujoco.mjtGeom.mjGEOM_CYLINDER
_CAP = mujoco.mjtGeom.mjGEOM_CAPSULE
_BOX = mujoco.mjtGeom.mjGEOM_BOX

SWITCH_ANGLE = math.radians(30.0)
"""(rad) where a flashlight's switch sits around the tube: this far from +z (away from the palm)
toward +y (distal), under the pad of a thumb wrapped over the tube."""
SWITCH_RADIAL = 0.045  # (m) the switch's x in the tool frame (where the thumb lies)
FLASHLIGHT_HEAD_X = 0.08
"""(m) a flashlight's head (its lens end) begins at least this far radial of the grasp centre:
a hand holds a short light by its body, the head beyond the thumb, whose proximal phalanx
lies 15-20 mm radial of a thumb tip on the switch (x 45 mm). A shorter light's tube reaches
further to the ulnar side instead. With the head at half the length, as on the other sticks,
the thumb of a switch-on grasp touches the head of short lights."""
SWITCH_BOSS = 0.006
"""(m) how far the switch's housing stands proud of the tube (side switches of hand-held lights
sit on a raised boss or boot, a few millimetres high): the wrapped thumb's tip reaches it
before its proximal phalanx meets the tube."""
SWITCH_BOSS_RADIUS = 0.0065  # (m) the housing's radius, around the button's 10 x 8 mm face
SWITCH_ARMATURE = 0.005  # (kg) the switch mechanism's reflected mass, at least


@dataclass(frozen=True)
class Stick(ToolSpec):
    """A round handle grasped across the palm, with a variant-specific head.

    The grasped cylinder runs along the tool x axis, centred on x = 0 except for the hammer,
    which is held a third of its length from the end of the handle. What lies beyond the
    handle sits on the radial (+x) side:

    - ``handle``: the handle alone (a broom stick, a tool handle);
    - ``flashlight``: a tube with a wider head (1.25 x radius, a fifth of the length: the lens
      end, beginning at x = max(length / 2, ``FLASHLIGHT_HEAD_X``)) and a sprung push switch
      on the tube, under the thumb (``SWITCH_ANGLE`` from +z toward +y, at x = 0.045): a
      button on a slide into a housing
      ``SWITCH_BOSS`` proud of the tube, ``switch_travel`` deep, whose spring needs
      ``switch_force`` to hold it pressed;
    - ``screwdriver``: a handle with a steel shaft of ``shaft_length`` (radius 0.25 x handle);
    - ``hammer``: a long handle with a steel head across it (along y) at the far end.

    Attributes:
        variant: one of STICK_VARIANTS.
        radius: radius of the grasped cylinder (m).
        length: length of the handle (m); for a hammer, the whole handle.
        shaft_length: screwdriver shaft (m), ignored by the other variants.
        head_density: density of metal heads and shafts (kg/m^3).
        switch_travel: flashlight switch stroke (m); push switches travel 1-3 mm.
        switch_force: flashlight switch spring force when fully pressed (N); 2-5 N for the
            tactile and clicky switches of hand-held lights.
    """

    variant: str = "handle"
    radius: float = 0.016  # (m)
    length: float = 0.14  # (m)
    shaft_length: float = 0.10  # (m)
    head_density: float = 7800.0  # (kg/m^3)
    switch_travel: float = 0.002  # (m)
    switch_force: float = 3.0  # (N)
    density: float = 700.0  # (kg/m^3)

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "radius": (0.002, 0.04),
        "length": (0.05, 0.40),
        "shaft_length": (0.02, 0.20),
        "head_density": (100.0, 9000.0),
        "switch_travel": (0.001, 0.004),
        "switch_force": (0.5, 10.0),
    }
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"variant": STICK_VARIANTS}
    CHOICE_BOUNDS: ClassVar[dict[tuple[str, str], dict[str, tuple[float, float]]]] = {
        # the thinnest flashlights (penlights) are about 10 mm across; thinner tubes, as light
        # as a straw, spin up under the switch's off-axis mass
        # as short as 10 cm, so that the grasp centre stays on the tube (FLASHLIGHT_HEAD_X)
        ("variant", "flashlight"): {"radius": (0.005, 0.04), "length": (0.10, 0.40)},
        # precision screwdrivers' handles are 6-13 mm across; below 10 mm a light handle's
        # axial inertia is too small for the use task's twist to be simulated stably
        ("variant", "screwdriver"): {"radius": (0.005, 0.04)},
    }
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

    def state_qpos(self) -> float | None:
        return 0.0 if self.variant == "flashlight" else None  # the switch starts released

    def part_geoms(self) -> dict[str, tuple[str, ...]]:
        if self.variant == "flashlight":
            return {"switch": ("tool/switch",), "lens": ("tool/head",)}
        if self.variant == "screwdriver":
            return {"shaft": ("tool/shaft",)}
        if self.variant == "hammer":
            return {"head": ("tool/head",)}
        return {}

    def grip_span(self) -> tuple[float, float]:
        """(m, tool frame) where the grasped cylinder starts and ends along x: centred on the
        grasp, but a hammer's a third of its length from its end, and a flashlight's radial
        end (where its head begins) at least ``FLASHLIGHT_HEAD_X`` out."""
        if self.variant == "hammer":
            return -self.length / 3, 2 * self.length / 3
        end = self.length / 2
        if self.variant == "flashlight":
            end = max(end, FLASHLIGHT_HEAD_X)
        return end - self.length, end

    def switch_position(self) -> tuple[float, float, float]:
        """Centre (m, tool frame) of the released switch button's top face."""
        x = SWITCH_RADIAL  # 35 mm or more short of the head (FLASHLIGHT_HEAD_X)
        # proud of its housing by travel + 1 mm
        top = self.radius + SWITCH_BOSS + self.switch_travel + 0.001
        return (x, top * math.sin(SWITCH_ANGLE), top * math.cos(SWITCH_ANGLE))

    def build(self, body: Any) -> None:
        r, half = self.radius, self.length / 2
        x0, x1 = self.grip_span()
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
            self._add_switch(body)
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

    def _add_switch(self, body: Any) -> None:
        """The push switch: a button body on a slide along -n (into the tube), n the outward
        normal at ``SWITCH_ANGLE``, in a housing (a cylinder along n, part of the tube, from
        half the radius in to ``SWITCH_BOSS`` out); collisions with the tube are filtered
        (parent and child)."""
        normal = (0.0, math.sin(SWITCH_ANGLE), math.cos(SWITCH_ANGLE))
        half_height = 0.002  # (m)
        top = self.switch_position()
        if SWITCH_BOSS > 0:
            inner, outer = 0.5 * self.radius, self.radius + SWITCH_BOSS
            self._geom(
                body,
                "tool/switch_boss",
                _CYL,
                (SWITCH_BOSS_RADIUS, 0.0),
                fromto=(top[0], inner * normal[1], inner * normal[2])
                + (top[0], outer * normal[1], outer * normal[2]),
            )
        centre = [top[0], *(t - half_height * n for t, n in zip(top[1:], normal[1:], strict=True))]
        tilt = (math.cos(-SWITCH_ANGLE / 2), math.sin(-SWITCH_ANGLE / 2), 0.0, 0.0)  # about x
        button = body.add_body(name="tool/switch_button", pos=centre, quat=list(tilt))
        add_sprung_slide(
            button,
            "tool/switch_slide",
            [0.0, 0.0, -1.0],  # the button's frame: z along the outward normal
            self.switch_travel,
            self.switch_force,
            damping=0.2,
            min_armature=SWITCH_ARMATURE,
        )
        self._geom(
            button,
            "tool/switch",
            _BOX,
            (min(0.005, self.radius), min(0.004, 0.8 * self.radius), half_height),
            density=1200.0,  # a rubber-capped button
            rgba=(0.15, 0.15, 0.15, 1.0),
        )
