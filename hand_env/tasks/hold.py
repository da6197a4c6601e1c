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

from hand_env.sim.readouts import Readouts, quat_angle_between
from hand_env.sim.scene import SUPPORT_TIMECONST, ToolWorld
from hand_env.tasks.base import RewardTerms, StepOutcome, Task
from hand_env.tasks.config import TaskConfig
from hand_env.tasks.schedule import PERTURB_DIRECTIONS, Phase, TablePhase, control_steps
from hand_env.tools.base import ToolSpec, ToolType
from hand_env.tools.clamp import CLAMP_MAX_OPEN

__all__ = ["HoldTask", "default_target_state", "is_operable"]


def default_target_state(tool: ToolSpec) -> float:
    """The operation's default target: clamps squeezed shut (0), triggers pulled fully (1)."""
    return 1.0 if tool.kind == "gun" else 0.0


def is_operable(tool: ToolSpec) -> bool:
    """Clamps and guns have an operation; everything else is only held."""
    return tool.kind in ("clamp", "gun")


class HoldTask(Task):
    """Grasp, hold through release and pulses, operate (see the module docstring)."""

    name = "hold"
    support_yield_time = 0.0
    """(s) the task's own ``support_yield_time`` (TaskConfig's None): the hold task's support
    lets go at once, at release."""

    def __init__(self, config: TaskConfig, dt: float) -> None:
        super().__init__(config, dt)
        steps = range(self.schedule.length)
        self.pulses = [self.schedule.pulse_index(t) for t in steps]  # -1: no pulse
        yield_time = config.support_yield_time
        if yield_time is None:
            yield_time = self.support_yield_time
        n = min(control_steps(yield_time, dt), self.schedule.reference_step) if yield_time else 0
        # the support weld's time constant per control step (s), from the n steps before
        # release on: growing geometrically to 10 x its own at the last one (0: unchanged)
        self._support_timeconst = [0.0] * self.schedule.length
        for k in range(n):
            self._support_timeconst[self.schedule.reference_step - n + k] = (
                SUPPORT_TIMECONST * 10.0 ** ((k + 1) / n)
            )
        self._ref_pose = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]  # palm frame, at release
        self._held = True
        self._dropped = False
        self._operable = False
        self._is_clamp = False
        self._target = 0.0
        self._pulse_force = 0.0  # (N)

    def target_state(
        self, tool: ToolSpec, requested: float | None, rng: np.random.Generator
    ) -> float:
        return default_target_state(tool) if requested is None else requested

    def initialize_episode(
        self, world: ToolWorld, readouts: Readouts, target_state: float, rng: np.random.Generator
    ) -> StepOutcome:
        self._place(world, rng)
        mujoco.mj_forward(world.model, world.data)
        return self._begin(world, readouts, target_state)

    def _place(self, world: ToolWorld, rng: np.random.Generator) -> None:
        """Put the tool where the episode starts: at the palm, on its support, with the
        seeded random offset."""
        c = self.config
        offset = rng.uniform(-c.position_noise, c.position_noise, 3)
        axis = rng.normal(size=3)
        norm = float(np.linalg.norm(axis))
        axis *= rng.uniform(0.0, c.rotation_noise) / max(norm, 1e-12)
        world.present_tool(c.clearance, offset, axis)
        world.model.eq_solref[world.support_eq, 0] = SUPPORT_TIMECONST  # a yield undone

    def _begin(self, world: ToolWorld, readouts: Readouts, target_state: float) -> StepOutcome:
        """Start the episode's judgement (the world is in its starting state)."""
        c = self.config
        tool = world.tool
        self._ref_pose = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        self._held = True
        self._dropped = False
        self._operable = is_operable(tool)
        self._is_clamp = tool.tool_type == ToolType.CLAMP
        self._target = target_state
        weight = world.tool_mass * float(np.linalg.norm(world.model.opt.gravity))  # (N)
        self._pulse_force = weight * c.perturb_scale
        state = readouts.tool_state()
        first = self.phases[0]
        return StepOutcome(first, info=self._info(0.0, 0.0, self._operation_done(first, state)))

    def before_step(self, world: ToolWorld, readouts: Readouts, step: int) -> None:
        d, sched = world.data, self.schedule
        if step == sched.reference_step:
            # the moment of release: the reference pose, then the support lets go
            self._ref_pose = readouts.tool_pose_list()
            d.eq_active[world.support_eq] = 0
            world.model.eq_solref[world.support_eq, 0] = SUPPORT_TIMECONST
        elif self._support_timeconst[step]:  # the support yields before release
            world.model.eq_solref[world.support_eq, 0] = self._support_timeconst[step]
        pulse = self.pulses[step]
        if pulse >= 0:
            rot = d.site_xmat[world.hand.grasp_site_id].reshape(3, 3)
            force = (rot @ PERTURB_DIRECTIONS[pulse]) * self._pulse_force
            d.xfrc_applied[world.tool_body, :3] = force
        elif step == sched.operate_start:
            d.xfrc_applied[world.tool_body] = 0.0

    POSE_CHECKED: tuple[Phase, ...] = (Phase.RELEASE, Phase.PERTURB)
    """The phases through which the tool must keep its pose at release."""

    def _track_pose(
        self, readouts: Readouts, phase: Phase | TablePhase
    ) -> tuple[float, float, bool]:
        """Displacement (m) and rotation (rad) from the pose at release, and whether the tool
        dropped this step; clears ``_held`` when a checked phase leaves the tolerance."""
        if phase == Phase.CLOSE:
            return 0.0, 0.0, False
        c = self.config
        pose = readouts.tool_pose_list()  # [x, y, z, qw, qx, qy, qz], palm frame
        ref = self._ref_pose
        displacement = math.dist(pose[:3], ref[:3])
        rotation = quat_angle_between(pose[3:], ref[3:])
        if phase in self.POSE_CHECKED and (
            displacement > c.position_tolerance or rotation > c.rotation_tolerance
        ):
            self._held = False
        dropped = math.hypot(*pose[:3]) > c.drop_distance
        self._dropped = self._dropped or dropped
        return displacement, rotation, dropped

    def after_step(
        self, world: ToolWorld, readouts: Readouts, step: int, contacts: np.ndarray, state: float
    ) -> StepOutcome:
        phase = self.phases[step]
        displacement, rotation, dropped = self._track_pose(readouts, phase)
        operated = self._operation_done(phase, state)
        success = (
            step + 1 >= self.schedule.operate_start
            and self._held
            and not self._dropped
            and operated
        )
        terms = self._reward_terms(phase, contacts, displacement, rotation, success, dropped, state)
        return StepOutcome(
            phase, success, dropped, terms, self._info(displacement, rotation, operated)
        )

    def _info(self, displacement: float, rotation: float, operated: bool) -> dict[str, object]:
        return {
            "displacement": displacement,
            "rotation": rotation,
            "held": self._held,
            "operated": operated,
        }

    def _operation_done(self, phase: Phase | TablePhase, state: float) -> bool:
        if not self._operable:
            return True
        if phase is not Phase.OPERATE:
            return False
        error = abs(state - self._target)
        if self._is_clamp:
            return error * CLAMP_MAX_OPEN <= self.config.clamp_tolerance
        return error <= self.config.trigger_tolerance

    def _common_terms(
        self,
        phase: Phase | TablePhase,
        contacts: np.ndarray,
        displacement: float,
        rotation: float,
        success: bool,
        dropped: bool,
    ) -> RewardTerms:
        """The terms both tasks share: success; and, when dense, contact, stability (after
        close) and the drop penalty."""
        c = self.config
        terms = RewardTerms()
        terms.success = c.success_reward_weight if success else 0.0
        if c.reward_type == "sparse":
            return terms
        terms.contact = c.contact_reward_weight * float(np.count_nonzero(contacts[:5])) / 5.0
        if phase != Phase.CLOSE:
            keep = max(0.0, 1.0 - displacement / c.position_tolerance) * max(
                0.0, 1.0 - rotation / c.rotation_tolerance
            )
            terms.stability = c.stability_reward_weight * keep
        if dropped:
            terms.drop = -c.drop_penalty_weight
        return terms

    def _reward_terms(
        self,
        phase: Phase | TablePhase,
        contacts: np.ndarray,
        displacement: float,
        rotation: float,
        success: bool,
        dropped: bool,
        state: float,
    ) -> RewardTerms:
        terms = self._common_terms(phase, contacts, displacement, rotation, success, dropped)
        if self.config.reward_type == "dense" and phase == Phase.OPERATE and self._operable:
            error = abs(state - self._target)
            terms.operation = self.config.operation_reward_weight * max(0.0, 1.0 - error)
        return terms
