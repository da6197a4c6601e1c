"""The table task (``task="table"``, ``ToolGraspTable-v0``): reach the tool lying on a table,
pick it up, hold it lifted through the pulses, and use it.

The episode starts with the tool at rest on the table (:mod:`hand_env.sim.rest`: its own rest
pose, turned by a random yaw over the full circle about the vertical, its centre of mass
placed uniformly within ``table_position_range`` of the table's centre per horizontal axis; a
clamp lies open, at its widest, as its return spring holds it) and the hand open above it, at
a random pose about the arm's home (:data:`HAND_START_RANGE`; raised over a tool whose top is
within 4 cm of the hand). The use task's command is
drawn as in ``ToolGrasp-v0`` (a clamp's opening, a trigger's travel, a flashlight's switch)
and its loads act in the operate phase.

| phase | default length | what happens |
|---|---|---|
| ``grasp`` | 3.0 s (75 steps) | reach the tool and close the fingers on it |
| ``lift`` | 1.0 s (25 steps) | raise it |
| ``hold`` | 1.0 s (25 steps) | keep it at least ``lift_height`` above its rest height |
| ``perturb`` | 6 x 0.2 s (30 steps) | the six pulses of the tool's weight, in the palm frame |
| ``operate`` | 1.0 s (25 steps) | the twist, the strike (as in the use task) |

From the start of the hold phase to the end, at every step: the tool stays at least
``lift_height`` above its rest height; within ``table_position_tolerance`` (5 cm) and
``rotation_tolerance`` (15 deg) of its pose relative to the palm at the start of the hold
phase; its state at the command and every contact gate of the use task holding.
``is_success`` is true on each operate step while all of that has held. The tool has dropped
(the episode terminates) when it leaves the table (its frame below the table top) or, from
the hold phase on, sinks below half of ``lift_height``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from hand_env.sim.hand import HandIndex
from hand_env.sim.readouts import Readouts, quat_angle_between
from hand_env.sim.rest import rest_pose
from hand_env.sim.scene import TABLE_CENTRE, TABLE_TOP, ToolWorld
from hand_env.tasks.base import RewardTerms, StepOutcome
from hand_env.tasks.config import TaskConfig
from hand_env.tasks.schedule import PhaseSchedule, TablePhase, TableSchedule
from hand_env.tasks.use import UseTask
from hand_env.tools.base import ToolFeatures, ToolSpec
from hand_env.tools.clamp import CLAMP_MAX_OPEN, Clamp

__all__ = ["HAND_START_RANGE", "TableRewardTerms", "TableTask"]

HAND_START_RANGE = (0.03, 0.03, 0.02, math.radians(30.0), math.radians(6.0), math.radians(6.0))
"""Half-widths of the uniform random start of the arm's joints about home: x, y, z (m; the
palm's grasp site is then 16-20 cm above the table top), yaw, pitch, roll (rad)."""
_OFF_TABLE = 0.02  # (m) a tool frame this far below the table top has left the table
_HAND_BOTTOM = 0.17  # (m) the flat hand's lowest point above the table top, the arm at home
_START_CLEARANCE = 0.04  # (m) the hand starts at least this far above the tool's top
_REACH_SCALE = 10.0  # (1/m) the reach term falls to 24 % at 2.5 cm, 76 % off at 10 cm


def _reach(world: ToolWorld) -> float:
    """(m) from the palm's grasp site to the tool's centre of mass."""
    d = world.data
    return math.dist(
        d.site_xpos[world.hand.grasp_site_id].tolist(), d.xipos[world.tool_body].tolist()
    )


@dataclass(slots=True)
class TableRewardTerms(RewardTerms):
    """The table task's reward terms: the shared ones, plus reaching and lifting."""

    reach: float = 0.0
    lift: float = 0.0

    @property
    def total(self) -> float:
        # RewardTerms.total's sum, then these two (written out: a slotted dataclass's
        # methods cannot call super() without arguments)
        shared = self.contact + self.stability + self.operation + self.gate + self.success
        return shared + self.drop + self.reach + self.lift

    def write_info(self, info: dict[str, Any]) -> None:
        RewardTerms.write_info(self, info)
        info["reward_reach"] = self.reach
        info["reward_lift"] = self.lift


