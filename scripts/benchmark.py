"""The ToolGrasp benchmark: every policy on the test, ood and paper splits of both envs.

    MUJOCO_GL=egl python scripts/benchmark.py --out results

Runs ``ToolGrasp-v0`` (the use task; ``--task hold``: ``ToolGraspHold-v0``, the hold task)
and ``ToolGraspTable-v0`` (the table task; ``--no-table`` leaves it out). Success is reported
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
residual and PPO from scratch. Each agent evaluated is its run's ``best_model.zip``: of the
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
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from hand_env import tool_split  # noqa: E402
from hand_env.registration import ENV_ID, HOLD_ENV_ID, TABLE_ENV_ID  # noqa: E402
from hand_env.tasks import IN_HAND_TASKS  # noqa: E402
from policies.benchmark.evaluation import (  # noqa: E402
    EpisodeResult,
    mean_over_groups,
    mean_over_groups_interval,
    summarise,
)
from policies.benchmark.executors import (
    ExecutorError,
    LocalExecutor,
    add_executor_arguments,
    executor_from_arguments,
)
from policies.benchmark.files import save_figure, write_json, write_text  # noqa: E402
from policies.benchmark.jobs import evaluation_part, no_setup, run_evaluation, train_run
from policies.benchmark.progress import Progress
from policies.benchmark.provenance import git_state, markdown_footer, provenance
from policies.benchmark.reporting import condition_table, seed_spread, seed_table, table
from policies.bpnn.network import BPNNPolicy, TrainConfig  # noqa: E402
from policies.bpnn.table import HeadError, WristHead, build_head, head_source
from policies.planner.knowledge_base import build_dataset, describe  # noqa: E402
from policies.registry import PolicySpec
from policies.rl.training import (  # noqa: E402
    RunConfig,
    TrainingError,
    best_evaluation,
    learning_curve,
    saved_run_config,
)

POLICIES = ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo")
RL_POLICIES = ("bpnn+ppo", "ppo")
"""The RL agents: one training run per seed (--seeds)."""
SEEDED_POLICIES = ("bpnn", *RL_POLICIES)
"""The learned policies, each trained with every seed of --seeds and evaluated once per seed
(their episodes pooled in the tables, each seed's rate in the seed table): the BPNN (its
weights' initialization, ``TrainConfig.seed``) and the agents; the residual agent of seed s
fine-tunes the BPNN of seed s."""
PLANNER_PART_TOOLS = {"use": 20, "hold": 20, "table": 10}
"""Tools per evaluation job of the live planners, by task (about a minute of planning)."""


@dataclass(frozen=True)
class EnvPlan:
    """One env of the run: its id, task, the RL agents' action modes, where its files go,
    how many presentations of each tool it is evaluated on, and how many evaluations each
    agent's learning curve has (20 episodes each, on training tools: ``RunConfig.eval_tools``)."""

    env_id: str
    task: str
    agent_modes: dict[str, str]  # RL policy -> RunConfig.mode
    runs_dir: Path
    episodes_per_tool: int
    plot_prefix: str
    curve_points: int


class Stages:
    """Prints each stage's heading and keeps its wall time (s)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._current: tuple[str, float] | None = None

    def __call__(self, text: str) -> None:
        self.stop()
        print(f"\n== {text} ({time.strftime('%H:%M:%S')})", flush=True)
        self._current = (text.split(" (")[0].split(",")[0], time.perf_counter())

    def stop(self) -> None:
        if self._current is not None:
            name, start = self._current
            self.seconds[name] = round(time.perf_counter() - start, 1)
            self._current = None


def plots(
    report: dict[str, Any],
    curves: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]],
    out: Path,
    prefix: str,
    title: str,
    metadata: dict[str, str],
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = sorted(k for k in report["planner"]["test"] if k != "all") + ["all"]
    fig, ax = plt.subplots(figsize=(11, 4))
    width = 0.8 / len(report)
    for i, (name, per_split) in enumerate(report.items()):
        rates = [100 * per_split["test"].get(k, {"success_rate": 0})["success_rate"] for k in kinds]
        ax.bar(np.arange(len(kinds)) + i * width, rates, width, label=name)
    ax.set_xticks(np.arange(len(kinds)) + 0.4 - width / 2, kinds, rotation=30, ha="right")
    ax.set_ylabel("success on the test split (%)")
    ax.set_title(title)
    ax.legend(ncol=3, fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / f"{prefix}success_per_kind.png", metadata=metadata)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, name in enumerate(RL_POLICIES):
        runs = [curve for (agent, _), curve in curves.items() if agent == name]
        colour = f"C{i}"
        for steps, success in runs:  # each seed, thin
            ax.plot(steps, 100 * success, color=colour, alpha=0.3, linewidth=1)
        lengths = {len(steps) for steps, _ in runs}
        if runs and len(lengths) == 1 and lengths != {0}:  # the seeds' mean, bold
            mean = np.mean([success for _, success in runs], axis=0)
            ax.plot(runs[0][0], 100 * mean, color=colour, marker="o", label=f"{name} (mean)")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("success on 20 presentations of training tools (%)")
    ax.set_title(f"{title}: PPO learning curves (thin: each seed)", fontsize=10)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, out / f"{prefix}learning_curves.png", metadata=metadata)
    plt.close(fig)


def summarise_env(
    evaluated: dict[tuple[str, ...], list[EpisodeResult]],
    env_id: str,
    splits: list[str],
    seeds: list[int],
    seed: int,
    by_condition: bool,
) -> dict[str, Any]:
    """One env's part of ``benchmark.json``: per policy and split, per tool kind
    (``policies``), per use condition (``conditions``) and across the training seeds of the
    learned policies (``seeds``)."""
    report: dict[str, Any] = {}
    conditions: dict[str, Any] = {}
    across_seeds: dict[str, Any] = {}
    for name in POLICIES:
        trained = seeds if name in SEEDED_POLICIES else [seed]
        report[name] = {}
        for split in splits:
            per_seed = [evaluated[(env_id, name, str(s), split)] for s in trained]
            pooled = [r for results in per_seed for r in results]
            report[name][split] = {k: v.as_dict() for k, v in summarise(pooled).items()}
            if by_condition:
                groups = summarise(pooled, by="use_condition")
                conditions.setdefault(name, {})[split] = {
                    "mean_over_conditions": mean_over_groups(groups),
                    "mean_over_conditions_ci95": list(mean_over_groups_interval(groups)),
                    "groups": {k: v.as_dict() for k, v in groups.items()},
                }
            if name in SEEDED_POLICIES:
                rates = [
                    mean_over_groups(summarise(results, by="use_condition"))
                    if by_condition
                    else summarise(results)["all"].success_rate
                    for results in per_seed
                ]
                across_seeds.setdefault(name, {})[split] = seed_spread(seeds, rates)
    return {"policies": report, "conditions": conditions, "seeds": across_seeds}


def env_markdown(
    plan: EnvPlan, part: dict[str, Any], splits: list[str], seeds: list[int]
) -> list[str]:
    """The tables of one env."""
    md = [f"## {plan.env_id} (task {plan.task}, {plan.episodes_per_tool} per tool)", ""]
    if part["conditions"]:
        for split in splits:
            md += [
                f"### {split} split: success per use condition (episodes)",
                "",
                condition_table(part["conditions"], split),
                "",
            ]
    for split in splits:
        md += [
            f"### {split} split: success (95% Wilson interval) per tool kind",
            "",
            table(part["policies"], split),
            "",
        ]
    md += [
        f"### Learned policies across training seeds {seeds} (the BPNN's and the agents'; the "
        "tables above pool their episodes; "
        + ("success: the mean over use conditions" if part["conditions"] else "success: pooled")
        + ")",
        "",
        seed_table(part["seeds"]),
        "",
    ]
    return md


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
        help="also run ToolGraspTable-v0 (default: with --task use)",
    )
    parser.add_argument("--full", action="store_true", help="200k RL steps per agent")
    parser.add_argument("--steps", type=int, default=None, help="RL steps per agent")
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
        default=1,
        help="ToolGraspTable-v0's presentations of each tool (default 1)",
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
    split_sizes = {"test": args.test_tools, "ood": args.ood_tools, "paper": None}
    splits = list(split_sizes)
    steps = args.steps if args.steps is not None else (200_000 if args.full else 20_000)
    if steps < 1000:
        parser.error(f"--steps {steps}: expected at least 1000")
    n_seeds = args.seeds if args.seeds is not None else (5 if args.full else 3)
    seeds = [args.seed + k for k in range(n_seeds)]
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    started = time.time()
    code = git_state()  # the code this run starts with (a later commit does not change it)
    stage = Stages()
    envs = [
        EnvPlan(
            ENV_ID if args.task == "use" else HOLD_ENV_ID,
            args.task,
            {"bpnn+ppo": "residual", "ppo": "fingertip"},
            out / "runs",
            args.episodes_per_tool,
            "",
            curve_points=8,
        )
    ]
    if with_table:
        envs.append(
            EnvPlan(
                TABLE_ENV_ID,
                "table",
                {"bpnn+ppo": "residual", "ppo": "joint"},
                out / "runs" / "table",
                args.table_episodes_per_tool,
                "table_",
                # a table episode is twice as long: at 8 points the curve's 20-episode
                # evaluations would cost more steps than the training itself
                curve_points=4,
            )
        )

    try:
        executor = executor_from_arguments(args)
    except ExecutorError as err:
        parser.error(str(err))
    stage("knowledge base (the planner; built once, resumable)")
    dataset_paths = {}
    # the use task's planner plans each test episode's command itself, so only the hold task
    # needs the test split's plans (it replays them)
    kb_splits = [("train", args.train_tools)]
    if args.task == "hold":
        kb_splits.append(("test", args.test_tools))
    train = None
    for split, n in kb_splits:
        path = args.data / args.task / (f"{split}.npz" if n is None else f"{split}_{n}.npz")
        data = build_dataset(
            split,
            n,
            path,
            workers=args.workers,
            seed=args.seed,
            progress=Progress(f"{split}: plans"),
            executor=executor,
            task=args.task,
        )
        print(f"  {path}: {describe(data)}")
        dataset_paths[split] = path
        if split == "train":
            train = data
    assert train is not None

    stage(
        "BPNN (the paper's training rule; fingertip network to "
        f"E < {TrainConfig().fingertip_goal}, see TrainConfig; seeds {seeds})"
    )
    # one network per seed, from the same knowledge base; the first seed's is bpnn.pt
    checkpoints = {s: out / ("bpnn.pt" if s == args.seed else f"bpnn_seed{s}.pt") for s in seeds}
    ok = train["success"]
    for s, checkpoint in checkpoints.items():
        policy, result_m, result_f = BPNNPolicy.fit(
            train["features"][ok],
            train["gesture"][ok],
            train["fingertips"][ok],
            TrainConfig(seed=s),
        )
        policy.save(checkpoint)
        print(
            f"  seed {s}: membership {result_m.iterations} iterations (converged "
            f"{result_m.converged}); fingertips {result_f.iterations} (converged "
            f"{result_f.converged}); {checkpoint}",
            flush=True,
        )

    head_path = out / "table_head.json"
    head_summary: dict[str, Any] = {}
    if with_table:
        stage(f"wrist head (the table planner on {args.head_tools} training tools)")
        saved_head = None
        if args.use_saved and head_path.is_file():
            try:
                saved_head = WristHead.load(head_path)
            except HeadError as err:
                raise SystemExit(f"error: --use-saved: {err}") from None
            wanted = head_source("train", args.head_tools)
            if saved_head.source != wanted:
                raise SystemExit(
                    f"error: --use-saved: {head_path} was built from {saved_head.source}; this "
                    f"run's head is built from {wanted} (delete it, or pick another --out)"
                )
        if saved_head is not None:
            print(f"  {head_path}: kept ({sum(saved_head.plans.values())} plans)")
            head_summary = {"kept": True, "plans": saved_head.plans}
        else:
            built = build_head("train", args.head_tools, executor, Progress("table plans"))
            if built.head is None:
                raise SystemExit(
                    f"error: none of the {len(built.success)} table plans succeeded; no wrist "
                    "head, so the table's BPNN cannot be evaluated (try more --head-tools)"
                )
            built.head.save(head_path)
            head_summary = {
                "plans": int(len(built.success)),
                "succeeded": int(built.success.sum()),
                "seconds_per_plan": float(np.median(built.seconds)),
            }
            print(
                f"  {head_path}: {head_summary['succeeded']} of {head_summary['plans']} plans "
                f"succeeded, {head_summary['seconds_per_plan']:.1f} s per plan (median)"
            )

    stage(f"RL agents, {steps} steps each, seeds {seeds}")
    runs = {
        (plan.env_id, name, seed): RunConfig(
            mode=plan.agent_modes[name],
            task=plan.task,
            steps=steps,
            seed=seed,
            bpnn=str(checkpoints[seed]),
            head=str(head_path) if plan.task == "table" else None,
            out=str(plan.runs_dir / name.replace("+", "_") / f"seed{seed}"),
            eval_every=min(steps, max(500, steps // plan.curve_points)),
            eval_episodes=20,
            checkpoint_every=max(5000, steps // 4),
        )
        for plan in envs
        for name in RL_POLICIES
        for seed in seeds
    }
    todo = {
        key: config
        for key, config in runs.items()
        if not (args.use_saved and (Path(config.out) / "best_model.zip").is_file())
    }
    # each run is one process on one core (SB3 on one torch thread), or one Ray task of one
    # CPU: the seeds of both agents train side by side, each exactly as it would alone
    trainer = (
        executor if args.executor == "ray" else LocalExecutor(min(args.workers, max(1, len(todo))))
    )
    try:
        for run_out, summary in trainer.map_unordered(train_run, list(todo.values()), no_setup):
            print(f"  {run_out}: {summary['steps_per_s'] or 0:.0f} steps/s", flush=True)
    except TrainingError as refusal:  # a saved run that this one cannot resume
        raise SystemExit(
            f"error: {refusal}\n(benchmark: --use-saved evaluates the saved agents as they are; "
            f"or delete {out / 'runs'}, or pick another --out)"
        ) from None
    # the residual agents act through the wrapper they were trained in, at their runs' scale
    residual_scale = {}
    for (env_id, name, seed), config in runs.items():
        if name != "bpnn+ppo":
            continue
        saved = saved_run_config(config.out)
        if saved is None:
            raise SystemExit(f"error: {config.out} has a model but no config")
        residual_scale[(env_id, seed)] = float(saved["residual_scale"])

    stage("evaluation")
    # the test tools are the ones the hold task's test knowledge base planned
    split_tools = {
        split: tool_split(split, n=n, seed=args.seed if split == "test" else 0)
        for split, n in split_sizes.items()
    }

    def spec(plan: EnvPlan, name: str, seed: int, split: str) -> PolicySpec:
        task = plan.task
        head = str(head_path) if task == "table" else ""
        # the hold task's test plans are the knowledge base's; the use task's commands are
        # drawn per episode, and the table's tools lie anywhere, so there the planner plans
        # each one
        if name == "planner" and split == "test" and task == "hold":
            return PolicySpec("stored_plans", dataset=str(dataset_paths["test"]), task=task)
        if name in ("random", "scripted", "planner"):
            return PolicySpec(name, seed=args.seed, task=task)
        if name == "bpnn":
            return PolicySpec(name, bpnn=str(checkpoints[seed]), task=task, head=head)
        agent = str(Path(runs[(plan.env_id, name, seed)].out) / "best_model.zip")
        scale = residual_scale[(plan.env_id, seed)] if name == "bpnn+ppo" else 0.0
        return PolicySpec(
            name,
            bpnn=str(checkpoints[seed]),
            agent=agent,
            residual_scale=scale,
            task=task,
            head=head,
        )

    jobs = []
    for plan in envs:
        for name in POLICIES:
            for seed in seeds if name in SEEDED_POLICIES else [args.seed]:
                for split in split_sizes:
                    job_spec = spec(plan, name, seed, split)
                    tools = split_tools[split]
                    # the live planners plan every tool: split into parts of about a minute's
                    # planning each, their jobs keep both workers busy to the end (a part's
                    # episodes get the seeds and commands they get in the whole split);
                    # others: one part
                    live = job_spec.kind == "planner"
                    part = PLANNER_PART_TOOLS[plan.task] if live else len(tools)
                    for k, first in enumerate(range(0, len(tools), part)):
                        jobs.append(
                            evaluation_part(
                                (plan.env_id, name, str(seed), split, str(k)),
                                job_spec,
                                tools,
                                first,
                                first + part,
                                args.seed,
                                plan.episodes_per_tool,
                            )
                        )
    # the live planners' jobs are the longest: started first, they do not finish last alone
    jobs.sort(key=lambda job: job.spec.kind != "planner")
    t0 = time.perf_counter()
    parts_done: dict[tuple[str, ...], list[EpisodeResult]] = {}
    for key, results in executor.map_unordered(run_evaluation, jobs, no_setup):
        parts_done[key] = results
        rate = summarise(results)["all"].success_rate
        headline = mean_over_groups(summarise(results, by="use_condition"))
        print(
            f"  {key[0]:17s} {key[1]:9s} seed {key[2]} {key[3]:5s} part {key[4]}: "
            f"{100 * rate:5.1f}% of {len(results)}"
            + (f", {100 * headline:5.1f}% over conditions" if key[0] != HOLD_ENV_ID else "")
            + f" ({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
    # each (env, policy, seed, split)'s episodes in tool order, its parts joined
    evaluated: dict[tuple[str, ...], list[EpisodeResult]] = {}
    for key in sorted(parts_done, key=lambda k: (*k[:4], int(k[4]))):
        evaluated.setdefault(key[:4], []).extend(parts_done[key])
    parts = {
        plan.env_id: {
            "task": plan.task,
            "episodes_per_tool": plan.episodes_per_tool,
            **summarise_env(evaluated, plan.env_id, splits, seeds, args.seed, plan.task != "hold"),
        }
        for plan in envs
    }
    if with_table:
        parts[TABLE_ENV_ID]["wrist_head"] = head_summary
    for plan in envs:  # which evaluated model of each run was kept, and its eval success
        for name, per_split in parts[plan.env_id]["seeds"].items():
            if name not in RL_POLICIES:
                continue
            kept = [best_evaluation(runs[(plan.env_id, name, s)].out) for s in seeds]
            for entry in per_split.values():
                entry["kept_steps"] = [steps for _, steps, _ in kept]
                entry["kept_eval_success"] = [rate for _, _, rate in kept]

    stage("writing results")
    stage.stop()
    record = provenance(
        seeds={
            "seed": args.seed,
            "rl": seeds,
            "bpnn": seeds,
            "evaluation": "seed + i * k + j for presentation j of tool i, k per tool",
            "commands": "the task's evaluation_commands(tool, ordinal, k, seed)",
            "planning": "10^12 + 10 * (seed + i) + k (see TeacherConfig); the table "
            "planner's from 7 * 10^6 (TABLE_PLANNING_SEEDS)",
        },
        started=started,
        git=code,
        stage_seconds=stage.seconds,
    )
    md = [
        "# ToolGrasp benchmark",
        "",
        f"Envs: {', '.join(p.env_id for p in envs)}; RL budget: {steps} steps per agent; "
        f"seed {args.seed}; {time.perf_counter() - t_start:.0f} s in all.",
        "",
    ]
    for plan in envs:
        md += env_markdown(plan, parts[plan.env_id], splits, seeds)
    text = "\n".join(md) + markdown_footer(record)
    write_text(out / "benchmark.md", text)
    json_path = args.json or out / "benchmark.json"
    write_json(
        json_path,
        {
            "envs": parts,
            "steps": steps,
            "seed": args.seed,
            "provenance": record,
        },
    )
    metadata = {"Comment": json.dumps(record), "Software": "ToolGrasp"}
    for plan in envs:
        curves = {
            (name, seed): learning_curve(config.out)
            for (env_id, name, seed), config in runs.items()
            if env_id == plan.env_id
        }
        plots(parts[plan.env_id]["policies"], curves, out, plan.plot_prefix, plan.env_id, metadata)
    print(text)
    seconds = time.perf_counter() - t_start
    print(f"\nwrote {out}/benchmark.md, {json_path} and the plots in {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
