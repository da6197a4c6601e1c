"""Build the grasp knowledge base for a tool split with the simulation planner.

    python scripts/make_dataset.py --split train --out data/train.npz --workers 2
    python scripts/make_dataset.py --split train --out data/train.npz --executor ray

Resumes an interrupted build (same split, n and seed): samples already in --out are kept and
only the missing tools are planned. Writes are atomic.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from hand_env.tasks import IN_HAND_TASKS
from hand_env.tools import SPLITS
from policies.benchmark.executors import (
    ExecutorError,
    add_executor_arguments,
    executor_from_arguments,
)
from policies.benchmark.progress import Progress
from policies.planner.knowledge_base import DatasetError, build_dataset, describe


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", required=True, choices=SPLITS, help="tool split to plan")
    parser.add_argument("--n", type=int, default=None, help="tools (default: the split's size)")
    parser.add_argument("--out", type=Path, required=True, help="the .npz to write or resume")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--task",
        choices=IN_HAND_TASKS,
        default="use",
        help="the task planned for (use: each tool under each of its commands)",
    )
    add_executor_arguments(parser)
    args = parser.parse_args(argv)
    if args.n is not None and args.n < 1:
        parser.error(f"--n {args.n}: expected a positive number of tools")
    if args.workers < 1:
        parser.error(f"--workers {args.workers}: expected at least 1")
    if args.out.suffix != ".npz":
        parser.error(f"--out {args.out}: expected a path ending in .npz")

    try:
        executor = executor_from_arguments(args)
    except ExecutorError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        data = build_dataset(
            args.split,
            args.n,
            args.out,
            workers=args.workers,
            seed=args.seed,
            progress=Progress(f"planning {args.split}: plans"),
            executor=executor,
            task=args.task,
        )
    except DatasetError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: the samples planned so far are saved in {args.out}; run the "
            "same command again to resume",
            file=sys.stderr,
        )
        return 130
    print(f"{args.out}: {describe(data)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
