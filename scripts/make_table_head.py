"""Build the BPNN's wrist head for a table env id from the table planner's plans.

    python scripts/make_table_head.py --split train --n 40 --workers 2 --out results/table_head.json
    python scripts/make_table_head.py --env-id ToolGraspTable-v0 --out results/table_head_v0.json

Plans every tool of the split's first ``--n`` (each under each of its use-task commands, as
the knowledge base does; lying, and standing where it stands) with
:class:`~policies.planner.table_planner.TablePlanner` in an env of ``--env-id``'s keywords
(default ``ToolGraspTable-v1``), and tabulates the successful plans by
gesture (:class:`~policies.bpnn.table.WristHead`). Prints the plans' success per rest pose and
gesture; the head is written atomically.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from hand_env.registration import TABLE_ENV_ID, TABLE_V1_ENV_ID, id_keywords
from hand_env.tools import SPLITS
from policies.benchmark.executors import LocalExecutor
from policies.benchmark.progress import Progress
from policies.bpnn.table import build_head


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", default="train", choices=SPLITS)
    parser.add_argument("--n", type=int, default=40, help="tools of the split (default 40)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, required=True, help="the head's JSON file")
    ids = [TABLE_ENV_ID, TABLE_V1_ENV_ID]
    parser.add_argument("--env-id", default=TABLE_V1_ENV_ID, choices=ids, help="the head's env")
    args = parser.parse_args(argv)
    if args.n < 1 or args.workers < 1:
        parser.error(f"--n {args.n}, --workers {args.workers}: expected positive numbers")
    t0 = time.perf_counter()
    executor = LocalExecutor(args.workers)
    keywords = id_keywords(args.env_id)
    built = build_head(args.split, args.n, executor, Progress("plans"), keywords)
    if built.head is None:
        print(
            f"error: none of the {len(built.success)} plans succeeded; no head written",
            file=sys.stderr,
        )
        return 1
    built.head.save(args.out)
    print(
        f"\n{int(built.success.sum())} of {len(built.success)} plans succeeded "
        f"({args.split}, {args.n} tools)"
    )
    print("| rest pose | gesture | plans | succeeded |\n|---|---|---|---|")
    for pose, g in sorted(set(zip(built.poses.tolist(), built.gestures.tolist(), strict=True))):
        mine = (built.gestures == g) & (built.poses == pose)
        print(f"| {pose} | {g} | {int(mine.sum())} | {int(built.success[mine].sum())} |")
    print(f"\nwrote {args.out} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
