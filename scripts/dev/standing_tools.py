"""The table planner (or the BPNN) on guns and clamps lying and standing, per use condition.

    python scripts/dev/standing_tools.py --split test --episodes 4 --workers 2
    python scripts/dev/standing_tools.py --kinds gun --commands 0.5,1.0 --tools 3 --json out.json
    python scripts/dev/standing_tools.py --policy bpnn --head results/table_head.json

For every gun and clamp of ``--split``, and every command of ``--commands`` (a clamp's
opening, a gun's trigger), the table planner plans once for the tool lying and once for it
standing (where it stays standing), then each plan runs ``--episodes`` table episodes on
evaluation seeds 0, 1, ... (the planner searches on its own seeds). With ``--policy bpnn``
the BPNN table policy (``--bpnn``, default the shipped seed 0 network, and the wrist head
``--head``) runs the same episodes instead. Prints, per use condition and rest pose, the
episodes that succeeded, and how many of the tools stand.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from hand_env.sim.rest import allowed_rest_poses
from hand_env.tasks import use_condition
from hand_env.tools import tool_split
from hand_env.tools.base import ToolSpec
from policies.planner.table_planner import TablePlanner
from policies.registry import PolicySpec, build_policy
from policies.shipped import baseline_file

_PLANNER: TablePlanner | None = None
_BPNN: Any = None


def _planner() -> TablePlanner:
    global _PLANNER
    if _PLANNER is None:
        _PLANNER = TablePlanner()
    return _PLANNER


def _bpnn_episode(spec: PolicySpec, tool: ToolSpec, command: float, pose: str, seed: int) -> bool:
    """One table episode of the BPNN table policy ``spec`` names: success."""
    global _BPNN
    if _BPNN is None:
        _BPNN = build_policy(spec)
    policy, env = _BPNN
    options = {"tool": tool, "target_state": command, "rest_pose": pose}
    obs, info = env.reset(seed=seed, options=options)
    first = True
    while True:
        action, _ = policy.predict(obs, episode_start=np.array([first]))
        first = False
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return bool(info["is_success"])


def run_tool(
    job: tuple[int, ToolSpec, list[float], int, PolicySpec | None],
) -> list[dict[str, object]]:
    """Every command and rest pose of one tool: its plans (or the BPNN) and their evaluation
    episodes."""
    index, tool, commands, episodes, bpnn = job
    planner = _planner()
    planner.env.reset(seed=0, options={"tool": tool, "target_state": commands[0]})
    poses = allowed_rest_poses(planner.env.world)
    rows: list[dict[str, object]] = []
    for command in commands:
        for pose in ("lying", "standing"):
            row: dict[str, object] = {
                "tool": index,
                "kind": tool.kind,
                "condition": use_condition(tool, command),
                "command": command,
                "rest_pose": pose,
                "stands": "standing" in poses,
            }
            if pose in poses and bpnn is not None:
                wins = [_bpnn_episode(bpnn, tool, command, pose, seed) for seed in range(episodes)]
                row.update(successes=sum(wins), episodes=episodes)
            elif pose in poses:
                plan = planner.plan(tool, target_state=command, rest_pose=pose)
                wins = [
                    planner.score(tool, command, plan.grasp, seed, pose)[1]
                    for seed in range(episodes)
                ]
                row.update(
                    planned=plan.success,
                    plan_seconds=plan.seconds,
                    successes=sum(wins),
                    episodes=episodes,
                )
            rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", default="test")
    parser.add_argument("--kinds", default="gun,clamp", help="comma-separated: gun, clamp")
    parser.add_argument("--commands", default="0,0.5,1", help="comma-separated, in [0, 1]")
    parser.add_argument("--tools", type=int, default=None, help="the first N guns and clamps")
    parser.add_argument("--episodes", type=int, default=4, help="evaluation episodes per plan")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None, help="write every row here")
    parser.add_argument("--policy", default="planner", choices=["planner", "bpnn"])
    parser.add_argument("--bpnn", default="", help="a BPNN checkpoint (default: shipped seed 0)")
    parser.add_argument("--head", default="", help="the wrist head (with --policy bpnn)")
    args = parser.parse_args()
    bpnn: PolicySpec | None = None
    if args.policy == "bpnn":
        if not args.head:
            parser.error("--policy bpnn needs --head (a wrist head: scripts/make_table_head.py)")
        network = args.bpnn or str(baseline_file("bpnn"))
        bpnn = PolicySpec("bpnn", bpnn=network, head=args.head, task="table")
        try:
            build_policy(bpnn)
        except ValueError as err:  # a missing or unreadable checkpoint or head, named
            parser.error(str(err))
    kinds = set(args.kinds.split(","))
    if not kinds <= {"gun", "clamp"}:
        parser.error(f"--kinds {args.kinds}: expected gun and/or clamp")
    commands = [float(c) for c in args.commands.split(",")]
    if not all(0.0 <= c <= 1.0 for c in commands) or args.episodes < 1 or args.workers < 1:
        parser.error("expected --commands in [0, 1], --episodes >= 1 and --workers >= 1")
    tools = [t for t in tool_split(args.split) if t.kind in kinds][: args.tools]
    jobs = [(i, t, commands, args.episodes, bpnn) for i, t in enumerate(tools)]

    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = [row for rows in pool.map(run_tool, jobs) for row in rows]
    seconds = time.perf_counter() - t0

    totals: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0])
    for row in rows:
        if "episodes" in row:
            cell = totals[(str(row["condition"]), str(row["rest_pose"]))]
            cell[0] += int(row["successes"])  # type: ignore[call-overload]
            cell[1] += int(row["episodes"])  # type: ignore[call-overload]
    print(f"{args.split} split, {len(tools)} tools, {args.episodes} episodes per plan")
    print(f"{'condition':<15} {'lying':>12} {'standing':>12}")
    for condition in sorted({c for c, _ in totals}):
        cells = [totals.get((condition, pose), [0, 0]) for pose in ("lying", "standing")]
        text = [f"{w}/{n} ({100 * w / n:.0f}%)" if n else "-" for w, n in cells]
        print(f"{condition:<15} {text[0]:>12} {text[1]:>12}")
    for kind in sorted(kinds):
        mine = {r["tool"]: bool(r["stands"]) for r in rows if r["kind"] == kind}
        print(f"{kind}s standing: {sum(mine.values())} of {len(mine)}")
    print(f"{seconds:.0f} s on {args.workers} workers")
    if args.json is not None:
        args.json.write_text(json.dumps({"rows": rows, "seconds": seconds}, indent=1))


if __name__ == "__main__":
    main()
