"""Soak ToolGrasp-v0 or ToolGraspTable-v1: many random-action steps, or episodes over the whole
tool space, counting crashes, non-finite states and MuJoCo warnings.

    python scripts/dev/soak.py --steps 1000000 --workers 2          # random actions, train split
    python scripts/dev/soak.py --corners                            # every corner of every class
    python scripts/dev/soak.py --space 1000                         # 1000 random tools per class
    python scripts/dev/soak.py --task table --steps 100000          # ToolGraspTable-v1
    python scripts/dev/soak.py --task table --steps 50000 --speculative  # speculative contacts

``--steps``: each worker steps its own env with uniform random actions (joint mode), resetting
at each episode end, until the workers together have taken the steps. ``--corners`` and
``--space`` run two episodes per tool, one under the close-all policy and one under random
actions, in the ``--task`` (default ``use``: commanded states and use loads);
:mod:`hand_env.tools.space` lists the corners and draws the tools. Every run prints
one row per tool class and ends with the totals; ``--json`` writes them too. Exit status 1
when anything went wrong.

``--task table`` runs ``ToolGraspTable-v1`` (guns and clamps standing where they stay
standing; random actions move the arm too; the close-all
episodes keep the wrist still) and also counts the control steps during which a contact with
the table is deeper than 5 mm (``deep``, a failure) and reports the deepest one. Depths are
measured at every physics step, not only at the control steps (a part moving at 2 m/s
travels 8 mm in one 4 ms physics step, and is out again a few steps later), through MuJoCo's
control callback (``mjcb_control``, which runs once in every physics step, after its
collision detection), and from where the table's contacts act,
``hand_env.sim.arena.TABLE_CONTACT_MARGIN`` (2 mm) above its face: a part that deep is that much
less deep in the face itself.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from hand_env import PhysicsWarning, ToolGraspEnv
from hand_env.registration import TABLE_V1_ENV_ID, id_keywords
from hand_env.tasks import TASK_NAMES
from hand_env.tools import KINDS, SPLITS, ToolSpec
from hand_env.tools.space import bound_corners, sample_tool
from policies.baselines.fist import closed_hand_action
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance

_COUNTS = ("episodes", "steps", "crashes", "non_finite", "warnings", "deep")
_DEEP = 0.005  # (m) a table contact deeper than this counts as a failure


def _empty() -> dict[str, int]:
    return dict.fromkeys(_COUNTS, 0)


def make_env(task: str, tools: str | list[ToolSpec], speculative: bool = False) -> ToolGraspEnv:
    """The soaked env: ``ToolGraspTable-v1`` for the table task (``speculative``: with
    speculative contacts), else ``ToolGrasp-v0``'s rules for ``task``."""
    if task == "table":
        keywords = id_keywords(TABLE_V1_ENV_ID) | {"speculative_contacts": speculative}
        return ToolGraspEnv(task="table", tools=tools, **keywords)
    return ToolGraspEnv(tools=tools, task=task)


def table_depth(env: ToolGraspEnv) -> tuple[float, int]:
    """(m) the deepest contact with the table now, measured from where the table's contacts
    act (``TABLE_CONTACT_MARGIN`` above its face: a contact's ``includemargin``), 0 without a
    table or a contact, and its index in ``env.data.contact`` (-1 without one). The depth
    into the face itself is this less the margin."""
    table = env.world.table_geom
    deepest, which = 0.0, -1
    if table < 0:
        return deepest, which
    d = env.data
    for i in range(d.ncon):
        contact = d.contact[i]
        if contact.geom1 != table and contact.geom2 != table:
            continue
        depth = float(contact.includemargin) - float(contact.dist)
        if depth > deepest:
            deepest, which = depth, i
    return deepest, which


