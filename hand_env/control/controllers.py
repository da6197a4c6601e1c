"""The two action modes and the one action codec that every part of ToolGrasp uses.

:class:`ActionCodec` converts between physical commands and normalized actions in [-1, 1]:

- joint targets (rad) <-> joint actions: each actuator's control range (= its joint's range)
  mapped onto [-1, 1], ``q = mid + a * half``;
- fingertip targets (m, wrist frame) <-> fingertip actions: each finger's workspace box mapped
  onto [-1, 1] per coordinate, ``t = low + (a + 1) * half``.

The env, the planner, the BPNN and the residual wrapper all convert through it, so they agree
by construction. :class:`JointController` and :class:`FingertipController` turn one step's
action into actuator targets; the fingertip controller carries the differential-IK command
from step to step.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from hand_env.control.ik import FingertipIK
from hand_env.sim.arm import WristController
from hand_env.sim.hand import FINGERS, HandIndex, load_hand_model

__all__ = [
    "ActionCodec",
    "ActionGuard",
    "ArmController",
    "Controller",
    "FingertipController",
    "JointController",
    "check_targets",
    "finger_controller",
]

N_JOINTS = 21
N_FINGERTIP = 3 * len(FINGERS)


class ActionCodec:
    """Normalized actions <-> joint targets (rad) and fingertip targets (m, wrist frame).

    Args:
        ctrl_range: (21, 2) each finger actuator's control range (rad), low and high.
        workspace: (5, 2, 3) each finger's fingertip box (m, wrist frame), low and high.
    """

    def __init__(self, ctrl_range: np.ndarray, workspace: np.ndarray) -> None:
        ctrl_range = np.asarray(ctrl_range, dtype=np.float64)
        workspace = np.asarray(workspace, dtype=np.float64)
        if ctrl_range.shape != (N_JOINTS, 2) or workspace.shape != (len(FINGERS), 2, 3):
            raise ValueError(
                f"ctrl_range of shape {ctrl_range.shape} and workspace of shape "
                f"{workspace.shape}: expected ({N_JOINTS}, 2) and ({len(FINGERS)}, 2, 3)"
            )
        self.ctrl_range = ctrl_range
        self.workspace = workspace
        lo, hi = ctrl_range.T
        self.ctrl_mid = (lo + hi) / 2  # (21,) (rad)
        self.ctrl_half = (hi - lo) / 2  # (21,) (rad)
        self.box_low = workspace[:, 0].reshape(-1)  # (15,) (m, wrist frame)
        self.box_half = (workspace[:, 1] - workspace[:, 0]).reshape(-1) / 2  # (15,) (m)

    @staticmethod
    @cache
    def for_hand() -> ActionCodec:
        """The codec of the ToolGrasp hand (the workspace is computed once per process)."""
        model = load_hand_model()
        return ActionCodec(HandIndex(model).ctrl_range, FingertipIK(model).workspace())

    def joints_to_action(self, joint_targets: np.ndarray) -> np.ndarray:
        """(..., 21) joint targets (rad) -> float32 joint actions (outside [-1, 1] beyond the
        control range)."""
        return ((np.asarray(joint_targets) - self.ctrl_mid) / self.ctrl_half).astype(np.float32)

    def action_to_joints(self, action: np.ndarray) -> np.ndarray:
        """(..., 21) joint actions -> joint targets (rad)."""
        return self.ctrl_mid + np.asarray(action, dtype=np.float64) * self.ctrl_half

    def targets_to_units(self, targets: np.ndarray) -> np.ndarray:
        """(..., 5, 3) fingertip targets (m) -> (..., 15) float64 fingertip actions."""
        t = np.asarray(targets, dtype=np.float64)
        flat = t.reshape(*t.shape[:-2], N_FINGERTIP)
        return (flat - self.box_low) / self.box_half - 1.0

    def units_to_targets(self, units: np.ndarray) -> np.ndarray:
        """(..., 15) fingertip actions -> (..., 5, 3) fingertip targets (m, wrist frame)."""
        u = np.asarray(units, dtype=np.float64)
        flat = self.box_low + (u + 1.0) * self.box_half
        return flat.reshape(*u.shape[:-1], len(FINGERS), 3)

    def check_workspace(self, workspace: np.ndarray, what: str) -> None:
        """Refuse a ``workspace`` (of a checkpoint, say) that differs from this codec's: its
        fingertip units would mean other positions here."""
        other = np.asarray(workspace, dtype=np.float64)
        if other.shape != self.workspace.shape or not np.allclose(
            other, self.workspace, rtol=0.0, atol=1e-9
        ):
            worst = (
                float(np.abs(other - self.workspace).max())
                if other.shape == self.workspace.shape
                else float("nan")
            )
            raise ValueError(
                f"{what}: its fingertip workspace (shape {other.shape}) differs from the env's "
                f"(shape {self.workspace.shape}; largest difference {worst:.3g} m), so its "
                "fingertip actions would command other positions; retrain it for this hand"
            )


class Controller:
    """Turns one step's normalized action into the actuator targets, and converts between
    fingertip targets and actions."""

    action_dim: int
    what: str  # what the action holds, for error messages

    def reset(self) -> None:
        """Forget the previous episode's command."""

    def start(self, arm_positions: np.ndarray) -> None:
        """The episode's starting state is set: ``arm_positions`` are the arm's joint positions
        (none without an arm)."""

    def command(self, action: np.ndarray, commit: bool) -> np.ndarray:
        """Actuator targets for ``action`` (clipped to [-1, 1], float64); ``commit`` False
        leaves the controller's state as it was. The result may be an internal buffer."""
        raise NotImplementedError

    def targets_to_action(self, targets: np.ndarray) -> np.ndarray:
        """The action (float32) commanding fingertip ``targets`` ((5, 3), m, wrist frame;
        checked finite)."""
        raise NotImplementedError

    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        """(5, 3) the fingertip targets (m, wrist frame) a clipped ``action`` commands."""
        raise NotImplementedError


