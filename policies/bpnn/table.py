"""The paper's network on the table: the BPNN's gesture and fingertips, a tabulated wrist
head, and the table's motion executor.

The BPNN maps the paper's three features (read from the observation, as in ``ToolGrasp-v0``)
to a gesture and fingertip targets in the wrist frame; the IK turns the targets into the
fingers' joint action. Where the wrist goes follows from the gesture through the
:class:`WristHead`, a table (not a learned network) built from the table planner's
successful plans on the knowledge-base tools: for each gesture, the median over its plans of
the hand's yaw relative to the tool's heading, the grasp site's offset from the tool frame's
origin along the hand's x and y axes, the site's height above the origin less the tool's
envelope radius, how hard the fingers squeeze (a blend toward the fist) and when they close.
A gesture without plans takes the median over all plans. A stick-style tool taken
palm-down is squeezed with the fist from the lift on (``TableGrasp.lift_fingers``): the
network cannot tell a hammer, whose head pulls it round in the hand under the use's pulses,
from a plain handle, and the firmer grip holds both. A tool the observation shows
standing (its x axis, a gun's grip or a clamp's handles, near vertical) is taken from the side
by the head's side rows, tabulated the same way from the planner's side grasps of standing
tools (:data:`SIDE_HEAD_COLUMNS`); a head without side rows takes it palm-down. The grasp then
comes from the observed tool pose alone, with no access to the tool's specification, and the
:class:`~policies.planner.table_planner.MotionExecutor` runs it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hand_env.control.ik import FingertipIK
from hand_env.env import ToolGraspEnv
from hand_env.sim.arm import home_wrist_rotation
from hand_env.sim.hand import load_hand_model
from hand_env.sim.observation import features_from_observation
from hand_env.sim.readouts import quat_to_matrix
from hand_env.sim.rest import (
    REST_POSES,
    RestPose,
    allowed_rest_poses,
    rest_pose,
    standing_orientation,
)
from hand_env.tasks import TABLE_OBSERVATION_STRUCTURE, TableConfig
from hand_env.tools import from_dict, tool_split
from hand_env.tools.base import ToolType
from policies.base import PolicyBase
from policies.baselines.fist import closed_hand_action
from policies.benchmark.executors import Executor
from policies.benchmark.files import write_json
from policies.bpnn.network import BPNNPolicy
from policies.planner.grasp_planner import TeacherConfig
from policies.planner.knowledge_base import FORMAT_VERSION, knowledge_base_commands
from policies.planner.table_planner import (
    TABLE_PLANNER_VERSION,
    MotionExecutor,
    TableGrasp,
    TablePlan,
    TablePlanner,
    TablePlannerConfig,
    planning_env,
    side_grasp,
)

__all__ = [
    "HEAD_FORMAT",
    "SIDE_HEAD_COLUMNS",
    "BPNNTablePolicy",
    "HeadBuild",
    "HeadError",
    "WristHead",
    "build_head",
    "head_row",
    "side_head_row",
    "head_source",
]

HEAD_FORMAT = ("toolgrasp-wrist-head", 3)
"""The wrist head file's name and version (2: what it was built from, ``source``; 3: the side
rows of standing tools). Version 2 files are read, without side rows."""
_READS = (2, 3)
HEAD_COLUMNS = ("yaw", "site_x", "site_y", "height_over_radius", "squeeze", "close_at")
"""What a head row holds: the yaw (rad), the site's offset from the tool frame's origin along
the hand's x and y axes (m), its height above the origin less the envelope radius (m), the
squeeze (0..1) and the close step (fraction of the grasp phase)."""
SIDE_HEAD_COLUMNS = (
    "tilt",
    "site_x",
    "site_y",
    "depth_over_radius",
    "squeeze",
    "close_at",
    "clear_over_origin",
)
"""What a side row (a standing tool's grasp) holds: the hand's tilt about its distal axis
(rad), the grasp site's place in the tool frame along its x and y (m), its depth below the
tool frame's origin along the tool's -z less the envelope radius (m), the squeeze, the close
step, and how far above the tool frame's origin the wrist passes over the tool (m)."""
S = TABLE_OBSERVATION_STRUCTURE
_STANDS_ABOVE = math.cos(math.radians(45.0))  # the tool's x axis this close to vertical


class HeadError(ValueError):
    """A wrist head file that cannot be read, or a head without plans."""


def head_row(plan: TablePlan, rest: RestPose, envelope_radius: float) -> np.ndarray:
    """The head row (:data:`HEAD_COLUMNS`) of a table plan made for a tool lying in ``rest``
    whose envelope radius is ``envelope_radius`` (m)."""
    yaw, dx, dy, dz, squeeze, close_at = plan.params.tolist()
    c, s = math.cos(yaw), math.sin(yaw)
    # the palm-down wrist turned by yaw (the planner's grasp): its x axis is the home x
    # (world y) turned, its y axis the home y (world x) turned
    hand_x = np.array([-s, c])
    hand_y = np.array([c, s])
    site = np.array(rest.centre) + hand_x * dx + hand_y * dy  # from the tool frame's origin
    height = rest.top - rest.height + dz
    rest_rot = quat_to_matrix(np.array(rest.quat))
    rest_heading = math.atan2(rest_rot[1, 0], rest_rot[0, 0])  # what an observer sees as 0
    return np.array(
        [
            yaw - rest_heading,
            float(site @ hand_x),
            float(site @ hand_y),
            height - envelope_radius,
            squeeze,
            close_at,
        ]
    )


def side_head_row(
    plan: TablePlan, rest: RestPose, envelope_radius: float, hand_site: np.ndarray
) -> np.ndarray:
    """The side row (:data:`SIDE_HEAD_COLUMNS`) of a table plan made for a tool standing in
    ``rest``; ``hand_site`` is the palm's grasp site (m, wrist frame)."""
    grasp = plan.grasp
    tilt, _, _, _, squeeze, close_at = plan.params.tolist()
    site = grasp.wrist_pos + grasp.wrist_rot @ hand_site  # (m, tool frame)
    return np.array(
        [
            tilt,
            float(site[0]),
            float(site[1]),
            -float(site[2]) - envelope_radius,
            squeeze,
            close_at,
            grasp.clear_height - rest.height,
        ]
    )


@dataclass(frozen=True)
class WristHead:
    """The wrist's grasp by gesture (see the module docstring).

    Attributes:
        rows: gesture number -> its median row (:data:`HEAD_COLUMNS`).
        fallback: the median row over every plan.
        plans: plans per gesture it was built from.
        source: what the plans were made for (:func:`head_source`; empty for a head fitted
            from rows given by hand), so that a saved head is reused only for the same.
        side_rows, side_fallback, side_plans: the same for side grasps of standing tools
            (:data:`SIDE_HEAD_COLUMNS`); empty and None without them.
    """

    rows: dict[int, tuple[float, ...]]
    fallback: tuple[float, ...]
    plans: dict[int, int]
    source: dict[str, Any] = field(default_factory=dict)
    side_rows: dict[int, tuple[float, ...]] = field(default_factory=dict)
    side_fallback: tuple[float, ...] | None = None
    side_plans: dict[int, int] = field(default_factory=dict)

    @classmethod
    def fit(
        cls,
        gestures: np.ndarray,
        rows: np.ndarray,
        source: dict[str, Any] | None = None,
        side_gestures: np.ndarray | None = None,
        side_rows: np.ndarray | None = None,
    ) -> WristHead:
        """The head of successful plans' ``gestures`` (n,) and head ``rows`` (n, 6), and of
        successful side plans' ``side_gestures`` (m,) and ``side_rows`` (m, 7) if given,
        made for ``source``."""
        by, fallback, counts = _tabulate(gestures, rows, HEAD_COLUMNS, circular=True)
        side: tuple[dict[int, tuple[float, ...]], tuple[float, ...] | None, dict[int, int]]
        side = ({}, None, {})
        if side_rows is not None and len(side_rows):
            side = _tabulate(
                np.asarray(side_gestures), side_rows, SIDE_HEAD_COLUMNS, circular=False
            )
        return cls(by, fallback, counts, dict(source or {}), *side)

    def row(self, gesture: int) -> np.ndarray:
        """The row for ``gesture`` (the fallback when no plan had it)."""
        return np.array(self.rows.get(int(gesture), self.fallback))

    def side_row(self, gesture: int) -> np.ndarray | None:
        """The side row for ``gesture`` (the side fallback when no side plan had it); None
        for a head without side rows."""
        if self.side_fallback is None:
            return None
        return np.array(self.side_rows.get(int(gesture), self.side_fallback))

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the head atomically (JSON)."""
        return write_json(
            path,
            {
                "format": HEAD_FORMAT[0],
                "version": HEAD_FORMAT[1],
                "columns": list(HEAD_COLUMNS),
                "rows": {str(k): list(v) for k, v in self.rows.items()},
                "fallback": list(self.fallback),
                "plans": {str(k): v for k, v in self.plans.items()},
                "source": self.source,
                "side_columns": list(SIDE_HEAD_COLUMNS),
                "side_rows": {str(k): list(v) for k, v in self.side_rows.items()},
                "side_fallback": None if self.side_fallback is None else list(self.side_fallback),
                "side_plans": {str(k): v for k, v in self.side_plans.items()},
            },
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> WristHead:
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, ValueError) as err:
            raise HeadError(f"{path}: not a readable wrist head ({err})") from None
        if not isinstance(data, dict) or data.get("format") != HEAD_FORMAT[0]:
            raise HeadError(f"{path}: not a ToolGrasp wrist head (format {HEAD_FORMAT[0]!r})")
        if data.get("version") not in _READS:
            raise HeadError(
                f"{path} has wrist head version {data.get('version')!r}; this ToolGrasp reads "
                f"versions {list(_READS)} (build it again with scripts/make_table_head.py)"
            )
        side_fallback = data.get("side_fallback")
        return cls(
            {int(k): tuple(v) for k, v in data["rows"].items()},
            tuple(data["fallback"]),
            {int(k): int(v) for k, v in data["plans"].items()},
            dict(data["source"]),
            {int(k): tuple(v) for k, v in data.get("side_rows", {}).items()},
            None if side_fallback is None else tuple(side_fallback),
            {int(k): int(v) for k, v in data.get("side_plans", {}).items()},
        )


@dataclass(frozen=True)
class HeadBuild:
    """What :func:`build_head` planned: the head (None when no plan of a lying tool
    succeeded), and each plan's gesture, success, seconds and rest pose, in job order (tool by
    tool, command by command, pose by pose)."""

    head: WristHead | None
    gestures: np.ndarray
    success: np.ndarray
    seconds: np.ndarray
    poses: np.ndarray


_HEAD_PLANNER: TablePlanner | None = None


def _start_head_planner(env_kwargs: dict[str, Any]) -> None:
    global _HEAD_PLANNER
    _HEAD_PLANNER = TablePlanner(env=planning_env(TableConfig(**env_kwargs)))


def _plan_head_row(
    job: tuple[int, dict[str, Any], float | None, str],
) -> tuple[int, str, int, bool, list[float], float] | None:
    """One knowledge-base (tool, command) planned on the table in a rest pose: (job index,
    pose, gesture, success, head or side row, seconds); None for a pose the tool does not
    stay in."""
    index, tool_dict, command, pose = job
    planner = _HEAD_PLANNER
    assert planner is not None, "the worker's table planner was not started"
    tool = from_dict(tool_dict)
    env = planner.env
    if pose != "lying":
        options: dict[str, Any] = {"tool": tool}
        if command is not None:
            options["target_state"] = command
        env.reset(seed=0, options=options)
        if pose not in allowed_rest_poses(env.world):
            return None
    plan = planner.plan(tool, target_state=command, rest_pose=pose)
    rest = rest_pose(env.world, pose)  # the planner's env holds the tool as it lay
    radius = env.task.observed_features(tool, command).envelope_radius
    if pose == "lying":
        row = head_row(plan, rest, radius)
    else:
        row = side_head_row(plan, rest, radius, planner.site)
    gesture = plan.hand_plan.gesture.number
    return index, pose, gesture, plan.success, row.tolist(), plan.seconds


def head_source(split: str, n: int, env_kwargs: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """What a head built by :func:`build_head` from the first ``n`` tools of ``split`` for an
    env of table keywords ``env_kwargs`` is made of: the split, the number of tools, the
    keywords, the table planner's settings and version
    (:data:`~policies.planner.table_planner.TABLE_PLANNER_VERSION`), those of the in-hand
    planner it starts from, and the knowledge-base format that marks what that planner plans
    (:data:`policies.planner.knowledge_base.FORMAT_VERSION`)."""
    env = {k: list(v) if isinstance(v, tuple) else v for k, v in (env_kwargs or {}).items()}
    return {
        "split": split,
        "tools": n,
        "env": dict(sorted(env.items())),
        "rest_poses": list(REST_POSES),
        "planner": dataclasses.asdict(TablePlannerConfig()),
        "planner_version": TABLE_PLANNER_VERSION,
        "hand_planner": dataclasses.asdict(TeacherConfig()),
        "hand_planner_version": FORMAT_VERSION,
    }


def build_head(
    split: str,
    n: int,
    executor: Executor,
    progress: Callable[[int, int], None] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
) -> HeadBuild:
    """Plan the first ``n`` tools of ``split``, each under each of its use-task
    knowledge-base commands, with the :class:`~policies.planner.table_planner.TablePlanner` (jobs on
    ``executor``), lying and, where the tool stands, standing, and tabulate the successful
    plans by gesture (the standing ones as side rows). The planner plans in a table env of
    ``env_kwargs`` (the keywords of the env the head is for: an id's
    :func:`~hand_env.registration.id_keywords`). ``progress(done, total)`` is called after
    each job."""
    keywords = dict(env_kwargs or {})
    tools = tool_split(split, n=n)
    pairs = [(tool, command) for tool in tools for command in knowledge_base_commands(tool, "use")]
    jobs = [
        (k, tool.to_dict(), command, pose)
        for k, (tool, command, pose) in enumerate(
            (tool, command, pose)
            for tool, command in pairs
            for pose in REST_POSES
            if pose == "lying" or standing_orientation(tool) is not None
        )
    ]
    results = []
    for done, result in enumerate(
        executor.map_unordered(_plan_head_row, jobs, partial(_start_head_planner, keywords)),
        start=1,
    ):
        if result is not None:
            results.append(result)
        if progress is not None:
            progress(done, len(jobs))
    results.sort()
    poses = np.array([r[1] for r in results], dtype=object)
    gestures = np.array([r[2] for r in results], dtype=int)
    success = np.array([r[3] for r in results], dtype=bool)
    seconds = np.array([r[5] for r in results], dtype=np.float64)
    lying = success & (poses == "lying")
    side = success & (poses != "lying")
    head = None
    if lying.any():
        head = WristHead.fit(
            gestures[lying],
            np.array([r[4] for r, ok in zip(results, lying, strict=True) if ok]),
            head_source(split, n, keywords),
            gestures[side],
            np.array([r[4] for r, ok in zip(results, side, strict=True) if ok]),
        )
    return HeadBuild(head, gestures, success, seconds, poses)


def _tabulate(
    gestures: np.ndarray, rows: np.ndarray, columns: tuple[str, ...], circular: bool
) -> tuple[dict[int, tuple[float, ...]], tuple[float, ...], dict[int, int]]:
    """Per gesture the median row and its plans, and the median over all rows (the first
    column's median ``circular``: a yaw)."""
    g = np.asarray(gestures, dtype=int)
    r = np.asarray(rows, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != len(columns) or len(r) != len(g) or not len(g):
        raise HeadError(
            f"gestures of shape {g.shape} and rows of shape {r.shape}: expected (n,) and "
            f"(n, {len(columns)}) with n >= 1 successful plans"
        )
    by: dict[int, tuple[float, ...]] = {}
    counts: dict[int, int] = {}
    for gesture in sorted(set(g.tolist())):
        mine = r[g == gesture]
        by[gesture] = tuple(float(v) for v in _median_row(mine, circular))
        counts[gesture] = int(len(mine))
    return by, tuple(float(v) for v in _median_row(r, circular)), counts


def _median_row(rows: np.ndarray, circular: bool = True) -> np.ndarray:
    """The per-column median; the yaw's (``circular``) as a circular median (about the
    circular mean)."""
    out = np.median(rows, axis=0)
    if not circular:
        return out
    yaw = rows[:, 0]
    mean = math.atan2(float(np.sin(yaw).mean()), float(np.cos(yaw).mean()))
    out[0] = mean + float(np.median((yaw - mean + math.pi) % (2.0 * math.pi) - math.pi))
    return out


class BPNNTablePolicy(PolicyBase):
    """The BPNN, the wrist head and the motion executor as one policy (SB3-like
    ``predict``) on a ``ToolGraspTable-v0`` env in joint mode. The grasp is worked out on an
    episode's first observation and kept through the episode."""

    def __init__(self, bpnn: BPNNPolicy, head: WristHead, env: ToolGraspEnv) -> None:
        self.bpnn = bpnn
        self.head = head
        self.env = env
        self.executor = MotionExecutor(env)
        self.ik = FingertipIK(load_hand_model())
        self.codec = env.codec
        self.fist = closed_hand_action(env.joint_names)
        self.home = home_wrist_rotation()
        self.site = env.world.hand.grasp_site_position  # (m, wrist frame)
        self._grasp: TableGrasp | None = None
        self.last_gesture = 0

    def grasp_for(self, observation: np.ndarray) -> TableGrasp:
        """The grasp for the tool as this observation shows it."""
        obs = np.asarray(observation, dtype=np.float64)
        features = features_from_observation(obs, self.env.observation_structure)
        plan = self.bpnn.plan(features)
        self.last_gesture = plan.gesture
        fingers_q = self.ik.solve_command(plan.fingertips).qpos
        bpnn_fingers = self.codec.joints_to_action(fingers_q)
        tool_rot = quat_to_matrix(obs[S["tool_table_quat"]])
        tool_pos = obs[S["tool_table_pos"]]
        side = self.head.side_row(plan.gesture) if tool_rot[2, 0] > _STANDS_ABOVE else None
        if side is not None:
            return self._side_grasp(side, float(features[2]), float(tool_pos[2]), bpnn_fingers)
        yaw, site_x, site_y, height, squeeze, close_at = self.head.row(plan.gesture).tolist()
        fingers = (1.0 - squeeze) * bpnn_fingers + squeeze * self.fist
        heading = math.atan2(tool_rot[1, 0], tool_rot[0, 0])  # the tool x axis' heading
        c, s = math.cos(heading + yaw), math.sin(heading + yaw)
        turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        wrist_world = turn @ self.home
        site = tool_pos + wrist_world[:, 0] * site_x + wrist_world[:, 1] * site_y
        site = site + [0.0, 0.0, float(features[2]) + height]
        wrist = site - wrist_world @ self.site
        stick = round(float(features[0])) == ToolType.STICK
        return TableGrasp(
            tool_rot.T @ (wrist - tool_pos),
            tool_rot.T @ wrist_world,
            fingers.astype(np.float32),
            close_at,
            lift_fingers=self.fist.astype(np.float32) if stick else None,
        )

    def _side_grasp(
        self, row: np.ndarray, radius: float, origin_z: float, bpnn_fingers: np.ndarray
    ) -> TableGrasp:
        """The side grasp of a side row for a standing tool of envelope radius ``radius``
        (m) whose frame's origin is ``origin_z`` (m, table frame) high."""
        tilt, site_x, site_y, depth, squeeze, close_at, clear = row.tolist()
        site = np.array([site_x, site_y, -(radius + depth)])  # (m, tool frame)
        fingers = (1.0 - squeeze) * bpnn_fingers + squeeze * self.fist
        return side_grasp(site, tilt, self.site, fingers, close_at, origin_z + clear)

    def reset(self) -> None:
        self._grasp = None

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        if self._grasp is None or first:
            self._grasp = self.grasp_for(observation)
        return self.executor.act(observation, self._grasp)
