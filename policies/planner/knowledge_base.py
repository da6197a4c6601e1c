"""The grasp knowledge base on disk: one ``.npz`` per split and task, built by the planner.

In the hold task a sample is a tool; in the use task it is a tool under one of its
knowledge-base commands (:func:`knowledge_base_commands`: clamps at six openings from shut
to the widest, guns carried, half and fully pulled, flashlights off and on, every other tool
once), so that the network learns the grasp as a function of (type, target state, envelope
radius). Arrays (N samples, in the order of tool index, then target state):

| key | shape | meaning |
|---|---|---|
| ``index`` | (N,) int64 | the tool's index in ``tool_split(split, n, seed)`` |
| ``target_state`` | (N,) float64 | the use task's command (NaN: none, or the hold task) |
| ``features`` | (N, 3) float32 | tool type (1-3), open state (0-1; use task: the target), R (m) |
| ``gesture`` | (N,) int64 | gesture number 1..17 |
| ``fingertips`` | (N, 5, 3) float64 | planned fingertip targets (m, wrist frame), thumb first |
| ``joint_targets`` | (N, 21) float64 | the IK's joint angles (rad) |
| ``success`` | (N,) bool | the plan succeeded on every search and validation seed |
| ``score`` | (N,) float64 | the plan's score |
| ``params`` | (N, 5) float64 | the template parameters |
| ``seconds`` | (N,) float64 | wall time of the plan |
| ``tools`` | (N,) str | each tool as JSON (``ToolSpec.to_dict``) |
| ``meta`` | () str | JSON: format version, task, split, n, seed |

Writes are atomic (a temporary file, then ``os.replace``): an interrupted build keeps every
sample saved before the interruption, and resuming adds the missing ones only.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hand_env.tasks import IN_HAND_TASKS, SWITCH_TARGETS, TRIGGER_TARGETS, commanded_states
from hand_env.tools import ToolSpec, from_dict, tool_split
from policies.base import PolicyBase
from policies.benchmark.executors import Executor, LocalExecutor

__all__ = [
    "CLAMP_COMMANDS",
    "FORMAT_VERSION",
    "DatasetError",
    "GraspDataset",
    "StoredPlans",
    "build_dataset",
    "knowledge_base_commands",
]

FORMAT_VERSION = 12
"""Raised whenever the planner changes what it plans (2: feature siblings, planning seeds
apart from evaluation seeds; 3: narrow plates get a shut-clamp sibling; 4: template defaults
chosen per gesture family; 5: a task and a target state per sample, 17 gestures; 6: template
defaults of their own for plans under a command; 7: scoring episodes end once they cannot
succeed, and the planner's settings are in the meta; 8: the use task's stick wraps keep the
thumb off a flashlight's switch; 9: and press 12 mm in; 10: commanded clamps' defaults: a
wrap pressed deeper, the thumb nearer the fingers, an open clamp's thumb along the handle with
the opening; 11: a commanded shut clamp's tripod pressed deeper; 12: the stick wraps pressed
6 mm in again), so that a stale knowledge base is refused, not reused."""
CLAMP_COMMANDS = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
"""The openings a clamp is planned at in the use task's knowledge base (1 = 30 deg)."""
_ARRAYS = (
    "index",
    "target_state",
    "features",
    "gesture",
    "fingertips",
    "joint_targets",
    "success",
    "score",
    "params",
    "seconds",
    "tools",
)


class DatasetError(ValueError):
    """A dataset file that is missing, corrupt, or made with other settings."""


