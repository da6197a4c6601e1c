"""Time SB3 PPO training on ToolGrasp-v0 (joint, fingertip and BPNN-residual modes) and on
AdroitHandHammer-v1, side by side, with 1 and 2 envs.

    python scripts/dev/bench_ppo.py --chunk 2048 --repeats 3 --bpnn results/bpnn.pt \\
        --json results/bench_ppo.json

Each configuration gets one PPO model (the settings of ``policies.rl.training``), warmed
up by one rollout; then the configurations take turns learning ``--chunk`` steps each,
``--repeats`` rounds, so that all of them see the same machine load. Reported: the median
steps per second over the rounds (rollouts and updates together, no evaluation, no progress
bar, no logging). Adroit needs the ``compare`` extra; without ``--bpnn`` the residual mode
is skipped.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym

import hand_env  # noqa: F401  (registers ToolGrasp-v0)
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance
from policies.rl.training import RunConfig, configure_torch, make_env, ppo_settings


def _adroit_thunk() -> gym.Env:
    import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
    return gym.make("AdroitHandHammer-v1")


def _thunks(name: str, n_envs: int, bpnn: Path | None) -> list[Callable[[], gym.Env]]:
    if name == "adroit_hammer":
        return [_adroit_thunk] * n_envs
    mode = name.removeprefix("toolgrasp_")
    config = RunConfig(mode=mode, bpnn=str(bpnn) if bpnn else None, seed=0)
    return [make_env(config, "train", rank, None) for rank in range(n_envs)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chunk", type=int, default=2048, help="steps per timed learn call")
    parser.add_argument("--repeats", type=int, default=3, help="timed rounds")
    parser.add_argument("--n-envs", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--bpnn", type=Path, help="BPNN checkpoint for the residual mode")
    parser.add_argument("--torch-threads", type=int, default=1)
    parser.add_argument("--json", type=Path, help="write the numbers to this JSON file")
    args = parser.parse_args(argv)
    started = time.time()
    if args.chunk < 1024 or args.repeats < 1:
        parser.error("--chunk must be >= 1024 (one rollout) and --repeats >= 1")
    if args.bpnn is not None and not args.bpnn.is_file():
        parser.error(f"--bpnn {args.bpnn}: no such checkpoint")
    configure_torch(args.torch_threads)
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    names = ["toolgrasp_joint", "toolgrasp_fingertip"]
    if args.bpnn is not None:
        names.append("toolgrasp_residual")
    try:
        _adroit_thunk().close()
        names.append("adroit_hammer")
    except Exception as err:  # the compare extra is optional
        print(f"(AdroitHandHammer-v1 skipped: {err})", file=sys.stderr)

    models: dict[str, Any] = {}
    for n in args.n_envs:
        for name in names:
            thunks = _thunks(name, n, args.bpnn)
            venv = SubprocVecEnv(thunks) if n > 1 else DummyVecEnv(thunks)
            model = PPO("MlpPolicy", venv, seed=0, device="cpu", verbose=0, **ppo_settings(n))
            model.learn(total_timesteps=1024)  # warm-up: one rollout and one update
            models[f"{name} x{n}"] = model
    rates: dict[str, list[float]] = {key: [] for key in models}
    for r in range(args.repeats):
        for key, model in models.items():
            t0 = time.perf_counter()
            model.learn(total_timesteps=args.chunk, reset_num_timesteps=False)
            rates[key].append(args.chunk / (time.perf_counter() - t0))
        print(f"round {r + 1}/{args.repeats} done", file=sys.stderr, flush=True)
    for model in models.values():
        model.get_env().close()

    results: dict[str, Any] = {}
    print("| env | n_envs | PPO steps/s (median) | rounds |")
    print("|---|---|---|---|")
    for key, values in rates.items():
        name, n = key.rsplit(" x", 1)
        median = statistics.median(values)
        results[key] = {"env": name, "n_envs": int(n), "steps_per_s": median, "rounds": values}
        print(f"| {name} | {n} | {median:.0f} | {', '.join(f'{v:.0f}' for v in values)} |")
    if args.json is not None:
        record = provenance(None, started)
        report = {"chunk": args.chunk, "repeats": args.repeats, "results": results}
        write_json(args.json, report | {"provenance": record})
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
