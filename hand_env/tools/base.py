"""ToolSpec, the base of every procedural tool, and the features the BPNN reads from it.

A tool is described by a frozen dataclass (sizes in metres, angles in radians, densities in
kg/m^3). Every field with a physical meaning is checked on construction against the range
declared in the class's ``BOUNDS``; a bad value raises :class:`ToolSpecError` naming the field,
the value and the allowed range.

Tool frame (the frame ``build`` writes geoms in): the origin is the centre of the grasped
part's cross-section at the grasp location; x runs along the grasped part (it lies across the
palm, radial to ulnar); y and z span the grasp plane, z pointing away from the palm when the
tool is presented. When a tool is presented to the hand, its frame is aligned with the palm's
grasp site frame (x radial, y distal, z palmar).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, fields
from functools import lru_cache
from typing import Any, ClassVar

import mujoco
import numpy as np

from hand_env.tools.geometry import GRIP_PREFIX, cross_section_points, smallest_enclosing_circle

__all__ = [
    "GRIP_PREFIX",
    "TOOL_BODY",
    "TOOL_CONTYPE",
    "TOOL_CONAFFINITY",
    "ToolFeatures",
    "ToolSpec",
    "ToolSpecError",
    "ToolType",
    "compiled_tool",
    "ENVELOPE_RADIUS_MAX",
    "PHYSICS_TIMESTEP",
    "add_sprung_slide",
    "spring_armature",
    "grip_section",
    "palm_side_extent",
]

TOOL_BODY = "tool"
"""Name of a tool's root body (it carries the free joint)."""
TOOL_CONTYPE = 2
TOOL_CONAFFINITY = 3
TOOL_FRICTION = (0.8, 0.01, 0.0001)  # (sliding, torsional (m), rolling (m))
TOOL_RGBA = (0.85, 0.55, 0.2, 1.0)
METAL_RGBA = (0.6, 0.62, 0.66, 1.0)

PHYSICS_TIMESTEP = 0.004  # (s) the world's physics step (``assets/hand/hand.xml``)
"""The physics step that tools' sprung parts are sized for (a test pins it to the hand's
``opt.timestep``)."""
SPRING_OMEGA_DT_MAX = 4.0 / 3.0
"""Largest natural frequency x physics step of a tool's sprung part: two thirds of 2, the
limit above which MuJoCo's explicit spring force diverges (joint stiffness is integrated
explicitly by every MuJoCo integrator; damping is implicit in ``implicitfast``)."""
ENVELOPE_RADIUS_MAX = 0.1  # (m)
"""Upper end of the documented envelope-radius range (0, 0.1] m; every tool the bounds admit
lies inside it."""


def add_sprung_slide(
    body: Any,
    name: str,
    axis: list[float],
    travel: float,
    force: float,
    damping: float,
    min_armature: float,
) -> None:
    """A slide joint on ``body`` (an ``MjsBody``) from 0 to ``travel`` (m) along ``axis``,
    with a spring that needs ``force`` (N) at full travel, ``damping`` (N s/m) and the
    armature of :func:`spring_armature` (at least ``min_armature``, kg)."""
    stiffness = force / travel  # (N/m)
    body.add_joint(
        name=name,
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=axis,
        range=[0.0, travel],
        stiffness=stiffness,
        springref=0.0,
        damping=damping,
        armature=spring_armature(stiffness, min_armature),
    )


def spring_armature(stiffness: float, minimum: float) -> float:
    """Armature (kg on a slide, kg m^2 on a hinge) that keeps a sprung tool part stable.

    A part of effective inertia ``a`` on a spring of ``stiffness`` k oscillates at
    omega = sqrt(k / a); stepped at ``PHYSICS_TIMESTEP`` h, the explicit spring stays stable
    while omega h < 2. This returns max(minimum, k (h / SPRING_OMEGA_DT_MAX)^2), so omega h
    never exceeds ``SPRING_OMEGA_DT_MAX``. The armature is the reflected inertia of the part's
    mechanism (a trigger's switch, a button's contact spring); below the ``minimum``, stiff
    enough parts keep their own.
    """
    return max(minimum, stiffness * (PHYSICS_TIMESTEP / SPRING_OMEGA_DT_MAX) ** 2)


class ToolSpecError(ValueError):
    """A tool specification with a field outside its allowed range."""


class ToolType(enum.IntEnum):
    """The paper's three tool styles (the BPNN's first input)."""

    CLAMP = 1
    STICK = 2
    GUN = 3


