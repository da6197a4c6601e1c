"""The phase schedule of a ToolGrasp episode, in control steps.

The hold episode runs through four phases, each a whole number of control steps:

1. ``close`` (``close_time``): the tool hangs on its support; the policy shapes the fingers.
2. ``release`` (``release_time``): the support lets go; gravity acts.
3. ``perturb`` (six pulses of ``pulse_time``): a force as large as the tool's weight (times
   ``perturb_scale``) pushes the tool's centre of mass along +x, -x, +y, -y, +z, -z of the
   palm frame in turn.
4. ``operate`` (``operate_time``): clamps must be squeezed to the target opening, triggers
   pulled to the target travel; other tools are just held.

The table episode (:class:`TableSchedule`, :class:`TablePhase`) runs through five:
``grasp`` (``grasp_time``: reach the tool on the table and close the fingers), ``lift``
(``lift_time``: raise it), ``hold`` (``hold_time``: keep it lifted), then the same six pulses
and the operate phase.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hand_env.tasks.config import HoldConfig, TableConfig

__all__ = [
    "PERTURB_DIRECTIONS",
    "EpisodePhase",
    "Phase",
    "PhaseSchedule",
    "Schedule",
    "TablePhase",
    "TableSchedule",
]

PERTURB_DIRECTIONS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float
)
"""Unit directions of the six pulses, in the palm frame, in the order they are applied."""


class EpisodePhase(enum.IntEnum):
    """A task's phases, in order (each task's schedule has its own)."""

    label: str
    """The phase's name in lower case, as ``info["phase"]`` reports it (set once per member:
    the env reads it every step)."""

    def __init__(self, value: int) -> None:
        self.label = self.name.lower()


class Phase(EpisodePhase):
    """The phases of the in-hand episode (``ToolGrasp-v0``, ``ToolGraspHold-v0``)."""

    CLOSE = 0
    RELEASE = 1
    PERTURB = 2
    OPERATE = 3


class TablePhase(EpisodePhase):
    """The phases of the table episode (``ToolGraspTable-v0``)."""

    GRASP = 0
    LIFT = 1
    HOLD = 2
    PERTURB = 3
    OPERATE = 4


def control_steps(seconds: float, dt: float) -> int:
    """A phase of ``seconds`` in whole control steps of ``dt`` (at least one)."""
    return max(1, round(seconds / dt))


class PhaseSchedule(Protocol):
    """What the task objects read of a schedule (both schedules below provide it)."""

    @property
    def pulse(self) -> int: ...
    @property
    def operate(self) -> int: ...
    @property
    def reference_step(self) -> int: ...
    @property
    def perturb_start(self) -> int: ...
    @property
    def operate_start(self) -> int: ...
    @property
    def length(self) -> int: ...
    def phase(self, step: int) -> EpisodePhase: ...
    def progress(self, step: int) -> float: ...
    def pulse_index(self, step: int) -> int: ...


class _PulsesThenOperate:
    """What both schedules end with: the six pulses from ``perturb_start``, then the operate
    phase."""

    pulse: int
    operate: int

    @property
    def perturb_start(self) -> int:
        raise NotImplementedError

    @property
    def operate_start(self) -> int:
        return self.perturb_start + 6 * self.pulse

    @property
    def length(self) -> int:
        """Control steps in a full episode."""
        return self.operate_start + self.operate

    def pulse_index(self, step: int) -> int:
        """Which of the six pulses acts during ``step`` (-1 outside the perturb phase)."""
        if not self.perturb_start <= step < self.operate_start:
            return -1
        return (step - self.perturb_start) // self.pulse


@dataclass(frozen=True)
class Schedule(_PulsesThenOperate):
    """Phase boundaries in control steps."""

    close: int
    release: int
    pulse: int
    operate: int

    @classmethod
    def from_config(cls, config: HoldConfig, dt: float) -> Schedule:
        times = (config.close_time, config.release_time, config.pulse_time, config.operate_time)
        return cls(*(control_steps(t, dt) for t in times))

    @property
    def release_start(self) -> int:
        return self.close

    @property
    def reference_step(self) -> int:
        """The control step before whose physics the tool's pose in the palm is taken as the
        reference it must keep (the moment of release)."""
        return self.release_start

    @property
    def perturb_start(self) -> int:
        return self.close + self.release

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


@dataclass(frozen=True)
class TableSchedule(_PulsesThenOperate):
    """Phase boundaries of the table episode in control steps: grasp, lift, hold, six
    pulses, operate."""

    grasp: int
    lift: int
    hold: int
    pulse: int
    operate: int

    @classmethod
    def from_config(cls, config: TableConfig, dt: float) -> TableSchedule:
        times = (
            config.grasp_time,
            config.lift_time,
            config.hold_time,
            config.pulse_time,
            config.operate_time,
        )
        return cls(*(control_steps(t, dt) for t in times))

    @property
    def hold_start(self) -> int:
        return self.grasp + self.lift

    @property
    def reference_step(self) -> int:
        """The step before whose physics the tool's pose in the palm becomes the reference:
        the start of the hold phase (the tool lifted)."""
        return self.hold_start

    @property
    def perturb_start(self) -> int:
        return self.hold_start + self.hold

    def _starts_lengths(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        starts = (0, self.grasp, self.hold_start, self.perturb_start, self.operate_start)
        lengths = (self.grasp, self.lift, self.hold, 6 * self.pulse, self.operate)
        return starts, lengths

    def phase_steps(self, phase: TablePhase) -> int:
        """Control steps in ``phase`` (the perturb phase: all six pulses)."""
        return self._starts_lengths()[1][phase]

    def phase(self, step: int) -> TablePhase:
        starts, _ = self._starts_lengths()
        index = sum(1 for start in starts[1:] if step >= start)
        return TablePhase(index)

    def progress(self, step: int) -> float:
        starts, lengths = self._starts_lengths()
        phase = self.phase(step)
        return (step + 1 - starts[phase]) / lengths[phase]
