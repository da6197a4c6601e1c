"""The hold task (``task="hold"``, ``ToolGraspHold-v0``): grasp, hold through release and six
pulses, then operate clamps and guns to their default targets.

The pose the tool has relative to the palm at the moment of release is the reference: through
release and perturb the tool must stay within ``position_tolerance`` and
``rotation_tolerance`` of it. A tool farther than ``drop_distance`` from the palm's grasp site
has dropped, which ends the episode. The support lets go at once, at release (the use task's
yields over the close phase's end: ``support_yield_time``). In the operate phase a clamp must
be at its target opening (within ``clamp_tolerance``) and a trigger at its target travel
(within ``trigger_tolerance``); the default targets are a clamp squeezed shut and a trigger
pulled fully.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from hand_env.sim.readouts import Readouts
from hand_env.sim.scene import ToolWorld
from hand_env.tasks.base import StepOutcome, Task
from hand_env.tasks.commands import is_operable
from hand_env.tasks.config import HoldConfig, UseConfig
from hand_env.tasks.rules import PalmPose, Pulses, Support, in_hand_terms
from hand_env.tasks.schedule import EpisodePhase, Phase, PhaseSchedule, Schedule
from hand_env.tools.base import ToolSpec, ToolType
from hand_env.tools.clamp import CLAMP_MAX_OPEN

__all__ = ["HoldTask", "InHandEpisode", "default_target_state", "is_operable"]


def default_target_state(tool: ToolSpec) -> float:
    """The operation's default target: clamps squeezed shut (0), triggers pulled fully (1)."""
    return 1.0 if tool.kind == "gun" else 0.0


class InHandEpisode(Task):
    """What the in-hand tasks (hold, use) share: the phase schedule (close, release, perturb,
    operate), the tool presented at the palm on its support, the support's release, the
    pulses, and the pose at release checked through ``pose_checked`` (a drop beyond
    ``drop_distance`` ends the episode)."""

    config: HoldConfig
    pose_checked: tuple[Phase, ...] = (Phase.RELEASE, Phase.PERTURB)
    """The phases through which the tool must keep its pose at release."""
    own_yield_time = 0.0
    """(s) the task's ``support_yield_time`` when the config's is None."""

    def __init__(self, config: HoldConfig | UseConfig, dt: float) -> None:
        super().__init__(config, dt)
        c = self.config
        yield_time = self.own_yield_time if c.support_yield_time is None else c.support_yield_time
        self.support = Support(self.schedule, yield_time, dt)
        self.pulses = Pulses(self.schedule, c.perturb_scale)
        self.pose = PalmPose(c.position_tolerance, c.rotation_tolerance)
        self._checked = [phase in self.pose_checked for phase in self.phases]
        self._held = True
        self._dropped = False

    def _make_schedule(self) -> PhaseSchedule:
        return Schedule.from_config(self.config, self.dt)

    def initialize_episode(
        self, world: ToolWorld, readouts: Readouts, target_state: float, rng: np.random.Generator
    ) -> StepOutcome:
        c = self.config
        offset = rng.uniform(-c.position_noise, c.position_noise, 3)
        axis = rng.normal(size=3)
        norm = float(np.linalg.norm(axis))
        axis *= rng.uniform(0.0, c.rotation_noise) / max(norm, 1e-12)
        world.present_tool(c.clearance, offset, axis)
        self.support.begin(world)
        mujoco.mj_forward(world.model, world.data)
        self.pose.begin()
        self.pulses.begin(world)
        self._held = True
        self._dropped = False
        return self._begin(world, readouts, target_state)

    def _begin(self, world: ToolWorld, readouts: Readouts, target_state: float) -> StepOutcome:
        raise NotImplementedError

    def before_step(self, world: ToolWorld, readouts: Readouts, step: int) -> None:
        if step == self.support.release_step:
            self.pose.capture(readouts)  # the moment of release: the reference pose
        self.support.before_step(world, step)
        self.pulses.before_step(world, step)

    def _track_pose(
        self, readouts: Readouts, step: int, phase: EpisodePhase
    ) -> tuple[float, float, bool]:
        """Displacement (m) and rotation (rad) from the pose at release, and whether the tool
        dropped this step; the tool is no longer held once a checked step leaves the
        tolerance."""
        if phase == Phase.CLOSE:
            return 0.0, 0.0, False
        pose = readouts.tool_pose_list()  # [x, y, z, qw, qx, qy, qz], palm frame
        displacement, rotation = self.pose.measure(pose)
        if self._checked[step] and not self.pose.within(displacement, rotation):
            self._held = False
        dropped = math.hypot(*pose[:3]) > self.config.drop_distance
        self._dropped = self._dropped or dropped
        return displacement, rotation, dropped

    def _info(self, displacement: float, rotation: float, operated: bool) -> dict[str, object]:
        return {
            "displacement": displacement,
            "rotation": rotation,
            "held": self._held,
            "operated": operated,
        }


class HoldTask(InHandEpisode):
    """Grasp, hold through release and pulses, operate (see the module docstring)."""

    name = "hold"
    config_type = HoldConfig

    def __init__(self, config: HoldConfig, dt: float) -> None:
        super().__init__(config, dt)
        self._operable = False
        self._is_clamp = False
        self._target = 0.0

    def target_state(
        self, tool: ToolSpec, requested: float | None, rng: np.random.Generator
    ) -> float:
        return default_target_state(tool) if requested is None else requested

    def _begin(self, world: ToolWorld, readouts: Readouts, target_state: float) -> StepOutcome:
        tool = world.tool
        self._operable = is_operable(tool)
        self._is_clamp = tool.tool_type == ToolType.CLAMP
        self._target = target_state
        first = self.phases[0]
        operated = self._operation_done(first, readouts.tool_state())
        return StepOutcome(first, info=self._info(0.0, 0.0, operated))

    def after_step(
        self, world: ToolWorld, readouts: Readouts, step: int, contacts: np.ndarray, state: float
    ) -> StepOutcome:
        phase = self.phases[step]
        displacement, rotation, dropped = self._track_pose(readouts, step, phase)
        operated = self._operation_done(phase, state)
        success = (
            step + 1 >= self.schedule.operate_start
            and self._held
            and not self._dropped
            and operated
        )
        c = self.config
        checked = phase != Phase.CLOSE
        terms = in_hand_terms(
            c, self.pose, checked, contacts, displacement, rotation, success, dropped
        )
        if c.reward_type == "dense" and phase == Phase.OPERATE and self._operable:
            error = abs(state - self._target)
            terms.operation = c.operation_reward_weight * max(0.0, 1.0 - error)
        return StepOutcome(
            phase, success, dropped, terms, self._info(displacement, rotation, operated)
        )

    def _operation_done(self, phase: EpisodePhase, state: float) -> bool:
        if not self._operable:
            return True
        if phase is not Phase.OPERATE:
            return False
        error = abs(state - self._target)
        if self._is_clamp:
            return error * CLAMP_MAX_OPEN <= self.config.clamp_tolerance
        return error <= self.config.trigger_tolerance
