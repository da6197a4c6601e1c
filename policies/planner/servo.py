"""The trigger servo: closed-loop control of a commanded trigger on top of an open-loop grasp.

The planner's plan and the BPNN's fingertips are one posture, held for the whole episode. A
trigger commanded to half travel is held by the index alone against its spring, within 0.2
of its travel (about 2 mm) either way: a grasp that settles the gun in the palm by a
millimetre or two, or a fingertip target a few millimetres off, moves it out of tolerance.
The servo reads the trigger's observed state and its command (the observation's
``tool_state`` and ``target_state``) and bends the index toward the closed hand while the
trigger lags the command, and straightens it while the trigger leads. Every control step
from ``start`` of the close phase on:

    u <- clip(u + gain * (target - state), -limit, limit)
    action[index] <- clip(action[index] + u * (closed[index] - open[index]), -1, 1)

where ``closed`` and ``open`` are the closed and the open hand's actions in the env's action
mode (joint targets, or fingertip targets) and ``index`` the index finger's flexion joints
(or its fingertip's three coordinates). It acts on guns commanded to a pull (a target of
:data:`~hand_env.tasks.CARRY_BELOW` or more); every other tool, and a carried gun, gets the
action unchanged. The planner scores its candidates through it (``TeacherConfig.servo``),
so the knowledge base's plans are searched and validated as the benchmark executes them.

On the table (:meth:`TriggerServo.for_table`) the same law corrects the fingers' part of the
27-value action, reading the table's observation, from ``start`` of the grasp phase on: the
table planner's side grasps of a standing gun go through it, and those of a standing clamp
through :class:`ClampServo`, which squeezes every finger while the clamp is open wider than
commanded.

Clamps are left alone: acting on the fingers of a clamp's moving handle in the same way (the
opening against its command) lost more clamps than it saved (``docs/notes/measurements.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hand_env.control.ik import FingertipIK
from hand_env.sim.hand import FINGERS, HandIndex, load_hand_model
from hand_env.tasks import CARRY_BELOW, OBSERVATION_STRUCTURE
from hand_env.tools.base import ToolType
from policies.base import PolicyBase
from policies.baselines.fist import closed_hand_action

__all__ = ["ClampServo", "ServoConfig", "ServoedPolicy", "TriggerServo"]

_S = OBSERVATION_STRUCTURE
_GUN = int(ToolType.GUN)


@dataclass(frozen=True)
class ServoConfig:
    """Attributes:
    gain: the change of ``u`` per control step per unit of trigger error (a fraction of the
        way from the open hand's action to the closed hand's).
    limit: the largest ``|u|``.
    start: the fraction of the close phase after which the servo acts (before it, the
        fingers are still closing onto the gun and the trigger's error says nothing).
    """

    gain: float = 0.02
    limit: float = 0.3
    start: float = 0.5

    def __post_init__(self) -> None:
        for name, high in (("gain", math.inf), ("limit", 1.0), ("start", 1.0)):
            value = getattr(self, name)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not (ok and math.isfinite(value) and 0.0 <= value <= high):
                bound = "a finite number >= 0" if high == math.inf else f"a number in [0, {high}]"
                raise ValueError(f"ServoConfig {name} = {value!r}: expected {bound}")


class TriggerServo:
    """The servo of one env's action mode (see the module docstring); :meth:`for_env` makes
    it for a ``ToolGrasp-v0`` env, :meth:`for_table` for a ``ToolGraspTable-v0`` one.

    Args:
        closed, open_hand: the closed and the open hand's actions, of the action's shape.
        index_mask: which action coordinates the index finger's flexion is.
        config: gain, limit and start.
    """

    tool_type: int = _GUN
    """The tool type (``ToolType``) the servo acts on."""

    def __init__(
        self,
        closed: np.ndarray,
        open_hand: np.ndarray,
        index_mask: np.ndarray,
        config: ServoConfig | None = None,
        structure: dict[str, slice] | None = None,
    ) -> None:
        closed = np.asarray(closed, dtype=np.float64)
        open_hand = np.asarray(open_hand, dtype=np.float64)
        mask = np.asarray(index_mask, dtype=bool)
        if closed.ndim != 1 or closed.shape != open_hand.shape or closed.shape != mask.shape:
            raise ValueError(
                f"closed {closed.shape}, open_hand {open_hand.shape} and index_mask "
                f"{mask.shape}: expected three arrays of one action's shape"
            )
        self.config = config or ServoConfig()
        self._direction = np.where(mask, closed - open_hand, 0.0)  # per unit of u
        self._u = 0.0
        s = _S if structure is None else structure  # the observation's slices
        self._size = s["phase_progress"].stop
        self._target, self._state = s["target_state"].start, s["tool_state"].start
        self._tool, self._phase = s["tool_type"].start + self.tool_type - 1, s["phase"].start
        self._progress = s["phase_progress"].start

    @classmethod
    def for_table(cls, env: Any, config: ServoConfig | None = None) -> TriggerServo:
        """The servo of a ``ToolGraspTable-v0`` env in joint mode: the index's flexion
        targets of the fingers' part of the action (the wrist's six values untouched)."""
        from hand_env.env import ToolGraspEnv
        from hand_env.tasks import TABLE_OBSERVATION_STRUCTURE

        base = getattr(env, "unwrapped", env)
        if (
            not isinstance(base, ToolGraspEnv)
            or base.config.task != "table"
            or base.config.action_mode != "joint"
        ):
            raise ValueError(
                f"the table's trigger servo acts in ToolGraspTable-v0 in joint mode, got {base!r}"
            )
        hand = HandIndex(load_hand_model())
        wrist = np.zeros(6)
        closed = np.concatenate([wrist, closed_hand_action(hand.joint_names)])
        open_hand = np.concatenate([wrist, base.codec.joints_to_action(hand.open_posture)])
        mask = np.array([False] * 6 + [cls._flexes(n) for n in hand.joint_names])
        return cls(closed, open_hand, mask, config, TABLE_OBSERVATION_STRUCTURE)

    @classmethod
    def for_env(cls, env: Any, config: ServoConfig | None = None) -> TriggerServo:
        """The servo of ``env`` (a ToolGrasp-v0 env, possibly wrapped), in its action mode."""
        from hand_env.env import ToolGraspEnv

        base = getattr(env, "unwrapped", env)
        if not isinstance(base, ToolGraspEnv) or base.config.task == "table":
            raise ValueError(
                f"the trigger servo acts in ToolGrasp-v0 (the in-hand tasks), got {base!r}"
            )
        model = load_hand_model()
        hand = HandIndex(model)
        closed_action = closed_hand_action(hand.joint_names)
        open_action = base.codec.joints_to_action(hand.open_posture)
        if base.config.action_mode == "joint":
            mask = np.array([cls._flexes(n) for n in hand.joint_names])
            return cls(closed_action, open_action, mask, config)
        ik = FingertipIK(model)
        closed_q = base.codec.action_to_joints(closed_action)
        closed_tips = base.codec.targets_to_units(ik.fingertips(closed_q))
        open_tips = base.codec.targets_to_units(ik.fingertips(hand.open_posture))
        mask = np.repeat(np.array(FINGERS) == "index", 3)
        return cls(closed_tips, open_tips, mask, config)

    def reset(self) -> None:
        """Forget the correction (at an episode's start)."""
        self._u = 0.0

    @staticmethod
    def _flexes(joint: str) -> bool:
        """Whether the servo bends ``joint`` (the index's flexion joints)."""
        return joint.startswith("rh_index_") and not joint.endswith("_abd")

    @staticmethod
    def _acts_on(target: float) -> bool:
        """Whether a command needs the servo: a pull, not a carry."""
        return target >= CARRY_BELOW

    @staticmethod
    def _lag(target: float, state: float) -> float:
        """How far the tool's state lags the command, in the direction the fingers close."""
        return target - state

    def correct(self, observation: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The action corrected for this step's observation (float32, in [-1, 1]); updates
        the servo's state. Call once per control step, with the step's observation."""
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape != (self._size,):
            raise ValueError(
                f"observation of shape {obs.shape}: the trigger servo reads one observation "
                f"of the env it was made for, shape ({self._size},)"
            )
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._direction.shape:
            raise ValueError(
                f"action of shape {a.shape}: expected {self._direction.shape} (the env's "
                "action mode the servo was made for)"
            )
        target = float(obs[self._target])
        if obs[self._tool] != 1.0 or not self._acts_on(target):
            return np.clip(a, -1.0, 1.0).astype(np.float32)
        closing = obs[self._phase] == 1.0
        if not closing or obs[self._progress] > self.config.start:
            error = self._lag(target, float(obs[self._state]))
            limit = self.config.limit
            self._u = min(limit, max(-limit, self._u + self.config.gain * error))
        return np.clip(a + self._u * self._direction, -1.0, 1.0).astype(np.float32)


class ClampServo(TriggerServo):
    """The same law for a clamp's opening: every finger squeezes harder while the clamp is
    open wider than its command and eases while it is shut tighter. The table planner's side
    grasps of a standing clamp go through it (:meth:`for_table`); in the hand it is not used
    (see the module docstring)."""

    tool_type = int(ToolType.CLAMP)

    @classmethod
    def for_env(cls, env: Any, config: ServoConfig | None = None) -> TriggerServo:
        raise ValueError(
            "the clamp servo acts on the table alone (ClampServo.for_table): in the hand it "
            "lost more clamps than it saved"
        )

    @staticmethod
    def _flexes(joint: str) -> bool:
        return not joint.endswith("_abd")  # every flexion joint, the thumb's included

    @staticmethod
    def _acts_on(target: float) -> bool:
        return True

    @staticmethod
    def _lag(target: float, state: float) -> float:
        return state - target  # open wider than commanded: squeeze


class ServoedPolicy(PolicyBase):
    """A policy whose every action goes through a :class:`TriggerServo`, with the same
    SB3-like ``predict``; the servo is reset at each episode's first observation (its phase
    progress 0). Other attributes are the wrapped policy's."""

    def __init__(self, policy: Any, servo: TriggerServo) -> None:
        self.policy = policy
        self.servo = servo

    @classmethod
    def for_env(cls, policy: Any, env: Any, config: ServoConfig | None = None) -> ServoedPolicy:
        """``policy`` acting in ``env`` through the servo of ``env``'s action mode."""
        return cls(policy, TriggerServo.for_env(env, config))

    def reset(self) -> None:
        self.servo.reset()
        reset = getattr(self.policy, "reset", None)
        if callable(reset):
            reset()

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        if observation.ndim != 1:
            raise ValueError(
                f"observation of shape {observation.shape}: a servoed policy acts in one env "
                "(the servo keeps state per episode), one observation at a time"
            )
        action, _ = self.policy.predict(observation, episode_start=np.array([first]))
        if first:
            self.servo.reset()
        return self.servo.correct(observation, action)

    def __getattr__(self, name: str) -> Any:
        if name in ("policy", "servo"):  # not set yet (unpickling)
            raise AttributeError(name)
        return getattr(self.policy, name)
