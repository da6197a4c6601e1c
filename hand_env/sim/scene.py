"""The ToolGrasp world: the hand, one tool on a free joint, its support, a floor and a light.

One world is compiled per tool *topology* (kind and variant: the same bodies, joints and
geoms) and kept. Loading another tool of that topology rewrites the numbers that differ
(geom sizes and placement, bounding volumes, masses and inertias, joint parameters) from the
tool's own small compiled model and refreshes the derived constants with ``mj_setConst``: no
XML is parsed and the world is not recompiled.

The support is a mocap body ``tool_support`` welded to the tool (equality ``tool_support``):
while the weld is active the tool hangs where the support is; deactivating it
(``data.eq_active``) lets gravity act.

A *table world* (``build_world(tool, table=True)``, the table task's) adds a table under the
hand, its top :data:`TABLE_TOP` above the floor and centred on :data:`TABLE_CENTRE`, and puts
the wrist on the six-joint servoed arm of :mod:`hand_env.sim.arm` instead of the fixed mount.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import mujoco
import numpy as np

from hand_env.sim.arm import ARM_JOINTS, add_arm
from hand_env.sim.hand import (
    FINGER_JOINTS,
    FINGERS,
    GRASP_SITE,
    HAND_XML,
    WRIST_BODY,
    HandIndex,
    assets_dir,
)
from hand_env.tools.base import (
    TOOL_BODY,
    ToolSpec,
    compiled_tool,
    palm_side_extent,
)

__all__ = [
    "CAMERA",
    "SUPPORT_BODY",
    "TABLE_CENTRE",
    "TABLE_CONTACT_MARGIN",
    "TABLE_FRICTION",
    "TABLE_GEOM",
    "TABLE_HALF_SIZE",
    "TABLE_SITE",
    "TABLE_TOP",
    "SUPPORT_WELD",
    "ToolWorld",
    "WorldCache",
    "build_world",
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
contact found only once the part is inside the table let it in by that much (7.26 mm in a
50 000-step soak); found up to 2 mm ahead, the solver stops it in the same step (1.89 mm on
the same soak). Tools at rest lie this far above the face."""

_BODY_FIELDS = ("body_pos", "body_quat", "body_ipos", "body_iquat", "body_mass", "body_inertia")
_GEOM_FIELDS = (
    "geom_size",
    "geom_pos",
    "geom_quat",
    "geom_rbound",
    "geom_aabb",
    "geom_rgba",
    "geom_friction",
)
_JOINT_FIELDS = ("jnt_pos", "jnt_axis", "jnt_range", "jnt_stiffness")
_DOF_FIELDS = ("dof_frictionloss", "dof_damping", "dof_armature")
_SITE_FIELDS = ("site_pos", "site_quat")


_VIEW_TARGET = np.array([0.06, 0.0, 0.255])  # (m, world) a little below the palm


def _look_at(pos: np.ndarray, target: np.ndarray) -> list[float]:
    """``xyaxes`` of a camera at ``pos`` looking at ``target`` with world z up."""
    forward = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return [*right.tolist(), *up.tolist()]


def _world_spec(tool: ToolSpec, table: bool = False) -> mujoco.MjSpec:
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


def _ids(model: mujoco.MjModel, obj: mujoco.mjtObj, names: list[str]) -> np.ndarray:
    return np.array([mujoco.mj_name2id(model, obj, n) for n in names], dtype=np.int64)


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int, start: int = 0) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or "" for i in range(start, count)]


