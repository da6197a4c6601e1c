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
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import hand_env  # noqa: F401  (registers ToolGrasp-v0)


def _controls(base: Any, action: np.ndarray, data: mujoco.MjData) -> np.ndarray:
    """The ctrl vector the env's step will write for ``action``."""
    if hasattr(base, "action_to_ctrl"):
        return base.action_to_ctrl(action)
    return np.clip(action, -1.0, 1.0) if data.ctrl.shape == action.shape else data.ctrl


def _time_side_by_side(env: gym.Env, steps: int, seed: int) -> dict[str, float]:
    """Env and raw physics per control step, interleaved; resets timed apart."""
    base = env.unwrapped
    rng = np.random.default_rng(seed)
    env.action_space.seed(seed)
    env_times, raw_times, reset_times = [], [], []
    t0 = time.perf_counter()
    env.reset(seed=seed)
    reset_times.append(time.perf_counter() - t0)
    scratch: dict[int, mujoco.MjData] = {}
    frame_skip = int(getattr(base, "frame_skip", 1))
    sim_time = 0.0
    for _ in range(steps):
        action = env.action_space.sample()
        model, data = base.model, base.data
        copy = scratch.get(id(model))
        if copy is None:
            copy = scratch[id(model)] = mujoco.MjData(model)
        # the raw step runs first, on a copy of the state with the controls the env will set:
        # both then start from memory the copy has just touched
        mujoco.mj_copyData(copy, model, data)
        copy.ctrl[:] = _controls(base, action, data)
        t0 = time.perf_counter()
        mujoco.mj_step(model, copy, nstep=frame_skip)
        t1 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        t2 = time.perf_counter()
        raw_times.append(t1 - t0)
        env_times.append(t2 - t1)
        sim_time += float(model.opt.timestep) * frame_skip
        if terminated or truncated:
            t0 = time.perf_counter()
            env.reset(seed=int(rng.integers(2**31)))
            reset_times.append(time.perf_counter() - t0)
    env_total = sum(env_times) + sum(reset_times)
    return {
        "steps": steps,
        "resets": len(reset_times),
        "steps_per_s": steps / env_total,
        "raw_steps_per_s": steps / sum(raw_times),
        "env_over_raw": statistics.median(env_times) / statistics.median(raw_times),
        "env_over_raw_mean": sum(env_times) / sum(raw_times),
        "step_us_median": 1e6 * statistics.median(env_times),
        "raw_us_median": 1e6 * statistics.median(raw_times),
        "reset_ms": 1e3 * statistics.median(reset_times),
        "sim_speed": sim_time / env_total,
        "control_dt": float(base.model.opt.timestep) * frame_skip,
    }


def _adroit(steps: int, seed: int) -> dict[str, float] | None:
    try:
        import gymnasium_robotics

        gym.register_envs(gymnasium_robotics)
        env = gym.make("AdroitHandHammer-v1")
    except Exception as err:  # the compare extra is optional
        print(f"(AdroitHandHammer-v1 skipped: {err})", file=sys.stderr)
        return None
    try:
        return _time_side_by_side(env, steps, seed)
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
    ours = _time_side_by_side(env, args.steps, args.seed)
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
        args.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.json.with_suffix(".tmp")
        tmp.write_text(json.dumps(result, indent=2))
        os.replace(tmp, args.json)
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
