"""Run the benchmark's policies over the tool space and count what raised.

Each policy is built as the benchmark builds it (:func:`policies.registry.build_policy`) and
runs one episode per tool: every corner of each class's bounds and ``--draws`` uniform draws
per class, in each task named. ``--search short`` scores fewer planner candidates (the same
code, a smaller search) so that a sweep of every corner fits in minutes.

    python scripts/dev/policy_sweep.py --tasks use hold --policies random scripted planner
    python scripts/dev/policy_sweep.py --tasks table --policies planner --bpnn results/bpnn.pt \
        --head results/table_head.json --corner-stride 3 --draws 20 --search short
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from hand_env.tools import KINDS
from policies.benchmark.tool_space import shorten_search, space_tools, sweep
from policies.registry import PolicyError, PolicySpec, build_policy

POLICIES = ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", nargs="+", default=["use"], choices=["hold", "use", "table"])
    parser.add_argument("--policies", nargs="+", default=["planner"], choices=POLICIES)
    parser.add_argument("--kinds", nargs="+", default=list(KINDS), choices=list(KINDS))
    parser.add_argument("--draws", type=int, default=0, help="uniform draws per class")
    parser.add_argument("--no-corners", dest="corners", action="store_false")
    parser.add_argument("--corner-stride", type=int, default=1, help="every k-th corner")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--search", choices=["default", "short"], default="default")
    parser.add_argument("--bpnn", default="", help="BPNN checkpoint (bpnn, bpnn+ppo)")
    parser.add_argument("--head", default="", help="the table's wrist head (bpnn on the table)")
    parser.add_argument("--agent", default="", help="SB3 zip of the task's ppo or bpnn+ppo run")
    parser.add_argument("--residual-scale", type=float, default=0.0)
    parser.add_argument("--json", type=Path, help="write the crashes and counts here")
    args = parser.parse_args(argv)
    try:
        tools = space_tools(args.kinds, args.corners, args.draws, args.seed, args.corner_stride)
    except ValueError as err:
        parser.error(str(err))
    print(f"{len(tools)} tools ({', '.join(args.kinds)})", flush=True)
    report: dict[str, Any] = {"tools": len(tools), "runs": []}
    total_crashes = 0
    for task in args.tasks:
        for name in args.policies:
            spec = PolicySpec(
                name,
                seed=args.seed,
                bpnn=args.bpnn,
                agent=args.agent,
                residual_scale=args.residual_scale,
                task=task,
                head=args.head,
            )
            try:
                policy, env = build_policy(spec)
            except PolicyError as err:
                print(f"{task:5} {name:9} not built: {err}", file=sys.stderr)
                return 2
            if name == "planner" and args.search == "short":
                shorten_search(policy)
            t0 = time.perf_counter()
            outcome = sweep(policy, env, tools, seed=args.seed)
            seconds = time.perf_counter() - t0
            by_kind: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0])
            for r in outcome.results:
                by_kind[r.tool_kind][0] += 1
                by_kind[r.tool_kind][2] += r.success
            for c in outcome.crashes:
                by_kind[c.tool.topology][0] += 1
                by_kind[c.tool.topology][1] += 1
            total_crashes += len(outcome.crashes)
            print(
                f"{task:5} {name:9} {outcome.episodes} episodes, {len(outcome.crashes)} raised, "
                f"{sum(r.success for r in outcome.results)} succeeded, "
                f"{len(outcome.physics_warnings)} physics warnings ({seconds:.0f} s)",
                flush=True,
            )
            for kind, (n, raised, won) in sorted(by_kind.items()):
                print(f"      {kind:20} {n:5} episodes {raised:4} raised {won:5} succeeded")
            for crash in outcome.crashes:
                print(f"      raised: {crash}")
            for warning in outcome.physics_warnings:
                print(f"      physics warning: {warning}")
            report["runs"].append(
                {
                    "task": task,
                    "policy": name,
                    "search": args.search if name == "planner" else None,
                    "episodes": outcome.episodes,
                    "successes": sum(r.success for r in outcome.results),
                    "seconds": seconds,
                    "by_kind": {
                        k: dict(zip(("episodes", "raised", "succeeded"), v, strict=True))
                        for k, v in sorted(by_kind.items())
                    },
                    "crashes": [str(c) for c in outcome.crashes],
                    "physics_warnings": list(outcome.physics_warnings),
                }
            )
    if args.json is not None:
        from policies.benchmark.files import write_json

        write_json(args.json, report)
    return 1 if total_crashes else 0


if __name__ == "__main__":
    raise SystemExit(main())
