"""The table task's scripted baseline: move the open hand onto the tool's centre, close, lift.

It knows where the tool is (the observation's ``tool_table_pos``) and nothing else about it:
it keeps the palm facing down as the episode starts it, brings the palm's grasp site above
the tool frame's origin, lowers it onto the tool (to the tool's envelope radius above the
origin), closes every finger as :class:`~policies.baselines.fist.ScriptedClosePolicy` does, and
lifts. The wrist's motion follows from the observation alone, so the policy carries no state
between steps.
"""

from __future__ import annotations

import numpy as np

from hand_env.sim.arm import WristController
from hand_env.sim.readouts import quat_to_matrix
from hand_env.tasks import TABLE_OBSERVATION_STRUCTURE
from hand_env.tasks.schedule import TablePhase
from policies.base import PolicyBase
from policies.baselines.fist import closed_hand_action

__all__ = ["CentreGraspPolicy"]

_APPROACH_HEIGHT = 0.05  # (m) the grasp site waits this far above the tool before lowering
_ALIGNED = 0.01  # (m) horizontal error below which the hand lowers
_CLOSE_AT = 0.6  # fraction of the grasp phase after which the fingers close
_LIFT_ACTION = 0.6  # wrist z action through the lift phase: 15 cm in 1 s at the defaults


class CentreGraspPolicy(PolicyBase):
    """Onto the tool's centre, close, lift (see the module docstring); SB3-like ``predict``.

    Args:
        joint_names: ``env.unwrapped.joint_names`` (the closed hand's joint order).
        max_step: ``env.unwrapped.controller.wrist.max_step`` (m per step at wrist action 1).
        open_action: (21,) the open hand's normalized joint action.
        site_in_wrist: (3,) the palm's grasp site in the wrist frame (m,
            ``HandIndex.grasp_site_position``).
    """

    def __init__(
        self,
        joint_names: tuple[str, ...],
        max_step: float,
        open_action: np.ndarray,
        site_in_wrist: np.ndarray,
    ) -> None:
        self.closed = closed_hand_action(joint_names)
        self.open = np.asarray(open_action, dtype=np.float32)
        self.max_step = max_step
        self.site_in_wrist = np.asarray(site_in_wrist, dtype=np.float64)

    @classmethod
    def for_env(cls, env: object) -> CentreGraspPolicy:
        """The policy for a ``ToolGraspTable-v0`` env (wrapped or not) in joint mode."""
        from hand_env.env import ToolGraspEnv

        base = getattr(env, "unwrapped", env)
        if (
            not (isinstance(base, ToolGraspEnv) and base.config.task == "table")
            or base.config.action_mode != "joint"
        ):
            raise ValueError(
                f"{env!r}: expected a ToolGraspTable-v0 env in joint mode (the centre grasp "
                "commands joint targets)"
            )
        wrist = base.controller.wrist  # type: ignore[attr-defined]
        hand = base.world.hand
        flat = base.codec.joints_to_action(base.task.start_posture(hand))
        return cls(base.joint_names, wrist.max_step, flat, hand.grasp_site_position)

    def act(self, observation: np.ndarray) -> np.ndarray:
        """(27,) the action for one table observation (97 values)."""
        s = TABLE_OBSERVATION_STRUCTURE
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape != (s["phase_progress"].stop,):
            raise ValueError(
                f"observation of shape {obs.shape}: expected ({s['phase_progress'].stop},), "
                "a ToolGraspTable-v0 observation"
            )
        phase = TablePhase(int(np.argmax(obs[s["phase"]])))
        progress = float(obs[s["phase_progress"]][0])
        tool = obs[s["tool_table_pos"]]
        radius = float(obs[s["envelope_radius"]][0])
        fingers = self.closed
        if phase == TablePhase.GRASP:
            target = tool + [0.0, 0.0, radius + _APPROACH_HEIGHT]
            rot = quat_to_matrix(obs[s["wrist_quat"]])
            site = obs[s["wrist_pos"]] + rot @ self.site_in_wrist
            if np.linalg.norm(site[:2] - tool[:2]) < _ALIGNED:
                target[2] = tool[2] + radius
            if progress < _CLOSE_AT:
                fingers = self.open
            # the grasp site toward the target without turning the hand: the error in
            # units of the largest step
            wrist = np.zeros(WristController.action_dim)
            wrist[:3] = np.clip((target - site) / self.max_step, -1.0, 1.0)
        elif phase == TablePhase.LIFT:
            wrist = np.zeros(6)
            wrist[2] = _LIFT_ACTION  # straight up
        else:
            wrist = np.zeros(6)
        return np.concatenate([wrist, fingers]).astype(np.float32)

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        if observation.ndim == 1:
            return self.act(observation)
        return np.stack([self.act(o) for o in observation])
