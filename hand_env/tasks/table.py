"""The table task (``task="table"``, ``ToolGraspTable-v0`` and ``-v1``): the hand, on an arm,
reaches a tool at rest on a table (lying; in v1 a gun or clamp standing), picks it up, holds it
lifted through six pulses and uses it.

The world, the tools, the use task's commands, loads and contact gates, the finger
controllers and the readouts are those of ``ToolGrasp-v0``
(:class:`~hand_env.env.ToolGraspEnv`'s docstring gives what is not repeated here).

## Scene
A table (box geom ``table``): a 1 x 1 m top, :data:`~hand_env.sim.arena.TABLE_TOP` = 10 cm above
the floor, its centre :data:`~hand_env.sim.arena.TABLE_CENTRE` under the palm when the arm is at
home; friction 0.8 sliding, 10 mm torsional, 2 mm rolling (condim 6: round tools come to
rest); its contacts take these and its stiffness alone (a higher geom priority than the
hand's and the tools'), and act from :data:`~hand_env.sim.arena.TABLE_CONTACT_MARGIN` = 2 mm
above its face, so that a finger driven fast onto it stops within a physics step, and a tool
at rest lies that far above the face; with ``speculative_contacts`` a contact a part would
make within a physics step is found in that step, so that a light tool flipped onto the table
is stopped at its face, not inside it (at a cost: every table step takes longer). The tool
lies on it in a stable rest pose of its own
(:mod:`hand_env.sim.rest`: a clamp flat, its hinge axis vertical; a gun on its side; a
flashlight along the table, its switch on top; every other tool along the table, its z axis
down), found by letting it settle once per tool; or standing, a gun on its grip's end and a
clamp on its handles' ends, where the tool stays up
(:func:`~hand_env.sim.rest.allowed_rest_poses`). ``rest_poses`` lists the poses an episode
draws among, uniformly over those the tool stays in, a tool that stays in none of them lying
(``ToolGraspTable-v0``: ``("lying",)``; ``ToolGraspTable-v1``: ``("standing",)``, every gun
and clamp that stays up standing; ``rest_poses=("lying", "standing")`` draws each gun and
clamp lying or standing); ``reset(options={"rest_pose": ...})`` picks one (``ValueError``
for a pose the tool does not stay in). Each episode turns the tool by a yaw drawn uniformly over the
full circle and places its centre of mass uniformly within ``table_position_range`` (5 cm) of
the table's centre per horizontal axis. A clamp lies (or stands) open, at its widest, as its
return spring holds it: the hand squeezes it to the command.

## The arm
The wrist is not a mocap body here: it sits on six joints (slides along world x, y, z;
hinges about the wrist's palmar, radial and distal axes: :data:`~hand_env.sim.arm.ARM_JOINTS`)
driven by position servos with finite force, 50 N per slide and 5 N m per hinge
(:class:`~hand_env.sim.arm.ArmServo`), damped and with the arm's mass as armature, the
hand's weight carried by gravity compensation. The hand can push on the table and the
tool only as hard as an arm would. Travel from home: x, y +-25 cm, z -25..+15 cm, yaw
+-180 deg, pitch +-60 deg, roll +-90 deg. The episode starts with the hand open, the arm
at a random pose about home (:data:`~hand_env.tasks.table.HAND_START_RANGE`: +-3 cm in x
and y, +-2 cm in z, +-30 deg yaw, +-6 deg pitch and roll; the palm 16-20 cm above the
table top).

## Action space
``Box(-1, 1, (6 + n,), float32)``: the wrist's motion, then the fingers exactly as in
``ToolGrasp-v0`` (``n`` = 21 joint targets or 15 fingertip targets, ``action_mode``).
The wrist part moves the arm servos' target: values 0-2 by up to ``wrist_speed x dt``
(1 cm at the defaults) along world x, y, z; values 3-5 turn it by a rotation vector of
up to ``wrist_turn_speed x dt`` (0.1 rad) per component about world x, y, z. Targets stop
at the ends of the arm's travel. ``env.unwrapped.controller.wrist.target`` is the current
target (the arm's six joint coordinates).

## Observation space
A flat ``Box(float32)`` of 97 values (``env.unwrapped.observation_structure``): the
``ToolGrasp-v0`` slices, with four sensed ones after ``touch``:

| slice | size | meaning (units) | bounds |
|---|---|---|---|
| ``wrist_pos`` | 3 | wrist frame origin in the table frame (m) | +- 0.5 (clipped) |
| ``wrist_quat`` | 4 | wrist orientation in the table frame (w, x, y, z) | +- 1 |
| ``tool_table_pos`` | 3 | tool frame origin in the table frame (m) | +- 0.5 (clipped) |
| ``tool_table_quat`` | 4 | tool orientation in the table frame | +- 1 |

and ``phase`` has five entries (grasp, lift, hold, perturb, operate). The table frame
has the world's axes (z up), its origin at the centre of the table top. ``tool_pos`` and
``tool_quat`` remain the tool's pose in the palm frame.

## Episode phases (control steps at 25 Hz)
``grasp`` 3.0 s (75: reach and close), ``lift`` 1.0 s (25), ``hold`` 1.0 s (25: lifted),
``perturb`` 6 x 0.2 s (30: the pulses, as in ``ToolGrasp-v0``), ``operate`` 1.0 s (25:
the use task's twist and strike): 180 steps (``grasp_time``, ``lift_time``, ``hold_time``,
``pulse_time``, ``operate_time``).

## Rewards (``reward_type="dense"``)
``reward = reward_reach + reward_contact + reward_lift + reward_stability +
reward_operation + reward_gate + reward_success + reward_drop``, each term in ``info``:

- ``reward_reach``: ``reach_reward_weight`` (0.2) x ``1 - tanh(10 d)``, ``d`` (m) the
  distance from the palm's grasp site to the tool's centre of mass, every step;
- ``reward_contact``: ``contact_reward_weight`` x the fraction of the five fingers on the
  tool, every step;
- ``reward_lift``: while at least two of the fingers and palm touch the tool,
  ``lift_reward_weight`` (0.5) x the lift as a fraction of ``lift_height`` (at most 1);
- from the hold phase on: ``reward_stability`` (``stability_reward_weight`` x
  ``(1 - d / table_position_tolerance)+ (1 - a / rotation_tolerance)+`` while lifted),
  ``reward_gate`` (``gate_reward_weight`` x the fraction of gates holding) and
  ``reward_operation`` (the use task's closeness to the commanded state);
- ``reward_success``: ``success_reward_weight`` on each step that counts as a success;
- ``reward_drop``: ``-drop_penalty_weight`` on the step the tool drops.

## Success (``info["is_success"]``)
True on each step of the operate phase while, at every step since the hold phase began,
the tool stayed at least ``lift_height`` (10 cm) above its rest height, within
``table_position_tolerance`` (5 cm) and ``rotation_tolerance`` (15 deg) of its pose
relative to the palm at the start of the hold phase, its state at the command and every
contact gate of the use task holding.

## Episode end
``terminated`` when the tool drops: it leaves the table (its frame 2 cm below the table
top) or, from the hold phase on, sinks below half of ``lift_height``. ``truncated`` at the
end of the schedule (180 steps), or on a MuJoCo warning (as in ``ToolGrasp-v0``).

## Info
That of ``ToolGrasp-v0``'s use task, plus ``lift`` (m, the tool frame above its rest
height), ``reach_distance`` (m), ``rest_pose`` (``"lying"`` or ``"standing"``) and
``reward_reach``, ``reward_lift``. ``displacement`` and
``rotation`` are relative to the pose at the start of the hold phase (0 before).

## Arguments
Those every task takes (:class:`~hand_env.tasks.config.EnvConfig`), the use's
(``switch_tolerance``, ``gate_reward_weight``, ``twist_force``, ``strike_speed``,
``clamp_spring_torque``) and the table task's (:class:`~hand_env.tasks.config.TableConfig`):
``grasp_time`` (3.0 s), ``lift_time`` (1.0 s), ``hold_time`` (1.0 s), ``lift_height``
(0.10 m), ``table_position_range`` (0.05 m), ``table_position_tolerance`` (0.05 m),
``wrist_speed`` (0.25 m/s), ``wrist_turn_speed`` (2.5 rad/s), ``reach_reward_weight`` (0.2),
``lift_reward_weight`` (0.5), ``rest_poses`` (``("lying",)``), ``speculative_contacts``
(False).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from hand_env.control.controllers import ArmController, Controller
from hand_env.sim.arena import TABLE_CENTRE, TABLE_TOP
from hand_env.sim.arm import WristController
from hand_env.sim.hand import HandIndex
from hand_env.sim.observation import ObservationLayout
from hand_env.sim.readouts import Readouts
from hand_env.sim.rest import REST_POSES, allowed_rest_poses, rest_pose
from hand_env.sim.scene import ToolWorld, WorldCache
from hand_env.tasks.base import RewardTerms, StepOutcome, Task
from hand_env.tasks.commands import is_operable, presented_for_use, use_features
from hand_env.tasks.config import EnvConfig, TableConfig
from hand_env.tasks.rules import PalmPose, Pulses
from hand_env.tasks.schedule import PhaseSchedule, TablePhase, TableSchedule
from hand_env.tasks.tool_use import ToolUse, UsesTool
from hand_env.tools.base import ToolFeatures, ToolSpec
from hand_env.tools.clamp import CLAMP_MAX_OPEN, Clamp

__all__ = [
    "HAND_START_RANGE",
    "TABLE_OBSERVATION",
    "TABLE_OBSERVATION_STRUCTURE",
    "TableRewardTerms",
    "TableTask",
]

TABLE_OBSERVATION = ObservationLayout(
    phases=len(TablePhase),
    extra_sensed=(
        ("wrist_pos", 3, 0.5),  # (m, table frame)
        ("wrist_quat", 4, 1.0),
        ("tool_table_pos", 3, 0.5),  # (m, table frame)
        ("tool_table_quat", 4, 1.0),
    ),
)
"""The table task's observation: the in-hand slices, the wrist's and the tool's pose in the
table frame after ``touch``, and five phases (97 values)."""
TABLE_OBSERVATION_STRUCTURE: dict[str, slice] = TABLE_OBSERVATION.structure
"""Slices of the table task's observation (``ToolGraspTable-v0``) by name."""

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


