"""Hold template parameters with no search on the training tools of one gesture: clean, and
with Gaussian noise on the targets (the network's error), as the use task's defaults were
chosen.

    python scripts/dev/probe_defaults.py --gesture stick_medium_wrap stick_large_wrap
    python scripts/dev/probe_defaults.py --gesture clamp_wrap \
        --params default 1.75,0.2,0.009,0.015,1.0
    python scripts/dev/probe_defaults.py --gesture clamp_distal --noise 0.004

Every training tool is taken under each of its knowledge-base commands
(:func:`policies.planner.knowledge_base.knowledge_base_commands`) whose gesture is one of
``--gesture``; each candidate is held on two presentations (planning seeds, never evaluation ones):
one with the template's targets, one with ``--noise`` metres of Gaussian noise on every target
coordinate
(seeded by the tool's index in the split). A candidate is ``default`` (the use task's default
for the plan), ``hold`` (the hold task's) or five numbers in ``PARAMETERS`` order. The
table gives episodes held per gesture, tool kind and command, and why the others failed:
``moved`` (the pose left its tolerance), ``drop``, ``over`` / ``under`` (the commanded state,
mean error above or below it), ``gate``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from hand_env import ToolGraspEnv, tool_split
from hand_env.tools import from_dict
from policies.benchmark.executors import LocalExecutor
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance
from policies.planner.gestures import GESTURES
from policies.planner.grasp_planner import PLANNING_SEEDS, Teacher
from policies.planner.knowledge_base import knowledge_base_commands
from policies.planner.templates import PARAMETERS, template_defaults

PROBE_SEED = PLANNING_SEEDS + 7
"""The first presentation seed of a probe (planning seeds: never an evaluation's)."""

_teacher: Teacher | None = None


def _start() -> None:
    global _teacher
    _teacher = Teacher(env=ToolGraspEnv(tools="paper", task="use"))


def _why(info: dict[str, Any], terminated: bool, errors: list[float]) -> str:
    if info["is_success"]:
        return "held"
    if terminated:
        return "drop"
    if not info["held"]:
        return "moved"
    if not info["state_held"]:
        return "over" if np.mean(errors) > 0 else "under"
    return "gate" if not info["gates_held"] else "other"


def probe(
    job: tuple[int, str, float | None, str, tuple[float, ...] | None, float],
) -> dict[str, Any]:
    """Hold one candidate on one tool-command, clean and noisy; the two outcomes."""
    index, tool_json, command, name, params, noise = job
    assert _teacher is not None
    teacher, tool = _teacher, from_dict(json.loads(tool_json))
    presented, command = teacher.presentation_of(tool, command)
    gesture = teacher.gesture(presented, command)
    if params is not None:
        p = np.array(params)
    elif name == "default":
        p = template_defaults(gesture, command, use_task=True)
    else:  # the hold task's, which knows no command
        p = template_defaults(gesture)
    base = teacher.targets(tool, p, target_state=command)
    rng = np.random.default_rng(index)
    outcomes = []
    for k in range(2):
        targets = base if k == 0 else base + rng.normal(0.0, noise, base.shape)
        _, action = teacher.joint_action(targets)
        options: dict[str, Any] = {"tool": presented}
        if command is not None:
            options["target_state"] = command
        teacher.env.reset(seed=PROBE_SEED + k, options=options)
        errors: list[float] = []
        while True:
            _, _, terminated, truncated, info = teacher.env.step(action)
            if info["phase"] != "close" and command is not None:
                errors.append(info["tool_state"] - command)
            if terminated or truncated:
                break
        outcomes.append(_why(info, terminated, errors))
    return {
        "candidate": name,
        "group": f"{gesture.name} {tool.topology}",
        "command": command,
        "outcomes": outcomes,
    }


def _candidate(text: str) -> tuple[str, tuple[float, ...] | None]:
    if text in ("default", "hold"):
        return text, None
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != len(PARAMETERS) or not all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected 'default', 'hold' or {len(PARAMETERS)} comma-separated numbers "
            f"({', '.join(PARAMETERS)})"
        )
    return text, values


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    names = [g.name for g in GESTURES]
    parser.add_argument("--gesture", nargs="+", required=True, choices=names, metavar="NAME")
    parser.add_argument("--params", nargs="+", type=_candidate, default=[("default", None)])
    parser.add_argument("--noise", type=float, default=0.002, help="(m) target noise")
    parser.add_argument("--tools", type=int, default=None, help="first N training tools")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, help="write the counts to this JSON file")
    args = parser.parse_args(argv)
    if not (np.isfinite(args.noise) and args.noise >= 0):
        parser.error(f"--noise {args.noise}: expected a distance >= 0 (m)")
    started = time.time()
    _start()
    assert _teacher is not None
    jobs = []
    for index, tool in enumerate(tool_split("train", n=args.tools)):
        for command in knowledge_base_commands(tool, "use"):
            presented, c = _teacher.presentation_of(tool, command)
            if _teacher.gesture(presented, c).name not in args.gesture:
                continue
            for name, params in args.params:
                jobs.append((index, json.dumps(tool.to_dict()), c, name, params, args.noise))
    if not jobs:
        parser.error(f"no training tool is planned with {args.gesture} in the use task")
    counts: dict[str, dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))
    for row in LocalExecutor(args.workers).map_unordered(probe, jobs, _start):
        label = row["group"] if row["command"] is None else f"{row['group']} {row['command']:g}"
        counts[row["candidate"]][label].extend(row["outcomes"])
    print(
        f"{len(jobs)} tool-commands x candidates, clean and with {args.noise * 1000:g} mm noise\n"
    )
    for name, groups in counts.items():
        held = sum(v.count("held") for v in groups.values())
        total = sum(len(v) for v in groups.values())
        print(f"{name}: {held} of {total} held")
        for group, outcomes in sorted(groups.items()):
            why = {w: outcomes.count(w) for w in sorted(set(outcomes)) if w != "held"}
            print(f"  {group}: {outcomes.count('held')} of {len(outcomes)}  {why or ''}")
    if args.json:
        summary = {
            name: {group: {w: v.count(w) for w in sorted(set(v))} for group, v in groups.items()}
            for name, groups in counts.items()
        }
        write_json(args.json, {"counts": summary, "provenance": provenance({}, started)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