class _PhysicsStepDepths:
    """The deepest table contact of ``env`` over every physics step since :meth:`take`, found
    by MuJoCo's control callback (set while the probe is in a ``with`` block; it runs in
    every physics step after the collision detection, for the contacts of the state that step
    starts from) and, for the state a control step ends in, by :meth:`take` itself. Enter it
    only around ``env.step``: the callback is MuJoCo's one for the whole process, and a data
    made inside MuJoCo (a reset's rest-pose worlds) reaches it as an error, not a call."""

    def __init__(self, env: ToolGraspEnv) -> None:
        self.env = env
        self._deepest: Deepest = (0.0, "")
        # an error inside the callback reaches its caller only as MuJoCo's "Python exception
        # raised": kept here, and raised by take() as itself
        self._error: Exception | None = None

    def __enter__(self) -> _PhysicsStepDepths:
        if self.env.world.table_geom >= 0:  # no table, no depths: no callback's cost
            mujoco.set_mjcb_control(self._check)
        return self

    def __exit__(self, *exc: object) -> None:
        mujoco.set_mjcb_control(None)

    def _check(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if data is not self.env.data or self._error is not None:  # another world; or failed
            return
        try:
            depth, which = table_depth(self.env)
            if depth > self._deepest[0]:
                self._deepest = (depth, _describe_table_contact(self.env, which))
        except Exception as err:  # raised again by take()
            self._error = err

    def take(self) -> Deepest:
        """The deepest contact since the last call (the state now included), and forget it;
        raises what failed in the callback, if anything did."""
        self._check(self.env.model, self.env.data)
        if self._error is not None:
            error, self._error = self._error, None
            raise error
        deepest, self._deepest = self._deepest, (0.0, "")
        return deepest


def _describe_table_contact(env: ToolGraspEnv, i: int) -> str:
    """What made table contact ``i``: the other geom and how fast it moves into the table
    (m/s, along the contact normal; at the 4 ms physics step, 1 m/s is 4 mm a step)."""
    m, d = env.model, env.data
    contact = d.contact[i]
    table = env.world.table_geom
    other = contact.geom2 if contact.geom1 == table else contact.geom1
    name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other) or f"geom {other}"
    velocity = np.zeros(6)  # (rad/s, m/s) at the geom, world frame
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, other, velocity, 0)
    normal = np.asarray(contact.frame[:3])  # points from geom1 to geom2
    into = float(velocity[3:] @ normal) * (1.0 if other == contact.geom1 else -1.0)
    return f"{name} ({env.tool!r}), moving into the table at {into:.2f} m/s"


Deepest = tuple[float, str]
"""The deepest table contact: its depth (m) and what made it ("" without one); the deeper of
two is their ``max``."""


def _episode(
    env: ToolGraspEnv, rng: np.random.Generator, tool: ToolSpec | None, close_all: bool
) -> tuple[dict[str, int], str, Deepest]:
    """One episode; returns its counts, a description of the first problem ("" if none) and
    its deepest table contact."""
    counts = _empty()
    counts["episodes"] = 1
    dim = int(env.action_space.shape[0])  # type: ignore[index]
    fist = np.zeros(dim, np.float32)
    fist[dim - 21 :] = closed_hand_action(env.joint_names)  # (the wrist still, on the table)
    deepest: Deepest = (0.0, "")
    probe = _PhysicsStepDepths(env)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PhysicsWarning)  # counted from info instead
            env.reset(
                seed=int(rng.integers(2**31)), options=None if tool is None else {"tool": tool}
            )
            # the probe's callback only while the env steps: a reset also steps worlds of its
            # own (the rest poses), which the callback could not tell apart
            with probe:
                probe.take()  # the state the reset left is the first step's to judge
                while True:
                    action = fist if close_all else rng.uniform(-1.0, 1.0, dim).astype(np.float32)
                    obs, reward, terminated, truncated, info = env.step(action)
                    counts["steps"] += 1
                    step_deepest = probe.take()  # over this control step's physics steps
                    deepest = max(deepest, step_deepest)
                    if step_deepest[0] > _DEEP:
                        counts["deep"] += 1
                    finite = (
                        np.all(np.isfinite(obs))
                        and math.isfinite(reward)
                        and np.all(np.isfinite(env.data.qpos))
                        and np.all(np.isfinite(env.data.qvel))
                    )
                    if not finite:
                        counts["non_finite"] += 1
                        problem = f"non-finite state at step {counts['steps']}"
                        return counts, problem, deepest
                    if info["physics_warning"]:
                        counts["warnings"] += 1
                        return counts, info["physics_warning"], deepest
                    if terminated or truncated:
                        return counts, "", deepest
    except Exception as err:  # a crash is what this script counts
        counts["crashes"] += 1
        return counts, f"{type(err).__name__}: {err}", deepest