class TableTask(UsesTool, Task):
    """Reach, grasp, lift, hold, use (see the module docstring)."""

    name = "table"
    config_type = TableConfig
    config: TableConfig
    observation = TABLE_OBSERVATION
    reset_options = ("rest_pose",)

    def __init__(self, config: TableConfig, dt: float) -> None:
        super().__init__(config, dt)
        c = self.config
        self.pulses = Pulses(self.schedule, c.perturb_scale)
        self.pose = PalmPose(c.table_position_tolerance, c.rotation_tolerance)
        self.use = ToolUse(c, self.schedule, dt)
        self._held = True
        self._dropped = False
        self._rest_height = 0.0  # (m) the tool frame's origin above the table top, at rest
        self._requested_pose: str | None = None
        self.rest_pose = "lying"
        """The rest pose the tool was presented in this episode (:data:`REST_POSES`)."""
        self._lift = 0.0
        # per control step: whether the pose, the lift and the use are checked (hold on)
        self._checked = [phase >= TablePhase.HOLD for phase in self.phases]

    def _make_schedule(self) -> PhaseSchedule:
        return TableSchedule.from_config(self.config, self.dt)

    @classmethod
    def make_worlds(cls, config: EnvConfig) -> WorldCache:
        """Table worlds: the table, and the wrist on the servoed arm (speculative contacts
        where ``config`` asks for them)."""
        speculative = isinstance(config, TableConfig) and config.speculative_contacts
        return WorldCache(table=True, speculative=speculative)

    def make_controller(self, fingers: Controller) -> Controller:
        """The wrist's motion (six values), then ``fingers``' action."""
        c, dt = self.config, self.dt
        return ArmController(fingers, WristController(c.wrist_speed * dt, c.wrist_turn_speed * dt))

    def take_options(self, options: dict[str, Any]) -> None:
        """``rest_pose``: the pose the tool is presented in (:data:`REST_POSES`; default
        ``"lying"``); ``"standing"`` only for a gun or clamp that stays standing."""
        pose = options.get("rest_pose")
        if pose is not None and pose not in REST_POSES:
            raise ValueError(f"options['rest_pose'] = {pose!r}: expected one of {list(REST_POSES)}")
        self._requested_pose = pose

    def presented_tool(self, tool: ToolSpec, target_state: float) -> ToolSpec:
        """A clamp lies open as its return spring holds it (at its widest); the hand must
        squeeze it to the command. Everything else as the use task presents it."""
        presented = presented_for_use(tool, target_state, self.config.clamp_spring_torque)
        if isinstance(presented, Clamp):
            return dataclasses.replace(presented, open_angle=CLAMP_MAX_OPEN)
        return presented

    def features(self, presented: ToolSpec, target_state: float) -> ToolFeatures:
        """The features ``ToolGrasp-v0`` observes for the same tool and command (a clamp's
        envelope at the commanded opening)."""
        if isinstance(presented, Clamp):
            presented = dataclasses.replace(presented, open_angle=target_state * CLAMP_MAX_OPEN)
        return use_features(presented, target_state)

    def start_posture(self, hand: HandIndex) -> np.ndarray:
        """The flat open hand: the thumb in the palm's plane, clear of the table below."""
        return hand.flat_posture

    def initialize_episode(
        self, world: ToolWorld, readouts: Readouts, target_state: float, rng: np.random.Generator
    ) -> StepOutcome:
        self._place(world, rng)
        mujoco.mj_forward(world.model, world.data)
        self.pose.begin()
        self.pulses.begin(world)
        self._held = True
        self._dropped = False
        self.use.begin(world, readouts, target_state)
        info: dict[str, object] = {
            "displacement": 0.0,
            "rotation": 0.0,
            "held": True,
            "operated": not is_operable(world.tool),
        }
        info = self.use.add_info(info, True, 0.0)
        info["lift"] = 0.0
        info["reach_distance"] = _reach(world)
        info["rest_pose"] = self.rest_pose
        return StepOutcome(self.phases[0], info=info, terms=TableRewardTerms())

    def _place(self, world: ToolWorld, rng: np.random.Generator) -> None:
        c = self.config
        pose = self._requested_pose
        if pose is None:
            pose = "lying"
            if c.rest_poses != ("lying",):
                allowed = allowed_rest_poses(world)
                poses = [p for p in c.rest_poses if p in allowed] or ["lying"]
                # drawn only where there is a choice
                pose = poses[int(rng.integers(len(poses)))] if len(poses) > 1 else poses[0]
        self.rest_pose = pose
        rest = rest_pose(world, pose)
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

    def before_step(self, world: ToolWorld, readouts: Readouts, step: int) -> None:
        if step == self.schedule.reference_step:
            self.pose.capture(readouts)  # the hold phase begins: the reference pose
        self.pulses.before_step(world, step)
        self.use.apply_loads(world, step)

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
            displacement, rotation = self.pose.measure(readouts.tool_pose_list())
            if not self.pose.within(displacement, rotation) or lift < c.lift_height:
                self._held = False
        dropped = height < -_OFF_TABLE or (checked and lift < 0.5 * c.lift_height)
        self._dropped = self._dropped or dropped

        state_ok, state_error = self.use.judge(readouts, state, checked)
        success = (
            step + 1 >= self.schedule.operate_start
            and self._held
            and not self._dropped
            and self.use.held
        )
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
                keep = self.pose.keep(displacement, rotation)
                terms.stability = c.stability_reward_weight * keep * (lift >= c.lift_height)
                self.use.add_terms(terms, state_error, gates=True)
            if dropped:
                terms.drop = -c.drop_penalty_weight
        info: dict[str, object] = {
            "displacement": displacement,
            "rotation": rotation,
            "held": self._held,
            "operated": state_ok,
        }
        info = self.use.add_info(info, state_ok, state_error)
        info["lift"] = lift
        info["reach_distance"] = reach
        info["rest_pose"] = self.rest_pose
        return StepOutcome(phase, success, dropped, terms, info)
