"""The ToolGrasp arena: the MJCF spec of a world (the hand, one tool on a free joint, its
support, a floor, a light, a camera; in a *table world* a table and the wrist on the arm of
:mod:`hand_env.sim.arm`) and the sensors the env observes.

The support is a mocap body ``tool_support`` welded to the tool (equality ``tool_support``):
while the weld is active the tool hangs where the support is; deactivating it
(``data.eq_active``) lets gravity act. A table world's table has its top :data:`TABLE_TOP`
above the floor, centred on :data:`TABLE_CENTRE` under the palm when the arm is at home.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hand_env.sim.arm import add_arm
from hand_env.sim.hand import (
    FINGER_JOINTS,
    FINGERS,
    GRASP_SITE,
    HAND_XML,
    WRIST_BODY,
    assets_dir,
)
from hand_env.tools.base import TOOL_BODY, ToolSpec

__all__ = [
    "CAMERA",
    "SENSOR_PREFIX",
    "SUPPORT_BODY",
    "SUPPORT_TIMECONST",
    "SUPPORT_WELD",
    "TABLE_CENTRE",
    "TABLE_CONTACT_MARGIN",
    "TABLE_FRICTION",
    "TABLE_GEOM",
    "TABLE_HALF_SIZE",
    "TABLE_SITE",
    "TABLE_TOP",
    "world_spec",
]

SUPPORT_BODY = "tool_support"
SUPPORT_WELD = "tool_support"
SUPPORT_TIMECONST = 0.01  # (s) the support weld's time constant (solref, critically damped)
CAMERA = "closeup"
TABLE_GEOM = "table"
TABLE_SITE = "table_centre"
TABLE_TOP = 0.10
"""(m, world) height of the table's top face above the floor."""
TABLE_CENTRE = (0.06, 0.0)
"""(m, world) the table top's centre: under the palm's grasp site when the arm is at home."""
TABLE_HALF_SIZE = (0.50, 0.50, 0.05)
"""(m) half-sizes of the table's box: a 1 x 1 m top, 10 cm thick, standing on the floor (the
longest tool of the bounds, laid at any yaw within the placement range, stays on it)."""
TABLE_FRICTION = (0.8, 0.01, 0.002)
"""The table top's friction: sliding, torsional (m), rolling (m). The table's contacts take
its parameters alone (its geom ``priority``), so a tool on the table slides, turns and rolls
with these: sliding and torsional as the tools' own, rolling resistance added."""
TABLE_CONTACT_MARGIN = 0.002
"""(m) the table's contacts act from this far above its face (MuJoCo's geom ``margin``): a
finger or a tool closing on the table at 1-2 m/s travels 4-8 mm in one physics step, so a
contact found only once the part is inside the table lets it in by that much; found up to
2 mm ahead, the solver stops it in the same step (docs/notes/table_task.md gives the soak's depths).
Tools at rest lie this far above the face."""

_VIEW_TARGET = np.array([0.06, 0.0, 0.255])  # (m, world) a little below the palm


def _look_at(pos: np.ndarray, target: np.ndarray) -> list[float]:
    """``xyaxes`` of a camera at ``pos`` looking at ``target`` with world z up."""
    forward = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return [*right.tolist(), *up.tolist()]


def world_spec(tool: ToolSpec, table: bool = False) -> mujoco.MjSpec:
    """The spec of ``tool``'s world (``table``: a table world), its sensors added."""
    spec = mujoco.MjSpec.from_file(str(assets_dir() / HAND_XML))
    if table:
        add_arm(spec)
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    world = spec.worldbody
    world.add_light(
        pos=[0.0, 0.0, 1.5], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[1.0, 1.0, 0.05],
        contype=2,
        conaffinity=3,
        rgba=[0.25, 0.35, 0.45, 1.0],
    )
    if table:
        centre = [TABLE_CENTRE[0], TABLE_CENTRE[1], TABLE_TOP]
        world.add_geom(
            name=TABLE_GEOM,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(TABLE_HALF_SIZE),
            pos=[TABLE_CENTRE[0], TABLE_CENTRE[1], TABLE_TOP - TABLE_HALF_SIZE[2]],
            contype=2,
            conaffinity=3,
            # as stiff as the physics step allows (MuJoCo keeps a contact's time constant at
            # two steps or more), and above the tools' and the hand's softer defaults: a
            # higher priority makes a contact take the table's parameters alone (MuJoCo 4.1
            # dropped the per-geom solmix weight), so that the arm's 50 N through a fingertip
            # or a tool sinks less than 5 mm
            solref=[0.004, 1.0],
            priority=1,
            margin=TABLE_CONTACT_MARGIN,
            # rolling resistance (condim 6) stops a round tool from rolling for ever: a
            # flashlight's wider head would roll it round in circles on a frictionless top
            condim=6,
            friction=list(TABLE_FRICTION),
            rgba=[0.55, 0.42, 0.3, 1.0],
        )
        world.add_site(name=TABLE_SITE, pos=centre, size=[0.005, 0.005, 0.005])
        cam_pos = np.array([0.30, -0.28, 0.32])  # (m, world): beside the table, above it
        view = np.array(centre) + [0.0, 0.0, 0.06]
    else:
        cam_pos = np.array([0.26, -0.22, 0.12])  # (m, world): below, ulnar and distal of the hand
        view = _VIEW_TARGET
    world.add_camera(name=CAMERA, pos=cam_pos.tolist(), xyaxes=_look_at(cam_pos, view))
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.35, 0.5, 0.65],
        rgb2=[0.05, 0.05, 0.08],
        width=64,
        height=384,
    )
    world.add_body(name=SUPPORT_BODY, mocap=True, pos=[0.05, 0.0, 0.25])
    tool_body = world.add_body(name=TOOL_BODY, pos=[0.05, 0.0, 0.25])
    tool_body.add_freejoint(name="tool/free")
    tool.build(tool_body)
    weld = spec.add_equality(
        name=SUPPORT_WELD,
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1=TOOL_BODY,
        name2=SUPPORT_BODY,
    )
    data = np.zeros(len(weld.data))
    data[6] = 1.0  # relpose: identity (pos 3:6, quat 6:10)
    data[10] = 1.0  # torquescale
    weld.data = data
    weld.solref = [SUPPORT_TIMECONST, 1.0]
    _add_sensors(spec, tool)
    if table:
        _add_table_sensors(spec)
    return spec