def _soak_steps(job: tuple[str, bool, str, int, int]) -> dict[str, Any]:
    task, speculative, split, steps, seed = job
    env = make_env(task, split, speculative)
    rng = np.random.default_rng(seed)
    totals, problems, deepest = _empty(), [], (0.0, "")
    while totals["steps"] < steps:
        counts, problem, episode_deepest = _episode(env, rng, None, close_all=False)
        deepest = max(deepest, episode_deepest)
        for key in _COUNTS:
            totals[key] += counts[key]
        if problem:
            problems.append(f"{env.tool!r}: {problem}")
        if not counts["steps"]:  # a failed reset: the steps would never be reached
            break
    return {"counts": totals, "problems": problems, **_deepest_entries(deepest)}


def _deepest_entries(deepest: Deepest) -> dict[str, Any]:
    return {"deepest_mm": 1000.0 * deepest[0], "deepest_contact": deepest[1]}


def _soak_tools(job: tuple[str, bool, str, list[ToolSpec], int]) -> dict[str, Any]:
    task, speculative, kind, tools, seed = job
    env = make_env(task, tools[:1], speculative)
    rng = np.random.default_rng(seed)
    totals, problems, deepest = _empty(), [], (0.0, "")
    for tool in tools:
        for close_all in (True, False):
            counts, problem, episode_deepest = _episode(env, rng, tool, close_all)
            deepest = max(deepest, episode_deepest)
            for key in _COUNTS:
                totals[key] += counts[key]
            if problem:
                policy = "close-all" if close_all else "random"
                problems.append(f"{tool!r} ({policy}): {problem}")
    return {
        "kind": kind,
        "tools": len(tools),
        "counts": totals,
        "problems": problems,
        **_deepest_entries(deepest),
    }


