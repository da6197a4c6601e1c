"""Measure the residual recipe's ingredients one at a time: an ablation on ToolGrasp-v0.

    python scripts/dev/ablate_residual.py --bpnn results/bpnn.pt --steps 20000 --seeds 0 1 \\
        --out results/ablation

Each variant is the default residual run (``RunConfig``'s defaults) with one setting changed,
plus ``all`` with every one changed; each trains on every seed, two runs at a time (one per
core), and keeps its model as training does (the evaluated model of the highest success on
training tools). The table gives, per variant, the mean over seeds of the evaluations on
training tools (the BPNN alone at step 0, the kept model) and the kept model on the
benchmark's test split (mean over use conditions, ``toolgrasp-eval``'s protocol). Runs already
in ``--out`` are kept (a run resumes), so an interrupted ablation goes on where it stopped.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from policies.benchmark.executors import LocalExecutor
from policies.benchmark.files import write_json
from policies.benchmark.jobs import no_setup, train_run
from policies.benchmark.protocol import Protocol, evaluate_protocol, load_policy
from policies.benchmark.provenance import provenance
from policies.rl.training import RunConfig, learning_curve

VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "zero last layer": {"zero_last_layer": True},
    "critic warm-up": {"critic_warmup_steps": "quarter"},
    "reward normalized": {"normalize_reward": True},
    "residual penalty": {"residual_penalty": 1.0},
    "gamma 0.999": {"gamma": 0.999},
}
"""Each variant's changes to the default run (``"quarter"``: a quarter of the steps)."""


def run_config(
    name: str, changes: dict[str, Any], seed: int, args: argparse.Namespace
) -> RunConfig:
    settings = {k: (args.steps // 4 if v == "quarter" else v) for k, v in changes.items()}
    return RunConfig(
        mode="residual",
        steps=args.steps,
        seed=seed,
        bpnn=str(args.bpnn),
        eval_every=max(500, args.steps // 8),
        checkpoint_every=max(5000, args.steps // 4),
        out=str(args.out / name.replace(" ", "_") / f"seed{seed}"),
        progress_bar=False,
        tensorboard=False,
        **settings,
    )


def headline_on_test(model: Path) -> float:
    """The kept model's mean over use conditions on the test split, under the benchmark's
    protocol."""
    protocol = Protocol("ToolGrasp-v0", splits=("test",))
    policy, env = load_policy(str(model), protocol)
    row = evaluate_protocol(policy, env, protocol, "kept")
    return float(row["conditions"]["kept"]["test"]["mean_over_conditions"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bpnn", type=Path, required=True, help="the network the residuals act on")
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--out", type=Path, default=Path("results/ablation"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-test", action="store_true", help="skip the test-split evaluation")
    parser.add_argument(
        "--variants", nargs="+", default=None, help="the variants to run (default: every one)"
    )
    args = parser.parse_args(argv)
    if not args.bpnn.is_file():
        parser.error(f"--bpnn {args.bpnn}: no such file (a BPNN checkpoint)")
    started = time.time()
    variants = dict(VARIANTS)
    variants["all"] = {k: v for changes in VARIANTS.values() for k, v in changes.items()}
    unknown = sorted(set(args.variants or ()) - set(variants))
    if unknown:
        parser.error(f"--variants {unknown}: expected any of {list(variants)}")
    if args.variants:
        variants = {name: variants[name] for name in args.variants}
    runs = {
        (name, seed): run_config(name, changes, seed, args)
        for name, changes in variants.items()
        for seed in args.seeds
    }
    jobs = list(runs.values())
    trained = LocalExecutor(args.workers).map_unordered(train_run, jobs, no_setup)
    for done, (out, summary) in enumerate(trained, start=1):
        kept_at = summary["best_model"]["steps"]
        print(f"  {out}: kept step {kept_at} ({done}/{len(runs)})", flush=True)

    rows: list[dict[str, Any]] = []
    for name, changes in variants.items():
        at_start: list[float] = []
        kept: list[float] = []
        test: list[float] = []
        for seed in args.seeds:
            folder = Path(runs[(name, seed)].out)
            at_start.append(float(learning_curve(folder)[1][0]))  # the BPNN's, at step 0
            summary = json.loads((folder / "summary.json").read_text())
            kept.append(float(summary["best_model"]["eval_success"]))
            if not args.no_test:
                test.append(headline_on_test(folder / "best_model.zip"))
        settings = dataclasses.asdict(runs[(name, args.seeds[0])])
        rows.append(
            {
                "variant": name,
                "changes": {k: settings[k] for k in changes},
                "train_eval_at_start": at_start,
                "train_eval_kept": kept,
                "test_headline_kept": test,
            }
        )
    print(f"\n{args.steps} steps, seeds {args.seeds}; means over the seeds\n")
    print("| variant | train eval, step 0 | train eval, kept | test, kept |")
    print("|---|---|---|---|")
    for row in rows:
        test_cell = f"{100 * statistics.mean(row['test_headline_kept']):.1f}%" if test else "-"
        print(
            f"| {row['variant']} | {100 * statistics.mean(row['train_eval_at_start']):.1f}% | "
            f"{100 * statistics.mean(row['train_eval_kept']):.1f}% | {test_cell} |"
        )
    record = provenance({"seeds": args.seeds}, started=started)
    write_json(
        args.out / "ablation.json",
        {"steps": args.steps, "seeds": args.seeds, "rows": rows, "provenance": record},
    )
    print(f"wrote {args.out / 'ablation.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
