"""Seeded, named tool sets: ``train``, ``test``, ``ood``, ``paper`` and ``space``.

Every kind has a sampling range per size parameter taken from real tools (DOMAIN.md section 4),
narrowed to what a 190 mm hand can hold across its palm: pistol grips 35-55 mm deep (real: 40-70
mm grip span), plates 25-50 mm wide. The *primary* size of each kind (the one that sets the
envelope radius) is split into ten equal bands: ``train`` draws from bands 0, 1, 3, 4, 5, 7, 8,
9 and ``test`` from the middle 60 % of the held-out bands 2 and 6, so every test tool has a
primary size at least 2 % of the range away from any train tool's, inside the train range.
``ood`` draws the primary size from outside the train range (below and above it, still inside
the ToolSpec bounds). Secondary sizes are drawn from their whole range in every split.

``paper`` is fixed: the paper's cylinder, square box and plate, and the clamp closed at 0.9 deg
with Table 1's sizes (X 8.3 mm, Y 14.7 mm) and open at 21 deg with Table 3's (14 mm x 14 mm).

``space`` draws from the whole tool space the API accepts: each class in turn, every field
uniform inside its ``BOUNDS`` (:func:`hand_env.tools.space.sample_tool`), far beyond what a hand
can hold. It is for checking that everything runs on any valid tool, not for measuring skill.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hand_env.tools.base import ToolSpec
from hand_env.tools.clamp import CLAMP_MAX_OPEN, Clamp
from hand_env.tools.gun import Gun
from hand_env.tools.shapes import Box, Cylinder, Plate
from hand_env.tools.stick import STICK_VARIANTS, Stick

__all__ = ["SPLITS", "SplitError", "tool_split"]

SPLITS = ("train", "test", "ood", "paper", "space")
_TRAIN_BANDS = (0, 1, 3, 4, 5, 7, 8, 9)
_TEST_BANDS = (2, 6)
_N_BANDS = 10
_DEFAULT_SIZES = {"train": 240, "test": 60, "ood": 60, "space": 120}


class SplitError(ValueError):
    """An unknown split name or a bad split size."""


CLAMP_SIZE_X = (0.006, 0.016)
"""(m) the clamps' handle-width range of the train and test splits."""
CLAMP_SIZE_Y = (0.008, 0.018)
"""(m) the clamps' handle-depth range in every split."""
PLATE_THICKNESS = (0.006, 0.016)
"""(m) the plates' thickness range in every split (the features do not measure it)."""


@dataclass(frozen=True)
class _Family:
    """How to sample one tool family: the primary size range and a constructor."""

    name: str
    primary: tuple[float, float]  # train range of the primary size (m)
    ood: tuple[tuple[float, float], tuple[float, float]]  # below and above the train range
    make: Callable[[float, np.random.Generator], ToolSpec]


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _stick(variant: str) -> Callable[[float, np.random.Generator], ToolSpec]:
    def make(radius: float, rng: np.random.Generator) -> ToolSpec:
        if variant == "hammer":
            length = _u(rng, 0.275, 0.335)
        elif variant == "screwdriver":
            length = _u(rng, 0.09, 0.12)
        elif variant == "flashlight":
            length = _u(rng, 0.12, 0.22)
        else:
            length = _u(rng, 0.11, 0.20)
        length = max(length, 4 * radius)
        return Stick(
            variant=variant,
            radius=radius,
            length=length,
            shaft_length=_u(rng, 0.06, 0.12),
            density=_u(rng, 500.0, 900.0),
            head_density=_u(rng, 2000.0, 3500.0) if variant == "hammer" else 7800.0,
        )

    return make


def _clamp(size_x: float, rng: np.random.Generator) -> ToolSpec:
    closed = rng.random() < 0.5
    open_angle = (
        _u(rng, 0.0, math.radians(3.0))
        if closed
        else _u(rng, math.radians(12.0), CLAMP_MAX_OPEN * 0.9)
    )
    return Clamp(
        size_x=size_x,
        size_y=_u(rng, *CLAMP_SIZE_Y),
        open_angle=open_angle,
        handle_length=_u(rng, 0.09, 0.14),
        jaw_length=_u(rng, 0.025, 0.05),
        hinge_friction=_u(rng, 0.01, 0.05),
        density=_u(rng, 1500.0, 3000.0),
    )


