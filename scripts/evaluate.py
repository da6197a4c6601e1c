"""Success per split and tool kind (or use condition), with 95 % intervals, for each policy.

python scripts/evaluate.py --splits test paper --policies random scripted --json results/eval.json
python scripts/evaluate.py --task use --episodes-per-tool 3 --splits test ood paper
python scripts/evaluate.py --task table --policies random scripted planner --splits test

With ``--task use`` the rows are the use conditions (clamp shut / half / open, trigger carry /
half / full, switch off / on, twist, strike, hold), and the headline is the mean over the
conditions (each counts once however many episodes it has) beside the pooled rate. ``--task
table`` evaluates on ``ToolGraspTable-v0`` (by use condition too): ``scripted`` is then the
centre grasp (:mod:`policies.baselines.centre_grasp`) and ``planner`` the table planner with its
motion executor (:mod:`policies.planner.table_planner`), ``bpnn`` the network with its wrist head
(``--head``, :mod:`policies.bpnn.table`). In every task ``bpnn+ppo`` and ``ppo`` are a run's
agent (``--agent``: its ``best_model.zip``; the residual's scale is read from the run's
``config.json``). Every policy is built by :func:`policies.registry.build_policy`.

In ``ToolGrasp-v0`` the planner and the BPNN run with the trigger servo, as the benchmark runs
them (:mod:`policies.planner.servo`); ``--no-servo`` runs their grasps open-loop.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym

from hand_env import tool_split
from hand_env.tasks import TASK_NAMES, TASKS, EnvConfig
from hand_env.tools import SPLITS
from policies.benchmark.cli import add_config_arguments, config_from_arguments, flag_of
from policies.benchmark.evaluation import (
    Policy,
    evaluate,
    mean_over_groups,
    mean_over_groups_interval,
    summarise,
)
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance
from policies.bpnn.network import BPNNError
from policies.registry import PolicyError, PolicySpec, build_policy

ENV_SET_HERE = ("tools", "action_mode")
"""Config fields this script sets itself: the tools (each split's), the action mode (the
policy's)."""
TASK_CONFIGS: tuple[type[EnvConfig], ...] = tuple(
    TASKS[name].config_type for name in ("use", "hold", "table")
)
"""Every task's config, the default task's first (its ``--task`` default is the flag's)."""


def _env_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The env keywords of the flags (those of ``--task``'s config; another task's flag
    given is refused)."""
    config = TASKS[args.task].config_type
    own = set(config.field_names())
    for other in TASK_CONFIGS:
        for f in dataclasses.fields(other):
            if f.name not in own and getattr(args, f.name) != f.default:
                raise SystemExit(
                    f"error: {flag_of(f.name)} is not a keyword of --task {args.task} (it is "
                    f"{other.__name__}'s)"
                )
    keywords = dataclasses.asdict(config_from_arguments(config, args, tools="paper"))
    return {k: v for k, v in keywords.items() if k not in ("task", "action_mode")}


def _spec(name: str, args: argparse.Namespace) -> PolicySpec:
    """The registry's spec of ``--policies name`` (the files it needs checked first)."""
    table = args.task == "table"
    if name in ("bpnn", "bpnn+ppo") and (args.bpnn is None or (table and args.head is None)):
        needs = "--bpnn CHECKPOINT and --head WRIST_HEAD" if table else "--bpnn CHECKPOINT"
        raise SystemExit(
            f"error: --task {args.task} --policies {name} needs {needs} (scripts/train_bpnn.py "
            "and scripts/make_table_head.py write them)"
        )
    scale = 0.0
    if name in ("bpnn+ppo", "ppo"):
        if args.agent is None:
            raise SystemExit(
                f"error: --policies {name} needs --agent MODEL_ZIP (scripts/finetune_sb3.py "
                "writes one: its run folder's best_model.zip)"
            )
        if name == "bpnn+ppo":
            from policies.rl.training import saved_run_config

            saved = saved_run_config(args.agent.parent)
            if saved is None or saved.get("mode") != "residual":
                raise SystemExit(
                    f"error: {args.agent}: no residual run's config.json beside it (its "
                    "residual scale is read from there)"
                )
            scale = float(saved["residual_scale"])
    return PolicySpec(
        name,
        seed=args.seed,
        bpnn=str(args.bpnn or ""),
        head=str(args.head or ""),
        agent=str(args.agent or ""),
        residual_scale=scale,
        task=args.task,
        servo=not args.no_servo,
        env_kwargs=_env_kwargs(args),
    )


def _make(name: str, args: argparse.Namespace) -> tuple[Policy, gym.Env]:
    try:
        return build_policy(_spec(name, args))
    except PolicyError as err:
        raise SystemExit(f"error: {err}") from None


POLICY_NAMES = ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--splits", nargs="+", default=["test", "paper"], choices=SPLITS)
    parser.add_argument(
        "--policies", nargs="+", default=["random", "scripted"], choices=POLICY_NAMES
    )
    parser.add_argument("--bpnn", type=Path, help="BPNN checkpoint for --policies bpnn")
    parser.add_argument(
        "--head", type=Path, help="the BPNN's wrist head for --task table --policies bpnn(+ppo)"
    )
    parser.add_argument(
        "--agent", type=Path, help="SB3 model zip (a run's best_model.zip) for bpnn+ppo / ppo"
    )
    parser.add_argument(
        "--no-servo",
        action="store_true",
        help="ToolGrasp-v0: the planner's and the BPNN's grasps open-loop (no trigger servo)",
    )
    parser.add_argument("--n", type=int, default=None, help="tools per split (default: all)")
    parser.add_argument("--seed", type=int, default=0)
    env_flags = parser.add_argument_group(
        "the env (every field of the tasks' configs but tools and action_mode)"
    )
    added: set[str] = set(ENV_SET_HERE)
    for config in TASK_CONFIGS:
        add_config_arguments(
            env_flags,
            config,
            exclude=added,
            choices={"task": TASK_NAMES, "reward_type": ("dense", "sparse")},
        )
        added |= set(config.field_names())
    parser.add_argument("--episodes-per-tool", type=int, default=1)
    parser.add_argument("--json", type=Path, help="write every number to this JSON file")
    args = parser.parse_args(argv)
    started = time.time()
    if args.n is not None and args.n < 1:
        parser.error(f"--n {args.n}: expected a positive number of tools")
    if args.episodes_per_tool < 1:
        parser.error(f"--episodes-per-tool {args.episodes_per_tool}: expected at least 1")
    by = "use_condition" if args.task in ("use", "table") else "tool_kind"

    report: dict[str, Any] = {}
    for name in args.policies:
        try:
            policy, env = _make(name, args)
        except BPNNError as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
        report[name] = {}
        for split in args.splits:
            tools = tool_split(split, n=args.n, seed=args.seed)
            results = evaluate(
                policy, env, tools, seed=args.seed, episodes_per_tool=args.episodes_per_tool
            )
            summary = summarise(results, by=by)
            report[name][split] = {k: v.as_dict() for k, v in summary.items()}
            print(f"\n{name} on {split} ({len(tools)} tools, {args.task} task)")
            if by == "use_condition":
                headline = mean_over_groups(summary)
                lo, hi = mean_over_groups_interval(summary)
                report[name][split]["mean_over_conditions"] = headline
                report[name][split]["mean_over_conditions_ci95"] = [lo, hi]
                print(
                    f"mean over {len(summary) - 1} conditions: {headline:.1%} "
                    f"(95% CI {lo:.1%}-{hi:.1%})"
                )
            group = by.replace("_", " ")
            print(f"| {group} | success | 95% CI | episodes | mean return | s per plan |")
            print("|---|---|---|---|---|---|")
            for kind, s in summary.items():
                print(
                    f"| {kind} | {s.success_rate:.1%} | {s.ci95[0]:.1%}-{s.ci95[1]:.1%} "
                    f"| {s.episodes} | {s.mean_return:.1f} | {s.seconds_per_plan:.2e} |"
                )
    if args.json:
        seeds = {
            "seed": args.seed,
            "episodes": f"seed + i * {args.episodes_per_tool} + k",
            "commands": "the task's evaluation_commands(tool, ordinal, k, seed)",
        }
        write_json(args.json, report | {"provenance": provenance(seeds, started)})
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
