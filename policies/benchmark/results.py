"""What a benchmark run reports: each env's part of ``benchmark.json``, its tables in
``benchmark.md`` and its plots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from policies.benchmark.evaluation import (
    EpisodeResult,
    condition_summary,
    mean_over_groups,
    summarise,
)
from policies.benchmark.files import save_figure, write_json, write_text
from policies.benchmark.plan import BenchmarkConfig, EnvPlan, Trained
from policies.benchmark.provenance import markdown_footer
from policies.benchmark.reporting import condition_table, seed_spread, seed_table, table
from policies.rl.training import best_evaluation, learning_curve

__all__ = [
    "summarise_run",
    "write_results",
    "env_markdown",
    "plots",
    "summarise_env",
]


def plots(
    report: dict[str, Any],
    curves: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]],
    out: Path,
    prefix: str,
    title: str,
    metadata: dict[str, str],
    agents: tuple[str, ...],
) -> None:
    """The test split's success per tool kind of every policy, and the learning curves of
    ``agents`` (each seed thin, their mean bold), as ``{prefix}success_per_kind.png`` and
    ``{prefix}learning_curves.png`` in ``out``."""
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
    for i, name in enumerate(agents):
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
    ax.set_title(f"{title}: the agents' learning curves (thin: each seed)", fontsize=10)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, out / f"{prefix}learning_curves.png", metadata=metadata)
    plt.close(fig)


def summarise_env(
    evaluated: dict[tuple[str, ...], list[EpisodeResult]],
    plan: EnvPlan,
    splits: list[str],
    seeds: list[int],
    seed: int,
) -> dict[str, Any]:
    """One env's part of ``benchmark.json``: per policy and split, per tool kind
    (``policies``), per use condition (``conditions``, but in the hold task) and across the
    training seeds of the learned policies (``seeds``: the BPNN's, its weights'
    initialization, and the agents'; the residual of seed s fine-tunes the BPNN of seed s)."""
    env_id, by_condition = plan.env_id, plan.task != "hold"
    report: dict[str, Any] = {}
    conditions: dict[str, Any] = {}
    across_seeds: dict[str, Any] = {}
    for name in plan.policies:
        trained = seeds if name in plan.seeded else [seed]
        report[name] = {}
        for split in splits:
            per_seed = [evaluated[(env_id, name, str(s), split)] for s in trained]
            pooled = [r for results in per_seed for r in results]
            report[name][split] = {k: v.as_dict() for k, v in summarise(pooled).items()}
            if by_condition:
                conditions.setdefault(name, {})[split] = condition_summary(pooled)
            if name in plan.seeded:
                rates = [
                    mean_over_groups(summarise(results, by="use_condition"))
                    if by_condition
                    else summarise(results)["all"].success_rate
                    for results in per_seed
                ]
                across_seeds.setdefault(name, {})[split] = seed_spread(seeds, rates)
    return {"policies": report, "conditions": conditions, "seeds": across_seeds}


def env_markdown(
    env_id: str,
    task: str,
    episodes_per_tool: int,
    part: dict[str, Any],
    splits: list[str],
    seeds: list[int],
) -> list[str]:
    """The tables of one env."""
    md = [f"## {env_id} (task {task}, {episodes_per_tool} per tool)", ""]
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


def summarise_run(
    config: BenchmarkConfig,
    envs: list[EnvPlan],
    trained: Trained,
    evaluated: dict[tuple[str, ...], list[EpisodeResult]],
) -> dict[str, Any]:
    """Each env's part of ``benchmark.json`` (``envs``), the kept agents' steps added."""
    seeds = list(config.seeds)
    splits = list(config.split_sizes)
    parts = {
        plan.env_id: {
            "task": plan.task,
            "episodes_per_tool": plan.episodes_per_tool,
            **summarise_env(evaluated, plan, splits, seeds, config.seed),
        }
        for plan in envs
    }
    for plan in envs:
        if plan.task == "table":
            parts[plan.env_id]["wrist_head"] = trained.head_summary
    for plan in envs:  # which evaluated model of each run was kept, and its eval success
        for name, per_split in parts[plan.env_id]["seeds"].items():
            if name not in plan.agents:
                continue
            kept = [best_evaluation(trained.runs[(plan.env_id, name, s)].out) for s in seeds]
            for entry in per_split.values():
                entry["kept_steps"] = [steps for _, steps, _ in kept]
                entry["kept_eval_success"] = [rate for _, _, rate in kept]
    return parts


def write_results(
    config: BenchmarkConfig,
    envs: list[EnvPlan],
    trained: Trained,
    parts: dict[str, Any],
    record: dict[str, Any],
    seconds: float,
) -> tuple[str, Path]:
    """``benchmark.md``, ``benchmark.json`` and the plots; returns the markdown and the
    JSON's path."""
    out, seeds, splits = config.out, list(config.seeds), list(config.split_sizes)
    md = [
        "# ToolGrasp benchmark",
        "",
        f"Envs: {', '.join(p.env_id for p in envs)}; RL budget: {config.steps} steps per "
        f"agent; seed {config.seed}; {seconds:.0f} s in all.",
        "",
    ]
    for plan in envs:
        part = parts[plan.env_id]
        md += env_markdown(plan.env_id, plan.task, plan.episodes_per_tool, part, splits, seeds)
    text = "\n".join(md) + markdown_footer(record)
    write_text(out / "benchmark.md", text)
    json_path = config.json_path or out / "benchmark.json"
    write_json(
        json_path,
        {"envs": parts, "steps": config.steps, "seed": config.seed, "provenance": record},
    )
    metadata = {"Comment": json.dumps(record), "Software": "ToolGrasp"}
    for plan in envs:
        curves = {
            (name, seed): learning_curve(run.out)
            for (env_id, name, seed), run in trained.runs.items()
            if env_id == plan.env_id
        }
        plots(
            parts[plan.env_id]["policies"],
            curves,
            out,
            plan.plot_prefix,
            plan.env_id,
            metadata,
            tuple(plan.agents),
        )
    return text, json_path
