"""Where a tool lies on the table: its stable rest pose, found by letting it settle.

A tool is laid down in one of the poses a person leaves it in (:data:`REST_POSES`), just above
the table, and simulated until it stops: the pose it comes to rest in, its orientation and the
height of its frame above the table top, is its rest pose. Every tool can lie
(:func:`lying_orientation`); a pistol grip can stand on its grip's end and a spring clamp on
its handles' ends (:func:`standing_orientation`) where its shape keeps it up
(:func:`allowed_rest_poses`). A table task episode places the tool at that pose, turned by a
random yaw about the vertical and moved about the table. Rest poses are found once per tool
and pose (the first episode that needs one) and kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hand_env.sim.arena import TABLE_CENTRE, TABLE_TOP
from hand_env.sim.arm import ARM_SERVO
from hand_env.sim.readouts import quat_to_matrix
from hand_env.sim.scene import ToolWorld
from hand_env.tools.base import ToolSpec
from hand_env.tools.clamp import Clamp
from hand_env.tools.gun import Gun
from hand_env.tools.stick import Stick

__all__ = [
    "REST_POSES",
    "RestPose",
    "RestPoseError",
    "allowed_rest_poses",
    "lying_orientation",
    "rest_pose",
    "settle",
    "standing_orientation",
]

REST_POSES = ("lying", "standing")
"""The rest poses a table episode can present a tool in, by name."""

_SETTLE_TIME = 1.5  # (s) simulated to let a tool come to rest
_AT_REST_SPEED = 0.005  # (m/s and rad/s) a tool slower than this has come to rest
_DROP_GAP = 0.001  # (m) the tool is laid down this far above the table
_STOPPING_DAMPING = 20.0  # (1/s, per kg of tool) damping that stops a tool still rolling
# a tool stood up stays standing when its long axis (x) ends within this of the laid one: a
# clamp open at its widest leans its fixed handle by half its opening (15 deg), a gun that
# falls onto its barrel leans 35 deg or more
_STANDING_TOLERANCE = math.radians(25.0)


class RestPoseError(RuntimeError):
    """A tool did not come to rest on the table."""


@dataclass(frozen=True)
class RestPose:
    """A tool's pose lying on the table, before the episode's yaw and position.

    Attributes:
        quat: (w, x, y, z) the tool frame's orientation in the world.
        height: (m) the tool frame's origin above the table top.
        centre: (m, world x y) where the tool's centre of mass lies relative to its frame's
            origin, in the world's horizontal plane.
        top: (m) the highest point of the tool's geoms' bounding boxes above the table top.
    """

    quat: tuple[float, float, float, float]
    height: float
    centre: tuple[float, float]
    top: float


def lying_orientation(tool: ToolSpec) -> np.ndarray:
    """(3, 3) the tool frame's orientation as it is laid down (columns: the tool's x y z axes
    in the world).

    - clamp: flat, its hinge axis (y) vertical;
    - gun: on its side, its grip's width (z) vertical;
    - flashlight: along the table, its switch on top;
    - every other tool (sticks, cylinders, boxes, plates): along the table, its z axis (the
      palm's normal when held) pointing down, so that the hand's grasps from ``ToolGrasp-v0``
      are reached from above, palm down.
    """
    if isinstance(tool, Clamp):
        return np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    if isinstance(tool, Stick) and tool.variant == "flashlight":
        return np.eye(3)  # its switch on top: a light laid on its switch rolls off it
    return np.diag([1.0, -1.0, -1.0])


def standing_orientation(tool: ToolSpec) -> np.ndarray | None:
    """(3, 3) the tool frame's orientation as it is stood up (columns: the tool's x y z axes
    in the world), or None for a tool that does not stand.

    - gun: on its grip's end, the grip (x) vertical, the barrel on top;
    - clamp: on its handles' ends, the handles (x) vertical, the jaws on top.

    Standing, the grip faces a hand that comes from the side, palm vertical, as it holds the
    tool in ``ToolGrasp-v0``.
    """
    if isinstance(tool, (Gun, Clamp)):
        return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    return None


def _orientation(tool: ToolSpec, pose: str) -> np.ndarray | None:
    if pose == "lying":
        return lying_orientation(tool)
    if pose == "standing":
        return standing_orientation(tool)
    raise ValueError(f"rest pose {pose!r}: expected one of {list(REST_POSES)}")


def _extent(world: ToolWorld, d: mujoco.MjData, sign: float) -> float:
    """(m, world z) the lowest (``sign`` -1) or highest (+1) point of the tool's geoms'
    bounding boxes in the state ``d``."""
    m = world.model
    best = -math.inf
    for g in world.tool_geoms:
        centre, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
        rot = d.geom_xmat[g].reshape(3, 3)
        z = float(d.geom_xpos[g, 2] + rot[2] @ centre + sign * (np.abs(rot[2]) @ half))
        best = max(best, sign * z)
    return sign * best


def _run_until_at_rest(world: ToolWorld, d: mujoco.MjData, steps: int) -> bool:
    """Step ``d`` up to ``steps`` physics steps; True once the tool is at rest."""
    m, dof = world.model, world.tool_dof
    for _ in range(steps // 25):
        mujoco.mj_step(m, d, nstep=25)
        if float(np.abs(d.qvel[dof : dof + 6]).max()) < _AT_REST_SPEED:
            return True
    return False


def settle(world: ToolWorld, pose: str = "lying") -> RestPose:
    """Lay the world's tool down on the table in ``pose`` (:data:`REST_POSES`), away from the
    hand, and simulate until it rests, in a state of its own (the world's ``data`` is left as
    it is). It settles without speculative contacts, whatever the world's setting, so that
    every table world presents a tool in the same rest pose (they share the rest poses
    found)."""
    m = world.model
    flags = m.opt.enableflags
    m.opt.enableflags = flags & ~int(mujoco.mjtEnableBit.mjENBL_SPECULATIVE)
    try:
        return _settle(world, pose)
    finally:
        m.opt.enableflags = flags


def _settle(world: ToolWorld, pose: str) -> RestPose:
    if not world.table:
        raise ValueError("rest poses are found in a table world (build_world(tool, table=True))")
    laid = _orientation(world.tool, pose)
    if laid is None:
        raise ValueError(f"{type(world.tool).__name__} has no {pose!r} rest pose")
    m = world.model
    d = mujoco.MjData(m)
    d.qpos[world.arm_qpos[2]] = ARM_SERVO.position_range[2][1]
    d.ctrl[world.arm_actuators] = d.qpos[world.arm_qpos]  # the hand held high, out of the way
    d.ctrl[world.hand.actuator_ids] = d.qpos[world.hand.qpos_adr]
    d.eq_active[world.support_eq] = 0
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, laid.reshape(-1))
    q = world.tool_qpos
    d.qpos[q : q + 3] = [TABLE_CENTRE[0], TABLE_CENTRE[1], TABLE_TOP + 0.2]
    d.qpos[q + 3 : q + 7] = quat
    state = world.tool.state_qpos()
    if world.state_qpos >= 0 and state is not None:
        d.qpos[world.state_qpos] = state
    mujoco.mj_forward(m, d)
    d.qpos[q + 2] -= _extent(world, d, -1.0) - (TABLE_TOP + _DROP_GAP)
    mujoco.mj_forward(m, d)
    steps = round(_SETTLE_TIME / m.opt.timestep)
    dof = world.tool_dof
    if not _run_until_at_rest(world, d, steps):
        # a tool that keeps rolling (a tiny light cone) is stopped by damping its free joint,
        # as a hand laying it down would hold it until it is still
        saved = m.dof_damping[dof : dof + 6].copy()
        m.dof_damping[dof : dof + 6] = _STOPPING_DAMPING * world.tool_mass
        try:
            stopped = _run_until_at_rest(world, d, steps)
        finally:
            m.dof_damping[dof : dof + 6] = saved
        if not stopped:
            raise RestPoseError(
                f"{world.tool!r} did not come to rest on the table within "
                f"{2 * _SETTLE_TIME} s (largest speed "
                f"{float(np.abs(d.qvel[dof : dof + 6]).max()):.3g})"
            )
    pos = d.qpos[q : q + 3]
    com = d.xipos[world.tool_body]
    return RestPose(
        quat=tuple(float(v) for v in d.qpos[q + 3 : q + 7]),  # type: ignore[arg-type]
        height=float(pos[2] - TABLE_TOP),
        centre=(float(com[0] - pos[0]), float(com[1] - pos[1])),
        top=_extent(world, d, 1.0) - TABLE_TOP,
    )


_CACHE: dict[tuple[ToolSpec, str], RestPose | None] = {}


def _settled(world: ToolWorld, pose: str) -> RestPose | None:
    """The world's tool settled in ``pose``, or None where it does not stay in it (kept)."""
    key = (world.tool, pose)
    if key not in _CACHE:
        rest: RestPose | None = None
        laid = _orientation(world.tool, pose)
        if laid is not None:
            rest = settle(world, pose)
            if pose != "lying":
                now = quat_to_matrix(rest.quat)
                lean = math.acos(max(-1.0, min(1.0, float(now[:, 0] @ laid[:, 0]))))
                rest = rest if lean <= _STANDING_TOLERANCE else None
        _CACHE[key] = rest
    return _CACHE[key]


def allowed_rest_poses(world: ToolWorld) -> tuple[str, ...]:
    """The rest poses (:data:`REST_POSES`) the world's tool stays in: ``"lying"``, and
    ``"standing"`` for a gun or clamp whose long axis ends within 25 deg of vertical once
    stood up and let settle (a gun whose barrel outweighs its grip's footprint falls)."""
    return tuple(p for p in REST_POSES if p == "lying" or _settled(world, p) is not None)


def rest_pose(world: ToolWorld, pose: str = "lying") -> RestPose:
    """The rest pose ``pose`` of the world's tool, in the state the world holds it (the table
    task presents each tool at rest: a clamp open at its widest, where its spring holds it, a
    trigger released). Found by :func:`settle` the first time, then kept; the world's state
    is not touched. ``ValueError`` for a pose the tool does not stay in."""
    rest = _settled(world, pose)
    if rest is None:
        raise ValueError(
            f"{world.tool!r} does not stay {pose} on the table: expected one of "
            f"{list(allowed_rest_poses(world))}"
        )
    return rest
