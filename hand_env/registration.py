"""Gymnasium registration of the ToolGrasp environments."""

from __future__ import annotations

__all__ = ["register_envs"]


def register_envs() -> None:
    """Register ``ToolGrasp-v0`` (idempotent)."""
