"""Success per split and tool kind, with 95 % confidence intervals, for each policy.

python scripts/evaluate.py --splits test paper --policies random scripted --json results/eval.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hand_env import ToolGraspEnv, tool_split
from hand_env.tools import SPLITS
from policies.evaluation import Policy, evaluate, summarise
from policies.random_policy import RandomPolicy
from policies.scripted import ScriptedClosePolicy

POLICIES: dict[str, Callable[[ToolGraspEnv, int], Policy]] = {
    "random": lambda env, seed: RandomPolicy(env.action_space.shape[0], seed),
    "scripted": lambda env, seed: ScriptedClosePolicy(env.joint_names),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--splits", nargs="+", default=["test", "paper"], choices=SPLITS)
    parser.add_argument("--policies", nargs="+", default=list(POLICIES), choices=list(POLICIES))
    parser.add_argument("--n", type=int, default=None, help="tools per split (default: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="write every number to this JSON file")
    args = parser.parse_args(argv)
    if args.n is not None and args.n < 1:
        parser.error(f"--n {args.n}: expected a positive number of tools")

    env = ToolGraspEnv(tools="paper")
    report: dict[str, Any] = {}
    for name in args.policies:
        policy = POLICIES[name](env, args.seed)
        report[name] = {}
        for split in args.splits:
            tools = tool_split(split, n=args.n, seed=args.seed)
            summary = summarise(evaluate(policy, env, tools, seed=args.seed))
            report[name][split] = {k: v.as_dict() for k, v in summary.items()}
            print(f"\n{name} on {split} ({len(tools)} tools)")
            print("| kind | success | 95% CI | episodes | mean return | s per plan |")
            print("|---|---|---|---|---|---|")
            for kind, s in summary.items():
                print(
                    f"| {kind} | {s.success_rate:.1%} | {s.ci95[0]:.1%}-{s.ci95[1]:.1%} "
                    f"| {s.episodes} | {s.mean_return:.1f} | {s.seconds_per_plan:.2e} |"
                )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.json.with_suffix(".tmp")
        tmp.write_text(json.dumps(report, indent=2))
        os.replace(tmp, args.json)
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