@dataclass(frozen=True)
class ToolFeatures:
    """The BPNN's three inputs for one tool.

    Attributes:
        tool_type: the style (1 clamp, 2 stick, 3 gun).
        open_state: 0 closed/released .. 1 fully open/pulled (clamps: open angle over the
            maximum jaw opening; guns: trigger position; everything else 0).
        envelope_radius: radius (m) of the smallest circle enclosing the grasped part's
            cross-section in the grasp plane, computed from the generated geometry.
    """

    tool_type: ToolType
    open_state: float
    envelope_radius: float  # (m)

    def as_array(self) -> np.ndarray:
        """``[type, open_state, envelope_radius]`` as float32 (the env's ``tool_features``)."""
        return np.array(
            [float(self.tool_type), self.open_state, self.envelope_radius], dtype=np.float32
        )


def _format_bound(value: float) -> str:
    return f"{value:g}"


@dataclass(frozen=True)
class ToolSpec:
    """Base class of all tools. Subclasses add their own fields and ``BOUNDS`` entries.

    Attributes:
        density: material density (kg/m^3); the tool's mass follows from it and the geometry.
    """

    density: float = 700.0  # (kg/m^3)

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {"density": (100.0, 9000.0)}
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {}
    """The allowed values of every non-numeric field (a stick's ``variant``)."""
    CHOICE_BOUNDS: ClassVar[dict[tuple[str, str], dict[str, tuple[float, float]]]] = {}
    """Narrower ranges of numeric fields for one value of a choice field, checked on
    construction like ``BOUNDS`` (see :meth:`bounds_for`)."""
    tool_type: ClassVar[ToolType]
    kind: ClassVar[str]
    """Short name of the tool family ("clamp", "stick", "gun", "cylinder", "box", "plate")."""

    def __post_init__(self) -> None:
        bounds = self.all_bounds()
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name not in bounds:
                continue
            lo, hi = bounds[f.name]
            ok = (
                isinstance(value, (int, float, np.floating, np.integer))
                and not isinstance(value, bool)
                and math.isfinite(float(value))
                and lo <= float(value) <= hi
            )
            if not ok:
                raise ToolSpecError(
                    f"{type(self).__name__}.{f.name} = {value!r} is outside the allowed range "
                    f"[{_format_bound(lo)}, {_format_bound(hi)}]"
                )
            object.__setattr__(self, f.name, float(value))
        choices = {name: getattr(self, name) for name in self.CHOICES}
        for (name, value), narrowed in self.CHOICE_BOUNDS.items():
            if choices.get(name) != value:
                continue
            for field_name, (lo, hi) in narrowed.items():
                got = getattr(self, field_name)
                if not lo <= got <= hi:
                    raise ToolSpecError(
                        f"{type(self).__name__}.{field_name} = {got!r} is outside the range "
                        f"[{_format_bound(lo)}, {_format_bound(hi)}] of a {name} = {value!r}"
                    )
        self._check()

    @classmethod
    def all_bounds(cls) -> dict[str, tuple[float, float]]:
        """The allowed range of every numeric field, the subclasses' entries last."""
        merged: dict[str, tuple[float, float]] = {}
        for klass in reversed(cls.__mro__):
            merged.update(getattr(klass, "BOUNDS", {}))
        return merged

    @classmethod
    def bounds_for(cls, choices: dict[str, str]) -> dict[str, tuple[float, float]]:
        """The allowed range of every numeric field once the choice fields are ``choices``:
        :meth:`all_bounds`, narrowed by ``CHOICE_BOUNDS`` (a flashlight's radius, say)."""
        bounds = cls.all_bounds()
        for (name, value), narrowed in cls.CHOICE_BOUNDS.items():
            if choices.get(name) == value:
                bounds.update(narrowed)
        return bounds

    def _check(self) -> None:
        """Cross-field checks of a subclass (raise ToolSpecError)."""

    # -- geometry -------------------------------------------------------------------------

    def build(self, body: Any) -> None:
        """Add this tool's geoms (and moving parts) to ``body`` (an ``MjsBody``), in the tool
        frame."""
        raise NotImplementedError

    @property
    def topology(self) -> str:
        """Name of the tool's structure: tools with one topology have the same bodies, joints
        and geoms (only sizes, masses and joint parameters differ), so a compiled world built
        for one of them can be reused for all by rewriting those numbers."""
        return self.kind

    def state_qpos(self) -> float | None:
        """Initial position of the tool's one internal joint (rad or m), None without one."""
        return None

    def open_state(self) -> float:
        """0 closed/released .. 1 open/pulled."""
        return 0.0

    def part_geoms(self) -> dict[str, tuple[str, ...]]:
        """The tool's named parts that a task's contact gates look at, each with its geoms
        (a clamp's handles, a trigger, a switch, a lens, a hammer's head, a shaft)."""
        return {}

    def features(self) -> ToolFeatures:
        """The BPNN's inputs, the envelope radius measured on the generated geometry."""
        return ToolFeatures(self.tool_type, self.open_state(), _envelope_radius(self))

    def to_dict(self) -> dict[str, Any]:
        """Kind and fields, plain values (the inverse of :func:`hand_env.tools.from_dict`)."""
        out: dict[str, Any] = {"kind": self.kind}
        out.update({f.name: getattr(self, f.name) for f in fields(self)})
        return out

    # -- geometry helpers for subclasses ----------------------------------------------------

    def _geom(
        self,
        body: Any,
        name: str,
        geom_type: mujoco.mjtGeom,
        size: tuple[float, ...],
        pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
        *,
        fromto: tuple[float, ...] | None = None,
        quat: tuple[float, float, float, float] | None = None,
        density: float | None = None,
        rgba: tuple[float, float, float, float] = TOOL_RGBA,
    ) -> Any:
        geom = body.add_geom(
            name=name,
            type=geom_type,
            size=list(size) + [0.0] * (3 - len(size)),
            pos=list(pos),
            density=self.density if density is None else density,
            contype=TOOL_CONTYPE,
            conaffinity=TOOL_CONAFFINITY,
            condim=4,
            friction=list(TOOL_FRICTION),
            rgba=list(rgba),
        )
        if fromto is not None:
            geom.fromto = list(fromto)
        if quat is not None:
            geom.quat = list(quat)
        return geom