@dataclass
class GraspDataset:
    """The arrays of one dataset file (see the module docstring)."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]

    def __len__(self) -> int:
        return int(self.arrays["index"].shape[0])

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]

    def tools(self) -> list[ToolSpec]:
        return [from_dict(json.loads(t)) for t in self.arrays["tools"]]

    @classmethod
    def empty(cls, meta: dict[str, Any]) -> GraspDataset:
        arrays: dict[str, np.ndarray] = {
            "index": np.zeros(0, np.int64),
            "target_state": np.zeros(0),
            "features": np.zeros((0, 3), np.float32),
            "gesture": np.zeros(0, np.int64),
            "fingertips": np.zeros((0, 5, 3)),
            "joint_targets": np.zeros((0, 21)),
            "success": np.zeros(0, bool),
            "score": np.zeros(0),
            "params": np.zeros((0, 5)),
            "seconds": np.zeros(0),
            "tools": np.zeros(0, dtype="<U1"),
        }
        return cls(arrays, dict(meta))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> GraspDataset:
        path = Path(path)
        if not path.is_file():
            raise DatasetError(f"no dataset at {path}; build one with scripts/make_dataset.py")
        try:
            with np.load(path, allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in _ARRAYS}
                meta = json.loads(str(npz["meta"]))
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
            raise DatasetError(
                f"{path} is not a readable ToolGrasp dataset ({type(err).__name__}: {err})"
            ) from err
        if meta.get("format_version") != FORMAT_VERSION:
            raise DatasetError(
                f"{path} has format version {meta.get('format_version')!r}; this ToolGrasp "
                f"reads version {FORMAT_VERSION} (an older planner made it: delete it to rebuild)"
            )
        n = arrays["index"].shape[0]
        if any(a.shape[0] != n for a in arrays.values()):
            raise DatasetError(f"{path} is inconsistent: arrays of different lengths")
        return cls(arrays, meta)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write atomically, samples sorted by tool index, then target state."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        keys = np.array([_command_key(t) for t in self.arrays["target_state"]])
        order = np.lexsort((keys, self.arrays["index"]))
        arrays = {k: v[order] for k, v in self.arrays.items()}
        tmp = path.with_name(path.name + ".tmp.npz")
        arrays["meta"] = np.array(json.dumps(self.meta))
        np.savez(tmp, **arrays)  # type: ignore[arg-type]
        os.replace(tmp, path)

    def append(self, sample: dict[str, Any]) -> None:
        for key in _ARRAYS:
            value = np.asarray(sample[key])[None]
            if key == "tools":
                joined = list(self.arrays[key]) + [str(sample[key])]
                self.arrays[key] = np.array(joined, dtype=str)
            else:
                self.arrays[key] = np.concatenate(
                    [self.arrays[key], value.astype(self.arrays[key].dtype)]
                )


# -- building ------------------------------------------------------------------------------


def knowledge_base_commands(tool: ToolSpec, task: str) -> tuple[float | None, ...]:
    """The commands ``tool`` is planned under in ``task``'s knowledge base (None: none)."""
    if task not in IN_HAND_TASKS:
        raise DatasetError(f"task = {task!r}: expected one of {IN_HAND_TASKS}")
    states = commanded_states(tool) if task == "use" else ""
    if states == "opening":
        return CLAMP_COMMANDS
    if states == "trigger":
        return TRIGGER_TARGETS
    if states == "switch":
        return SWITCH_TARGETS
    return (None,)


def _command_key(target_state: float | None) -> float:
    """A sample's target state as its sort and lookup key (no command, None or NaN, first)."""
    if target_state is None or math.isnan(target_state):
        return -1.0
    return round(float(target_state), 9)


_TEACHERS: dict[str, Any] = {}


def _init_worker() -> None:
    _TEACHERS.clear()


def _plan_one(job: tuple[int, dict[str, Any], int, str, float | None]) -> dict[str, Any]:
    index, tool_dict, seed, task, command = job
    teacher = _TEACHERS.get(task)
    if teacher is None:
        from hand_env import ToolGraspEnv
        from policies.planner.grasp_planner import Teacher

        teacher = _TEACHERS[task] = Teacher(env=ToolGraspEnv(tools="paper", task=task))
    tool = from_dict(tool_dict)
    plan = teacher.plan(tool, seed=seed, target_state=command)
    return {
        "index": index,
        "target_state": np.nan if command is None else command,
        "features": teacher.env.task.observed_features(tool, command).as_array(),
        "gesture": plan.gesture.number,
        "fingertips": plan.fingertips,
        "joint_targets": plan.joint_targets,
        "success": plan.success,
        "score": plan.score,
        "params": plan.params,
        "seconds": plan.seconds,
        "tools": json.dumps(tool_dict),
    }


