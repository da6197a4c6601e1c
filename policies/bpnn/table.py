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
A gesture without plans takes the median over all plans. The grasp then comes from the
observed tool pose alone, with no access to the tool's specification, and the
:class:`~policies.planner.table_planner.MotionExecutor` runs it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hand_env.control.ik import FingertipIK
from hand_env.env import ToolGraspEnv
from hand_env.sim.arm import home_wrist_rotation
from hand_env.sim.hand import load_hand_model
from hand_env.sim.observation import features_from_observation
from hand_env.sim.readouts import quat_to_matrix
from hand_env.sim.rest import RestPose, rest_pose
from hand_env.tasks import TABLE_OBSERVATION_STRUCTURE
from hand_env.tools import from_dict, tool_split
from policies.base import PolicyBase
from policies.baselines.fist import closed_hand_action
from policies.benchmark.executors import Executor
from policies.benchmark.files import write_json
from policies.bpnn.network import BPNNPolicy
from policies.planner.grasp_planner import TeacherConfig
from policies.planner.knowledge_base import FORMAT_VERSION, knowledge_base_commands
from policies.planner.table_planner import (
    MotionExecutor,
    TableGrasp,
    TablePlan,
    TablePlanner,
    TablePlannerConfig,
)

__all__ = [
    "HEAD_FORMAT",
    "BPNNTablePolicy",
    "HeadBuild",
    "HeadError",
    "WristHead",
    "build_head",
    "head_row",
    "head_source",
]

HEAD_FORMAT = ("toolgrasp-wrist-head", 2)
"""The wrist head file's name and version (2: what it was built from, ``source``)."""
HEAD_COLUMNS = ("yaw", "site_x", "site_y", "height_over_radius", "squeeze", "close_at")
"""What a head row holds: the yaw (rad), the site's offset from the tool frame's origin along
the hand's x and y axes (m), its height above the origin less the envelope radius (m), the
squeeze (0..1) and the close step (fraction of the grasp phase)."""
S = TABLE_OBSERVATION_STRUCTURE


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


@dataclass(frozen=True)
class WristHead:
    """The wrist's grasp by gesture (see the module docstring).

    Attributes:
        rows: gesture number -> its median row (:data:`HEAD_COLUMNS`).
        fallback: the median row over every plan.
        plans: plans per gesture it was built from.
        source: what the plans were made for (:func:`head_source`; empty for a head fitted
            from rows given by hand), so that a saved head is reused only for the same.
    """

    rows: dict[int, tuple[float, ...]]
    fallback: tuple[float, ...]
    plans: dict[int, int]
    source: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def fit(
        cls, gestures: np.ndarray, rows: np.ndarray, source: dict[str, Any] | None = None
    ) -> WristHead:
        """The head of successful plans' ``gestures`` (n,) and head ``rows`` (n, 6), made
        for ``source``."""
        g = np.asarray(gestures, dtype=int)
        r = np.asarray(rows, dtype=np.float64)
        if r.ndim != 2 or r.shape[1] != len(HEAD_COLUMNS) or len(r) != len(g) or not len(g):
            raise HeadError(
                f"gestures of shape {g.shape} and rows of shape {r.shape}: expected (n,) and "
                f"(n, {len(HEAD_COLUMNS)}) with n >= 1 successful plans"
            )
        by: dict[int, tuple[float, ...]] = {}
        counts: dict[int, int] = {}
        for gesture in sorted(set(g.tolist())):
            mine = r[g == gesture]
            by[gesture] = tuple(float(v) for v in _median_row(mine))
            counts[gesture] = int(len(mine))
        return cls(by, tuple(float(v) for v in _median_row(r)), counts, dict(source or {}))

    def row(self, gesture: int) -> np.ndarray:
        """The row for ``gesture`` (the fallback when no plan had it)."""
        return np.array(self.rows.get(int(gesture), self.fallback))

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
        if data.get("version") != HEAD_FORMAT[1]:
            raise HeadError(
                f"{path} has wrist head version {data.get('version')!r}; this ToolGrasp reads "
                f"version {HEAD_FORMAT[1]} (build it again with scripts/make_table_head.py)"
            )
        return cls(
            {int(k): tuple(v) for k, v in data["rows"].items()},
            tuple(data["fallback"]),
            {int(k): int(v) for k, v in data["plans"].items()},
            dict(data["source"]),
        )


