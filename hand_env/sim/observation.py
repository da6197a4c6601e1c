"""The ToolGrasp observation: its layout, its bounds and its assembly.

The first slices are MuJoCo sensors of the world (read by index from ``sensordata``); the
rest are the tool's state, the episode's command and constants, and the phase clock. Every
observation is clipped to its bounds and returned as a fresh float32 array. Each task names its
layout (:class:`ObservationLayout`): the in-hand one, with any sensed slices of its own after
``touch`` and as many phases as its schedule has.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from hand_env.sim.hand import FINGERS
from hand_env.sim.readouts import Readouts
from hand_env.sim.scene import ToolWorld
from hand_env.tools.base import ENVELOPE_RADIUS_MAX, ToolFeatures

__all__ = [
    "SENSED",
    "ObservationBuilder",
    "ObservationLayout",
    "features_from_observation",
]

_N_JOINTS = 21
_QPOS_MARGIN = 0.1  # (rad) contacts can push a joint slightly past its limit
_FINGERTIP_BOUND = 0.25  # (m) every fingertip stays inside this box around the wrist
_TOOL_POS_BOUND = 0.5  # (m) tool positions relative to the palm are clipped to this box
_QVEL_BOUND = 100.0  # (rad/s) far above what the damped finger servos reach; clipped
_TOUCH_BOUND = 200.0  # (N) ten times a fingertip's force; clipped

SENSED = ("qpos", "qvel", "fingertips", "tool_pos", "tool_quat", "touch")
"""The slices every observation takes straight from MuJoCo sensors, in order."""


@dataclass(frozen=True)
class ObservationLayout:
    """The slices of a task's observation, in order: the sensed ones (:data:`SENSED`, then
    ``extra_sensed``), the tool's state, the command, the BPNN features, ``phases`` one-hot
    phase entries and the phase's progress.

    Attributes:
        phases: how many phases the task's schedule has.
        extra_sensed: (name, size, bound) of each sensed slice after ``touch``: the world's
            sensor group of that name, clipped to +- bound.
    """

    phases: int
    extra_sensed: tuple[tuple[str, int, float], ...] = ()

    @cached_property
    def sizes(self) -> dict[str, int]:
        """Each slice's size, in order."""
        sizes = {
            "qpos": _N_JOINTS,
            "qvel": _N_JOINTS,
            "fingertips": 3 * len(FINGERS),
            "tool_pos": 3,
            "tool_quat": 4,
            "touch": len(FINGERS) + 1,
        }
        sizes.update({name: size for name, size, _ in self.extra_sensed})
        sizes.update(
            tool_state=1,
            target_state=1,
            tool_type=3,
            open_state=1,
            envelope_radius=1,
            phase=self.phases,
            phase_progress=1,
        )
        return sizes

    @cached_property
    def structure(self) -> dict[str, slice]:
        """Each slice by name (an env's ``observation_structure``)."""
        out, start = {}, 0
        for name, size in self.sizes.items():
            out[name] = slice(start, start + size)
            start += size
        return out

    @property
    def sensed(self) -> tuple[str, ...]:
        """The sensed slices' names, in order."""
        return SENSED + tuple(name for name, _, _ in self.extra_sensed)

    @property
    def size(self) -> int:
        return self.structure["phase_progress"].stop


def features_from_observation(
    observation: np.ndarray, structure: Mapping[str, slice]
) -> np.ndarray:
    """(n, 3) or (3,) [tool type 1-3, open state, envelope radius] read from observations
    laid out as ``structure`` (an env's ``observation_structure``)."""
    obs = np.asarray(observation, dtype=np.float64)
    size = structure["phase_progress"].stop
    if obs.ndim == 0 or obs.shape[-1] != size:
        raise ValueError(
            f"observation of shape {obs.shape}: expected (..., {size}) observations of the "
            "env whose observation_structure was given"
        )
    s = structure
    tool_type = obs[..., s["tool_type"]].argmax(axis=-1) + 1.0
    return np.stack(
        [tool_type, obs[..., s["open_state"]][..., 0], obs[..., s["envelope_radius"]][..., 0]],
        axis=-1,
    )


