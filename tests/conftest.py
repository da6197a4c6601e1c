"""Shared test set-up: headless rendering and small helpers."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
