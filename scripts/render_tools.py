"""Render each tool kind in the hand, tiled into one PNG.

MUJOCO_GL=egl python scripts/render_tools.py --out docs/tools.png
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from hand_env.sim.arena import CAMERA
from hand_env.sim.scene import WorldCache
from hand_env.tools import Box, Clamp, Cylinder, Gun, Plate, Stick, ToolSpec

SHOWCASE: tuple[tuple[str, ToolSpec], ...] = (
    ("clamp (open 21 deg)", Clamp(size_x=0.014, size_y=0.014, open_angle=np.radians(21.0))),
    ("stick / handle", Stick(variant="handle", radius=0.016, length=0.14)),
    ("stick / flashlight", Stick(variant="flashlight", radius=0.013, length=0.16)),
    ("stick / screwdriver", Stick(variant="screwdriver", radius=0.015, length=0.10)),
    ("stick / hammer", Stick(variant="hammer", radius=0.014, length=0.30)),
    ("gun", Gun()),
    ("cylinder", Cylinder(radius=0.02, length=0.14)),
    ("box", Box(side=0.03, length=0.14)),
    ("plate", Plate(width=0.05, thickness=0.01, length=0.14)),
)


def render_showcase(width: int, height: int) -> np.ndarray:
    """One image per showcase tool, tiled 3 x 3 (uint8 RGB)."""
    worlds = WorldCache()
    tiles = []
    for _, tool in SHOWCASE:
        world = worlds.get(tool)
        mujoco.mj_resetData(world.model, world.data)
        world.present_tool()
        mujoco.mj_forward(world.model, world.data)
        with mujoco.Renderer(world.model, height, width) as renderer:
            renderer.update_scene(world.data, camera=CAMERA)
            tiles.append(renderer.render().copy())
    rows = [np.concatenate(tiles[i : i + 3], axis=1) for i in range(0, len(tiles), 3)]
    return np.concatenate(rows, axis=0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/tools.png"), help="PNG path")
    parser.add_argument("--width", type=int, default=320, help="tile width (px)")
    parser.add_argument("--height", type=int, default=240, help="tile height (px)")
    args = parser.parse_args(argv)
    if args.width < 16 or args.height < 16:
        parser.error(f"tile size {args.width}x{args.height} is too small: at least 16x16")
    from PIL import Image

    image = render_showcase(args.width, args.height)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp.png")
    Image.fromarray(image).save(tmp)
    tmp.replace(args.out)
    print(f"wrote {args.out} ({image.shape[1]}x{image.shape[0]}, {len(SHOWCASE)} tools)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