class ObservationBuilder:
    """Assembles observations of ``layout`` into one buffer; ``low`` / ``high`` are the
    bounds."""

    def __init__(self, joint_range: np.ndarray, layout: ObservationLayout) -> None:
        self.layout = layout
        self._readouts: dict[str, Readouts] = {}
        s = self.structure = dict(layout.structure)
        self.size = size = layout.size
        self._n_sensed = s[layout.sensed[-1]].stop
        self._obs = np.zeros(size)
        self._clipped = np.zeros(size)  # (float64)
        self._i_tool_state = s["tool_state"].start
        self._i_progress = s["phase_progress"].start
        self._phase = s["phase"]
        self.low, self.high = self._bounds(np.asarray(joint_range))

    def _bounds(self, joint_range: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.structure
        lo = np.zeros(self.size)
        hi = np.zeros(self.size)
        lo[s["qpos"]] = joint_range[:, 0] - _QPOS_MARGIN
        hi[s["qpos"]] = joint_range[:, 1] + _QPOS_MARGIN
        lo[s["fingertips"]], hi[s["fingertips"]] = -_FINGERTIP_BOUND, _FINGERTIP_BOUND
        lo[s["tool_pos"]], hi[s["tool_pos"]] = -_TOOL_POS_BOUND, _TOOL_POS_BOUND
        lo[s["tool_quat"]], hi[s["tool_quat"]] = -1.0, 1.0
        for name in (
            "tool_type",
            "open_state",
            "tool_state",
            "target_state",
            "phase",
            "phase_progress",
        ):
            lo[s[name]], hi[s[name]] = 0.0, 1.0
        lo[s["envelope_radius"]], hi[s["envelope_radius"]] = 0.0, ENVELOPE_RADIUS_MAX
        lo[s["qvel"]], hi[s["qvel"]] = -_QVEL_BOUND, _QVEL_BOUND
        lo[s["touch"]], hi[s["touch"]] = 0.0, _TOUCH_BOUND
        for name, _, bound in self.layout.extra_sensed:
            lo[s[name]], hi[s[name]] = -bound, bound
        return lo, hi

    def readouts(self, world: ToolWorld) -> Readouts:
        """The readouts of ``world`` for this layout (made and checked once per world)."""
        read = self._readouts.get(world.topology)
        if read is None or read.world is not world:
            extra = [name for name, _, _ in self.layout.extra_sensed]
            read = self._readouts[world.topology] = Readouts(world, extra)
            self.check_sensor_runs(read.observation_runs)
        return read

    def check_sensor_runs(self, sensor_runs: Sequence[tuple[slice, slice]]) -> None:
        """Raise unless ``sensor_runs`` fill the sensed slices exactly, in order (checked once
        per world: :meth:`build` trusts them)."""
        covered = [(dst.start, dst.stop, src.stop - src.start) for dst, src in sensor_runs]
        starts = [0] + [stop for _, stop, _ in covered[:-1]]
        if (
            not covered
            or [a for a, _, _ in covered] != starts
            or covered[-1][1] != self._n_sensed
            or any(b - a != n for a, b, n in covered)
        ):
            raise ValueError(
                f"sensor runs {covered} (start, stop, length): expected consecutive runs "
                f"filling the observation's first {self._n_sensed} entries"
            )

    def set_episode_constants(self, features: ToolFeatures, target_state: float) -> None:
        """The entries that stay fixed through an episode."""
        s, o = self.structure, self._obs
        o[s["tool_type"]] = 0.0
        o[s["tool_type"].start + int(features.tool_type) - 1] = 1.0
        o[s["open_state"]] = features.open_state
        o[s["envelope_radius"]] = features.envelope_radius
        o[s["target_state"]] = target_state

    def build(
        self, readouts: Readouts, tool_state: float, phase: int, progress: float
    ) -> np.ndarray:
        """A fresh float32 observation (never a view of an internal buffer) of the world
        ``readouts`` read, their sensed slices first (``Readouts.observation_runs``)."""
        o, sensordata = self._obs, readouts.data.sensordata
        for dst, src in readouts.observation_runs:  # slice copies: cheaper than one gather
            o[dst] = sensordata[src]
        o[self._i_tool_state] = tool_state
        o[self._phase] = 0.0
        o[self._phase.start + int(phase)] = 1.0
        o[self._i_progress] = min(1.0, progress)
        # clipped in float64, rounded to float32 on the way out (two ufuncs: the values of
        # clip-then-astype, without clip's Python wrapper; min commutes with the rounding)
        np.maximum(o, self.low, out=self._clipped)
        return np.minimum(self._clipped, self.high, dtype=np.float32)
