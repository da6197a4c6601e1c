"""Named physics readouts of a ToolGrasp world (the dm_control ``Physics`` role).

Every readout is a MuJoCo sensor of the world (see :mod:`hand_env.sim.arena`),
computed by the simulator itself in its position and velocity stages; the env keeps them
current after each control step. All positions are in metres. "Wrist frame": the frame of the
hand's mocap body ``rh_wrist`` (x radial, y distal, z palmar). "Palm frame": the frame of the
palm's grasp site ``rh_grasp_site`` (same axes, origin on the palm's palmar face).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from hand_env.sim.hand import FINGERS
from hand_env.sim.scene import ToolWorld
from hand_env.tools.base import ToolType
from hand_env.tools.clamp import CLAMP_MAX_OPEN
from hand_env.tools.gun import Gun
from hand_env.tools.stick import Stick

__all__ = ["N_CONTACT_GROUPS", "Readouts", "quat_angle_between", "quat_to_matrix"]

N_CONTACT_GROUPS = len(FINGERS) + 1  # five fingers, then the palm


def quat_angle_between(q1: Sequence[float], q2: Sequence[float]) -> float:
    """Angle (rad) of the rotation taking unit quaternion ``q1`` to ``q2`` (w, x, y, z):
    ``2 acos |q1 . q2|``, in plain floats (this runs every control step)."""
    dot = abs(q1[0] * q2[0] + q1[1] * q2[1] + q1[2] * q2[2] + q1[3] * q2[3])
    return 2.0 * math.acos(min(1.0, dot))


def quat_to_matrix(quat: Sequence[float] | np.ndarray) -> np.ndarray:
    """(3, 3) the rotation matrix of quaternion ``quat`` (w, x, y, z; normalized here: an
    observation's float32 quaternion is a little off unit length)."""
    q = np.asarray(quat, dtype=np.float64)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q / np.linalg.norm(q))
    return mat.reshape(3, 3)


def _contiguous_runs(index: np.ndarray) -> tuple[tuple[slice, slice], ...]:
    """``index`` (a gather's indices) as (destination slice, source slice) pairs, one per run
    of consecutive indices: ``out[dst] = src[s]`` over the pairs equals ``out[:] = src[index]``."""
    breaks = [0, *(np.flatnonzero(np.diff(index) != 1) + 1).tolist(), len(index)]
    return tuple(
        (slice(a, b), slice(int(index[a]), int(index[b - 1]) + 1))
        for a, b in zip(breaks[:-1], breaks[1:], strict=True)
        if b > a
    )


class Readouts:
    """Readouts of one world; sensor addresses are looked up once. ``extra_sensed``: the
    sensor groups an observation reads after the touch sensors (a task's
    :attr:`~hand_env.sim.observation.ObservationLayout.extra_sensed` names)."""

    def __init__(self, world: ToolWorld, extra_sensed: Sequence[str] = ()) -> None:
        self.world = world
        adr = world.sensor_adr
        self.qpos = adr["qpos"]
        self.qvel = adr["qvel"]
        self.tips = adr["tip"]
        self.tool_pos = adr["tool_pos"]
        self.tool_quat = adr["tool_quat"]
        self.contact = adr["contact"]
        touch = world.hand.touch_sensor_adr
        self.touch_slice = slice(int(touch[0]), int(touch[-1]) + 1)
        self.state_adr = adr["tool_state"].start if "tool_state" in adr else -1
        self.observation_index = np.concatenate(
            [
                np.arange(adr[g].start, adr[g].stop)
                for g in ("qpos", "qvel", "tip", "tool_pos", "tool_quat")
            ]
            + [np.arange(self.touch_slice.start, self.touch_slice.stop)]
            + [np.arange(adr[g].start, adr[g].stop) for g in extra_sensed]
        )
        """sensordata indices of the env observation's sensed slices, in order."""
        self.observation_runs = _contiguous_runs(self.observation_index)
        """:attr:`observation_index` as ``(slice into the observation, slice of sensordata)``
        pairs, one per contiguous run (slice copies cost less than a gather)."""
        self.tool_table_pos = adr.get("tool_table_pos", slice(0, 0))
        """Table worlds: the tool frame's origin in the table frame (m; world axes, origin at
        the table top's centre)."""
        self.part_names: tuple[str, ...] = tuple(world.tool.part_geoms())
        """The tool's gated parts, the rows of :meth:`part_contacts`."""
        self.parts = adr.get("part", slice(0, 0))
        self.state_scale = 0.0
        self.refresh()

    def refresh(self) -> None:
        """Update what depends on the loaded tool (call after ``world.load_tool``)."""
        tool = self.world.tool
        if tool.tool_type == ToolType.CLAMP:
            self.state_scale = 1.0 / CLAMP_MAX_OPEN
        elif isinstance(tool, Gun):
            self.state_scale = 1.0 / tool.trigger_travel
        elif isinstance(tool, Stick) and tool.variant == "flashlight":
            self.state_scale = 1.0 / tool.switch_travel
        else:
            self.state_scale = 0.0

    @property
    def data(self) -> mujoco.MjData:
        return self.world.data

    def joint_positions(self) -> np.ndarray:
        """(21,) finger joint angles (rad), in ``HandIndex.joint_names`` order."""
        return self.data.sensordata[self.qpos]

    def joint_velocities(self) -> np.ndarray:
        """(21,) finger joint velocities (rad/s)."""
        return self.data.sensordata[self.qvel]

    def fingertip_positions(self) -> np.ndarray:
        """(5, 3) fingertip site positions (m, wrist frame), thumb first."""
        return self.data.sensordata[self.tips].reshape(len(FINGERS), 3)

    def tool_pose_in_palm(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame origin (m) and orientation (unit quaternion w, x, y, z) in the palm
        frame."""
        s = self.data.sensordata
        return s[self.tool_pos], s[self.tool_quat]

    def tool_pose_list(self) -> list[float]:
        """``[x, y, z, qw, qx, qy, qz]`` of :meth:`tool_pose_in_palm` as Python floats."""
        return self.data.sensordata[self.tool_pos.start : self.tool_quat.stop].tolist()

    def tool_height(self) -> float:
        """Table worlds: (m) the tool frame's origin above the table top."""
        return float(self.data.sensordata[self.tool_table_pos.start + 2])

    def touch(self) -> np.ndarray:
        """(6,) normal force (N) on the distal phalanges (thumb first) and on the palm."""
        return self.data.sensordata[self.touch_slice]

    def contacts_per_finger(self) -> np.ndarray:
        """(6,) number of contacts between the tool and each finger (thumb first), then the
        palm."""
        return self.data.sensordata[self.contact].astype(np.int64)

    def part_contacts(self) -> np.ndarray:
        """(parts, 6) number of contacts between each gated part of the tool
        (:attr:`part_names`) and each finger (thumb first), then the palm."""
        return self.data.sensordata[self.parts].reshape(-1, N_CONTACT_GROUPS).astype(np.int64)

    def tool_state(self) -> float:
        """The tool's state now: 0 closed/released .. 1 open/pulled/pressed (0 without a joint),
        clipped to [0, 1]: a trigger pressed into its stop, or jaws pressed shut, overshoots
        the soft joint limit a little but is at the end of its travel."""
        if self.state_adr < 0:
            return 0.0
        state = float(self.data.sensordata[self.state_adr]) * self.state_scale
        return min(max(state, 0.0), 1.0)