def build_dataset(
    split: str,
    n: int | None,
    out: str | os.PathLike[str],
    workers: int = 1,
    seed: int = 0,
    save_every: int = 10,
    progress: Callable[[int, int], None] | None = None,
    executor: Executor | None = None,
    task: str = "use",
) -> GraspDataset:
    """Plan every tool of ``tool_split(split, n, seed)`` (in the use task, under each of its
    :func:`knowledge_base_commands`) into ``out``, resuming what is there.

    A sample depends on its tool, command and seed alone, and the file is sorted by tool index, so a
    build gives the same arrays whatever the executor and the number of workers (but the
    ``seconds`` each plan took).

    Args:
        split, n, seed: which tools (``n=None``: the split's default size).
        out: the ``.npz`` path; an existing file made with the same settings is resumed.
        workers: planner processes of the default local executor (each plans whole tools).
        save_every: write the file after this many new samples (and at the end).
        progress: called with (done, total) after each sample.
        executor: where to plan (default: ``LocalExecutor(workers)``; ``RayExecutor`` for a
            cluster); results stream into ``out`` as they arrive.
        task: ``use`` (the default) or ``hold``: the task the plans are made and scored in.
    """
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise DatasetError(f"workers = {workers!r}: expected a positive integer")
    executor = executor or LocalExecutor(workers)
    tools = tool_split(split, n=n, seed=seed)
    commands = [knowledge_base_commands(t, task) for t in tools]
    from policies.planner.grasp_planner import TeacherConfig

    meta = {
        "format_version": FORMAT_VERSION,
        "task": task,
        "split": split,
        "n": len(tools),
        "seed": seed,
        "planner": dataclasses.asdict(TeacherConfig()),  # what _plan_one's teacher uses
    }
    out = Path(out)
    if out.exists():
        data = GraspDataset.load(out)
        differ = _differences(data.meta, meta)
        if differ:
            raise DatasetError(
                f"{out} holds a dataset made with other settings ({'; '.join(differ)}): choose "
                "another --out or delete it"
            )
    else:
        data = GraspDataset.empty(meta)
    keys = [_command_key(t) for t in data["target_state"]]
    done = set(zip(data["index"].tolist(), keys, strict=True))
    jobs = [
        (i, t.to_dict(), seed * 100_003 + i, task, command)
        for i, t in enumerate(tools)
        for command in commands[i]
        if (i, _command_key(command)) not in done
    ]
    total = sum(len(c) for c in commands)
    if progress:
        progress(len(done), total)
    unsaved = 0
    try:
        for sample in executor.map_unordered(_plan_one, jobs, _init_worker):
            data.append(sample)
            unsaved += 1
            if progress:
                progress(len(data), total)
            if unsaved >= save_every:
                data.save(out)
                unsaved = 0
    finally:
        if unsaved or not out.exists():
            data.save(out)
    return GraspDataset.load(out)


def _differences(saved: dict[str, Any], wanted: dict[str, Any]) -> list[str]:
    """'key: saved, here wanted' for each setting (a planner setting by its own name) in
    which a saved file's meta differs from this build's."""
    out = []
    for key, value in wanted.items():
        old = saved.get(key)
        if isinstance(value, dict) and isinstance(old, dict):
            out += [
                f"{key}.{k}: {old.get(k)!r}, here {v!r}"
                for k, v in value.items()
                if old.get(k) != v
            ]
        elif old != value:
            out.append(f"{key}: {old!r}, here {value!r}")
    return out


def describe(data: GraspDataset) -> str:
    """One line: samples, success rate, seconds per plan."""
    n = len(data)
    rate = float(np.mean(data["success"])) if n else 0.0
    secs = float(np.mean(data["seconds"])) if n else 0.0
    return f"{n} samples, planner success {rate:.1%}, {secs:.2f} s per plan"


class StoredPlans(PolicyBase):
    """The planner's plans from the knowledge base, replayed ``episodes_per_tool`` episodes per
    tool in order (the plans were made by the same planner: replaying them spares planning
    them again)."""

    def __init__(self, actions: np.ndarray, episodes_per_tool: int = 1) -> None:
        self.actions, self.episodes_per_tool, self.episode = actions, episodes_per_tool, -1

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        if first:
            self.episode += 1
        return self.actions[self.episode // self.episodes_per_tool]
