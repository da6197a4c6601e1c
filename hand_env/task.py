"""The ToolGrasp episode: phases, perturbation pulses, success and reward terms.

The episode runs through four phases, each a whole number of control steps:

1. ``close`` (``close_time``): the tool hangs on its support; the policy shapes the fingers.
2. ``release`` (``release_time``): the support lets go; gravity acts.
3. ``perturb`` (six pulses of ``pulse_time``): a force as large as the tool's weight (times
   ``perturb_scale``) pushes the tool's centre of mass along +x, -x, +y, -y, +z, -z of the
   palm frame in turn.
4. ``operate`` (``operate_time``): clamps must be squeezed to the target opening, triggers
   pulled to the target travel; other tools are just held.

The pose the tool has relative to the palm at the moment of release is the reference: through
release and perturb the tool must stay within ``position_tolerance`` and
``rotation_tolerance`` of it. A tool farther than ``drop_distance`` from the palm's grasp site
has dropped, which ends the episode.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from hand_env.tools.base import ToolSpec

__all__ = ["Phase", "RewardTerms", "TaskConfig", "TaskConfigError", "PERTURB_DIRECTIONS"]

PERTURB_DIRECTIONS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float
)
"""Unit directions of the six pulses, in the palm frame, in the order they are applied."""


class TaskConfigError(ValueError):
    """A ToolGrasp configuration value outside its allowed range."""


class Phase(enum.IntEnum):
    CLOSE = 0
    RELEASE = 1
    PERTURB = 2
    OPERATE = 3

    @property
    def label(self) -> str:
        return self.name.lower()


@dataclass(frozen=True)
class TaskConfig:
    """Everything that defines a ToolGrasp episode; every field is an env keyword.

    Attributes:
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
        perturb_scale: pulse force in multiples of the tool's weight.
        position_noise: (m) half-width of the uniform random offset of the presented tool,
            per axis of the palm frame.
        rotation_noise: (rad) largest random rotation of the presented tool.
        clearance: (m) gap between palm and tool when presented.
        width, height: rgb_array image size (px).
    """

    tools: str | Sequence[ToolSpec] = "train"
    action_mode: str = "joint"
    ik_iterations: int = 1
    frame_skip: int = 10
    close_time: float = 1.0  # (s)
    release_time: float = 0.4  # (s)
    pulse_time: float = 0.2  # (s)
    operate_time: float = 1.0  # (s)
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
        "position_tolerance",
        "rotation_tolerance",
        "drop_distance",
        "clamp_tolerance",
        "trigger_tolerance",
    )
    _NON_NEGATIVE = (
        "contact_reward_weight",
        "stability_reward_weight",
        "operation_reward_weight",
        "success_reward_weight",
        "drop_penalty_weight",
        "perturb_scale",
        "position_noise",
        "rotation_noise",
        "clearance",
    )

    def __post_init__(self) -> None:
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
        if self.rotation_noise > math.pi or self.position_noise > 0.02:
            raise TaskConfigError(
                f"position_noise = {self.position_noise!r} (at most 0.02 m) and rotation_noise "
                f"= {self.rotation_noise!r} (at most pi) keep the tool inside the hand"
            )

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


ACTION_MODES = ("joint", "fingertip")


@dataclass(frozen=True)
class Schedule:
    """Phase boundaries in control steps."""

    close: int
    release: int
    pulse: int
    operate: int

    @classmethod
    def from_config(cls, config: TaskConfig, dt: float) -> Schedule:
        def steps(seconds: float) -> int:
            return max(1, round(seconds / dt))

        return cls(
            steps(config.close_time),
            steps(config.release_time),
            steps(config.pulse_time),
            steps(config.operate_time),
        )

    @property
    def release_start(self) -> int:
        return self.close

    @property
    def perturb_start(self) -> int:
        return self.close + self.release

    @property
    def operate_start(self) -> int:
        return self.perturb_start + 6 * self.pulse

    @property
    def length(self) -> int:
        """Control steps in a full episode."""
        return self.operate_start + self.operate

    def phase(self, step: int) -> Phase:
        """Phase of control step ``step`` (0-based)."""
        if step < self.release_start:
            return Phase.CLOSE
        if step < self.perturb_start:
            return Phase.RELEASE
        if step < self.operate_start:
            return Phase.PERTURB
        return Phase.OPERATE

    def progress(self, step: int) -> float:
        """Fraction of its phase done once control step ``step`` has run."""
        phase = self.phase(step)
        starts = (0, self.release_start, self.perturb_start, self.operate_start)
        lengths = (self.close, self.release, 6 * self.pulse, self.operate)
        return (step + 1 - starts[phase]) / lengths[phase]

    def pulse_index(self, step: int) -> int:
        """Which of the six pulses acts during ``step`` (-1 outside the perturb phase)."""
        if not self.perturb_start <= step < self.operate_start:
            return -1
        return (step - self.perturb_start) // self.pulse


@dataclass
class RewardTerms:
    """One step's reward terms; ``total`` is their sum."""

    contact: float = 0.0
    stability: float = 0.0
    operation: float = 0.0
    success: float = 0.0
    drop: float = 0.0

    @property
    def total(self) -> float:
        return self.contact + self.stability + self.operation + self.success + self.drop

    def as_info(self) -> dict[str, float]:
        return {
            "reward_contact": self.contact,
            "reward_stability": self.stability,
            "reward_operation": self.operation,
            "reward_success": self.success,
            "reward_drop": self.drop,
        }


def default_target_state(tool: ToolSpec) -> float:
    """The operation's default target: clamps squeezed shut (0), triggers pulled fully (1)."""
    return 1.0 if tool.kind == "gun" else 0.0


def is_operable(tool: ToolSpec) -> bool:
    """Clamps and guns have an operation; everything else is only held."""
    return tool.kind in ("clamp", "gun")
