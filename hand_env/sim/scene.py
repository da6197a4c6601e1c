"""The ToolGrasp world: one compiled arena (:mod:`hand_env.sim.arena`) per tool topology, its
index of ids and addresses, and the tool loaded into it.

One world is compiled per tool *topology* (kind and variant: the same bodies, joints and
geoms) and kept. Loading another tool of that topology rewrites the numbers that differ
(geom sizes and placement, bounding volumes, masses and inertias, joint parameters) from the
tool's own small compiled model and refreshes the derived constants with ``mj_setConst``: no
XML is parsed and the world is not recompiled.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import mujoco
import numpy as np

from hand_env.sim.arena import (
    SENSOR_PREFIX,
    SUPPORT_BODY,
    SUPPORT_WELD,
    TABLE_GEOM,
    world_spec,
)
from hand_env.sim.arm import ARM_JOINTS
from hand_env.sim.hand import HandIndex
from hand_env.tools.base import (
    TOOL_BODY,
    ToolSpec,
    compiled_tool,
    palm_side_extent,
)

__all__ = ["ToolWorld", "WorldCache", "build_world"]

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


def build_world(tool: ToolSpec, table: bool = False, speculative: bool = False) -> ToolWorld:
    """Compile a world for ``tool``'s topology, with ``tool`` loaded (``table``: a table
    world; ``speculative``: with MuJoCo's speculative contacts)."""
    spec = world_spec(tool, table)
    if speculative:
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SPECULATIVE)
    model = spec.compile()
    return ToolWorld(model, mujoco.MjData(model), tool.topology, tool, table)


class WorldCache:
    """Compiled worlds by topology; ``get`` loads the asked-for tool into its world
    (``table``: every world of the cache is a table world; ``speculative``: every world has
    MuJoCo's speculative contacts)."""

    def __init__(self, max_worlds: int = 16, table: bool = False, speculative: bool = False):
        self._worlds: OrderedDict[str, ToolWorld] = OrderedDict()
        self._max = max_worlds
        self._table = table
        self._speculative = speculative

    def get(self, tool: ToolSpec) -> ToolWorld:
        world = self._worlds.get(tool.topology)
        if world is None:
            world = build_world(tool, self._table, self._speculative)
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