class ActionGuard:
    """Checks an action and clips it to [-1, 1] into a buffer that the next call reuses:
    a wrong shape or a non-finite value raises ``ValueError`` naming what was expected."""

    def __init__(self, dim: int, what: str) -> None:
        self.what = what
        self._buffer = np.zeros(dim)
        self._low, self._high = np.full(dim, -1.0), np.full(dim, 1.0)

    def __call__(self, action: np.ndarray) -> np.ndarray:
        a, shape = action, self._buffer.shape
        if type(a) is not np.ndarray or a.dtype.kind != "f" or a.shape != shape:
            a = np.asarray(action, dtype=np.float64)
            if a.shape != shape:
                raise ValueError(
                    f"action has shape {a.shape}: expected {shape} normalized {self.what} in "
                    "[-1, 1]"
                )
        # a finite dot product rules out NaN and inf cheaply (a huge finite value can
        # overflow it: only then look element by element)
        if not math.isfinite(a.dot(a)) and not bool(np.isfinite(a).all()):
            bad = np.flatnonzero(~np.isfinite(a)).tolist()
            raise ValueError(f"action has non-finite values at indices {bad}: {a[bad].tolist()}")
        # the clip as two ufuncs on array bounds (np.clip's Python wrapper and scalar bounds
        # cost more than the arithmetic)
        np.maximum(a, self._low, out=self._buffer)
        return np.minimum(self._buffer, self._high, out=self._buffer)


def check_targets(targets: np.ndarray) -> np.ndarray:
    """``targets`` as float64 (5, 3) fingertip positions, or ``ValueError``."""
    t = np.asarray(targets, dtype=np.float64)
    if t.shape != (len(FINGERS), 3) or not np.all(np.isfinite(t)):
        raise ValueError(
            f"targets of shape {t.shape}: expected finite (5, 3) fingertip positions (m, "
            "wrist frame), thumb first"
        )
    return t


class JointController(Controller):
    """``action_mode="joint"``: absolute joint position targets."""

    action_dim = N_JOINTS
    what = "joint targets"

    def __init__(self, codec: ActionCodec, ik: FingertipIK) -> None:
        self.codec = codec
        self.ik = ik
        self._ctrl = np.zeros(N_JOINTS)

    def targets_to_action(self, targets: np.ndarray) -> np.ndarray:
        """The normalized joint angles of the IK solution from the relaxed posture."""
        return self.codec.joints_to_action(self.ik.solve_command(check_targets(targets)).qpos)

    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        """The forward kinematics of the joint targets."""
        return self.ik.fingertips(self.codec.action_to_joints(action))

    def command(self, action: np.ndarray, commit: bool) -> np.ndarray:
        np.multiply(action, self.codec.ctrl_half, out=self._ctrl)
        self._ctrl += self.codec.ctrl_mid  # as action_to_joints, without temporaries
        return self._ctrl


