"""Where MuJoCo's runtime warnings go: a Python warning category and a logger, not a file.

MuJoCo's default warning handler prints to stdout and appends to ``MUJOCO_LOG.TXT`` in the
working directory. :func:`install_mujoco_warning_handler` (called when a
:class:`~hand_env.env.ToolGraspEnv` is built) replaces it, unless the process already has a
handler of its own, with one that keeps the latest messages for the env to report and passes
each to the ``hand_env.mujoco`` logger. The env then raises a :class:`PhysicsWarning` naming the
episode's tool, once per episode in which MuJoCo warned (the episode is truncated there, as
``info["physics_warning"]`` says).

The handler never raises: MuJoCo calls it from inside ``mj_step``, where a Python exception
(a ``warnings`` filter set to ``error``, say) could not unwind through the C code.
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from collections import deque

import mujoco
import numpy as np

__all__ = [
    "PhysicsWarning",
    "WarningWatch",
    "install_mujoco_warning_handler",
    "recent_mujoco_messages",
]

LOGGER = logging.getLogger("hand_env.mujoco")
_MESSAGES: deque[str] = deque(maxlen=8)


class PhysicsWarning(RuntimeWarning):
    """MuJoCo warned during a ToolGrasp episode (an unstable state, a full contact buffer)."""


def _on_mujoco_warning(message: str) -> None:
    text = message.strip()
    _MESSAGES.append(text)
    with contextlib.suppress(Exception):  # a broken log handler must not unwind through mj_step
        LOGGER.warning("MuJoCo: %s", text)


def install_mujoco_warning_handler() -> bool:
    """Route MuJoCo's warnings to :data:`LOGGER` and the env (no ``MUJOCO_LOG.TXT``).

    Returns True when ours is installed (now or before), False when the process had already
    installed a handler of its own, which is then left alone."""
    current = mujoco.get_mju_user_warning()
    if current is None:
        mujoco.set_mju_user_warning(_on_mujoco_warning)
        return True
    return current is _on_mujoco_warning


def recent_mujoco_messages() -> list[str]:
    """MuJoCo's warning texts since the last call (oldest first; at most the last 8)."""
    out = list(_MESSAGES)
    _MESSAGES.clear()
    return out


class WarningWatch:
    """MuJoCo's warning counters of one episode's MjData, checked after each step."""

    def __init__(self) -> None:
        self._counts: np.ndarray | None = None  # a live view into the watched MjData
        self._seen = b""  # the counters' bytes at the last check

    def start(self, data: mujoco.MjData) -> None:
        """Watch ``data`` from now on (a live view of ``mjData.warning[].number``)."""
        self._counts = data.warning.number
        self._seen = self._counts.tobytes()

    def check(self, time: float, tool: object) -> str:
        """A new MuJoCo warning since the last check, or "" (the common case costs a copy of
        the counters' bytes and a comparison, less than any numpy reduction); a new one is also
        raised as a :class:`PhysicsWarning` naming the episode's ``time`` (s) and ``tool``, at
        the caller of the caller (the env's ``step``'s caller). MuJoCo's own checks of qpos,
        qvel and qacc (NaN, inf or huge values: mjWARN_BADQPOS / BADQVEL / BADQACC) reset the
        state and count a warning, so a non-finite state shows here too."""
        counts = self._counts
        assert counts is not None, "WarningWatch.check before start"
        seen = counts.tobytes()
        if seen == self._seen:
            return ""
        self._seen = seen
        names = [mujoco.mjtWarning(i).name for i, n in enumerate(counts) if n > 0]
        texts = recent_mujoco_messages()
        message = "MuJoCo warning: " + ", ".join(names) + (f" ({texts[-1]})" if texts else "")
        warnings.warn(
            f"{message} at t = {time:.2f} s of an episode with {tool!r}; the episode is "
            "truncated (info['physics_warning'])",
            PhysicsWarning,
            stacklevel=3,
        )
        return message
