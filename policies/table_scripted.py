"""The table task's scripted baseline: move the open hand onto the tool's centre, close, lift.

It knows where the tool is (the observation's ``tool_table_pos``) and nothing else about it:
it keeps the palm facing down as the episode starts it, brings the palm's grasp site above
the tool frame's origin, lowers it onto the tool (to the tool's envelope radius above the
origin), closes every finger as :class:`~policies.scripted.ScriptedClosePolicy` does, and
lifts. The wrist's motion follows from the observation alone, so the policy carries no state
between steps.
"""

from __future__ import annotations

import numpy as np

from hand_env.arm import WristController
from hand_env.hand import GRASP_SITE, WRIST_BODY, load_hand_model
from hand_env.observation import TABLE_OBSERVATION_STRUCTURE
from hand_env.tasks.schedule import TablePhase
from policies.scripted import closed_hand_action

__all__ = ["CentreGraspPolicy", "grasp_site_in_wrist", "wrist_action_toward"]

_APPROACH_HEIGHT = 0.05  # (m) the grasp site waits this far above the tool before lowering
_ALIGNED = 0.01  # (m) horizontal error below which the hand lowers
_CLOSE_AT = 0.6  # fraction of the grasp phase after which the fingers close
_LIFT_ACTION = 0.6  # wrist z action through the lift phase: 15 cm in 1 s at the defaults


def grasp_site_in_wrist() -> np.ndarray:
    """(3,) the palm's grasp site in the wrist frame (m)."""
    import mujoco

    model = load_hand_model()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, GRASP_SITE)
    wrist = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, WRIST_BODY)
    rot = data.xmat[wrist].reshape(3, 3)
    return np.asarray(rot.T @ (data.site_xpos[site] - data.xpos[wrist]))


def _quat_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = (float(v) for v in q / np.linalg.norm(q))
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def wrist_action_toward(
    observation: np.ndarray, site_target: np.ndarray, site_in_wrist: np.ndarray, max_step: float
) -> np.ndarray:
    """(6,) the wrist action that moves the grasp site toward ``site_target`` (m, table frame)
    without turning the hand: the position error in units of ``max_step`` (m per step),
    clipped to [-1, 1]."""
    s = TABLE_OBSERVATION_STRUCTURE
    wrist_pos = observation[s["wrist_pos"]].astype(np.float64)
    rot = _quat_to_matrix(observation[s["wrist_quat"]].astype(np.float64))
    site = wrist_pos + rot @ site_in_wrist
    action = np.zeros(WristController.action_dim)
    action[:3] = np.clip((np.asarray(site_target) - site) / max_step, -1.0, 1.0)
    return action


class CentreGraspPolicy:
    """Onto the tool's centre, close, lift (see the module docstring); SB3-like ``predict``.

    Args:
        joint_names: ``env.unwrapped.joint_names`` (the closed hand's joint order).
        max_step: ``env.unwrapped.controller.wrist.max_step`` (m per step at wrist action 1).
        open_action: (21,) the open hand's normalized joint action.
    """

    def __init__(
        self, joint_names: tuple[str, ...], max_step: float, open_action: np.ndarray
    ) -> None:
        self.closed = closed_hand_action(joint_names)
        self.open = np.asarray(open_action, dtype=np.float32)
        self.max_step = max_step
        self.site_in_wrist = grasp_site_in_wrist()

    @classmethod
    def for_env(cls, env: object) -> CentreGraspPolicy:
        """The policy for a ``ToolGraspTable-v0`` env (wrapped or not) in joint mode."""
        from hand_env.table_env import ToolGraspTableEnv

        base = getattr(env, "unwrapped", env)
        if not isinstance(base, ToolGraspTableEnv) or base.config.action_mode != "joint":
            raise ValueError(
                f"{env!r}: expected a ToolGraspTable-v0 env in joint mode (the centre grasp "
                "commands joint targets)"
            )
        wrist = base.controller.wrist  # type: ignore[attr-defined]
        flat = base.codec.joints_to_action(base._world.hand.flat_posture)
        return cls(base.joint_names, wrist.max_step, flat)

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
            rot = _quat_to_matrix(obs[s["wrist_quat"]])
            site = obs[s["wrist_pos"]] + rot @ self.site_in_wrist
            if np.linalg.norm(site[:2] - tool[:2]) < _ALIGNED:
                target[2] = tool[2] + radius
            if progress < _CLOSE_AT:
                fingers = self.open
            wrist = wrist_action_toward(obs, target, self.site_in_wrist, self.max_step)
        elif phase == TablePhase.LIFT:
            wrist = np.zeros(6)
            wrist[2] = _LIFT_ACTION  # straight up
        else:
            wrist = np.zeros(6)
        return np.concatenate([wrist, fingers]).astype(np.float32)

    def predict(
        self,
        observation: np.ndarray,
        state: object = None,
        episode_start: object = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        obs = np.asarray(observation)
        if obs.ndim == 1:
            return self.act(obs), None
        return np.stack([self.act(o) for o in obs]), None
