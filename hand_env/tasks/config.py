"""TaskConfig: every keyword of a ToolGrasp env, validated on construction."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

from hand_env.tools.base import ToolSpec
from hand_env.tools.clamp import Clamp

__all__ = ["ACTION_MODES", "IN_HAND_TASKS", "TASK_NAMES", "TaskConfig", "TaskConfigError"]

ACTION_MODES = ("joint", "fingertip")
TASK_NAMES = ("hold", "use", "table")
"""The ``task=`` names (:data:`hand_env.tasks.TASKS` maps each to its task object)."""
IN_HAND_TASKS = ("hold", "use")
"""The tasks of ``ToolGraspEnv`` (the tool presented in the palm); ``table`` is
``ToolGraspTableEnv``'s."""


class TaskConfigError(ValueError):
    """A ToolGrasp configuration value outside its allowed range."""


@dataclass(frozen=True)
class TaskConfig:
    """Everything that defines a ToolGrasp episode; every field is an env keyword.

    Attributes:
        task: which episode's rules apply (:data:`TASK_NAMES`); ``use`` (the default): the
            tool's use commands the state (a clamp's opening, a trigger's travel,
            a flashlight's switch) and loads (a screwdriver's twist, a hammer's strike), held
            with contact gates from the end of the close phase on (:mod:`hand_env.tasks.use`);
            ``hold``: grasp, hold through release and six pulses, operate clamps and guns to
            their default targets; ``table`` (``ToolGraspTable-v0`` only): reach the tool
            lying on a table, pick it up, hold it lifted and use it
            (:mod:`hand_env.tasks.table`).
        tools: a split name (``train``, ``test``, ``ood``, ``paper``) or a sequence of
            ToolSpec; each reset draws one uniformly (unless ``options["tool"]`` says).
        action_mode: ``joint``: normalized absolute joint position targets; ``fingertip``:
            normalized fingertip targets inside per-finger workspace boxes, turned into joint
            targets by the differential-IK controller every control step.
        ik_iterations: fingertip mode: warm-started IK iterations per control step after
            the episode's first (which is solved in full).
        frame_skip: physics steps (4 ms) per control step; 10 gives 25 Hz control.
        close_time, release_time, pulse_time, operate_time: phase durations (s); the
            perturb phase lasts 6 x pulse_time.
        support_yield_time: (s) how long before release the support starts to let go: over
            the close phase's last ``support_yield_time`` its weld softens (its time constant
            grows geometrically to 10 x its own), so that the grasp has taken the tool's
            weight before the checks begin at release, where the weld is switched off. None:
            the task's own (:attr:`~hand_env.tasks.hold.HoldTask.support_yield_time`: 0.2 s
            in the use task, 0 in the hold task, whose support lets go at once); the table
            task has no support (None or 0 only).
        grasp_time, lift_time, hold_time: table task: durations (s) of its first three
            phases (reach and grasp, lift, hold lifted); pulses and operate follow.
        reward_type: ``dense`` (shaping terms + success bonus) or ``sparse`` (success alone).
        contact_reward_weight: per step, times the fraction of fingers touching the tool.
        stability_reward_weight: per step after release, times how well the tool keeps its
            pose (1 unmoved, 0 at the tolerance or beyond).
        operation_reward_weight: per operate step of a clamp or gun, times 1 - |state error|.
        success_reward_weight: per step while the episode counts as a success.
        drop_penalty_weight: subtracted once when the tool drops.
        position_tolerance: (m) allowed displacement relative to the palm after release.
        rotation_tolerance: (rad) allowed rotation relative to the palm after release.
        drop_distance: (m) distance from the grasp site at which the tool has dropped.
        clamp_tolerance: (rad) a clamp is operated when its opening is this close to target.
        trigger_tolerance: trigger state (0..1) error accepted as operated.
        switch_tolerance: use task: switch state (0 released .. 1 pressed) error accepted.
        gate_reward_weight: use task: per step after close, times the fraction of the tool's
            contact gates that hold.
        twist_force: use task: (N) the screwdriver's twist, as a force tangent to the handle's
            surface: a torque of twist_force x radius about the shaft, each way (0.2 N m on a
            16 mm handle).
        strike_speed: use task: (m/s) the hammer's strike, as the speed its head loses in the
            blow: an impulse of head mass x strike_speed (0.5 N s on a 0.42 kg head).
        lift_height: table task: (m) how far above its rest height the tool must be held
            from the hold phase on.
        table_position_range: table task: (m) half-width of the uniform random placement of
            the tool's centre of mass about the table's centre, per horizontal axis.
        table_position_tolerance: table task: (m) allowed displacement of the lifted tool
            relative to the palm (its pose at the start of the hold phase).
        wrist_speed: table task: (m/s) largest speed of the wrist's position target per axis:
            a wrist action of 1 moves it ``wrist_speed x dt`` in one control step.
        wrist_turn_speed: table task: (rad/s) largest turning rate of the wrist's orientation
            target per axis.
        reach_reward_weight: table task: per step, times ``1 - tanh(10 d)`` for the distance
            ``d`` (m) from the palm's grasp site to the tool's centre of mass.
        lift_reward_weight: table task: per step while the hand touches the tool with at least
            two of its fingers and palm, times the lift as a fraction of ``lift_height``
            (capped at 1).
        clamp_spring_torque: use task: (N m) the return spring a clamp without one of its own
            (``Clamp.spring_torque = 0``) is presented with: its opening torque at shut, half
            of it at the widest opening. Held open only by its hinge's friction, a clamp
            carried by its moving handle shuts under its own weight; against the spring, an
            opening is held by squeezing to it, as a trigger is held at half travel.
        perturb_scale: pulse force in multiples of the tool's weight.
        position_noise: (m) half-width of the uniform random offset of the presented tool,
            per axis of the palm frame.
        rotation_noise: (rad) largest random rotation of the presented tool.
        clearance: (m) gap between palm and tool when presented.
        width, height: rgb_array image size (px).
    """

    task: str = "use"
    tools: str | Sequence[ToolSpec] = "train"
    action_mode: str = "joint"
    ik_iterations: int = 1
    frame_skip: int = 10
    close_time: float = 1.0  # (s)
    release_time: float = 0.4  # (s)
    pulse_time: float = 0.2  # (s)
    operate_time: float = 1.0  # (s)
    support_yield_time: float | None = None  # (s)
    grasp_time: float = 3.0  # (s)
    lift_time: float = 1.0  # (s)
    hold_time: float = 1.0  # (s)
    reward_type: str = "dense"
    contact_reward_weight: float = 0.2
    stability_reward_weight: float = 0.5
    operation_reward_weight: float = 0.5
    success_reward_weight: float = 1.0
    drop_penalty_weight: float = 10.0
    position_tolerance: float = 0.02  # (m)
    rotation_tolerance: float = math.radians(15.0)  # (rad)
    drop_distance: float = 0.06  # (m)
    clamp_tolerance: float = math.radians(3.0)  # (rad)
    trigger_tolerance: float = 0.2
    switch_tolerance: float = 0.25
    gate_reward_weight: float = 0.3
    twist_force: float = 12.5  # (N)
    strike_speed: float = 1.2  # (m/s)
    clamp_spring_torque: float = 0.25  # (N m)
    lift_height: float = 0.10  # (m)
    table_position_range: float = 0.05  # (m)
    table_position_tolerance: float = 0.05  # (m)
    wrist_speed: float = 0.25  # (m/s)
    wrist_turn_speed: float = 2.5  # (rad/s)
    reach_reward_weight: float = 0.2
    lift_reward_weight: float = 0.5
    perturb_scale: float = 1.0
    position_noise: float = 0.003  # (m)
    rotation_noise: float = math.radians(5.0)  # (rad)
    clearance: float = 0.002  # (m)
    width: int = 480  # (px)
    height: int = 360  # (px)

    _POSITIVE = (
        "close_time",
        "release_time",
        "pulse_time",
        "operate_time",
        "grasp_time",
        "lift_time",
        "hold_time",
        "lift_height",
        "table_position_tolerance",
        "wrist_speed",
        "wrist_turn_speed",
        "position_tolerance",
        "rotation_tolerance",
        "drop_distance",
        "clamp_tolerance",
        "trigger_tolerance",
        "switch_tolerance",
    )
    _NON_NEGATIVE = (
        "contact_reward_weight",
        "stability_reward_weight",
        "operation_reward_weight",
        "success_reward_weight",
        "drop_penalty_weight",
        "gate_reward_weight",
        "twist_force",
        "strike_speed",
        "clamp_spring_torque",
        "table_position_range",
        "reach_reward_weight",
        "lift_reward_weight",
        "perturb_scale",
        "position_noise",
        "rotation_noise",
        "clearance",
    )

    def __post_init__(self) -> None:
        if self.task not in TASK_NAMES:
            raise TaskConfigError(f"task = {self.task!r}: expected one of {TASK_NAMES}")
        if self.action_mode not in ACTION_MODES:
            raise TaskConfigError(
                f"action_mode = {self.action_mode!r}: expected one of {ACTION_MODES}"
            )
        if self.reward_type not in ("dense", "sparse"):
            raise TaskConfigError(
                f"reward_type = {self.reward_type!r}: expected 'dense' or 'sparse'"
            )
        for name in ("frame_skip", "width", "height", "ik_iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise TaskConfigError(f"{name} = {value!r}: expected a positive integer")
        for name in self._POSITIVE + self._NON_NEGATIVE:
            value = getattr(self, name)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            ok = ok and math.isfinite(value) and (value > 0 or name in self._NON_NEGATIVE)
            if not ok or value < 0:
                bound = "> 0" if name in self._POSITIVE else ">= 0"
                raise TaskConfigError(f"{name} = {value!r}: expected a finite number {bound}")
        lo, hi = Clamp.BOUNDS["spring_torque"]
        if not lo <= self.clamp_spring_torque <= hi:
            raise TaskConfigError(
                f"clamp_spring_torque = {self.clamp_spring_torque!r}: expected a torque in "
                f"[{lo}, {hi}] N m (Clamp.BOUNDS['spring_torque'])"
            )
        if self.rotation_noise > math.pi or self.position_noise > 0.02:
            raise TaskConfigError(
                f"position_noise = {self.position_noise!r} (at most 0.02 m) and rotation_noise "
                f"= {self.rotation_noise!r} (at most pi) keep the tool inside the hand"
            )
        if self.support_yield_time is not None:
            value = self.support_yield_time
            limit = 0.0 if self.task == "table" else self.close_time
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not (ok and math.isfinite(value) and 0 <= value <= limit):
                where = (
                    "the table task has no support: expected None or 0"
                    if self.task == "table"
                    else f"expected None or a time in [0, close_time = {self.close_time}] s"
                )
                raise TaskConfigError(f"support_yield_time = {value!r}: {where}")
        if self.table_position_range > 0.15 or self.lift_height > 0.25:
            raise TaskConfigError(
                f"table_position_range = {self.table_position_range!r} (at most 0.15 m) and "
                f"lift_height = {self.lift_height!r} (at most 0.25 m) keep the tool on the "
                "table and the lift within the arm's reach"
            )

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))
