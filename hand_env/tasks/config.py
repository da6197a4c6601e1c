"""Each task's configuration: the env keywords it takes, validated on construction.

:class:`EnvConfig` holds the keywords every task shares (the tools, the action, the control
rate, the reward weights, the operation tolerances, the pulses, the image size);
:class:`HoldConfig`, :class:`UseConfig` and :class:`TableConfig` add their task's own. A field's
``metadata["check"]`` names the rule its value must meet (``"> 0"``, ``">= 0"``, ``"int >= 1"``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

from hand_env.sim.rest import REST_POSES
from hand_env.tools.base import ToolSpec
from hand_env.tools.clamp import Clamp

__all__ = [
    "ACTION_MODES",
    "IN_HAND_TASKS",
    "TASK_NAMES",
    "EnvConfig",
    "HoldConfig",
    "TableConfig",
    "TaskConfigError",
    "UseConfig",
]

ACTION_MODES = ("joint", "fingertip")
TASK_NAMES = ("hold", "use", "table")
"""The built-in tasks' ``task=`` names (:data:`hand_env.tasks.TASKS` maps each to its task
object)."""
IN_HAND_TASKS = ("hold", "use")
"""The tasks whose tool is presented in the palm (``table``'s lies on a table)."""


class TaskConfigError(ValueError):
    """A ToolGrasp configuration value outside its allowed range."""


def _positive(default: float) -> Any:
    return field(default=default, metadata={"check": "> 0"})


def _non_negative(default: float) -> Any:
    return field(default=default, metadata={"check": ">= 0"})


def _count(default: int) -> Any:
    return field(default=default, metadata={"check": "int >= 1"})


@dataclass(frozen=True)
class EnvConfig:
    """The keywords every ToolGrasp task takes."""

    task: str = ""
    """which episode's rules apply (:data:`hand_env.tasks.TASKS`); each task's config fixes
    its own."""
    tools: str | Sequence[ToolSpec] = "train"
    """a split name (``train``, ``test``, ``ood``, ``paper``, ``space``) or a sequence of
    ToolSpec; each reset draws one uniformly (unless ``options["tool"]`` says)."""
    action_mode: str = "joint"
    """``joint``: normalized absolute joint position targets; ``fingertip``: normalized
    fingertip targets inside per-finger workspace boxes, turned into joint targets by the
    differential-IK controller every control step."""
    ik_iterations: int = _count(1)
    """fingertip mode: warm-started IK iterations per control step after the episode's first
    (which is solved in full)."""
    frame_skip: int = _count(10)
    """physics steps (4 ms) per control step; 10 gives 25 Hz control."""
    pulse_time: float = _positive(0.2)
    """(s) the length of each of the six pulses of the perturb phase."""
    operate_time: float = _positive(1.0)
    """(s) the length of the operate phase."""
    reward_type: str = "dense"
    """``dense`` (shaping terms + success bonus) or ``sparse`` (success alone)."""
    contact_reward_weight: float = _non_negative(0.2)
    """per step, times the fraction of fingers touching the tool."""
    stability_reward_weight: float = _non_negative(0.5)
    """per checked step, times how well the tool keeps its pose (1 unmoved, 0 at the tolerance
    or beyond)."""
    operation_reward_weight: float = _non_negative(0.5)
    """times the closeness of the tool's state to its target."""
    success_reward_weight: float = _non_negative(1.0)
    """per step while the episode counts as a success."""
    drop_penalty_weight: float = _non_negative(10.0)
    """subtracted once when the tool drops."""
    rotation_tolerance: float = _positive(math.radians(15.0))
    """(rad) allowed rotation relative to the palm while the pose is checked."""
    clamp_tolerance: float = _positive(math.radians(3.0))
    """(rad) a clamp is at its target when its opening is this close to it."""
    trigger_tolerance: float = _positive(0.2)
    """trigger state (0..1) error accepted as at the target."""
    perturb_scale: float = _non_negative(1.0)
    """pulse force in multiples of the tool's weight."""
    width: int = _count(480)
    """(px) rgb_array image width."""
    height: int = _count(360)
    """(px) rgb_array image height."""

    def __post_init__(self) -> None:
        if self.action_mode not in ACTION_MODES:
            raise TaskConfigError(
                f"action_mode = {self.action_mode!r}: expected one of {ACTION_MODES}"
            )
        if self.reward_type not in ("dense", "sparse"):
            raise TaskConfigError(
                f"reward_type = {self.reward_type!r}: expected 'dense' or 'sparse'"
            )
        own = type(self).__dataclass_fields__["task"].default
        if type(self) is not EnvConfig and self.task != own:
            raise TaskConfigError(
                f"task = {self.task!r} in {type(self).__name__}: expected {own!r} (each task "
                "has its own config: hand_env.tasks.TASKS[task].config_type)"
            )
        for f in fields(self):
            check = f.metadata.get("check")
            if check is not None:
                _check_field(f.name, getattr(self, f.name), check)
        self._check()

    def _check(self) -> None:
        """The rules that tie fields together (each task's config adds its own)."""

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


def _check_field(name: str, value: Any, check: str) -> None:
    if check == "int >= 1":
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise TaskConfigError(f"{name} = {value!r}: expected a positive integer")
        return
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (check == "> 0" and value == 0):
        raise TaskConfigError(f"{name} = {value!r}: expected a finite number {check}")


@dataclass(frozen=True)
class _InHandFields:
    close_time: float = _positive(1.0)
    """(s) the close phase: the tool hangs on its support while the fingers close."""
    release_time: float = _positive(0.4)
    """(s) the release phase: the support lets go, gravity acts."""
    support_yield_time: float | None = None
    """(s) how long before release the support starts to let go: over the close phase's last
    ``support_yield_time`` its weld softens (its time constant grows geometrically to 10 x its
    own), so that the grasp has taken the tool's weight before the checks begin at release,
    where the weld is switched off. None: the task's own (0.2 s in the use task, 0 in the hold
    task, whose support lets go at once)."""
    position_tolerance: float = _positive(0.02)
    """(m) allowed displacement relative to the palm after release."""
    drop_distance: float = _positive(0.06)
    """(m) distance from the grasp site at which the tool has dropped."""
    position_noise: float = _non_negative(0.003)
    """(m) half-width of the uniform random offset of the presented tool, per axis of the palm
    frame."""
    rotation_noise: float = _non_negative(math.radians(5.0))
    """(rad) largest random rotation of the presented tool."""
    clearance: float = _non_negative(0.002)
    """(m) gap between palm and tool when presented."""


@dataclass(frozen=True)
class _UseFields:
    switch_tolerance: float = _positive(0.25)
    """switch state (0 released .. 1 pressed) error accepted."""
    gate_reward_weight: float = _non_negative(0.3)
    """per checked step, times the fraction of the tool's contact gates that hold."""
    twist_force: float = _non_negative(12.5)
    """(N) the screwdriver's twist, as a force tangent to the handle's surface: a torque of
    twist_force x radius about the shaft, each way (0.2 N m on a 16 mm handle)."""
    strike_speed: float = _non_negative(1.2)
    """(m/s) the hammer's strike, as the speed its head loses in the blow: an impulse of head
    mass x strike_speed (0.5 N s on a 0.42 kg head)."""
    clamp_spring_torque: float = _non_negative(0.25)
    """(N m) the return spring a clamp without one of its own (``Clamp.spring_torque = 0``)
    is presented with: its opening torque at shut, half of it at the widest opening."""


@dataclass(frozen=True)
class HoldConfig(_InHandFields, EnvConfig):
    """The hold task's keywords (``ToolGraspHold-v0``): the shared ones and the in-hand
    presentation's."""

    task: str = "hold"
    """which episode's rules apply (:data:`TASK_NAMES`)."""

    def _check(self) -> None:
        if self.rotation_noise > math.pi or self.position_noise > 0.02:
            raise TaskConfigError(
                f"position_noise = {self.position_noise!r} (at most 0.02 m) and rotation_noise "
                f"= {self.rotation_noise!r} (at most pi) keep the tool inside the hand"
            )
        value = self.support_yield_time
        if value is not None:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not (ok and math.isfinite(value) and 0 <= value <= self.close_time):
                raise TaskConfigError(
                    f"support_yield_time = {value!r}: expected None or a time in "
                    f"[0, close_time = {self.close_time}] s"
                )


def _check_spring(config: _UseFields) -> None:
    lo, hi = Clamp.BOUNDS["spring_torque"]
    if not lo <= config.clamp_spring_torque <= hi:
        raise TaskConfigError(
            f"clamp_spring_torque = {config.clamp_spring_torque!r}: expected a torque in "
            f"[{lo}, {hi}] N m (Clamp.BOUNDS['spring_torque'])"
        )


@dataclass(frozen=True)
class UseConfig(_UseFields, HoldConfig):
    """The use task's keywords (``ToolGrasp-v0``): the hold task's and the use's (the
    commanded states' tolerances, the loads, the gates' reward, the clamp's spring)."""

    task: str = "use"
    """which episode's rules apply (:data:`TASK_NAMES`)."""

    def _check(self) -> None:
        super()._check()
        _check_spring(self)


@dataclass(frozen=True)
class TableConfig(_UseFields, EnvConfig):
    """The table task's keywords (``ToolGraspTable-v0``): the shared ones, the use's, and the
    table's phases, lift, placement, arm and reward terms."""

    task: str = "table"
    """which episode's rules apply (:data:`TASK_NAMES`)."""
    grasp_time: float = _positive(3.0)
    """(s) the grasp phase: reach the tool on the table and close the fingers on it."""
    lift_time: float = _positive(1.0)
    """(s) the lift phase: raise it."""
    hold_time: float = _positive(1.0)
    """(s) the hold phase: keep it lifted."""
    lift_height: float = _positive(0.10)
    """(m) how far above its rest height the tool must be held from the hold phase on."""
    table_position_range: float = _non_negative(0.05)
    """(m) half-width of the uniform random placement of the tool's centre of mass about the
    table's centre, per horizontal axis."""
    table_position_tolerance: float = _positive(0.05)
    """(m) allowed displacement of the lifted tool relative to the palm (its pose at the start
    of the hold phase)."""
    wrist_speed: float = _positive(0.25)
    """(m/s) largest speed of the wrist's position target per axis: a wrist action of 1 moves
    it ``wrist_speed x dt`` in one control step."""
    wrist_turn_speed: float = _positive(2.5)
    """(rad/s) largest turning rate of the wrist's orientation target per axis."""
    reach_reward_weight: float = _non_negative(0.2)
    """per step, times ``1 - tanh(10 d)`` for the distance ``d`` (m) from the palm's grasp
    site to the tool's centre of mass."""
    lift_reward_weight: float = _non_negative(0.5)
    """per step while the hand touches the tool with at least two of its fingers and palm,
    times the lift as a fraction of ``lift_height`` (capped at 1)."""
    rest_poses: tuple[str, ...] = ("lying",)
    """the rest poses an episode presents its tool in, drawn uniformly among those the tool
    stays in (``hand_env.sim.rest.REST_POSES``: ``"lying"``, which every tool takes, and
    ``"standing"``, a gun or clamp upright); a tool that stays in none of them lies
    (``("standing",)``: every gun and clamp that stays up stands, every other tool lies).
    ``reset(options={"rest_pose": ...})`` picks one."""
    speculative_contacts: bool = False
    """MuJoCo's speculative contacts in the table world (``mjENBL_SPECULATIVE``): a contact
    that a part moving fast would make within a physics step is found, and acts, in that
    step, so that the part is stopped at the surface instead of inside it."""

    def _check(self) -> None:
        _check_spring(self)
        if not isinstance(self.speculative_contacts, bool):
            raise TaskConfigError(
                f"speculative_contacts = {self.speculative_contacts!r}: expected True or False"
            )
        if isinstance(self.rest_poses, list):
            object.__setattr__(self, "rest_poses", tuple(self.rest_poses))
        poses = self.rest_poses
        if (
            not isinstance(poses, tuple)
            or not poses
            or len(set(poses)) != len(poses)
            or not set(poses) <= set(REST_POSES)
        ):
            raise TaskConfigError(
                f"rest_poses = {poses!r}: expected a non-empty tuple of distinct names from "
                f"{REST_POSES}"
            )
        if self.table_position_range > 0.15 or self.lift_height > 0.25:
            raise TaskConfigError(
                f"table_position_range = {self.table_position_range!r} (at most 0.15 m) and "
                f"lift_height = {self.lift_height!r} (at most 0.25 m) keep the tool on the "
                "table and the lift within the arm's reach"
            )