def _gun(depth: float, rng: np.random.Generator) -> ToolSpec:
    return Gun(
        grip_depth=depth,
        grip_width=_u(rng, 0.025, 0.035),
        grip_length=_u(rng, 0.09, 0.11),
        barrel_length=_u(rng, 0.10, 0.20),
        barrel_angle=math.radians(_u(rng, 100.0, 110.0)),
        trigger=0.0,
        trigger_travel=_u(rng, 0.005, 0.012),
        trigger_force=_u(rng, 2.0, 5.0),
        density=_u(rng, 400.0, 800.0),
    )


def _cylinder(radius: float, rng: np.random.Generator) -> ToolSpec:
    return Cylinder(radius=radius, length=_u(rng, 0.12, 0.20), density=_u(rng, 300.0, 1200.0))


def _box(side: float, rng: np.random.Generator) -> ToolSpec:
    return Box(side=side, length=_u(rng, 0.12, 0.20), density=_u(rng, 300.0, 1200.0))


def _plate(width: float, rng: np.random.Generator) -> ToolSpec:
    return Plate(
        width=width,
        thickness=_u(rng, *PLATE_THICKNESS),
        length=_u(rng, 0.12, 0.20),
        density=_u(rng, 300.0, 1200.0),
    )


_FAMILIES: tuple[_Family, ...] = (
    _Family("clamp", CLAMP_SIZE_X, ((0.004, 0.0055), (0.0165, 0.020)), _clamp),
    *(
        _Family(f"stick/{v}", (0.010, 0.022), ((0.005, 0.009), (0.023, 0.028)), _stick(v))
        for v in STICK_VARIANTS
    ),
    _Family("gun", (0.035, 0.055), ((0.028, 0.033), (0.057, 0.062)), _gun),
    _Family("cylinder", (0.010, 0.022), ((0.005, 0.009), (0.023, 0.028)), _cylinder),
    _Family("box", (0.018, 0.034), ((0.010, 0.016), (0.036, 0.044)), _box),
    _Family("plate", (0.025, 0.050), ((0.015, 0.022), (0.052, 0.060)), _plate),
)


def _primary(split: str, family: _Family, rng: np.random.Generator) -> float:
    lo, hi = family.primary
    if split == "ood":
        band = family.ood[int(rng.integers(2))]
        return _u(rng, *band)
    width = (hi - lo) / _N_BANDS
    if split == "train":
        b = _TRAIN_BANDS[int(rng.integers(len(_TRAIN_BANDS)))]
        return _u(rng, lo + b * width, lo + (b + 1) * width)
    # test: the middle 60 % of a held-out band, at least 2 % of the range from any train size
    b = _TEST_BANDS[int(rng.integers(len(_TEST_BANDS)))]
    return _u(rng, lo + (b + 0.2) * width, lo + (b + 0.8) * width)


def paper_tools() -> list[ToolSpec]:
    """The paper's five scenarios (section 4.2): cylinder, square box, plate, closed and open
    clamp. The simple shapes' sizes are not given in the paper; ours are mid-range."""
    return [
        Cylinder(radius=0.016, length=0.16),
        Box(side=0.028, length=0.16),
        Plate(width=0.045, thickness=0.010, length=0.16),
        Clamp(size_x=0.0083, size_y=0.0147, open_angle=math.radians(0.9)),
        Clamp(size_x=0.014, size_y=0.014, open_angle=math.radians(21.0)),
    ]


def tool_split(name: str, n: int | None = None, seed: int = 0) -> list[ToolSpec]:
    """A seeded list of tools.

    Args:
        name: one of ``SPLITS``.
        n: how many tools (default 240 train, 60 test, 60 ood, 120 space; ``paper`` has 5
            and takes ``n`` <= 5 to truncate). Families (in ``space``, classes) are cycled so
            every kind appears evenly.
        seed: the same (name, n, seed) always gives the same tools.
    """
    if name not in SPLITS:
        raise SplitError(f"unknown split {name!r}: expected one of {SPLITS}")
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise SplitError(f"split size n = {n!r} must be a positive integer or None")
    if name == "paper":
        paper = paper_tools()
        return paper if n is None else paper[:n]
    count = _DEFAULT_SIZES[name] if n is None else n
    # independent streams per split so that train and test never share a draw
    rng = np.random.default_rng([seed, SPLITS.index(name)])
    if name == "space":
        from hand_env.tools.space import sample_tool

        classes = (Clamp, Stick, Gun, Cylinder, Box, Plate)
        return [sample_tool(classes[i % len(classes)], rng) for i in range(count)]
    tools: list[ToolSpec] = []
    for i in range(count):
        family = _FAMILIES[i % len(_FAMILIES)]
        tools.append(family.make(_primary(name, family, rng), rng))
    return tools
