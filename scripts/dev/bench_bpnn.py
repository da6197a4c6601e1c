"""Time the BPNN's plans: one tool at a time and batches, from features to fingertip targets.

python scripts/dev/bench_bpnn.py --checkpoint results/bpnn.pt --json results/bench_bpnn.json

"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hand_env.tasks import OBSERVATION_STRUCTURE
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance
from policies.bpnn.network import BPNNError, BPNNPolicy


def time_calls(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, required=True)
    parser.add_argument("--batch", type=int, default=4096)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    started = time.time()
    try:
        policy = BPNNPolicy.load(args.checkpoint)
    except BPNNError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    rng = np.random.default_rng(0)
    one = np.array([2.0, 0.0, 0.016])
    batch = np.stack(
        [
            rng.integers(1, 4, args.batch).astype(float),
            rng.uniform(0, 1, args.batch),
            rng.uniform(0.005, 0.03, args.batch),
        ],
        axis=1,
    )
    s = OBSERVATION_STRUCTURE
    obs = np.zeros((args.batch, s["phase_progress"].stop), dtype=np.float32)
    obs[np.arange(args.batch), s["tool_type"].start + batch[:, 0].astype(int) - 1] = 1.0
    obs[:, s["open_state"].start] = batch[:, 1]
    obs[:, s["envelope_radius"].start] = batch[:, 2]
    for _ in range(50):
        policy.plan(one)
    result = {
        "plan_us": 1e6 * time_calls(lambda: policy.plan(one), 2000),
        "predict_one_us": 1e6 * time_calls(lambda: policy.predict(obs[0]), 2000),
        "batch": args.batch,
        "batch_plan_ms": 1e3 * time_calls(lambda: policy.outputs(batch), 200),
        "batch_predict_ms": 1e3 * time_calls(lambda: policy.predict(obs), 200),
    }
    print(f"one plan (features -> gesture, verdict, fingertips): {result['plan_us']:.1f} us")
    print(f"one predict (observation -> fingertip action): {result['predict_one_us']:.1f} us")
    print(
        f"batch of {args.batch}: outputs {result['batch_plan_ms']:.2f} ms, predict "
        f"{result['batch_predict_ms']:.2f} ms"
    )
    if args.json:
        result["provenance"] = provenance(None, started)
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