FINGER_BASE_BODY = {f: f"rh_{f}_proximal" for f in FINGERS} | {"thumb": "rh_thumb_metacarpal"}
SENSOR_PREFIX = "toolgrasp/"


def _add_sensors(spec: mujoco.MjSpec, tool: ToolSpec) -> None:
    """The readouts the env observes, computed by MuJoCo in the position and velocity stages.

    Sensor order (names ``toolgrasp/...``): joint angles (21), joint velocities (21),
    fingertip positions in the wrist frame (5 x 3), tool position (3) and orientation (4) in
    the palm frame, contacts between the tool and each finger's subtree and the palm (6),
    contacts between each of the tool's named parts (:meth:`ToolSpec.part_geoms`) and each
    finger and the palm (6 per part), and, when the tool has one, the position of its
    internal joint.
    """
    joints = [f"rh_{f}_{j}" for f in FINGERS for j in FINGER_JOINTS[f]]
    add = spec.add_sensor
    for group, kind in (
        ("qpos", mujoco.mjtSensor.mjSENS_JOINTPOS),
        ("qvel", mujoco.mjtSensor.mjSENS_JOINTVEL),
    ):
        for joint in joints:
            add(
                name=f"{SENSOR_PREFIX}{group}/{joint}",
                type=kind,
                objtype=mujoco.mjtObj.mjOBJ_JOINT,
                objname=joint,
            )
    for finger in FINGERS:
        add(
            name=f"{SENSOR_PREFIX}tip/{finger}",
            type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"rh_{finger}_tip",
            reftype=mujoco.mjtObj.mjOBJ_XBODY,  # body frame, not inertial
            refname=WRIST_BODY,
        )
    for name, kind in (
        ("tool_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS),
        ("tool_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT),
    ):
        add(  # XBODY: the body frame (BODY would be its inertial frame)
            name=f"{SENSOR_PREFIX}{name}",
            type=kind,
            objtype=mujoco.mjtObj.mjOBJ_XBODY,
            objname=TOOL_BODY,
            reftype=mujoco.mjtObj.mjOBJ_SITE,
            refname=GRASP_SITE,
        )
    # contacts of each finger's subtree and of the palm with the whole tool, then with each
    # of its gated parts (one geom per part today; more would need a sensor per geom)
    _add_contact_sensors(spec, "contact", mujoco.mjtObj.mjOBJ_XBODY, TOOL_BODY)
    for part, geoms in tool.part_geoms().items():
        (geom,) = geoms
        _add_contact_sensors(spec, f"part/{part}", mujoco.mjtObj.mjOBJ_GEOM, geom)
    state_joints = [
        j
        for j in ("tool/hinge", "tool/trigger_slide", "tool/switch_slide")
        if spec.joint(j) is not None
    ]
    for joint in state_joints:
        add(
            name=f"{SENSOR_PREFIX}tool_state",
            type=mujoco.mjtSensor.mjSENS_JOINTPOS,
            objtype=mujoco.mjtObj.mjOBJ_JOINT,
            objname=joint,
        )


def _add_table_sensors(spec: mujoco.MjSpec) -> None:
    """The table world's extra readouts: the wrist's position and orientation in the table
    frame (the world's axes, its origin at the table top's centre: ``toolgrasp/wrist_pos``,
    ``toolgrasp/wrist_quat``) and the tool's (``toolgrasp/tool_table_pos``,
    ``toolgrasp/tool_table_quat``)."""
    for name, objtype, objname in (
        ("wrist", mujoco.mjtObj.mjOBJ_XBODY, WRIST_BODY),
        ("tool_table", mujoco.mjtObj.mjOBJ_XBODY, TOOL_BODY),
    ):
        for suffix, kind in (
            ("pos", mujoco.mjtSensor.mjSENS_FRAMEPOS),
            ("quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT),
        ):
            spec.add_sensor(
                name=f"{SENSOR_PREFIX}{name}_{suffix}",
                type=kind,
                objtype=objtype,
                objname=objname,
                reftype=mujoco.mjtObj.mjOBJ_SITE,
                refname=TABLE_SITE,
            )


def _add_contact_sensors(
    spec: mujoco.MjSpec, group: str, reftype: mujoco.mjtObj, refname: str
) -> None:
    """Contact sensors ``toolgrasp/<group>/<finger>`` (each finger's subtree, thumb first) and
    ``toolgrasp/<group>/palm`` against ``refname``; each reads whether a contact was found."""
    found = [1, 0, 1]  # intprm of a contact sensor: data="found", num=0 (all), reduce
    touching = [
        (finger, mujoco.mjtObj.mjOBJ_XBODY, FINGER_BASE_BODY[finger]) for finger in FINGERS
    ] + [("palm", mujoco.mjtObj.mjOBJ_BODY, WRIST_BODY)]
    for name, objtype, objname in touching:
        spec.add_sensor(
            name=f"{SENSOR_PREFIX}{group}/{name}",
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=objtype,
            objname=objname,
            reftype=reftype,
            refname=refname,
            intprm=found,
        )
