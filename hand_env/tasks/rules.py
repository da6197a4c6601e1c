"""Episode rules that tasks compose: the support, the pulses, the pose check and the in-hand
reward terms.

Each component keeps its own per-episode state; a task calls ``begin`` at the episode's start
and its other methods at each step, in the order the task's docstring gives.
"""

from __future__ import annotations

import math

import numpy as np

from hand_env.sim.arena import SUPPORT_TIMECONST
from hand_env.sim.readouts import Readouts, quat_angle_between
from hand_env.sim.scene import ToolWorld
from hand_env.tasks.base import RewardTerms
from hand_env.tasks.config import EnvConfig
from hand_env.tasks.schedule import PERTURB_DIRECTIONS, PhaseSchedule, control_steps

__all__ = ["PalmPose", "Pulses", "Support", "in_hand_terms"]

_IDENTITY_POSE = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)


class Support:
    """The support the tool hangs on while the fingers close: welded to it until the moment of
    release (``schedule.reference_step``), softening over the ``yield_time`` (s) before it (its
    weld's time constant growing geometrically to 10 x its own)."""

    def __init__(self, schedule: PhaseSchedule, yield_time: float, dt: float) -> None:
        release = schedule.reference_step
        n = min(control_steps(yield_time, dt), release) if yield_time else 0
        self.release_step = release
        # the weld's time constant per control step (s); 0: unchanged
        self.timeconst = [0.0] * schedule.length
        for k in range(n):
            self.timeconst[release - n + k] = SUPPORT_TIMECONST * 10.0 ** ((k + 1) / n)

    @staticmethod
    def begin(world: ToolWorld) -> None:
        """Undo a previous episode's yield (the world is reset, the support active)."""
        world.model.eq_solref[world.support_eq, 0] = SUPPORT_TIMECONST

    def before_step(self, world: ToolWorld, step: int) -> None:
        if step == self.release_step:
            world.data.eq_active[world.support_eq] = 0
            world.model.eq_solref[world.support_eq, 0] = SUPPORT_TIMECONST
        elif self.timeconst[step]:
            world.model.eq_solref[world.support_eq, 0] = self.timeconst[step]


class Pulses:
    """Six pushes of the tool's centre of mass along +x, -x, +y, -y, +z, -z of the palm frame,
    each as large as the tool's weight times ``scale``, one per pulse of the perturb phase;
    cleared when the operate phase begins."""

    def __init__(self, schedule: PhaseSchedule, scale: float) -> None:
        self.index = [schedule.pulse_index(t) for t in range(schedule.length)]  # -1: none
        self.operate_start = schedule.operate_start
        self.scale = scale
        self.force = 0.0  # (N) this episode's

    def begin(self, world: ToolWorld) -> None:
        weight = world.tool_mass * float(np.linalg.norm(world.model.opt.gravity))  # (N)
        self.force = weight * self.scale

    def before_step(self, world: ToolWorld, step: int) -> None:
        d, pulse = world.data, self.index[step]
        if pulse >= 0:
            rot = d.site_xmat[world.hand.grasp_site_id].reshape(3, 3)
            d.xfrc_applied[world.tool_body, :3] = (rot @ PERTURB_DIRECTIONS[pulse]) * self.force
        elif step == self.operate_start:
            d.xfrc_applied[world.tool_body] = 0.0


class PalmPose:
    """The tool's pose relative to the palm against a reference taken once per episode
    (:meth:`capture`), within ``position_tolerance`` (m) and ``rotation_tolerance`` (rad)."""

    def __init__(self, position_tolerance: float, rotation_tolerance: float) -> None:
        self.position_tolerance = position_tolerance
        self.rotation_tolerance = rotation_tolerance
        self.reference = list(_IDENTITY_POSE)  # [x, y, z, qw, qx, qy, qz] (m, palm frame)

    def begin(self) -> None:
        self.reference = list(_IDENTITY_POSE)

    def capture(self, readouts: Readouts) -> None:
        self.reference = readouts.tool_pose_list()

    def measure(self, pose: list[float]) -> tuple[float, float]:
        """Displacement (m) and rotation (rad) of ``pose`` (palm frame) from the reference."""
        ref = self.reference
        return math.dist(pose[:3], ref[:3]), quat_angle_between(pose[3:], ref[3:])

    def within(self, displacement: float, rotation: float) -> bool:
        return not (displacement > self.position_tolerance or rotation > self.rotation_tolerance)

    def keep(self, displacement: float, rotation: float) -> float:
        """How well the pose is kept: 1 unmoved, falling linearly to 0 at either tolerance."""
        return max(0.0, 1.0 - displacement / self.position_tolerance) * max(
            0.0, 1.0 - rotation / self.rotation_tolerance
        )


def in_hand_terms(
    config: EnvConfig,
    pose: PalmPose,
    checked: bool,
    contacts: np.ndarray,
    displacement: float,
    rotation: float,
    success: bool,
    dropped: bool,
) -> RewardTerms:
    """The terms the in-hand tasks share: success; and, when dense, contact, stability (once
    ``checked``, after the close phase) and the drop penalty."""
    c = config
    terms = RewardTerms()
    terms.success = c.success_reward_weight if success else 0.0
    if c.reward_type == "sparse":
        return terms
    terms.contact = c.contact_reward_weight * float(np.count_nonzero(contacts[:5])) / 5.0
    if checked:
        terms.stability = c.stability_reward_weight * pose.keep(displacement, rotation)
    if dropped:
        terms.drop = -c.drop_penalty_weight
    return terms
