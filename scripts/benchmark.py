"""The ToolGrasp benchmark: every policy on the test, ood and paper splits of both envs.

    MUJOCO_GL=egl python scripts/benchmark.py --out results

Runs ``ToolGrasp-v0`` (the use task; ``--task hold``: ``ToolGraspHold-v0``, the hold task)
and ``ToolGraspTable-v1`` (the table task; ``--no-table`` leaves it out). Success is reported
per use condition (clamp shut / half / open, trigger carry / half / full, switch off / on,
twist, strike, hold), with the mean over conditions as the headline (each counts once however
many episodes it has) beside the pooled rate, and per tool kind.

Builds what is missing (the knowledge-base datasets, resumable), trains the BPNN (a network
per seed of ``--seeds``, all from the one knowledge base), builds the
BPNN's wrist head for the table (the table planner on the first ``--head-tools`` training
tools), trains the RL agents of both envs with a small budget (``--full``: the 200k-step
budget of the headline numbers; ``--use-saved``: keep agents and a head already in --out; an
interrupted agent's run resumes from its checkpoint, and a saved run with other settings is
refused, not overwritten), then evaluates random, scripted, planner, BPNN, BPNN + PPO
residual and PPO from scratch (``--algos ppo sac``: also BPNN + SAC residual and SAC from
scratch, ``bpnn+sac`` and ``sac``). Each agent evaluated is its run's ``best_model.zip``: of the
models its learning curve evaluated (before the first step and at 8 points, 20 presentations
of training tools each, the same ones every time; 4 points on the table), the one with the
highest success, then the highest return (``policies.rl.training.best_evaluation``); the test,
ood and paper splits never choose it. In ``ToolGrasp-v0`` the BPNN and the agents act in fingertip
mode, ``--episodes-per-tool`` (3) presentations of each tool; on the table every policy acts
in joint mode (the wrist's motion, then the fingers), ``scripted`` is the centre grasp and
``planner`` and ``bpnn`` run the motion executor, ``--table-episodes-per-tool`` (1)
presentations of each tool. Writes into --out: ``benchmark.md`` (the tables), ``benchmark.json``
(every number, each env's under its id in ``envs``: per policy, split and tool kind,
``success_rate``, ``ci95``, ``episodes``, ``mean_return``, ``seconds_per_plan``; with the
commands, ``conditions`` holds the same per use condition, ``mean_over_conditions`` and
its interval; ``seeds`` the learned policies' spread over their training seeds and the step of
each agent's model kept),
``success_per_kind.png`` and ``learning_curves.png`` (``table_success_per_kind.png`` and
``table_learning_curves.png`` for the table).

The stages are the functions of :mod:`policies.benchmark.pipeline`; this script holds only
its arguments.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from hand_env.tasks import IN_HAND_TASKS  # noqa: E402
from policies.benchmark.executors import (  # noqa: E402
    ExecutorError,
    add_executor_arguments,
    executor_from_arguments,
)
from policies.benchmark.pipeline import BenchmarkConfig, BenchmarkError, run_benchmark  # noqa: E402
from policies.rl.training import ALGOS  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--data", type=Path, default=Path("data"), help="dataset folder")
    parser.add_argument(
        "--task",
        choices=IN_HAND_TASKS,
        default="use",
        help="the in-hand env's task (default: use, ToolGrasp-v0; hold: ToolGraspHold-v0)",
    )
    parser.add_argument(
        "--table",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also run ToolGraspTable-v1 (default: with --task use)",
    )
    parser.add_argument("--full", action="store_true", help="200k RL steps per agent")
    parser.add_argument("--steps", type=int, default=None, help="RL steps per agent")
    parser.add_argument(
        "--algos",
        nargs="+",
        choices=ALGOS,
        default=["ppo"],
        help="the SB3 algorithms trained, each as a residual on the BPNN and from scratch "
        "(default: ppo)",
    )
    parser.add_argument(
        "--use-saved", action="store_true", help="keep trained agents and a wrist head in --out"
    )
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    add_executor_arguments(parser)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--seeds",
        type=int,
        default=None,
        help="training seeds of the BPNN and of each RL agent (default 3; --full: 5)",
    )
    parser.add_argument("--json", type=Path, default=None, help="default: OUT/benchmark.json")
    parser.add_argument("--train-tools", type=int, default=None, help="default: 240")
    parser.add_argument("--test-tools", type=int, default=None, help="default: 60")
    parser.add_argument("--ood-tools", type=int, default=30)
    parser.add_argument(
        "--head-tools",
        type=int,
        default=40,
        help="training tools the table planner plans for the BPNN's wrist head (default 40)",
    )
    parser.add_argument(
        "--episodes-per-tool",
        type=int,
        default=3,
        help="ToolGrasp-v0's presentations of each tool (seeds seed + i * k + j)",
    )
    parser.add_argument(
        "--table-episodes-per-tool",
        type=int,
        default=3,
        help="ToolGraspTable-v1's presentations of each tool (default 3)",
    )
    args = parser.parse_args(argv)
    counts = (
        "train_tools",
        "test_tools",
        "ood_tools",
        "head_tools",
        "episodes_per_tool",
        "table_episodes_per_tool",
        "workers",
        "seeds",
    )
    for flag in counts:
        value = getattr(args, flag)
        if value is not None and value < 1:
            parser.error(f"--{flag.replace('_', '-')} {value}: expected a positive number")
    if args.steps is not None and args.full:
        parser.error("--steps and --full: give one (--full means --steps 200000)")
    with_table = args.task == "use" if args.table is None else args.table
    if with_table and args.task != "use":
        parser.error(
            "--task hold --table: the table task is a use task, its BPNN the use task's; "
            "run the table with --task use"
        )
    steps = args.steps if args.steps is not None else (200_000 if args.full else 20_000)
    if steps < 1000:
        parser.error(f"--steps {steps}: expected at least 1000")
    n_seeds = args.seeds if args.seeds is not None else (5 if args.full else 3)
    config = BenchmarkConfig(
        out=args.out,
        data=args.data,
        task=args.task,
        with_table=with_table,
        steps=steps,
        seeds=tuple(args.seed + k for k in range(n_seeds)),
        seed=args.seed,
        train_tools=args.train_tools,
        test_tools=args.test_tools,
        ood_tools=args.ood_tools,
        head_tools=args.head_tools,
        episodes_per_tool=args.episodes_per_tool,
        table_episodes_per_tool=args.table_episodes_per_tool,
        use_saved=args.use_saved,
        workers=args.workers,
        json_path=args.json,
        algos=tuple(dict.fromkeys(args.algos)),
    )
    try:
        executor = executor_from_arguments(args)
    except ExecutorError as err:
        parser.error(str(err))
    t_start = time.perf_counter()
    try:
        text, json_path = run_benchmark(config, executor)
    except BenchmarkError as err:
        raise SystemExit(f"error: {err}") from None
    print(text)
    seconds = time.perf_counter() - t_start
    print(f"\nwrote {args.out}/benchmark.md, {json_path} and the plots in {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
