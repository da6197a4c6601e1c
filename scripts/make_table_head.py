"""Build the BPNN's wrist head for ToolGraspTable-v0 from the table planner's plans.

    python scripts/make_table_head.py --split train --n 40 --workers 2 --out results/table_head.json

Plans every tool of the split's first ``--n`` (each under each of its use-task commands, as
the knowledge base does) with :class:`~policies.table_planner.TablePlanner`, and tabulates
the successful plans by gesture (:class:`~policies.table_bpnn.WristHead`). Prints the plans'
success per gesture; the head is written atomically.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from hand_env.rest import rest_pose
from hand_env.tools import SPLITS, from_dict, tool_split
from policies.dataset import knowledge_base_commands
from policies.executors import LocalExecutor
from policies.table_bpnn import WristHead, head_row

_PLANNER: Any = None


def _start() -> None:
    global _PLANNER
    from policies.table_planner import TablePlanner

    _PLANNER = TablePlanner()


def _plan(job: tuple[int, dict[str, Any], float | None]) -> tuple[int, int, bool, list[float]]:
    index, tool_dict, command = job
    tool = from_dict(tool_dict)
    plan = _PLANNER.plan(tool, target_state=command)
    env = _PLANNER.env
    rest = rest_pose(env._world)  # the planner's env holds the tool as it lay
    radius = env.task.observed_features(tool, command).envelope_radius
    row = head_row(plan, rest, radius)
    return index, plan.hand_plan.gesture.number, plan.success, row.tolist()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", default="train", choices=SPLITS)
    parser.add_argument("--n", type=int, default=40, help="tools of the split (default 40)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, required=True, help="the head's JSON file")
    args = parser.parse_args(argv)
    if args.n < 1 or args.workers < 1:
        parser.error(f"--n {args.n}, --workers {args.workers}: expected positive numbers")
    t0 = time.perf_counter()
    tools = tool_split(args.split, n=args.n)
    jobs: list[tuple[int, dict[str, Any], float | None]] = []
    for tool in tools:
        commands = knowledge_base_commands(tool, "use")
        for command in commands:
            jobs.append((len(jobs), tool.to_dict(), command))
    results = []
    for k, result in enumerate(LocalExecutor(args.workers).map_unordered(_plan, jobs, _start)):
        results.append(result)
        print(f"  plans {k + 1}/{len(jobs)} ({time.perf_counter() - t0:.0f} s)", flush=True)
    results.sort()
    gestures = np.array([r[1] for r in results])
    success = np.array([r[2] for r in results])
    rows = np.array([r[3] for r in results])
    if not success.any():
        print(
            f"error: none of the {len(results)} plans succeeded; no head written", file=sys.stderr
        )
        return 1
    head = WristHead.fit(gestures[success], rows[success])
    head.save(args.out)
    print(
        f"\n{int(success.sum())} of {len(results)} plans succeeded "
        f"({args.split}, {len(tools)} tools)"
    )
    print("| gesture | plans | succeeded |\n|---|---|---|")
    for g in sorted(set(gestures.tolist())):
        mine = gestures == g
        print(f"| {g} | {int(mine.sum())} | {int(success[mine].sum())} |")
    print(f"\nwrote {args.out} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
