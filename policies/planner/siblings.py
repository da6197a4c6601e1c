"""Feature siblings: tools the network's three features cannot tell apart.

A plan for a tool must grasp every tool of its features, since the network sees only those:
the planner scores each plan on the tool and its siblings (:func:`feature_siblings`) and
lays the template out on whichever sits nearest the palm, so that the knowledge base is a
function of the features, which the network can learn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hand_env.tools.base import ToolSpec, ToolSpecError, ToolType
from hand_env.tools.clamp import Clamp
from hand_env.tools.shapes import Box, Cylinder, Plate
from hand_env.tools.splits import CLAMP_SIZE_X, CLAMP_SIZE_Y, PLATE_THICKNESS

__all__ = ["CLOSED_CLAMP_STATE", "FeatureSiblings", "feature_siblings"]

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