@dataclass
class ToolWorld:
    """A compiled world for one tool topology, and the tool currently loaded in it."""

    model: mujoco.MjModel
    data: mujoco.MjData
    topology: str
    tool: ToolSpec
    table: bool = False
    """A table world: the table, and the wrist on the servoed arm (:mod:`hand_env.sim.arm`)."""
    hand: HandIndex = field(init=False)
    tool_body: int = field(init=False)
    tool_qpos: int = field(init=False)  # qpos address of the tool's free joint (7 values)
    tool_dof: int = field(init=False)  # qvel address (6 values)
    state_qpos: int = field(init=False)  # qpos address of the clamp hinge / trigger, or -1
    support_mocap: int = field(init=False)
    support_eq: int = field(init=False)
    arm_qpos: np.ndarray = field(init=False)  # qpos addresses of the arm's 6 joints (or none)
    arm_dof: np.ndarray = field(init=False)  # their qvel addresses
    arm_actuators: np.ndarray = field(init=False)  # their servos' actuator ids
    table_geom: int = field(init=False)  # the table's geom id, or -1
    tool_geoms: np.ndarray = field(init=False)  # world ids of the tool's geoms
    sensor_adr: dict[str, slice] = field(init=False)  # sensordata slices of the readouts
    _maps: dict[str, tuple[np.ndarray, np.ndarray]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        m = self.model
        self.hand = HandIndex(m)
        self.tool_body = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, TOOL_BODY))
        free = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "tool/free"))
        self.tool_qpos = int(m.jnt_qposadr[free])
        self.tool_dof = int(m.jnt_dofadr[free])
        support = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, SUPPORT_BODY))
        self.support_mocap = int(m.body_mocapid[support])
        self.support_eq = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, SUPPORT_WELD))
        arm = (
            _ids(m, mujoco.mjtObj.mjOBJ_JOINT, list(ARM_JOINTS))
            if self.table
            else np.zeros(0, dtype=np.int64)
        )
        self.arm_qpos = np.asarray(m.jnt_qposadr[arm], dtype=np.int64)
        self.arm_dof = np.asarray(m.jnt_dofadr[arm], dtype=np.int64)
        self.arm_actuators = (
            _ids(m, mujoco.mjtObj.mjOBJ_ACTUATOR, list(ARM_JOINTS))
            if self.table
            else np.zeros(0, dtype=np.int64)
        )
        self.table_geom = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, TABLE_GEOM))
        is_tool_body = self._is_tool_body()
        self.tool_geoms = np.flatnonzero(is_tool_body[m.geom_bodyid])
        self.state_qpos = -1
        for j in range(m.njnt):
            if j != free and is_tool_body[m.jnt_bodyid[j]]:
                self.state_qpos = int(m.jnt_qposadr[j])
        self.sensor_adr = self._sensor_slices()
        self._maps = self._index_maps(compiled_tool(self.tool))
        self.load_tool(self.tool)

    def _sensor_slices(self) -> dict[str, slice]:
        """sensordata slices of the ``toolgrasp/`` sensors, grouped by the name's first part
        (``qpos``, ``qvel``, ``tip``, ``tool_pos``, ``tool_quat``, ``contact``,
        ``tool_state``); each group is contiguous."""
        m = self.model
        groups: dict[str, list[int]] = {}
        for i in range(m.nsensor):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, i) or ""
            if not name.startswith(SENSOR_PREFIX):
                continue
            group = name[len(SENSOR_PREFIX) :].split("/")[0]
            adr, dim = int(m.sensor_adr[i]), int(m.sensor_dim[i])
            groups.setdefault(group, []).extend(range(adr, adr + dim))
        slices = {}
        for group, idx in groups.items():
            if idx != list(range(idx[0], idx[-1] + 1)):
                raise RuntimeError(f"sensors of group {group!r} are not contiguous")
            slices[group] = slice(idx[0], idx[-1] + 1)
        return slices

    def _is_tool_body(self) -> np.ndarray:
        """(nbody,) True for the tool's root body and its descendants."""
        m = self.model
        mask = np.zeros(m.nbody, dtype=bool)
        for b in range(m.nbody):
            mask[b] = b == self.tool_body or (b > 0 and mask[m.body_parentid[b]])
        return mask

    def _index_maps(self, small: mujoco.MjModel) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Index pairs (tool-only model ids, world ids) matched by name, per object type."""
        maps = {}
        for key, obj, count, start in (
            ("body", mujoco.mjtObj.mjOBJ_BODY, small.nbody, 1),
            ("geom", mujoco.mjtObj.mjOBJ_GEOM, small.ngeom, 0),
            ("joint", mujoco.mjtObj.mjOBJ_JOINT, small.njnt, 0),
            ("site", mujoco.mjtObj.mjOBJ_SITE, small.nsite, 0),
        ):
            names = _names(small, obj, count, start)
            src = np.arange(start, count)
            dst = _ids(self.model, obj, names)
            if np.any(dst < 0):
                raise RuntimeError(f"tool {key}s {names} do not all exist in the world")
            maps[key] = (src, dst)
        j_src, j_dst = maps["joint"]
        maps["dof"] = (small.jnt_dofadr[j_src], self.model.jnt_dofadr[j_dst])
        maps["qpos_spring"] = (small.jnt_qposadr[j_src], self.model.jnt_qposadr[j_dst])
        return maps

    def load_tool(self, tool: ToolSpec) -> None:
        """Write ``tool``'s numbers into this world (it must have this world's topology)."""
        if tool.topology != self.topology:
            raise ValueError(
                f"tool topology {tool.topology!r} does not match this world's {self.topology!r}"
            )
        small = compiled_tool(tool)
        m = self.model
        for key, names in (
            ("body", _BODY_FIELDS),
            ("geom", _GEOM_FIELDS),
            ("joint", _JOINT_FIELDS),
            ("dof", _DOF_FIELDS),
            ("site", _SITE_FIELDS),
        ):
            src, dst = self._maps[key]
            for name in names:
                getattr(m, name)[dst] = getattr(small, name)[src]
        # the root body's placement comes from the free joint, not from body_pos
        src, dst = self._maps["qpos_spring"]
        m.qpos_spring[dst] = small.qpos_spring[src]
        mujoco.mj_setConst(m, self.data)
        self.tool = tool

    def present_tool(
        self,
        clearance: float = 0.002,
        offset_pos: np.ndarray | None = None,
        offset_rotvec: np.ndarray | None = None,
    ) -> None:
        """Place the tool at the palm's grasp site, held by the (active) support.

        The tool frame is aligned with the grasp site frame and moved along the palm normal
        until the grasped part is ``clearance`` (m) off the palm; ``offset_pos`` (m) and
        ``offset_rotvec`` (rad, axis-angle) perturb that pose, both in the grasp site frame.
        Velocities of the tool are zeroed and its internal joint set to the tool's state.
        """
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        site_pos = d.site_xpos[self.hand.grasp_site_id]
        site_rot = d.site_xmat[self.hand.grasp_site_id].reshape(3, 3)
        local = np.array([0.0, 0.0, palm_side_extent(self.tool) + clearance])
        if offset_pos is not None:
            local = local + offset_pos
        rot = site_rot
        if offset_rotvec is not None and np.any(offset_rotvec):
            quat_offset = np.zeros(4)
            mujoco.mju_axisAngle2Quat(
                quat_offset,
                offset_rotvec / np.linalg.norm(offset_rotvec),
                float(np.linalg.norm(offset_rotvec)),
            )
            mat_offset = np.zeros(9)
            mujoco.mju_quat2Mat(mat_offset, quat_offset)
            rot = site_rot @ mat_offset.reshape(3, 3)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.reshape(-1))
        pos = site_pos + site_rot @ local
        d.qpos[self.tool_qpos : self.tool_qpos + 3] = pos
        d.qpos[self.tool_qpos + 3 : self.tool_qpos + 7] = quat
        d.qvel[self.tool_dof : self.tool_dof + 6] = 0.0
        state = self.tool.state_qpos()
        if self.state_qpos >= 0 and state is not None:
            d.qpos[self.state_qpos] = state
        d.mocap_pos[self.support_mocap] = pos
        d.mocap_quat[self.support_mocap] = quat
        d.eq_active[self.support_eq] = 1

    @property
    def tool_mass(self) -> float:
        """Total mass of the tool (kg)."""
        return float(self.model.body_subtreemass[self.tool_body])


def build_world(tool: ToolSpec, table: bool = False) -> ToolWorld:
    """Compile a world for ``tool``'s topology, with ``tool`` loaded (``table``: a table
    world)."""
    model = _world_spec(tool, table).compile()
    return ToolWorld(model, mujoco.MjData(model), tool.topology, tool, table)


class WorldCache:
    """Compiled worlds by topology; ``get`` loads the asked-for tool into its world
    (``table``: every world of the cache is a table world)."""

    def __init__(self, max_worlds: int = 16, table: bool = False) -> None:
        self._worlds: OrderedDict[str, ToolWorld] = OrderedDict()
        self._max = max_worlds
        self._table = table

    def get(self, tool: ToolSpec) -> ToolWorld:
        world = self._worlds.get(tool.topology)
        if world is None:
            world = build_world(tool, self._table)
            self._worlds[tool.topology] = world
            if len(self._worlds) > self._max:
                self._worlds.popitem(last=False)
        else:
            self._worlds.move_to_end(tool.topology)
            if world.tool != tool:
                world.load_tool(tool)
        return world

    def __len__(self) -> int:
        return len(self._worlds)
