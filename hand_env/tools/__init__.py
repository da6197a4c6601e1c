"""Procedural, parametric tools (see :mod:`hand_env.tools.base` for the frame conventions)."""

from __future__ import annotations

from typing import Any

from hand_env.tools.base import ToolFeatures, ToolSpec, ToolSpecError, ToolType, compiled_tool
from hand_env.tools.clamp import CLAMP_MAX_OPEN, Clamp
from hand_env.tools.gun import Gun
from hand_env.tools.shapes import Box, Cylinder, Plate
from hand_env.tools.splits import SPLITS, SplitError, paper_tools, tool_split
from hand_env.tools.stick import STICK_VARIANTS, Stick

__all__ = [
    "CLAMP_MAX_OPEN",
    "KINDS",
    "SPLITS",
    "STICK_VARIANTS",
    "Box",
    "Clamp",
    "Cylinder",
    "Gun",
    "Plate",
    "SplitError",
    "Stick",
    "ToolFeatures",
    "ToolSpec",
    "ToolSpecError",
    "ToolType",
    "compiled_tool",
    "from_dict",
    "paper_tools",
    "tool_split",
]

KINDS: dict[str, type[ToolSpec]] = {
    cls.kind: cls for cls in (Clamp, Stick, Gun, Cylinder, Box, Plate)
}
"""Tool classes by their ``kind`` name."""


def from_dict(values: dict[str, Any]) -> ToolSpec:
    """Rebuild a tool from :meth:`ToolSpec.to_dict` output."""
    values = dict(values)
    kind = values.pop("kind", None)
    if kind not in KINDS:
        raise ToolSpecError(f"unknown tool kind {kind!r}: expected one of {tuple(KINDS)}")
    return KINDS[kind](**values)
