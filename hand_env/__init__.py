"""ToolGrasp: a MuJoCo dexterous hand grasping and operating procedural tools."""

from __future__ import annotations

from hand_env.env import ToolGraspEnv
from hand_env.registration import register_envs
from hand_env.sim.diagnostics import PhysicsWarning
from hand_env.tools import (
    Box,
    Clamp,
    Cylinder,
    Gun,
    Plate,
    Stick,
    ToolFeatures,
    ToolSpec,
    ToolSpecError,
    ToolType,
    tool_split,
)

__all__ = [
    "Box",
    "Clamp",
    "Cylinder",
    "Gun",
    "PhysicsWarning",
    "Plate",
    "Stick",
    "ToolFeatures",
    "ToolSpec",
    "ToolSpecError",
    "ToolGraspEnv",
    "ToolType",
    "tool_split",
]

register_envs()
