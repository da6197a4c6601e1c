"""The ToolGrasp observation: its layout, its bounds and its assembly.

The first six slices are MuJoCo sensors of the world (read by index from ``sensordata``); the
rest are the tool's state, the episode's command and constants, and the phase clock. Every
observation is clipped to its bounds and returned as a fresh float32 array.
"""

from __future__ import annotations

import numpy as np

from hand_env.hand import FINGERS
from hand_env.tasks.schedule import Phase
from hand_env.tools.base import ENVELOPE_RADIUS_MAX, ToolFeatures

__all__ = ["OBSERVATION_STRUCTURE", "ObservationBuilder", "features_from_observation"]

_N_JOINTS = 21
_QPOS_MARGIN = 0.1  # (rad) contacts can push a joint slightly past its limit
_FINGERTIP_BOUND = 0.25  # (m) every fingertip stays inside this box around the wrist
_TOOL_POS_BOUND = 0.5  # (m) tool positions relative to the palm are clipped to this box
_QVEL_BOUND = 100.0  # (rad/s) far above what the damped finger servos reach; clipped
_TOUCH_BOUND = 200.0  # (N) ten times a fingertip's force; clipped

LAYOUT: dict[str, int] = {
    "qpos": _N_JOINTS,
    "qvel": _N_JOINTS,
    "fingertips": 3 * len(FINGERS),
    "tool_pos": 3,
    "tool_quat": 4,
    "touch": len(FINGERS) + 1,
    "tool_state": 1,
    "target_state": 1,
    "tool_type": 3,
    "open_state": 1,
    "envelope_radius": 1,
    "phase": len(Phase),
    "phase_progress": 1,
}
"""Observation slices in order, with their sizes."""

SENSED = ("qpos", "qvel", "fingertips", "tool_pos", "tool_quat", "touch")
"""The slices that come straight from MuJoCo sensors, in order."""


def _slices(layout: dict[str, int]) -> dict[str, slice]:
    out, start = {}, 0
    for name, size in layout.items():
        out[name] = slice(start, start + size)
        start += size
    return out


OBSERVATION_STRUCTURE: dict[str, slice] = _slices(LAYOUT)
"""Slices of the ToolGrasp observation by name (the same as each env's
``observation_structure``)."""
OBSERVATION_SIZE = OBSERVATION_STRUCTURE["phase_progress"].stop


def features_from_observation(observation: np.ndarray) -> np.ndarray:
    """(n, 3) or (3,) [tool type 1-3, open state, envelope radius] read from observations."""
    obs = np.asarray(observation, dtype=np.float64)
    s = OBSERVATION_STRUCTURE
    if obs.shape[-1] != OBSERVATION_SIZE:
        raise ValueError(
            f"observation of shape {obs.shape}: expected (..., {OBSERVATION_SIZE}) "
            "ToolGrasp-v0 observations"
        )
    tool_type = obs[..., s["tool_type"]].argmax(axis=-1) + 1.0
    return np.stack(
        [tool_type, obs[..., s["open_state"]][..., 0], obs[..., s["envelope_radius"]][..., 0]],
        axis=-1,
    )


class ObservationBuilder:
    """Assembles observations into one buffer; ``low`` / ``high`` are the bounds."""

    def __init__(self, joint_range: np.ndarray) -> None:
        s = self.structure = dict(OBSERVATION_STRUCTURE)
        self._obs = np.zeros(OBSERVATION_SIZE)
        self._clipped = np.zeros(OBSERVATION_SIZE)
        self._n_sensed = sum(LAYOUT[name] for name in SENSED)
        self._i_tool_state = s["tool_state"].start
        self._i_progress = s["phase_progress"].start
        self._phase = s["phase"]
        self.low, self.high = self._bounds(np.asarray(joint_range))

    def _bounds(self, joint_range: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.structure
        lo = np.zeros(OBSERVATION_SIZE)
        hi = np.zeros(OBSERVATION_SIZE)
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
        return lo, hi

    def set_episode_constants(self, features: ToolFeatures, target_state: float) -> None:
        """The entries that stay fixed through an episode."""
        s, o = self.structure, self._obs
        o[s["tool_type"]] = 0.0
        o[s["tool_type"].start + int(features.tool_type) - 1] = 1.0
        o[s["open_state"]] = features.open_state
        o[s["envelope_radius"]] = features.envelope_radius
        o[s["target_state"]] = target_state

    def build(
        self,
        sensordata: np.ndarray,
        sensor_index: np.ndarray,
        tool_state: float,
        phase: Phase,
        progress: float,
    ) -> np.ndarray:
        """A fresh float32 observation (never a view of an internal buffer)."""
        o = self._obs
        np.take(sensordata, sensor_index, out=o[: self._n_sensed])
        o[self._i_tool_state] = tool_state
        o[self._phase] = 0.0
        o[self._phase.start + int(phase)] = 1.0
        o[self._i_progress] = min(1.0, progress)
        np.clip(o, self.low, self.high, out=self._clipped)
        return self._clipped.astype(np.float32)
