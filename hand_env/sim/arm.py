"""The arm of the table task: the wrist on six servoed joints with finite force.

In ``ToolGrasp-v0`` the wrist is a mocap body, fixed in space. On the table
(``ToolGraspTable-v0``) the wrist body instead carries six joints, in this order: slides
along world x, y, z, then hinges about the wrist's own palmar (yaw), radial (pitch) and distal
(roll) axes. Each joint has a position servo whose force or torque is bounded, and damping and
armature that stand for the arm's mass, so the hand can push on the table or the tool only as
hard as an arm would; it is never a kinematic body. The arm's own weight and the hand's are
carried by gravity compensation (``gravcomp``), as a person's shoulder carries them.

:class:`WristController` holds the wrist's target between control steps: each step's action
moves it by a bounded amount, in the world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import mujoco
import numpy as np

from hand_env.sim.hand import WRIST_BODY, load_hand_model

__all__ = [
    "ARM_JOINTS",
    "ARM_SERVO",
    "ArmServo",
    "WristController",
    "add_arm",
    "home_wrist_rotation",
]

ARM_JOINTS = (
    "arm/x",
    "arm/y",
    "arm/z",
    "arm/yaw",
    "arm/pitch",
    "arm/roll",
)
"""The wrist's joints: slides along world x, y, z (m, from the home pose), then hinges about
the wrist frame's z (palmar: yaw), x (radial: pitch) and y (distal: roll) (rad)."""


@dataclass(frozen=True)
class ArmServo:
    """Gains and limits of the wrist's six servos.

    The limits are those of a moderate human arm effort: adults push, pull and lift with one
    arm at 100-200 N statically and turn the forearm or bend the wrist at 5-10 N m, so 50 N
    and 5 N m are working efforts, not maxima. 50 N lifts the heaviest tool of the set about
    eight times over and presses on the table no harder than a person steadies a hand on it.

    Attributes:
        position_range: (m) each slide's travel from the home pose, low and high (world x,
            y, z).
        rotation_range: (rad) yaw, pitch and roll travel from the home orientation.
        force_limit: (N) each slide servo's largest force.
        torque_limit: (N m) each hinge servo's largest torque.
        position_gain: (N/m) slide servo stiffness.
        rotation_gain: (N m/rad) hinge servo stiffness.
        position_damping: (N s/m) slide damping (critical for the armature below).
        rotation_damping: (N m s/rad) hinge damping.
        position_armature: (kg) the arm's mass the slides move.
        rotation_armature: (kg m^2) the forearm's inertia the hinges turn.
    """

    position_range: tuple[tuple[float, float], ...] = ((-0.25, 0.25), (-0.25, 0.25), (-0.25, 0.15))
    rotation_range: tuple[tuple[float, float], ...] = (
        (-math.pi, math.pi),
        (-math.radians(60.0), math.radians(60.0)),
        (-math.radians(90.0), math.radians(90.0)),
    )
    force_limit: float = 50.0  # (N)
    torque_limit: float = 5.0  # (N m)
    position_gain: float = 2000.0  # (N/m)
    rotation_gain: float = 40.0  # (N m/rad)
    position_damping: float = 100.0  # (N s/m)
    rotation_damping: float = 2.0  # (N m s/rad)
    position_armature: float = 1.0  # (kg)
    rotation_armature: float = 0.02  # (kg m^2)

    @property
    def joint_range(self) -> np.ndarray:
        """(6, 2) each arm joint's range (m for the slides, rad for the hinges)."""
        return np.array(self.position_range + self.rotation_range, dtype=np.float64)


ARM_SERVO = ArmServo()


@cache
def _home_wrist_rotation() -> np.ndarray:
    model = load_hand_model()
    wrist = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, WRIST_BODY)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, model.body_quat[wrist])
    return mat.reshape(3, 3)


def home_wrist_rotation() -> np.ndarray:
    """(3, 3) the wrist frame's orientation in the world at the home pose (palm down; the
    hand model is read once per process)."""
    return _home_wrist_rotation().copy()


def add_arm(spec: mujoco.MjSpec, servo: ArmServo = ARM_SERVO) -> None:
    """Turn the hand's mocap mount in ``spec`` into the six-joint servoed arm."""
    wrist = spec.body(WRIST_BODY)
    wrist.mocap = False
    wrist.gravcomp = 1.0
    home = home_wrist_rotation()  # joint axes are given in the wrist body's frame
    axes = [home.T @ e for e in np.eye(3)] + [
        np.array(e) for e in ((0, 0, 1), (1, 0, 0), (0, 1, 0))
    ]
    ranges = servo.joint_range
    degrees = spec.compiler.degree  # the hand's file gives angles in degrees
    for i, (name, axis) in enumerate(zip(ARM_JOINTS, axes, strict=True)):
        slide = i < 3
        joint = wrist.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_SLIDE if slide else mujoco.mjtJoint.mjJNT_HINGE,
            axis=axis.tolist(),
            range=(ranges[i] if slide or not degrees else np.degrees(ranges[i])).tolist(),
            damping=servo.position_damping if slide else servo.rotation_damping,
            armature=servo.position_armature if slide else servo.rotation_armature,
            frictionloss=0.0,
        )
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        gain = servo.position_gain if slide else servo.rotation_gain
        limit = servo.force_limit if slide else servo.torque_limit
        actuator = spec.add_actuator(
            name=name,
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrlrange=ranges[i].tolist(),
            forcerange=[-limit, limit],
        )
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.set_to_position(kp=gain)


