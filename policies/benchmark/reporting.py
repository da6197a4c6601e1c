"""Tables of a benchmark run, rendered from its ``benchmark.json``.

The README's and the leaderboard's tables are rendered by these functions from the committed
``docs/benchmark*.json`` (a test checks that they are), so a table cannot drift from the run
that produced it.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

__all__ = [
    "TABLE_MARKER",
    "condition_table",
    "headline_cell",
    "headline_table",
    "readme_tables",
    "render",
    "seed_spread",
    "seed_table",
    "table",
]

TABLE_MARKER = re.compile(
    r"<!-- table: (?P<source>[\w./-]+) (?P<which>[\w:-]+) -->\n(?P<body>.*?)\n<!-- end table -->",
    re.DOTALL,
)
"""A rendered table in a Markdown file: ``<!-- table: docs/benchmark.json test -->``, the
table, ``<!-- end table -->``; ``which`` is a split name (per tool kind), ``use-`` and a split
name (per use condition), or ``seeds``, after the env's id and a colon where the file holds
several envs (``ToolGraspTable-v0:use-test``); ``headline`` is every env's headline."""

SMOKE_STEPS = 20_000
"""The main job's default RL budget: a smoke test of the training, labelled so wherever its
numbers appear."""


def _cell(summary: dict[str, Any], kind: str) -> str:
    if kind not in summary:
        return "-"
    lo, hi = summary[kind]["ci95"]
    return f"{100 * summary[kind]['success_rate']:.0f}% ({100 * lo:.0f}-{100 * hi:.0f})"


def seed_spread(seeds: list[int], rates: list[float]) -> dict[str, Any]:
    """Each seed's success rate, their mean, standard deviation (n - 1) and range."""
    values = np.asarray(rates, dtype=float)
    return {
        "seeds": list(seeds),
        "success_rate": values.tolist(),
        "mean": float(values.mean()),
        "std": float(values.std(ddof=1)) if len(values) > 1 else 0.0,
        "min": float(values.min()),
        "max": float(values.max()),
    }


def seed_table(across_seeds: dict[str, Any]) -> str:
    """The learned policies' success per training seed, with their spread, and (where the run
    reported it) the step of each agent's model kept (``best_model.zip``; "-" for the BPNN,
    which has no evaluations to keep a model from)."""
    kept = any("kept_steps" in s for per_split in across_seeds.values() for s in per_split.values())
    columns = ["policy", "split", "mean", "std", "range", "per seed"]
    columns += ["model kept at (steps)"] if kept else []
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for name, per_split in across_seeds.items():
        for split, s in per_split.items():
            each = ", ".join(f"{100 * r:.1f}" for r in s["success_rate"])
            row = (
                f"| {name} | {split} | {100 * s['mean']:.1f}% | {100 * s['std']:.1f} | "
                f"{100 * s['min']:.1f}-{100 * s['max']:.1f} | {each} |"
            )
            if kept:
                steps = s.get("kept_steps")
                row += " " + (", ".join(str(k) for k in steps) if steps else "-") + " |"
            lines.append(row)
    return "\n".join(lines)


def table(report: dict[str, Any], split: str) -> str:
    kinds = sorted({k for p in report.values() for k in p.get(split, {}) if k != "all"})
    header = "| policy | all | " + " | ".join(kinds) + " | mean return | s per plan |"
    lines = [header, "|" + "---|" * (len(kinds) + 4)]
    for name, per_split in report.items():
        s = per_split.get(split)
        if not s:
            continue

        row = [_cell(s, "all")] + [_cell(s, k) for k in kinds]
        lines.append(
            f"| {name} | "
            + " | ".join(row)
            + f" | {s['all']['mean_return']:.1f} | {s['all']['seconds_per_plan']:.1e} |"
        )
    return "\n".join(lines)


