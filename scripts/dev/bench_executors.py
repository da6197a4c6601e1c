"""Knowledge-base throughput: the local process pool against Ray, same tools, same workers.

    python scripts/dev/bench_executors.py --n 24 --workers 2 --rounds 2

Each round builds the same knowledge base (``--split``, ``--n`` tools) once with the local pool
of ``--workers`` processes and once on a local Ray instance of ``--workers`` CPUs, in turn, and
checks that the two files hold the same arrays. Prints plans per second of each, and Ray's
throughput over the pool's (medians over the rounds).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hand_env.tools import SPLITS
from policies.benchmark.executors import LocalExecutor, RayExecutor
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance
from policies.planner.knowledge_base import build_dataset


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", default="train", choices=SPLITS)
    parser.add_argument("--n", type=int, default=24, help="tools per build")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    for name in ("n", "workers", "rounds"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} {getattr(args, name)}: expected a positive number")
    started = time.time()
    import ray

    ray.init(num_cpus=args.workers, log_to_driver=False)
    executors = {"local": LocalExecutor(args.workers), "ray": RayExecutor()}
    rates: dict[str, list[float]] = {name: [] for name in executors}
    with tempfile.TemporaryDirectory() as folder:
        for r in range(args.rounds):
            built = {}
            for name, executor in executors.items():
                path = Path(folder) / f"{name}{r}.npz"
                t0 = time.perf_counter()
                built[name] = build_dataset(args.split, args.n, path, executor=executor)
                rates[name].append(args.n / (time.perf_counter() - t0))
                print(f"round {r}: {name:5s} {rates[name][-1]:.2f} plans/s", flush=True)
            for key in built["local"].arrays:
                if key != "seconds":
                    np.testing.assert_array_equal(built["local"][key], built["ray"][key], key)
    ray.shutdown()
    median = {name: statistics.median(v) for name, v in rates.items()}
    ratio = median["ray"] / median["local"]
    print(
        f"\n{args.n} plans per build, {args.workers} workers, {args.rounds} rounds: local pool "
        f"{median['local']:.2f} plans/s, Ray {median['ray']:.2f} plans/s, Ray / pool = "
        f"{ratio:.2f} (medians); the builds hold the same arrays"
    )
    if args.json:
        record = provenance(None, started)
        write_json(args.json, {"plans_per_s": rates, "ray_over_pool": ratio, "provenance": record})
    return 0


if __name__ == "__main__":
    sys.exit(main())
