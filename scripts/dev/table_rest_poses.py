"""A table policy under the benchmark's protocol with the tools lying, or drawn lying or standing.

    python scripts/dev/table_rest_poses.py --policy planner --splits test
    python scripts/dev/table_rest_poses.py --policy scripted --rest-poses lying --splits test ood

Runs ``--policy`` (a registry kind: ``planner``, ``scripted``, ``random``) on
``ToolGraspTable-v0`` with ``rest_poses`` set (default: lying or standing, drawn per episode),
on the protocol's tools, seeds and commands (:class:`~policies.benchmark.protocol.Protocol`),
and prints per split the mean over use conditions, the pooled rate, and every use condition
split by the pose its episodes drew.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

from hand_env.tools import tool_split
from policies.benchmark.evaluation import condition_summary, evaluate
from policies.benchmark.protocol import Protocol
from policies.benchmark.reporting import headline_cell
from policies.registry import PolicySpec, build_policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="planner", choices=["planner", "scripted", "random"])
    parser.add_argument("--rest-poses", nargs="+", default=["lying", "standing"])
    parser.add_argument("--splits", nargs="+", default=["test"], choices=["test", "ood", "paper"])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    protocol = Protocol("ToolGraspTable-v0", tuple(args.splits), None, args.seed)
    spec = PolicySpec(args.policy, task="table", env_kwargs={"rest_poses": tuple(args.rest_poses)})
    try:
        policy, env = build_policy(spec)
    except ValueError as err:  # a bad rest_poses, named by the config's check
        parser.error(str(err))
    sizes = dict(protocol.split_sizes)
    for split in protocol.splits:
        t0 = time.perf_counter()
        seed = protocol.seed if split == "test" else 0
        tools = tool_split(split, n=sizes[split], seed=seed)
        results = evaluate(policy, env, tools, protocol.seed, protocol.presentations)
        seconds = time.perf_counter() - t0
        pooled = sum(r.success for r in results) / len(results)
        print(f"{split}: {headline_cell(condition_summary(results))}, {100 * pooled:.0f}% pooled")
        cells: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0])
        for r in results:
            cell = cells[(r.use_condition, r.rest_pose)]
            cell[0] += r.success
            cell[1] += 1
        for (condition, pose), (wins, n) in sorted(cells.items()):
            print(f"  {condition:<14} {pose:<9} {wins}/{n}")
        print(f"  {len(results)} episodes, {seconds:.0f} s")


if __name__ == "__main__":
    main()
