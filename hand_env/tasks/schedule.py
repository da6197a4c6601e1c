"""The phase schedule of a ToolGrasp episode, in control steps.

The hold episode runs through four phases, each a whole number of control steps:

1. ``close`` (``close_time``): the tool hangs on its support; the policy shapes the fingers.
2. ``release`` (``release_time``): the support lets go; gravity acts.
3. ``perturb`` (six pulses of ``pulse_time``): a force as large as the tool's weight (times
   ``perturb_scale``) pushes the tool's centre of mass along +x, -x, +y, -y, +z, -z of the
   palm frame in turn.
4. ``operate`` (``operate_time``): clamps must be squeezed to the target opening, triggers
   pulled to the target travel; other tools are just held.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from hand_env.tasks.config import TaskConfig

__all__ = ["PERTURB_DIRECTIONS", "Phase", "Schedule"]

PERTURB_DIRECTIONS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float
)
"""Unit directions of the six pulses, in the palm frame, in the order they are applied."""


class Phase(enum.IntEnum):
    CLOSE = 0
    RELEASE = 1
    PERTURB = 2
    OPERATE = 3

    @property
    def label(self) -> str:
        return self.name.lower()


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
