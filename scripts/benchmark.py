"""The ToolGrasp benchmark: every policy on the test, ood and paper splits.

    MUJOCO_GL=egl python scripts/benchmark.py --out results

The task is the use task (``--task hold``: the hold task), where the tool's use commands the
grasp: success is reported per use condition (clamp shut / half / open, trigger carry / half /
full, switch off / on, twist, strike, hold), with the mean over conditions as the headline
(each counts once however many episodes it has) beside the pooled rate, and per tool kind.

Builds what is missing (the knowledge-base datasets, the BPNN checkpoint), trains the RL agents
with a small budget (``--full``: the 200k-step budget of the headline numbers; ``--use-saved``:
keep agents already trained in --out; an interrupted agent's run resumes from its checkpoint,
and a saved run with other settings is refused, not overwritten), then evaluates random,
scripted, planner, BPNN, BPNN + PPO residual and PPO from scratch (fingertip mode),
``--episodes-per-tool`` (3) presentations of each tool, and writes into --out:
``benchmark.md`` (the tables), ``benchmark.json`` (every number: per policy, split and tool
kind, ``success_rate``, ``ci95``, ``episodes``, ``mean_return``, ``seconds_per_plan``; in
the use task ``conditions`` holds the same per use condition and ``mean_over_conditions``),
``success_per_kind.png`` and ``learning_curves.png``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from hand_env import tool_split  # noqa: E402
from hand_env.tasks import IN_HAND_TASKS  # noqa: E402
from policies.bpnn import BPNNPolicy, TrainConfig  # noqa: E402
from policies.dataset import build_dataset, describe  # noqa: E402
from policies.evaluation import EpisodeResult, mean_over_groups, summarise  # noqa: E402
from policies.executors import (
    ExecutorError,
    LocalExecutor,
    add_executor_arguments,
    executor_from_arguments,
)
from policies.files import save_figure, write_json, write_text  # noqa: E402
from policies.progress import Progress
from policies.provenance import git_state, markdown_footer, provenance
from policies.reporting import condition_table, seed_spread, seed_table, table
from policies.roster import EvaluationJob, PolicySpec, no_setup, run_evaluation, train_run
from policies.training import (  # noqa: E402
    RunConfig,
    TrainingError,
    learning_curve,
    saved_run_config,
)

POLICIES = ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo")
RL_POLICIES = ("bpnn+ppo", "ppo")
"""The policies trained with several seeds (--seeds)."""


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
    ax.legend(ncol=3, fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "success_per_kind.png", metadata=metadata)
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
    ax.set_ylabel("success on the test split (%)")
    ax.set_title("PPO learning curves (eval callback; thin: each seed)")
    ax.legend()
    fig.tight_layout()
    save_figure(fig, out / "learning_curves.png", metadata=metadata)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--data", type=Path, default=Path("data"), help="dataset folder")
    parser.add_argument(
        "--task", choices=IN_HAND_TASKS, default="use", help="the env's task (default: use)"
    )
    parser.add_argument("--full", action="store_true", help="200k RL steps per agent")
    parser.add_argument("--steps", type=int, default=None, help="RL steps per agent")
    parser.add_argument("--use-saved", action="store_true", help="keep trained agents in --out")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    add_executor_arguments(parser)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--seeds", type=int, default=None, help="RL seeds per agent (default 3; --full: 5)"
    )
    parser.add_argument("--json", type=Path, default=None, help="default: OUT/benchmark.json")
    parser.add_argument("--train-tools", type=int, default=None, help="default: 240")
    parser.add_argument("--test-tools", type=int, default=None, help="default: 60")
    parser.add_argument("--ood-tools", type=int, default=30)
    parser.add_argument(
        "--episodes-per-tool",
        type=int,
        default=3,
        help="evaluation presentations of each tool (seeds seed + i * k + j)",
    )
    args = parser.parse_args(argv)
    for flag in ("train_tools", "test_tools", "ood_tools", "episodes_per_tool", "workers", "seeds"):
        value = getattr(args, flag)
        if value is not None and value < 1:
            parser.error(f"--{flag.replace('_', '-')} {value}: expected a positive number")
    if args.steps is not None and args.full:
        parser.error("--steps and --full: give one (--full means --steps 200000)")
    split_sizes = {"test": args.test_tools, "ood": args.ood_tools, "paper": None}
    steps = args.steps if args.steps is not None else (200_000 if args.full else 20_000)
    if steps < 1000:
        parser.error(f"--steps {steps}: expected at least 1000")
    n_seeds = args.seeds if args.seeds is not None else (5 if args.full else 3)
    rl_seeds = [args.seed + k for k in range(n_seeds)]
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    started = time.time()
    code = git_state()  # the code this run starts with (a later commit does not change it)
    stage = Stages()

    try:
        executor = executor_from_arguments(args)
    except ExecutorError as err:
        parser.error(str(err))
    stage("knowledge base (the planner; built once, resumable)")
    datasets = {}
    dataset_paths = {}
    for split, n in (("train", args.train_tools), ("test", args.test_tools)):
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
        datasets[split] = data
        dataset_paths[split] = path

    stage(
        "BPNN (the paper's training rule; fingertip network to "
        f"E < {TrainConfig().fingertip_goal}, see TrainConfig)"
    )
    checkpoint = out / "bpnn.pt"
    train = datasets["train"]
    ok = train["success"]
    policy, result_m, result_f = BPNNPolicy.fit(
        train["features"][ok], train["gesture"][ok], train["fingertips"][ok], TrainConfig()
    )
    policy.save(checkpoint)
    print(
        f"  membership: {result_m.iterations} iterations (converged {result_m.converged}); "
        f"fingertips: {result_f.iterations} (converged {result_f.converged}); {checkpoint}"
    )

    stage(f"RL agents, {steps} steps each, seeds {rl_seeds}")
    runs = {
        (name, seed): RunConfig(
            mode=mode,
            task=args.task,
            steps=steps,
            seed=seed,
            bpnn=str(checkpoint),
            out=str(out / "runs" / name.replace("+", "_") / f"seed{seed}"),
            eval_every=min(steps, max(500, steps // 8)),
            eval_episodes=20,
            checkpoint_every=max(5000, steps // 4),
        )
        for name, mode in (("bpnn+ppo", "residual"), ("ppo", "fingertip"))
        for seed in rl_seeds
    }
    todo = {
        key: config
        for key, config in runs.items()
        if not (args.use_saved and (Path(config.out) / "model.zip").is_file())
    }
    # each run is one process on one core (SB3 on one torch thread), or one Ray task of one
    # CPU: the seeds of both agents train side by side, each exactly as it would alone
    trainer = (
        executor if args.executor == "ray" else LocalExecutor(min(args.workers, max(1, len(todo))))
    )
    try:
        for run_out, summary in trainer.map_unordered(train_run, list(todo.values()), no_setup):
            print(f"  {run_out}: {summary['steps_per_s'] or 0:.0f} steps/s")
    except TrainingError as refusal:  # a saved run that this one cannot resume
        raise SystemExit(
            f"error: {refusal}\n(benchmark: --use-saved evaluates the saved agents as they are; "
            f"or delete {out / 'runs'}, or pick another --out)"
        ) from None
    curves = {key: learning_curve(c.out) for key, c in runs.items()}
    # the residual agents act through the wrapper they were trained in, at their runs' scale
    residual_scale = {}
    for seed in rl_seeds:
        saved = saved_run_config(runs[("bpnn+ppo", seed)].out)
        if saved is None:
            raise SystemExit(f"error: {runs[('bpnn+ppo', seed)].out} has a model but no config")
        residual_scale[seed] = float(saved["residual_scale"])

    stage("evaluation")
    per_tool = args.episodes_per_tool
    # the test tools are the test knowledge base's (in the use task it holds a tool once per
    # command)
    split_tools = {
        split: tool_split(split, n=n, seed=args.seed if split == "test" else 0)
        for split, n in split_sizes.items()
    }

    task = args.task

    def spec(name: str, seed: int, split: str) -> PolicySpec:
        # the hold task's test plans are the knowledge base's; the use task's commands are
        # drawn per episode, so there the planner plans each one
        if name == "planner" and split == "test" and task == "hold":
            return PolicySpec("stored_plans", dataset=str(dataset_paths["test"]), task=task)
        if name in ("random", "scripted", "planner"):
            return PolicySpec(name, seed=args.seed, task=task)
        if name == "bpnn":
            return PolicySpec(name, bpnn=str(checkpoint), task=task)
        agent = str(Path(runs[(name, seed)].out) / "model.zip")
        scale = residual_scale[seed] if name == "bpnn+ppo" else 0.0
        return PolicySpec(name, bpnn=str(checkpoint), agent=agent, residual_scale=scale, task=task)

    jobs = [
        EvaluationJob(
            (name, str(seed), split),
            spec(name, seed, split),
            tuple(t.to_dict() for t in split_tools[split]),
            args.seed,
            per_tool,
        )
        for name in POLICIES
        for seed in (rl_seeds if name in RL_POLICIES else [args.seed])
        for split in split_sizes
    ]
    t0 = time.perf_counter()
    evaluated: dict[tuple[str, ...], list[EpisodeResult]] = {}
    for key, results in executor.map_unordered(run_evaluation, jobs, no_setup):
        evaluated[key] = results
        rate = summarise(results)["all"].success_rate
        headline = mean_over_groups(summarise(results, by="use_condition"))
        print(
            f"  {key[0]:9s} seed {key[1]} {key[2]:5s}: {100 * rate:5.1f}% of {len(results)}"
            + (f", {100 * headline:5.1f}% over conditions" if task == "use" else "")
            + f" ({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
    report: dict[str, Any] = {}
    conditions: dict[str, Any] = {}
    across_seeds: dict[str, Any] = {}
    for name in POLICIES:
        seeds = rl_seeds if name in RL_POLICIES else [args.seed]
        report[name] = {}
        for split in split_sizes:
            per_seed = [evaluated[(name, str(seed), split)] for seed in seeds]
            pooled = [r for results in per_seed for r in results]
            summary = summarise(pooled)
            report[name][split] = {k: v.as_dict() for k, v in summary.items()}
            if task == "use":
                by_condition = summarise(pooled, by="use_condition")
                conditions.setdefault(name, {})[split] = {
                    "mean_over_conditions": mean_over_groups(by_condition),
                    "groups": {k: v.as_dict() for k, v in by_condition.items()},
                }
            if name in RL_POLICIES:
                rates = [
                    mean_over_groups(summarise(results, by="use_condition"))
                    if task == "use"
                    else summarise(results)["all"].success_rate
                    for results in per_seed
                ]
                across_seeds.setdefault(name, {})[split] = seed_spread(rl_seeds, rates)

    stage("writing results")
    stage.stop()
    record = provenance(
        seeds={
            "seed": args.seed,
            "rl": rl_seeds,
            "evaluation": f"seed + i * {per_tool} + k for presentation k of tool i",
            "planning": "10^12 + 10 * (seed + i) + k (see TeacherConfig)",
        },
        started=started,
        git=code,
        stage_seconds=stage.seconds,
    )
    md = [
        "# ToolGrasp benchmark",
        "",
        f"Task: {task}; RL budget: {steps} steps per agent; seed {args.seed}; "
        f"{args.episodes_per_tool} presentations per tool; "
        f"{time.perf_counter() - t_start:.0f} s in all.",
        "",
    ]
    if task == "use":
        for split in split_sizes:
            md += [
                f"## {split} split: success per use condition (episodes)",
                "",
                condition_table(conditions, split),
                "",
            ]
    for split in split_sizes:
        md += [
            f"## {split} split: success (95% Wilson interval) per tool kind",
            "",
            table(report, split),
            "",
        ]
    md += [
        f"## RL agents across seeds {rl_seeds} (the tables above pool their episodes; "
        + ("success: the mean over use conditions" if task == "use" else "success: pooled")
        + ")",
        "",
        seed_table(across_seeds),
        "",
    ]
    text = "\n".join(md) + markdown_footer(record)
    write_text(out / "benchmark.md", text)
    json_path = args.json or out / "benchmark.json"
    write_json(
        json_path,
        {
            "task": task,
            "steps": steps,
            "seed": args.seed,
            "policies": report,
            "conditions": conditions,
            "rl_seeds": across_seeds,
            "provenance": record,
        },
    )
    plots(report, curves, out, {"Comment": json.dumps(record), "Software": "ToolGrasp"})
    print(text)
    print(
        f"\nwrote {out}/benchmark.md, {json_path}, {out}/success_per_kind.png, "
        f"{out}/learning_curves.png in {time.perf_counter() - t_start:.0f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
