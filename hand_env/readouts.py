"""Named physics readouts of a ToolGrasp world (the dm_control ``Physics`` role).

All positions are in metres. "Wrist frame": the frame of the hand's mocap body ``rh_wrist``
(x radial, y distal, z palmar). "Palm frame": the frame of the palm's grasp site
``rh_grasp_site`` (same axes, origin on the palm's palmar face).
"""

from __future__ import annotations

import mujoco
import numpy as np

from hand_env.hand import FINGERS
from hand_env.scene import ToolWorld
from hand_env.tools.base import ToolType
from hand_env.tools.clamp import CLAMP_MAX_OPEN
from hand_env.tools.gun import Gun

__all__ = ["Readouts", "rotation_angle"]

N_CONTACT_GROUPS = len(FINGERS) + 1  # five fingers, then the palm


def rotation_angle(quat: np.ndarray) -> float:
    """Angle (rad) of the rotation a unit quaternion ``[w, x, y, z]`` represents."""
    return float(2.0 * np.arctan2(np.linalg.norm(quat[1:]), abs(quat[0])))


class Readouts:
    """Readouts of one world; ids are looked up once."""

    def __init__(self, world: ToolWorld) -> None:
        self.world = world
        hand = world.hand
        self._tips = hand.fingertip_site_ids
        self._site = hand.grasp_site_id
        self._wrist = hand.wrist_body_id
        self._touch = hand.touch_sensor_adr
        self._qpos = hand.qpos_adr
        self._qvel = hand.dof_adr
        # (ngeom,) contact group of each geom: 0-4 fingers, 5 palm, -1 not the hand
        owner = hand.body_finger
        self._geom_group = owner[world.model.geom_bodyid]
        is_tool = np.zeros(world.model.ngeom, dtype=bool)
        is_tool[world.tool_geoms] = True
        self._geom_is_tool = is_tool
        self._quat = np.zeros(4)

    @property
    def data(self) -> mujoco.MjData:
        return self.world.data

    def joint_positions(self) -> np.ndarray:
        """(21,) finger joint angles (rad)."""
        return self.data.qpos[self._qpos]

    def joint_velocities(self) -> np.ndarray:
        """(21,) finger joint velocities (rad/s)."""
        return self.data.qvel[self._qvel]

    def fingertip_positions(self) -> np.ndarray:
        """(5, 3) fingertip site positions (m, wrist frame), thumb first."""
        d = self.data
        rot = d.xmat[self._wrist].reshape(3, 3)
        return (d.site_xpos[self._tips] - d.xpos[self._wrist]) @ rot

    def tool_pose_in_palm(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame origin (m) and orientation (unit quaternion w, x, y, z) in the palm
        frame."""
        d = self.data
        rot = d.site_xmat[self._site].reshape(3, 3)
        body = self.world.tool_body
        pos = rot.T @ (d.xpos[body] - d.site_xpos[self._site])
        rel = rot.T @ d.xmat[body].reshape(3, 3)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rel.reshape(-1))
        return pos, quat

    def touch(self) -> np.ndarray:
        """(6,) normal force (N) on the distal phalanges (thumb first) and on the palm."""
        return self.data.sensordata[self._touch]

    def contacts_per_finger(self) -> np.ndarray:
        """(6,) number of contacts between the tool and each finger (thumb first), then the
        palm."""
        d = self.data
        counts = np.zeros(N_CONTACT_GROUPS, dtype=np.int64)
        if d.ncon == 0:
            return counts
        geoms = d.contact.geom  # (ncon, 2)
        tool = self._geom_is_tool[geoms]
        group = self._geom_group[geoms]
        mask0 = tool[:, 1] & (group[:, 0] >= 0)
        mask1 = tool[:, 0] & (group[:, 1] >= 0)
        groups = np.concatenate([group[mask0, 0], group[mask1, 1]])
        counts += np.bincount(groups, minlength=N_CONTACT_GROUPS)
        return counts

    def tool_state(self) -> float:
        """The tool's state now: 0 closed/released .. 1 open/pulled (0 without a joint)."""
        world = self.world
        if world.state_qpos < 0:
            return 0.0
        q = float(self.data.qpos[world.state_qpos])
        tool = world.tool
        if tool.tool_type == ToolType.CLAMP:
            return q / CLAMP_MAX_OPEN
        assert isinstance(tool, Gun)
        return q / tool.trigger_travel

    def tool_height(self) -> float:
        """World z of the tool frame origin (m)."""
        return float(self.data.xpos[self.world.tool_body, 2])