def _print_table(rows: list[dict[str, Any]]) -> dict[str, int]:
    print(
        "| tools | tool count | episodes | steps | crashes | non-finite | warnings | "
        "deep table contacts | deepest table contact (mm) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    total = _empty()
    for row in rows:
        c = row["counts"]
        for key in _COUNTS:
            total[key] += c[key]
        print(
            f"| {row['kind']} | {row.get('tools', '-')} | {c['episodes']} | {c['steps']} | "
            f"{c['crashes']} | {c['non_finite']} | {c['warnings']} | {c['deep']} | "
            f"{row.get('deepest_mm', 0.0):.2f} |"
        )
    deepest = max(row.get("deepest_mm", 0.0) for row in rows)
    print(
        f"| all | {sum(r.get('tools', 0) for r in rows) or '-'} | {total['episodes']} | "
        f"{total['steps']} | {total['crashes']} | {total['non_finite']} | {total['warnings']} | "
        f"{total['deep']} | {deepest:.2f} |"
    )
    return total


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--steps", type=int, help="random-action steps in all (default 100000)")
    what.add_argument("--corners", action="store_true", help="every corner of every class")
    what.add_argument("--space", type=int, metavar="N", help="N random tools per class")
    parser.add_argument("--tools", default="train", choices=SPLITS, help="split for --steps")
    parser.add_argument("--task", default="use", choices=TASK_NAMES, help="the episode's rules")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="write the counts and problems here")
    parser.add_argument(
        "--speculative", action="store_true", help="table task: with speculative contacts"
    )
    args = parser.parse_args(argv)
    if args.speculative and args.task != "table":
        parser.error("--speculative: only the table task takes speculative contacts")
    for name in ("steps", "space", "workers"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name} {value}: expected a positive number")

    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        if args.corners or args.space:
            jobs = []
            for i, (kind, cls) in enumerate(KINDS.items()):
                if args.corners:
                    tools = list(bound_corners(cls))
                else:
                    rng = np.random.default_rng([args.seed, i])
                    tools = [sample_tool(cls, rng) for _ in range(args.space)]
                # split each class in pieces so that both workers stay busy
                for j, piece in enumerate(np.array_split(np.arange(len(tools)), args.workers)):
                    seed = args.seed * 1000 + 10 * i + j
                    piece_tools = [tools[k] for k in piece]
                    jobs.append((args.task, args.speculative, kind, piece_tools, seed))
            parts = list(pool.map(_soak_tools, jobs))
            merged: dict[str, dict[str, Any]] = {}
            for part in parts:
                row = merged.setdefault(
                    part["kind"],
                    {
                        "kind": part["kind"],
                        "tools": 0,
                        "counts": _empty(),
                        "problems": [],
                        "deepest_mm": 0.0,
                        "deepest_contact": "",
                    },
                )
                row["tools"] += part["tools"]
                if part["deepest_mm"] > row["deepest_mm"]:
                    row["deepest_mm"] = part["deepest_mm"]
                    row["deepest_contact"] = part["deepest_contact"]
                for key in _COUNTS:
                    row["counts"][key] += part["counts"][key]
                row["problems"] += part["problems"]
            rows = list(merged.values())
            label = "every corner of the bounds" if args.corners else f"{args.space} random tools"
            label += " per class, one close-all and one random-action episode each"
        else:
            steps = args.steps or 100_000
            share = [len(p) for p in np.array_split(np.arange(steps), args.workers)]
            parts = list(
                pool.map(
                    _soak_steps,
                    [
                        (args.task, args.speculative, args.tools, n, args.seed + w)
                        for w, n in enumerate(share)
                    ],
                )
            )
            counts = _empty()
            for part in parts:
                for key in _COUNTS:
                    counts[key] += part["counts"][key]
            problems = [p for part in parts for p in part["problems"]]
            deepest_part = max(parts, key=lambda part: part["deepest_mm"])
            rows = [
                {
                    "kind": f"split {args.tools}",
                    "counts": counts,
                    "problems": problems,
                    "deepest_mm": deepest_part["deepest_mm"],
                    "deepest_contact": deepest_part["deepest_contact"],
                }
            ]
            label = f"{steps} random-action steps on the {args.tools} split"
    wall = time.perf_counter() - start
    print(f"soak: {label}; {args.task} task, {args.workers} workers, {wall:.0f} s\n")
    total = _print_table(rows)
    deepest_row = max(rows, key=lambda row: row["deepest_mm"])
    if deepest_row["deepest_contact"]:
        print(
            f"\ndeepest table contact: {deepest_row['deepest_mm']:.2f} mm, "
            f"{deepest_row['deepest_contact']}"
        )
    problems = [p for row in rows for p in row["problems"]]
    for problem in problems[:20]:
        print(f"- {problem}")
    if len(problems) > 20:
        print(f"- ... and {len(problems) - 20} more")
    if args.json:
        record = provenance({"seed": args.seed}, time.time() - wall)
        write_json(
            args.json,
            {"label": label, "wall_s": wall, "total": total, "rows": rows, "provenance": record},
        )
    bad = total["crashes"] + total["non_finite"] + total["warnings"] + total["deep"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
