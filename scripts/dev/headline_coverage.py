"""How often the headline's interval covers the true mean over conditions, by simulation.

    python scripts/dev/headline_coverage.py --report docs/benchmark.json --split test
    python scripts/dev/headline_coverage.py --report docs/benchmark.json --policies planner bpnn \
        --rates 0.5 0.9 --runs 4000

For each policy of a benchmark run, its measured rate of each use condition is taken as the
true rate; the run's episode counts per condition are drawn again ``--runs`` times (seeded
binomial draws), and each draw's interval (``mean_rate_interval``, the one the
benchmark reports) is checked against the true mean. ``--rates`` adds cases in which every
condition has the same true rate. A 95 % interval should cover about 95 % of the draws.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from policies.benchmark.evaluation import mean_rate_interval


def coverage(
    episodes: np.ndarray, rates: np.ndarray, runs: int, rng: np.random.Generator
) -> tuple[float, float]:
    """(the fraction of ``runs`` draws whose interval holds the mean of ``rates``, the
    intervals' mean width)."""
    truth = float(rates.mean())
    covered, width = 0, 0.0
    for _ in range(runs):
        wins = rng.binomial(episodes, rates)
        lo, hi = mean_rate_interval(wins.tolist(), episodes.tolist())
        covered += lo <= truth <= hi
        width += hi - lo
    return covered / runs, width / runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--report", type=Path, default=Path("docs/benchmark.json"))
    parser.add_argument("--env", default="ToolGrasp-v0", help="the env's id in the report")
    parser.add_argument("--split", default="test")
    parser.add_argument("--policies", nargs="+", default=["scripted", "planner", "bpnn"])
    parser.add_argument("--rates", nargs="*", type=float, default=[0.5, 0.9])
    parser.add_argument("--runs", type=int, default=4000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error(f"--runs {args.runs}: expected a positive number of draws")
    if any(not 0.0 <= r <= 1.0 for r in args.rates):
        parser.error(f"--rates {args.rates}: expected rates in [0, 1]")
    try:
        report = json.loads(args.report.read_text())
        conditions = report["envs"][args.env]["conditions"]
    except (OSError, ValueError, KeyError) as err:
        print(
            f"error: {args.report} has no per-condition results of {args.env} ({err!r}); "
            "expected a benchmark.json of scripts/benchmark.py",
            file=sys.stderr,
        )
        return 2
    rng = np.random.default_rng(args.seed)
    cases: list[tuple[str, np.ndarray, np.ndarray]] = []
    episodes = None
    for policy in args.policies:
        try:
            groups = conditions[policy][args.split]["groups"]
        except KeyError:
            print(f"error: no {policy!r} results on {args.split!r} in the report", file=sys.stderr)
            return 2
        named = {k: v for k, v in groups.items() if k != "all"}
        episodes = np.array([g["episodes"] for g in named.values()])
        rates = np.array([g["success_rate"] for g in named.values()])
        cases.append((f"{policy}'s rates", episodes, rates))
    if episodes is None:
        parser.error("--policies: expected at least one policy")
    for rate in args.rates:
        cases.append((f"every condition at {rate:g}", episodes, np.full(len(episodes), rate)))
    print(
        f"{args.env} {args.split}: {len(episodes)} conditions, "
        f"{', '.join(str(n) for n in episodes)} episodes; {args.runs} draws each"
    )
    print("| true rates | true mean | coverage | mean width |")
    print("|---|---|---|---|")
    for name, n, rates in cases:
        covered, width = coverage(n, rates, args.runs, rng)
        print(f"| {name} | {100 * rates.mean():.1f}% | {100 * covered:.1f}% | {100 * width:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
