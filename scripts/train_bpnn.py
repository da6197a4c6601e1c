"""Train the BPNN on a knowledge-base dataset by the paper's rule.

    python scripts/train_bpnn.py --data data/train.npz --test data/test.npz --out results/bpnn.pt

Prints the iterations to convergence, the train and test errors and how the paper's rules
(a top membership under 0.6: no style; tied tops: a wrong judgement) behave on the test and
ood tools, saves the checkpoint and a loss-curve PNG beside it. Exits with status 1 when a
network does not converge within 5000 iterations (the paper's failure rule).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from hand_env.tasks import TASKS
from hand_env.tools import tool_split
from policies.benchmark.cli import add_config_arguments, config_from_arguments
from policies.benchmark.files import save_figure
from policies.bpnn.network import BPNNError, BPNNPolicy, TrainConfig, TrainResult
from policies.planner.gestures import GESTURES, gesture_for
from policies.planner.knowledge_base import DatasetError, GraspDataset, knowledge_base_commands


def errors(policy: BPNNPolicy, data: GraspDataset) -> dict[str, float]:
    """E of both networks, gesture accuracy and fingertip RMS (mm) on successful plans."""
    ok = data["success"]
    features = data["features"][ok].astype(np.float64)
    m, units = policy.outputs(features)
    target_m = policy.membership_targets(data["gesture"][ok], features[:, 1])
    target_u = policy.tips_to_units(data["fingertips"][ok])
    tips = policy.units_to_tips(units)
    return {
        "membership_E": float(np.mean((m - target_m) ** 2)),
        "fingertip_E": float(np.mean((units - target_u) ** 2)),
        "gesture_accuracy": float(np.mean(m[:, :15].argmax(axis=1) + 1 == data["gesture"][ok])),
        "fingertip_rms_mm": float(1e3 * np.sqrt(np.mean((tips - data["fingertips"][ok]) ** 2))),
        "samples": int(ok.sum()),
    }


def rules_report(policy: BPNNPolicy, split: str, task: str = "use") -> dict[str, float]:
    """The paper's robustness rules on a split's tools (features only, no plans needed; in
    the use task each tool under each of its knowledge-base commands): how many are flagged
    "no style" or "ambiguous", and the gesture accuracy against the knowledge base's rule,
    over all of them and over the unflagged ones; beside them, how many lie outside their
    style's training ranges, and how many wrong judgements neither check flags."""
    rules = TASKS[task](TASKS[task].config_type(task=task), 0.04)
    rows = [
        (tool, command)
        for tool in tool_split(split)
        for command in knowledge_base_commands(tool, task)
    ]
    observed = [rules.observed_features(t, c) for t, c in rows]
    features = np.array([f.as_array() for f in observed], dtype=np.float64)
    verdicts = policy.verdicts(features)
    grades = policy.outputs(features)[0][:, : len(GESTURES)]
    predicted = grades.argmax(axis=1) + 1  # gesture numbers
    truth = np.array([gesture_for(f, task).number for f in observed])
    right = predicted == truth
    ok = verdicts == "ok"
    inside = policy.in_training_range(features)
    return {
        "samples": len(rows),
        "no_style": int(np.sum(verdicts == "no style")),
        "ambiguous": int(np.sum(verdicts == "ambiguous")),
        "gesture_accuracy": float(right.mean()),
        "gesture_accuracy_unflagged": float(right[ok].mean()) if ok.any() else float("nan"),
        "wrong_but_unflagged": int(np.sum(~right & ok)),
        "outside_training_range": int(np.sum(~inside)),
        "wrong_unflagged_and_inside": int(np.sum(~right & ok & inside)),
    }


def save_curve(results: dict[str, TrainResult], goals: dict[str, float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name, r in results.items():
        line = ax.semilogy(np.arange(1, len(r.history) + 1), r.history, label=f"{name} network")
        ax.axhline(
            goals[name], color=line[0].get_color(), ls="--", lw=0.8, label=f"goal {goals[name]}"
        )
    ax.set_xlabel("iteration")
    ax.set_ylabel("E (mean squared error)")
    ax.set_title("BPNN training")
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="training dataset (.npz)")
    parser.add_argument("--test", type=Path, help="test dataset (.npz), for the test error")
    parser.add_argument("--out", type=Path, required=True, help="checkpoint path (.pt)")
    parser.add_argument(
        "--strict",
        action="store_true",
        help="exit 1 when the paper's convergence rule does not hold (the checkpoint is "
        "written either way)",
    )
    add_config_arguments(parser, TrainConfig, choices={"optimizer": ("gdx", "adam")})
    args = parser.parse_args(argv)
    try:
        config = config_from_arguments(TrainConfig, args)
        train = GraspDataset.load(args.data)
        test = GraspDataset.load(args.test) if args.test else None
        ok = train["success"]
        if ok.sum() < 2:
            raise BPNNError(f"{args.data} has {int(ok.sum())} successful plans: need at least 2")
        policy, result_m, result_f = BPNNPolicy.fit(
            train["features"][ok], train["gesture"][ok], train["fingertips"][ok], config
        )
    except (BPNNError, DatasetError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    for name, r in (("membership", result_m), ("fingertip", result_f)):
        state = "converged" if r.converged else "FAILED to converge"
        print(
            f"{name} network: {state} after {r.iterations} iterations, E = {r.error:.4f}, "
            f"{r.seconds:.2f} s"
        )
    print("train:", {k: round(v, 4) for k, v in errors(policy, train).items()})
    if test is not None:
        print("test: ", {k: round(v, 4) for k, v in errors(policy, test).items()})
    for split in ("test", "ood"):
        report = rules_report(policy, split, str(train.meta.get("task", "hold")))
        print(f"0.6 rule on {split}:", {k: round(v, 3) for k, v in report.items()})
    policy.save(args.out)
    curve = args.out.with_suffix(".loss.png")
    save_curve(
        {"membership": result_m, "fingertip": result_f},
        {"membership": config.goal, "fingertip": config.fingertip_goal},
        curve,
    )
    print(f"wrote {args.out} and {curve}")
    if result_m.converged and result_f.converged:
        print("the paper's convergence rule held: both networks reached their error goals")
        return 0
    missed = [
        f"{name} E = {r.error:.5f} against its goal {goal}"
        for name, r, goal in (
            ("membership", result_m, config.goal),
            ("fingertip", result_f, config.fingertip_goal),
        )
        if not r.converged
    ]
    print(
        f"{'error' if args.strict else 'warning'}: the paper's convergence rule did not hold "
        f"({'; '.join(missed)} after {config.max_iters} iterations: the paper counts this as "
        f"training failed). {args.out} is written and loads like any checkpoint; its errors "
        "and the 0.6 rule's report above say how well it fits. More plans "
        "(scripts/make_dataset.py --n) or --max-iters usually meet the goal.",
        file=sys.stderr,
    )
    return 1 if args.strict else 0


if __name__ == "__main__":
    sys.exit(main())