def condition_table(conditions: dict[str, Any], split: str) -> str:
    """Success per use condition on ``split``: the headline mean over conditions (each counts
    once) with its interval where the run reported one, the pooled rate with its interval,
    then each condition (episodes in brackets)."""
    from hand_env.tasks import USE_CONDITIONS

    present = {c for p in conditions.values() for c in p.get(split, {}).get("groups", {})}
    names = [c for c in USE_CONDITIONS if c in present]
    lines = [
        "| policy | mean over conditions | pooled | " + " | ".join(names) + " |",
        "|" + "---|" * (len(names) + 3),
    ]
    for policy, per_split in conditions.items():
        s = per_split.get(split)
        if not s:
            continue
        groups = s["groups"]
        cells = [
            f"{100 * groups[c]['success_rate']:.0f}% ({groups[c]['episodes']})"
            if c in groups
            else "-"
            for c in names
        ]
        headline = f"**{100 * s['mean_over_conditions']:.1f}%**"
        if "mean_over_conditions_ci95" in s:  # absent from runs before it was reported
            lo, hi = s["mean_over_conditions_ci95"]
            headline += f" ({100 * lo:.0f}-{100 * hi:.0f})"
        lines.append(
            f"| {policy} | {headline} | {_cell(groups, 'all')} | " + " | ".join(cells) + " |"
        )
    return "\n".join(lines)


def headline_cell(entry: dict[str, Any]) -> str:
    """``**91.2%** (87-94)``: the mean over use conditions of a ``conditions`` entry, and its
    interval."""
    lo, hi = entry["mean_over_conditions_ci95"]
    return f"**{100 * entry['mean_over_conditions']:.1f}%** ({100 * lo:.0f}-{100 * hi:.0f})"


def _budget(policy: str, steps: int, n_seeds: int) -> str:
    if policy == "bpnn":
        return f"the knowledge base, {n_seeds} seeds"
    if policy in ("random", "scripted", "planner"):
        return "none"
    label = " (smoke)" if steps <= SMOKE_STEPS else ""  # an RL agent
    return f"{steps // 1000}k steps{label}, {n_seeds} seeds"


def headline_table(report: dict[str, Any], split: str = "test") -> str:
    """Each policy's headline on ``split`` in every env of a ``benchmark.json`` with ``envs``:
    the mean over use conditions with its interval (the pooled rate for an env without
    conditions), and what each learned row was trained with."""
    envs = report["envs"]
    lines = [
        "| policy | " + " | ".join(f"{env_id} {split}" for env_id in envs) + " | training |",
        "|---|" + "---|" * len(envs) + "---|",
    ]
    first = next(iter(envs.values()))
    for policy in first["policies"]:
        cells = []
        for part in envs.values():
            conditions = part["conditions"].get(policy, {}).get(split)
            if conditions:
                cells.append(headline_cell(conditions))
            else:
                cells.append(_cell(part["policies"][policy][split], "all"))
        spread = first["seeds"].get(policy, {}).get(split, {})
        budget = _budget(policy, int(report["steps"]), len(spread.get("seeds", [])))
        lines.append(f"| {policy} | " + " | ".join(cells) + f" | {budget} |")
    return "\n".join(lines)


def render(report: dict[str, Any], which: str) -> str:
    """The table ``which`` (a split, ``use-`` and a split, or ``seeds``; ``ENV_ID:`` before
    it for one env of a file with ``envs``) of a ``benchmark.json`` dict."""
    if which == "headline":
        return headline_table(report)
    env_id, _, which = which.rpartition(":")
    if "envs" in report:
        if env_id not in report["envs"]:
            raise KeyError(
                f"table {env_id + ':' if env_id else ''}{which}: expected one of the file's "
                f"envs before a colon ({', '.join(report['envs'])})"
            )
        report = report["envs"][env_id]
    elif env_id:
        raise KeyError(f"table {env_id}:{which}: this benchmark.json holds one env, no 'envs'")
    if which == "seeds":  # "rl_seeds" in files written before the BPNN had seeds
        return seed_table(report["seeds"] if "seeds" in report else report["rl_seeds"])
    if which.startswith("use-"):
        return condition_table(report["conditions"], which.removeprefix("use-"))
    return table(report["policies"], which)


def readme_tables(markdown: str) -> list[tuple[str, str, str]]:
    """Every marked table of ``markdown``: (source, which, body)."""
    return [(m["source"], m["which"], m["body"]) for m in TABLE_MARKER.finditer(markdown)]
