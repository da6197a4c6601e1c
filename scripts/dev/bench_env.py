"""Time ToolGrasp-v0 against raw MuJoCo stepping of the same model (and Adroit hammer).

    python scripts/dev/bench_env.py --steps 5000 --json results/bench_env.json
    python scripts/dev/bench_env.py --tasks hold use --modes joint fingertip --rounds 3 --no-compare
    python scripts/dev/bench_env.py --tasks use table --rounds 5 --no-compare   # ToolGraspTable-v1
    python scripts/dev/bench_env.py --tasks table --speculative --rounds 5 --no-compare

Each (task, action mode) is timed in every round, the rounds interleaved, and the medians over
the rounds are printed, with each task's step cost over the first task's in the same mode.

Env steps use random actions and include resets. The raw rate steps a copy of the env's state
(same model, same contacts, same controls) with ``mujoco.mj_step(model, data, nstep)`` for
the same substeps, timed side by side with each env step, so the ratio is measured on
identical physics (the env's physics skips the sensors of the physics steps whose values
the next one overwrites, ``hand_env.sim.physics.advance_physics``; ``mj_step`` computes them every
time). With the ``compare`` extra installed, AdroitHandHammer-v1 is timed the same way in
the same run.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym

import hand_env  # noqa: F401  (registers ToolGrasp-v0)
from hand_env.registration import ENV_ID, TABLE_V1_ENV_ID
from hand_env.tasks import ACTION_MODES, TASK_NAMES
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance
from policies.benchmark.timing import time_env_against_physics

SPECULATIVE = "table+speculative"  # the table env with speculative_contacts=True


def _adroit(steps: int, seed: int) -> dict[str, float] | None:
    try:
        import gymnasium_robotics

        gym.register_envs(gymnasium_robotics)
        env = gym.make("AdroitHandHammer-v1")
    except Exception as err:  # the compare extra is optional
        print(f"(AdroitHandHammer-v1 skipped: {err})", file=sys.stderr)
        return None
    try:
        return time_env_against_physics(env, steps, seed)
    finally:
        env.close()


def _print_row(name: str, r: dict[str, float]) -> None:
    print(
        f"| {name} | {r['control_dt']:.3f} | {r['steps_per_s']:.0f} | {r['raw_steps_per_s']:.0f} "
        f"| {r['env_over_raw']:.3f} ({r['env_over_raw_mean']:.3f}) "
        f"| {r['reset_ms']:.3f} ({r['reset_ms_mean']:.3f}) "
        f"| {r['sim_speed']:.1f} |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000, help="control steps per env")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tools", default="train", help="split the env draws tools from")
    parser.add_argument("--tasks", nargs="+", default=["hold"], choices=TASK_NAMES)
    parser.add_argument("--modes", nargs="+", default=["joint"], choices=ACTION_MODES)
    parser.add_argument("--rounds", type=int, default=1, help="interleaved rounds (medians)")
    parser.add_argument("--no-compare", action="store_true", help="skip AdroitHandHammer-v1")
    parser.add_argument("--json", type=Path, help="write the numbers to this JSON file")
    parser.add_argument(
        "--speculative",
        action="store_true",
        help="also time the table env with speculative contacts, in the same rounds",
    )
    args = parser.parse_args(argv)
    started = time.time()
    if args.steps < 100:
        parser.error(f"--steps {args.steps}: use at least 100 steps for a stable median")
    if args.rounds < 1:
        parser.error(f"--rounds {args.rounds}: expected at least 1")

    if args.speculative and "table" not in args.tasks:
        parser.error("--speculative: add the table task to --tasks")
    tasks = [*args.tasks, *([SPECULATIVE] if args.speculative else [])]
    combos = [(task, mode) for mode in args.modes for task in tasks]
    envs = {
        c: gym.make(
            TABLE_V1_ENV_ID if c[0] in ("table", SPECULATIVE) else ENV_ID,
            tools=args.tools,
            task="table" if c[0] == SPECULATIVE else c[0],
            action_mode=c[1],
            **({"speculative_contacts": True} if c[0] == SPECULATIVE else {}),
        )
        for c in combos
    }
    runs: dict[tuple[str, str], list[dict[str, float]]] = {c: [] for c in combos}
    for _ in range(args.rounds):
        for combo, env in envs.items():
            env.unwrapped.reset(seed=args.seed)
            runs[combo].append(time_env_against_physics(env, args.steps, args.seed))
    for env in envs.values():
        env.close()
    medians = {c: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for c, rs in runs.items()}
    result: dict[str, Any] = {f"{task}/{mode}": m for (task, mode), m in medians.items()}
    adroit = None if args.no_compare else _adroit(args.steps, args.seed)
    if adroit is not None:
        result["adroit_hammer"] = adroit

    print(
        f"{args.steps} control steps each, random actions, resets included; medians of "
        f"{args.rounds} interleaved round(s)\n"
    )
    print(
        "| env | control dt (s) | env steps/s | raw steps/s | env/raw median (mean) "
        "| reset median (mean) (ms) | sim s per wall s |"
    )
    print("|---|---|---|---|---|---|---|")
    for (task, mode), m in medians.items():
        env_id = TABLE_V1_ENV_ID if task in ("table", SPECULATIVE) else ENV_ID
        _print_row(f"{env_id} {task} {mode}", m)
    if adroit is not None:
        _print_row("AdroitHandHammer-v1", adroit)
        first = medians[combos[0]]
        print(
            f"\nsim speed ToolGrasp / Adroit hammer: {first['sim_speed'] / adroit['sim_speed']:.2f}"
        )
    if len(tasks) > 1:
        print()
        for mode in args.modes:
            base = medians[(tasks[0], mode)]["step_us_median"]
            for task in tasks[1:]:
                ratio = medians[(task, mode)]["step_us_median"] / base
                print(f"{mode} mode: {task} step / {tasks[0]} step = {ratio:.3f} (medians)")
    if args.json:
        write_json(args.json, result | {"provenance": provenance({"seed": args.seed}, started)})
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
