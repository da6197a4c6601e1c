"""Pictures of a ToolGrasp world: offscreen RGB frames and the passive interactive viewer."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from hand_env.sim.arena import CAMERA
from hand_env.sim.scene import ToolWorld

__all__ = ["WorldRenderer"]


class WorldRenderer:
    """One offscreen renderer per world topology (a world's model changes with its topology)
    and one passive viewer, reopened when the world changes."""

    def __init__(self, width: int, height: int) -> None:
        self.width, self.height = width, height  # (px)
        self._renderers: dict[str, mujoco.Renderer] = {}
        self._viewer: Any = None
        self._viewer_model: mujoco.MjModel | None = None

    def rgb(self, world: ToolWorld) -> np.ndarray:
        """(height, width, 3) uint8 frame from the ``closeup`` camera."""
        renderer = self._renderers.get(world.topology)
        if renderer is None or renderer.model is not world.model:
            try:
                renderer = mujoco.Renderer(world.model, self.height, self.width)
            except Exception as err:  # mujoco.FatalError and GL errors
                raise RuntimeError(
                    f"could not create an OpenGL context for rendering ({err}); on a machine "
                    "without a display set MUJOCO_GL=egl (or osmesa) before importing mujoco"
                ) from err
            self._renderers[world.topology] = renderer
        renderer.update_scene(world.data, camera=CAMERA)
        return renderer.render()

    def show(self, world: ToolWorld) -> None:
        """Sync the passive viewer with ``world`` (opened on first use)."""
        from mujoco import viewer

        if self._viewer is not None and self._viewer_model is not world.model:
            self._viewer.close()
            self._viewer = None
        if self._viewer is None:
            self._viewer = viewer.launch_passive(world.model, world.data)
            self._viewer_model = world.model
        self._viewer.sync()

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