@dataclass(frozen=True)
class HeadBuild:
    """What :func:`build_head` planned: the head (None when no plan succeeded), and each
    plan's gesture, success and seconds, in job order (tool by tool, command by command)."""

    head: WristHead | None
    gestures: np.ndarray
    success: np.ndarray
    seconds: np.ndarray


_HEAD_PLANNER: TablePlanner | None = None


def _start_head_planner() -> None:
    global _HEAD_PLANNER
    _HEAD_PLANNER = TablePlanner()


def _plan_head_row(
    job: tuple[int, dict[str, Any], float | None],
) -> tuple[int, int, bool, list[float], float]:
    """One knowledge-base (tool, command) planned on the table: (job index, gesture,
    success, head row, seconds)."""
    index, tool_dict, command = job
    planner = _HEAD_PLANNER
    assert planner is not None, "the worker's table planner was not started"
    tool = from_dict(tool_dict)
    plan = planner.plan(tool, target_state=command)
    env = planner.env
    rest = rest_pose(env.world)  # the planner's env holds the tool as it lay
    radius = env.task.observed_features(tool, command).envelope_radius
    row = head_row(plan, rest, radius)
    return index, plan.hand_plan.gesture.number, plan.success, row.tolist(), plan.seconds


def head_source(split: str, n: int) -> dict[str, Any]:
    """What a head built by :func:`build_head` from the first ``n`` tools of ``split`` is
    made of: the split, the number of tools, the table planner's settings and those of the
    in-hand planner it starts from, and the knowledge-base format that marks what that
    planner plans (:data:`policies.planner.knowledge_base.FORMAT_VERSION`)."""
    return {
        "split": split,
        "tools": n,
        "planner": dataclasses.asdict(TablePlannerConfig()),
        "hand_planner": dataclasses.asdict(TeacherConfig()),
        "hand_planner_version": FORMAT_VERSION,
    }


def build_head(
    split: str,
    n: int,
    executor: Executor,
    progress: Callable[[int, int], None] | None = None,
) -> HeadBuild:
    """Plan the first ``n`` tools of ``split``, each under each of its use-task
    knowledge-base commands, with the :class:`~policies.planner.table_planner.TablePlanner` (jobs on
    ``executor``) and tabulate the successful plans by gesture. ``progress(done, total)`` is
    called after each plan."""
    tools = tool_split(split, n=n)
    jobs = [
        (k, tool.to_dict(), command)
        for k, (tool, command) in enumerate(
            (tool, command) for tool in tools for command in knowledge_base_commands(tool, "use")
        )
    ]
    results = []
    for result in executor.map_unordered(_plan_head_row, jobs, _start_head_planner):
        results.append(result)
        if progress is not None:
            progress(len(results), len(jobs))
    results.sort()
    gestures = np.array([r[1] for r in results], dtype=int)
    success = np.array([r[2] for r in results], dtype=bool)
    rows = np.array([r[3] for r in results], dtype=np.float64)
    seconds = np.array([r[4] for r in results], dtype=np.float64)
    head = None
    if success.any():
        head = WristHead.fit(gestures[success], rows[success], head_source(split, n))
    return HeadBuild(head, gestures, success, seconds)


def _median_row(rows: np.ndarray) -> np.ndarray:
    """The per-column median; the yaw's as a circular median (about the circular mean)."""
    out = np.median(rows, axis=0)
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
        yaw, site_x, site_y, height, squeeze, close_at = self.head.row(plan.gesture).tolist()
        fingers_q = self.ik.solve_command(plan.fingertips).qpos
        fingers = (1.0 - squeeze) * self.codec.joints_to_action(fingers_q) + squeeze * self.fist
        tool_rot = quat_to_matrix(obs[S["tool_table_quat"]])
        tool_pos = obs[S["tool_table_pos"]]
        heading = math.atan2(tool_rot[1, 0], tool_rot[0, 0])  # the tool x axis' heading
        c, s = math.cos(heading + yaw), math.sin(heading + yaw)
        turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        wrist_world = turn @ self.home
        site = tool_pos + wrist_world[:, 0] * site_x + wrist_world[:, 1] * site_y
        site = site + [0.0, 0.0, float(features[2]) + height]
        wrist = site - wrist_world @ self.site
        return TableGrasp(
            tool_rot.T @ (wrist - tool_pos),
            tool_rot.T @ wrist_world,
            fingers.astype(np.float32),
            close_at,
        )

    def reset(self) -> None:
        self._grasp = None

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        if self._grasp is None or first:
            self._grasp = self.grasp_for(observation)
        return self.executor.act(observation, self._grasp)