class WristController:
    """The wrist's servo targets (the six arm joints), moved by each step's wrist action.

    A wrist action is six numbers in [-1, 1]: the first three move the target position by up
    to ``max_step`` (m) along world x, y, z; the last three turn the target orientation by a
    rotation vector of up to ``max_turn`` (rad) per component, about world x, y, z. Targets
    stay inside the joints' ranges (a move past a range's end stops there).

    Args:
        max_step: (m) largest change of the position target per control step and axis.
        max_turn: (rad) largest rotation of the orientation target per control step and axis.
        servo: the arm's ranges.
    """

    action_dim = 6

    def __init__(self, max_step: float, max_turn: float, servo: ArmServo = ARM_SERVO) -> None:
        self.max_step = max_step
        self.max_turn = max_turn
        self._range = servo.joint_range
        self._low = self._range[:, 0].tolist()
        self._high = self._range[:, 1].tolist()
        # rows of home^T: a world rotation vector in the wrist's home frame (plain floats:
        # this runs every control step)
        self._home_t = home_wrist_rotation().T.tolist()
        self.target = np.zeros(6)  # (m, m, m, rad, rad, rad) the arm joints' targets
        self._out = np.zeros(6)

    def reset(self, joint_positions: np.ndarray) -> None:
        """Start an episode with the target at the arm's current joint positions."""
        self.target = np.array(joint_positions, dtype=np.float64)

    def command(self, action: np.ndarray, commit: bool) -> np.ndarray:
        """The arm joints' targets after ``action`` (six values in [-1, 1]); ``commit`` False
        leaves the stored target as it was. The result may be an internal buffer."""
        t = self.target.tolist()
        a = action[:6].tolist()
        lo, hi, step = self._low, self._high, self.max_step
        out = [min(max(t[i] + a[i] * step, lo[i]), hi[i]) for i in range(3)]
        wx, wy, wz = (a[3] * self.max_turn, a[4] * self.max_turn, a[5] * self.max_turn)
        angle = math.sqrt(wx * wx + wy * wy + wz * wz)
        if angle > 0.0:
            # the world-frame turn in the home frame, as a quaternion, times the hinges' own
            h = self._home_t
            k = math.sin(0.5 * angle) / angle
            tw = math.cos(0.5 * angle)
            tx = k * (h[0][0] * wx + h[0][1] * wy + h[0][2] * wz)
            ty = k * (h[1][0] * wx + h[1][1] * wy + h[1][2] * wz)
            tz = k * (h[2][0] * wx + h[2][1] * wy + h[2][2] * wz)
            w, x, y, z = _quat_zxy(t[3], t[4], t[5])
            qw = tw * w - tx * x - ty * y - tz * z
            qx = tw * x + tx * w + ty * z - tz * y
            qy = tw * y - tx * z + ty * w + tz * x
            qz = tw * z + tx * y - ty * x + tz * w
            # the zxy angles of that rotation: R = Rz(yaw) Rx(pitch) Ry(roll) gives pitch =
            # asin R[2,1], roll = atan2(-R[2,0], R[2,2]), yaw = atan2(-R[0,1], R[1,1])
            pitch = math.asin(max(-1.0, min(1.0, 2.0 * (qy * qz + qw * qx))))
            roll = math.atan2(-2.0 * (qx * qz - qw * qy), 1.0 - 2.0 * (qx * qx + qy * qy))
            yaw = math.atan2(-2.0 * (qx * qy - qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz))
            # the yaw nearest the previous one, so that a turn never jumps a full circle
            yaw += 2.0 * math.pi * round((t[3] - yaw) / (2.0 * math.pi))
            turned = (yaw, pitch, roll)
            out += [min(max(turned[i], lo[3 + i]), hi[3 + i]) for i in range(3)]
        else:
            out += t[3:6]
        self._out[:] = out
        if commit:
            self.target[:] = self._out
        return self._out


def _quat_zxy(yaw: float, pitch: float, roll: float) -> tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) of ``Rz(yaw) Rx(pitch) Ry(roll)``: the arm hinges'
    rotation in the wrist's home frame."""
    cz, sz = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    cx, sx = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * roll), math.sin(0.5 * roll)
    # qz * qx = (cz cx, cz sx, sz sx, sz cx), then times qy = (cy, 0, sy, 0)
    w, x, y, z = cz * cx, cz * sx, sz * sx, sz * cx
    return (w * cy - y * sy, x * cy - z * sy, w * sy + y * cy, z * cy + x * sy)
