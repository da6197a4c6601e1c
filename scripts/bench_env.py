"""Time ToolGrasp-v0 against raw MuJoCo stepping of the same model (and Adroit hammer).

    python scripts/bench_env.py --steps 5000 --json results/bench_env.json

Env steps use random actions and include resets. The raw rate steps a copy of the env's state
(same model, same contacts, same controls) with ``mujoco.mj_step(model, data, nstep)`` for
the same substeps, timed side by side with each env step, so the ratio is measured on
identical physics. With the ``compare`` extra installed, AdroitHandHammer-v1 is timed the
same way in the same run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym

import hand_env  # noqa: F401  (registers ToolGrasp-v0)
from hand_env.timing import time_env_against_physics
from policies.files import write_json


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
        f"| {r['env_over_raw']:.3f} ({r['env_over_raw_mean']:.3f}) | {r['reset_ms']:.3f} "
        f"| {r['sim_speed']:.1f} |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000, help="control steps per env")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tools", default="train", help="split the env draws tools from")
    parser.add_argument("--no-compare", action="store_true", help="skip AdroitHandHammer-v1")
    parser.add_argument("--json", type=Path, help="write the numbers to this JSON file")
    args = parser.parse_args(argv)
    if args.steps < 100:
        parser.error(f"--steps {args.steps}: use at least 100 steps for a stable median")

    env = gym.make("ToolGrasp-v0", tools=args.tools)
    env.unwrapped.reset(seed=args.seed)
    ours = time_env_against_physics(env, args.steps, args.seed)
    env.close()
    result: dict[str, Any] = dict(ours)
    adroit = None if args.no_compare else _adroit(args.steps, args.seed)
    if adroit is not None:
        result["adroit_hammer"] = adroit

    print(f"{args.steps} control steps each, random actions, resets included\n")
    print(
        "| env | control dt (s) | env steps/s | raw steps/s | env/raw median (mean) "
        "| reset median (ms) | sim s per wall s |"
    )
    print("|---|---|---|---|---|---|---|")
    _print_row("ToolGrasp-v0", ours)
    if adroit is not None:
        _print_row("AdroitHandHammer-v1", adroit)
        print(
            f"\nsim speed ToolGrasp / Adroit hammer: {ours['sim_speed'] / adroit['sim_speed']:.2f}"
        )
    if args.json:
        write_json(args.json, result)
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
