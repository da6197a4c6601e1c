"""Stepping a ToolGrasp world: one control step of physics, and the actuator index."""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["advance_physics", "index_or_slice"]

_NO_SENSORS = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


def advance_physics(model: mujoco.MjModel, data: mujoco.MjData, frame_skip: int) -> None:
    """One control step of physics: ``frame_skip`` physics steps from a state whose position
    and velocity stages are computed (``mj_step1`` has run), leaving them computed, sensors
    included, for the state it ends in.

    ``mj_step2``, then ``frame_skip - 1`` x ``mj_step``, then ``mj_step1`` does the work of
    ``frame_skip`` ``mj_step`` calls, bit for bit. Sensors do not act on the dynamics, and
    only their values at the step's end are read (the observation and the task's
    judgements): the position and velocity sensors of the end state (``mj_step1``) and the
    acceleration-stage ones (touch, contact counts) of the last physics step, as every
    ``mj_step`` leaves them. So the sensors are switched off (``mjDSBL_SENSOR``) for every
    physics step before the last, where MuJoCo would compute values that the next step
    overwrites; states and sensor values stay bit for bit those of ``frame_skip``
    ``mj_step`` calls. The model's own disable flags are restored, also after an error."""
    if frame_skip == 1:
        mujoco.mj_step2(model, data)
        mujoco.mj_step1(model, data)
        return
    opt = model.opt
    flags = opt.disableflags
    opt.disableflags = flags | _NO_SENSORS
    try:
        mujoco.mj_step2(model, data)
        if frame_skip > 2:
            mujoco.mj_step(model, data, nstep=frame_skip - 2)
    finally:
        opt.disableflags = flags
    mujoco.mj_step(model, data)
    mujoco.mj_step1(model, data)


def index_or_slice(index: np.ndarray) -> np.ndarray | slice:
    """``index`` as a slice when it is a contiguous ascending run (a slice's write into
    ``ctrl`` costs less than a fancy-indexed one), else unchanged."""
    start = int(index[0]) if len(index) else 0
    if np.array_equal(index, np.arange(start, start + len(index))):
        return slice(start, start + len(index))
    return index