def x_axis_fromto(x0: float, x1: float, y: float = 0.0, z: float = 0.0) -> tuple[float, ...]:
    """``fromto`` of a capsule or cylinder running along the tool's x axis."""
    return (x0, y, z, x1, y, z)


def tool_only_spec(spec: ToolSpec) -> mujoco.MjSpec:
    """An MjSpec holding just the tool (root body with a free joint) at the world origin."""
    mj = mujoco.MjSpec()
    mj.compiler.degree = False
    body = mj.worldbody.add_body(name=TOOL_BODY)
    body.add_freejoint(name="tool/free")
    spec.build(body)
    return mj


@lru_cache(maxsize=512)
def compiled_tool(spec: ToolSpec) -> mujoco.MjModel:
    """The tool alone, compiled (cached per spec: specs are frozen and hashable). A compiled
    tool takes about 150 kB, and the use task makes a spec per commanded clamp opening, so the
    cache keeps the 512 most recent (a training split's 240 tools and room to spare)."""
    return tool_only_spec(spec).compile()


_SCRATCH: dict[str, mujoco.MjData] = {}


def _scratch_data(topology: str, model: mujoco.MjModel) -> mujoco.MjData:
    """A reusable MjData for tool-only models of one topology (they share every size, so
    one MjData serves them all; creating one costs more than the kinematics it serves)."""
    data = _SCRATCH.get(topology)
    if data is None or data.qpos.shape[0] != model.nq or data.xpos.shape[0] != model.nbody:
        data = _SCRATCH[topology] = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    return data


@lru_cache(maxsize=4096)
def grip_section(spec: ToolSpec) -> np.ndarray:
    """(k, 2) boundary points (y, z) of the grasped part's cross-section in the grasp plane,
    from the compiled geometry at the tool's initial state (cached per spec)."""
    model = compiled_tool(spec)
    data = _scratch_data(spec.topology, model)
    state = spec.state_qpos()
    if model.njnt > 1 and state is not None:
        data.qpos[model.jnt_qposadr[1]] = state
    mujoco.mj_kinematics(model, data)
    points = cross_section_points(model, data)
    points.setflags(write=False)
    return points


def palm_side_extent(spec: ToolSpec) -> float:
    """How far (m) the grasped part reaches from the tool origin toward the palm (-z)."""
    return float(-grip_section(spec)[:, 1].min())


@lru_cache(maxsize=4096)
def _envelope_radius(spec: ToolSpec) -> float:
    return smallest_enclosing_circle(grip_section(spec))[1]
