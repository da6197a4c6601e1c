"""The ToolGrasp hand: where its MJCF lives and the names of its parts.

The hand is a right, human-sized (190 mm) anthropomorphic hand (``assets/hand/hand.xml``).
Its wrist body ``rh_wrist`` is a mocap body: the 6-DoF mount is kinematic, moved by writing
``data.mocap_pos`` / ``data.mocap_quat``. All positions that ToolGrasp reports "in the wrist
frame" are expressed in that body's frame: x radial (toward the thumb), y distal (toward the
fingertips), z palmar (out of the palm).

Only this module and :mod:`hand_env.sim.arena` know where files are; everything else takes a
compiled ``mujoco.MjModel``.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np

__all__ = [
    "FINGER_JOINTS",
    "FINGERS",
    "GRASP_SITE",
    "WRIST_BODY",
    "HAND_XML",
    "SCENE_XML",
    "FLAT_POSTURE_DEG",
    "OPEN_POSTURE_DEG",
    "RELAXED_POSTURE_DEG",
    "HandError",
    "HandIndex",
    "assets_dir",
    "load_hand_model",
]

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
"""Finger names, thumb first: the order of every per-finger array in ToolGrasp."""

PREFIX = "rh_"
WRIST_BODY = "rh_wrist"
GRASP_SITE = "rh_grasp_site"
PALM_TOUCH_SENSOR = "rh_touch_palm"

FINGER_JOINTS: dict[str, tuple[str, ...]] = {
    "thumb": ("cmc_abd", "cmc_flex", "mcp_abd", "mcp", "ip"),
    "index": ("abd", "mcp", "pip", "dip"),
    "middle": ("abd", "mcp", "pip", "dip"),
    "ring": ("abd", "mcp", "pip", "dip"),
    "little": ("abd", "mcp", "pip", "dip"),
}
"""Joint suffixes per finger, proximal to distal (full name: ``rh_<finger>_<suffix>``)."""


OPEN_POSTURE_DEG: dict[str, float] = {
    "thumb_cmc_abd": 65.0,
    "thumb_cmc_flex": -20.0,
    "thumb_mcp": -10.0,
    "thumb_ip": -15.0,
    "index_mcp": -10.0,
    "middle_mcp": -10.0,
    "ring_mcp": -10.0,
    "little_mcp": -10.0,
}
"""The open hand every episode starts from (deg; joints not named are at 0): the thumb turned
out of the palm, pointing palmar, the fingers straight and slightly extended, so that a tool
can be presented at the grasp site without touching the hand."""


FLAT_POSTURE_DEG: dict[str, float] = {**OPEN_POSTURE_DEG, "thumb_cmc_abd": -40.0}
"""The flat open hand of the table task's start (deg): the open posture with the thumb swung
into the palm's plane (radial abduction), so that the palm can come down onto a tool lying on
the table (the open posture's thumb reaches 11 cm palmar of the wrist, this one's 1 cm)."""


RELAXED_POSTURE_DEG: dict[str, float] = {
    "thumb_cmc_abd": 30.0,
    "thumb_cmc_flex": 5.0,
    "thumb_mcp": 20.0,
    "thumb_ip": 20.0,
    **{
        f"{f}_{j}": v for f in FINGERS[1:] for j, v in (("mcp", 30.0), ("pip", 40.0), ("dip", 25.0))
    },
}
"""A relaxed, half-closed hand (deg; joints not named at 0): the IK's default start and the
posture its null-space term pulls toward (typical grasp postures are near MCP 60, PIP 60,
DIP 40: Hume 1990; this is the open end of that)."""


class HandError(ValueError):
    """A model does not contain the ToolGrasp hand, or contains it incompletely."""


def assets_dir() -> Path:
    """The folder holding ``hand/hand.xml`` and ``hand/scene.xml``.

    Installed (wheel or editable) the assets are the package ``hand_env.assets``; run from a
    source checkout without installing, they are the repository's top-level ``assets/``.
    """
    candidates = []
    try:
        spec = importlib.util.find_spec("hand_env.assets")
    except ModuleNotFoundError:
        spec = None
    if spec is not None and spec.submodule_search_locations is not None:
        candidates += [Path(p) for p in spec.submodule_search_locations]
    candidates.append(Path(__file__).resolve().parents[2] / "assets")
    for path in candidates:
        if (path / "hand" / "hand.xml").is_file():
            return path
    raise FileNotFoundError(
        f"the hand model (hand/hand.xml) was not found in {[str(p) for p in candidates]}; "
        "reinstall toolgrasp (pip install .)"
    )


HAND_XML = "hand/hand.xml"
SCENE_XML = "hand/scene.xml"


def load_hand_model(scene: bool = False) -> mujoco.MjModel:
    """Compile the hand alone (``hand.xml``) or with floor, light and test object."""
    return mujoco.MjModel.from_xml_path(str(assets_dir() / (SCENE_XML if scene else HAND_XML)))


def _require_id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(model, obj, name)
    if index < 0:
        kind = str(obj).split(".")[-1].removeprefix("mjOBJ_").lower()
        raise HandError(
            f"the model has no {kind} named {name!r}: expected a model containing the "
            f"ToolGrasp hand (assets/hand/hand.xml)"
        )
    return int(index)


@dataclass(frozen=True)
class HandIndex:
    """Ids of the hand's parts in a compiled model, looked up once.

    Works on any model that contains the hand (the hand alone, the scene, or a ToolGrasp
    world with a tool). Per-finger arrays are ordered as :data:`FINGERS`.
    """

    model: mujoco.MjModel

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        """The 21 finger joints, finger by finger (thumb first), proximal to distal."""
        return tuple(f"{PREFIX}{f}_{j}" for f in FINGERS for j in FINGER_JOINTS[f])

    @cached_property
    def joint_ids(self) -> np.ndarray:
        return np.array(
            [_require_id(self.model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.joint_names]
        )

    @cached_property
    def qpos_adr(self) -> np.ndarray:
        """qpos addresses of the finger joints (all hinges: one value each)."""
        return np.asarray(self.model.jnt_qposadr[self.joint_ids])

    @cached_property
    def dof_adr(self) -> np.ndarray:
        """qvel addresses of the finger joints."""
        return np.asarray(self.model.jnt_dofadr[self.joint_ids])

    @cached_property
    def joint_range(self) -> np.ndarray:
        """(21, 2) joint limits (rad)."""
        return np.array(self.model.jnt_range[self.joint_ids])

    @cached_property
    def finger_of_joint(self) -> np.ndarray:
        """(21,) index into FINGERS of each finger joint."""
        return np.array([i for i, f in enumerate(FINGERS) for _ in FINGER_JOINTS[f]])

    @cached_property
    def actuator_ids(self) -> np.ndarray:
        """The 21 finger actuators, in the order of :attr:`joint_names`."""
        return np.array(
            [
                _require_id(
                    self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{PREFIX}A_{n[len(PREFIX) :]}"
                )
                for n in self.joint_names
            ]
        )

    @cached_property
    def ctrl_range(self) -> np.ndarray:
        """(21, 2) actuator control ranges (rad: position targets)."""
        return np.array(self.model.actuator_ctrlrange[self.actuator_ids])

    @cached_property
    def open_posture(self) -> np.ndarray:
        """(21,) joint angles (rad) of :data:`OPEN_POSTURE_DEG`, in joint order."""
        return np.radians([OPEN_POSTURE_DEG.get(n[len(PREFIX) :], 0.0) for n in self.joint_names])

    @cached_property
    def flat_posture(self) -> np.ndarray:
        """(21,) joint angles (rad) of :data:`FLAT_POSTURE_DEG`, in joint order."""
        return np.radians([FLAT_POSTURE_DEG.get(n[len(PREFIX) :], 0.0) for n in self.joint_names])

    @cached_property
    def relaxed_posture(self) -> np.ndarray:
        """(21,) joint angles (rad) of :data:`RELAXED_POSTURE_DEG`, in joint order."""
        return np.radians(
            [RELAXED_POSTURE_DEG.get(n[len(PREFIX) :], 0.0) for n in self.joint_names]
        )

    @cached_property
    def fingertip_site_ids(self) -> np.ndarray:
        """(5,) fingertip sites (the IK targets), thumb first."""
        return np.array(
            [_require_id(self.model, mujoco.mjtObj.mjOBJ_SITE, f"{PREFIX}{f}_tip") for f in FINGERS]
        )

    @cached_property
    def grasp_site_id(self) -> int:
        return _require_id(self.model, mujoco.mjtObj.mjOBJ_SITE, GRASP_SITE)

    @cached_property
    def grasp_site_position(self) -> np.ndarray:
        """(3,) the palm's grasp site in the wrist frame (m): the site is the wrist body's."""
        return np.array(self.model.site_pos[self.grasp_site_id])

    @cached_property
    def wrist_body_id(self) -> int:
        return _require_id(self.model, mujoco.mjtObj.mjOBJ_BODY, WRIST_BODY)

    @cached_property
    def wrist_mocap_id(self) -> int:
        mocap = int(self.model.body_mocapid[self.wrist_body_id])
        if mocap < 0:
            raise HandError(f"body {WRIST_BODY!r} is not a mocap body")
        return mocap

    @cached_property
    def touch_sensor_adr(self) -> np.ndarray:
        """(6,) sensordata addresses: the five distal phalanges (thumb first), then the palm."""
        names = [f"{PREFIX}touch_{f}" for f in FINGERS] + [PALM_TOUCH_SENSOR]
        ids = [_require_id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, n) for n in names]
        return np.asarray(self.model.sensor_adr[ids])