class FingertipController(Controller):
    """``action_mode="fingertip"``: fingertip targets in the wrist frame through the IK.

    The first command of an episode is solved in full (``FingertipIK.solve_command``, as the
    planner solves its joint targets) and held while the targets stay unchanged; later, changed
    targets are tracked from the current command by ``iterations`` warm-started iterations per
    step (``FingertipIK.track``), and held again once tracking stops making progress.
    """

    action_dim = N_FINGERTIP
    what = "fingertip targets"

    def __init__(
        self, codec: ActionCodec, ik: FingertipIK, initial: np.ndarray, iterations: int
    ) -> None:
        self.codec = codec
        self.ik = ik
        self.iterations = iterations
        self._initial = np.asarray(initial, dtype=np.float64).copy()
        self.joint_command = self._initial.copy()  # (21,) the IK's current solution (rad)
        self.targets = np.full((len(FINGERS), 3), np.nan)  # last commanded (m, wrist frame)
        self._started = False
        self._settled = False

    def targets_to_action(self, targets: np.ndarray) -> np.ndarray:
        """The targets' normalized box coordinates (a target outside its finger's box gives
        values outside [-1, 1], which a step clips to the box)."""
        return self.codec.targets_to_units(check_targets(targets)).astype(np.float32)

    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        return self.codec.units_to_targets(action)

    def reset(self) -> None:
        self.joint_command = self._initial.copy()
        self.targets[:] = np.nan
        self._started = False
        self._settled = False

    def command(self, action: np.ndarray, commit: bool) -> np.ndarray:
        goal = self.codec.units_to_targets(action)  # (5, 3)
        if self._settled and np.array_equal(goal, self.targets):
            return self.joint_command
        if self._started:
            # goal is finite (a clipped action's), the command inside the limits
            q = self.ik.track_unchecked(goal, self.joint_command, self.iterations)
            # tracking is deterministic: once it makes no progress it never will for these
            # targets, so the command is held like a full solve's
            settled = q is self.joint_command
        else:
            q, settled = self.ik.solve_command(goal).qpos, True
        if commit:
            self._started = True
            self.targets = goal
            self.joint_command = q
            self._settled = settled
        return q


def finger_controller(
    action_mode: str, codec: ActionCodec, ik: FingertipIK, initial: np.ndarray, iterations: int
) -> Controller:
    """The fingers' controller of ``action_mode`` (``joint`` or ``fingertip``; ``initial``
    and ``iterations``: the fingertip controller's posture and IK iterations per step)."""
    if action_mode == "fingertip":
        return FingertipController(codec, ik, initial, iterations)
    return JointController(codec, ik)


class ArmController(Controller):
    """The table task's action: the wrist's motion, then the fingers in either mode.

    The first six action values move the wrist's target
    (:class:`~hand_env.sim.arm.WristController`); the rest go to ``fingers``. :meth:`command`
    returns the fingers' 21 targets followed by the arm's six (the env's actuators in that order).
    """

    def __init__(self, fingers: Controller, wrist: WristController) -> None:
        self.fingers = fingers
        self.wrist = wrist
        self.action_dim = wrist.action_dim + fingers.action_dim
        self.what = f"wrist motion (6) and {fingers.what}"
        self._ctrl = np.zeros(N_JOINTS + wrist.action_dim)

    def reset(self) -> None:
        self.fingers.reset()

    def start(self, arm_positions: np.ndarray) -> None:
        self.wrist.reset(arm_positions)

    def targets_to_action(self, targets: np.ndarray) -> np.ndarray:
        """The wrist's part 0 (its target stays where it is), then the fingers' action."""
        wrist = np.zeros(self.wrist.action_dim, np.float32)
        return np.concatenate([wrist, self.fingers.targets_to_action(targets)])

    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        """The targets of the action's finger part."""
        return self.fingers.action_to_targets(action[self.wrist.action_dim :])

    def command(self, action: np.ndarray, commit: bool) -> np.ndarray:
        n = self.wrist.action_dim
        self._ctrl[:N_JOINTS] = self.fingers.command(action[n:], commit)
        self._ctrl[N_JOINTS:] = self.wrist.command(action[:n], commit)
        return self._ctrl