class TableTask(UseTask):
    """Reach, grasp, lift, hold, use (see the module docstring)."""

    name = "table"
    on_table = True
    support_yield_time = 0.0  # the tool lies on the table: no support

    def __init__(self, config: TaskConfig, dt: float) -> None:
        super().__init__(config, dt)
        self._rest_height = 0.0  # (m) the tool frame's origin above the table top, at rest
        self._lift = 0.0
        # per control step: whether the pose, the lift and the use are checked (hold on)
        self._checked = [phase >= TablePhase.HOLD for phase in self.phases]

    def _make_schedule(self, config: TaskConfig, dt: float) -> PhaseSchedule:
        return TableSchedule.from_config(config, dt)

    def presented_tool(self, tool: ToolSpec, target_state: float) -> ToolSpec:
        """A clamp lies open as its return spring holds it (at its widest); the hand must
        squeeze it to the command. Everything else as the use task presents it."""
        presented = super().presented_tool(tool, target_state)
        if isinstance(presented, Clamp):
            return dataclasses.replace(presented, open_angle=CLAMP_MAX_OPEN)
        return presented

    def features(self, presented: ToolSpec, target_state: float) -> ToolFeatures:
        """The features ``ToolGrasp-v0`` observes for the same tool and command (a clamp's
        envelope at the commanded opening)."""
        if isinstance(presented, Clamp):
            presented = dataclasses.replace(presented, open_angle=target_state * CLAMP_MAX_OPEN)
        return super().features(presented, target_state)

    def start_posture(self, hand: HandIndex) -> np.ndarray:
        """The flat open hand: the thumb in the palm's plane, clear of the table below."""
        return hand.flat_posture

    def _place(self, world: ToolWorld, rng: np.random.Generator) -> None:
        c = self.config
        rest = rest_pose(world)
        d = world.data
        start = rng.uniform(-1.0, 1.0, 6) * np.array(HAND_START_RANGE)
        # over a tool taller than the usual start clears, the hand starts higher
        start[2] += max(0.0, rest.top + _START_CLEARANCE - _HAND_BOTTOM)
        d.qpos[world.arm_qpos] = start
        d.ctrl[world.arm_actuators] = start
        d.eq_active[world.support_eq] = 0

        yaw = float(rng.uniform(-math.pi, math.pi))
        offset = rng.uniform(-c.table_position_range, c.table_position_range, 2)
        turn = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, turn, np.array(rest.quat))
        cz, sz = math.cos(yaw), math.sin(yaw)
        cx, cy = rest.centre  # the centre of mass relative to the frame, at rest (m)
        q = world.tool_qpos
        d.qpos[q] = TABLE_CENTRE[0] + offset[0] - (cz * cx - sz * cy)
        d.qpos[q + 1] = TABLE_CENTRE[1] + offset[1] - (sz * cx + cz * cy)
        d.qpos[q + 2] = TABLE_TOP + rest.height
        d.qpos[q + 3 : q + 7] = quat
        state = world.tool.state_qpos()
        if world.state_qpos >= 0 and state is not None:
            d.qpos[world.state_qpos] = state
        self._rest_height = rest.height
        self._lift = 0.0

    def after_step(
        self, world: ToolWorld, readouts: Readouts, step: int, contacts: np.ndarray, state: float
    ) -> StepOutcome:
        c = self.config
        phase = self.phases[step]
        height = readouts.tool_height()
        lift = self._lift = height - self._rest_height
        checked = self._checked[step]
        displacement = rotation = 0.0
        if checked:
            pose = readouts.tool_pose_list()  # palm frame
            ref = self._ref_pose
            displacement = math.dist(pose[:3], ref[:3])
            rotation = quat_angle_between(pose[3:], ref[3:])
            if (
                displacement > c.table_position_tolerance
                or rotation > c.rotation_tolerance
                or lift < c.lift_height
            ):
                self._held = False
        dropped = height < -_OFF_TABLE or (checked and lift < 0.5 * c.lift_height)
        self._dropped = self._dropped or dropped

        state_ok, state_error, success = self._judge_use(world, readouts, step, state, checked)
        terms = TableRewardTerms()
        terms.success = c.success_reward_weight if success else 0.0
        reach = _reach(world)
        if c.reward_type == "dense":
            groups = contacts.tolist()  # the fingers' and the palm's contact counts
            touching = len(groups) - groups.count(0)
            terms.reach = c.reach_reward_weight * (1.0 - math.tanh(_REACH_SCALE * reach))
            fingers = 5 - groups[:5].count(0)
            terms.contact = c.contact_reward_weight * float(fingers) / 5.0
            if touching >= 2:
                terms.lift = c.lift_reward_weight * min(1.0, max(0.0, lift) / c.lift_height)
            if checked:
                keep = max(0.0, 1.0 - displacement / c.table_position_tolerance) * max(
                    0.0, 1.0 - rotation / c.rotation_tolerance
                )
                terms.stability = c.stability_reward_weight * keep * (lift >= c.lift_height)
                self._use_terms(terms, state_error, gates=True)
            if dropped:
                terms.drop = -c.drop_penalty_weight
        info = self._add_use_info(
            self._info(displacement, rotation, state_ok), state_ok, state_error
        )
        info["lift"] = lift
        info["reach_distance"] = reach
        return StepOutcome(phase, success, dropped, terms, info)

    def _begin(self, world: ToolWorld, readouts: Readouts, target_state: float) -> StepOutcome:
        outcome = super()._begin(world, readouts, target_state)
        outcome.info["lift"] = 0.0
        outcome.info["reach_distance"] = _reach(world)
        outcome.terms = TableRewardTerms()
        return outcome
