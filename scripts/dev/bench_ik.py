"""Benchmark FingertipIK on random reachable targets, beside mink and dm_control.

    python scripts/dev/bench_ik.py --targets 500 --json results/bench_ik.json

Targets are the fingertip positions of seeded random in-limit joint configurations (reachable
by construction); every solver starts from the hand's relaxed posture and must bring all five
fingertips within 1 mm. With the ``compare`` extra installed, mink (a FrameTask per fingertip,
orientation cost 0, plus configuration limits, solved with daqp) and dm_control's
``inverse_kinematics.qpos_from_site_pose`` (one fingertip at a time, with that finger's
joints) run on the same hand and targets in the same run. Also times the env's control step
in fingertip mode against the raw physics of the same step.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from hand_env.control.ik import FingertipIK
from hand_env.sim.hand import FINGER_JOINTS, FINGERS, HandIndex, load_hand_model
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance

TOL = 1e-3  # (m)


def _targets(ik: FingertipIK, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    configs = rng.uniform(ik.lower, ik.upper, size=(n, ik.lower.size))
    return np.array([ik.fingertips(q) for q in configs])  # (n, 5, 3), wrist frame


def _summary(errors: list[float], iters: list[int], seconds: float, total_iters: int) -> dict:
    e = np.array(errors)
    return {
        "success_rate": float(np.mean(e <= TOL)),
        "iterations_median": float(np.median(iters)),
        "iterations_p95": float(np.percentile(iters, 95)),
        "us_per_iter": 1e6 * seconds / max(1, total_iters),
        "us_per_solve": 1e6 * seconds / len(iters),
        "error_p50_mm": float(np.percentile(e, 50) * 1e3),
        "error_p95_mm": float(np.percentile(e, 95) * 1e3),
        "error_p99_mm": float(np.percentile(e, 99) * 1e3),
        "error_max_mm": float(e.max() * 1e3),
    }


def bench_ours(model: mujoco.MjModel, targets: np.ndarray, max_iters: int) -> dict[str, Any]:
    ik = FingertipIK(model)
    errors, iters, seconds = [], [], 0.0
    misses = dict.fromkeys(FINGERS, 0)
    for target in targets:
        t0 = time.perf_counter()
        result = ik.solve(target, tol=TOL, max_iters=max_iters)
        seconds += time.perf_counter() - t0
        errors.append(float(result.error.max()))
        iters.append(result.iterations)
        for finger, e in zip(FINGERS, result.error, strict=True):
            misses[finger] += int(e > TOL)
    out = _summary(errors, iters, seconds, sum(iters))
    out["misses_per_finger"] = misses
    # one warm-started control-step update (what fingertip mode runs every step)
    q = ik.relaxed.copy()
    step_times = []
    for target in targets[:200]:
        t0 = time.perf_counter()
        q = ik.track(target, q, iterations=1)
        step_times.append(time.perf_counter() - t0)
    out["us_per_control_step"] = 1e6 * statistics.median(step_times)
    return out


def _world_targets(model: mujoco.MjModel, targets: np.ndarray) -> np.ndarray:
    """Wrist-frame targets in the world frame of the model's default wrist pose."""
    hand = HandIndex(model)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pos = data.xpos[hand.wrist_body_id]
    rot = data.xmat[hand.wrist_body_id].reshape(3, 3)
    return pos + targets @ rot.T


def bench_mink(model: mujoco.MjModel, targets: np.ndarray, max_iters: int) -> dict | None:
    try:
        import mink
    except ImportError as missing:
        print(f"(mink skipped: {missing})", file=sys.stderr)
        return None
    hand = HandIndex(model)
    config = mink.Configuration(model)
    tasks = [
        mink.FrameTask(f"rh_{f}_tip", "site", position_cost=1.0, orientation_cost=0.0)
        for f in FINGERS
    ]
    limits = [mink.ConfigurationLimit(model)]
    start = np.zeros(model.nq)
    start[hand.qpos_adr] = hand.relaxed_posture
    errors, iters, seconds = [], [], 0.0
    for world in _world_targets(model, targets):
        config.update(start)
        for task, point in zip(tasks, world, strict=True):
            task.set_target(mink.SE3.from_translation(point))
        err, used = np.inf, 0
        while used < max_iters:
            used += 1
            t0 = time.perf_counter()
            velocity = mink.solve_ik(config, tasks, 1.0, "daqp", 1e-3, limits=limits)
            config.integrate_inplace(velocity, 1.0)
            seconds += time.perf_counter() - t0
            tips = config.data.site_xpos[hand.fingertip_site_ids]
            err = float(np.linalg.norm(tips - world, axis=1).max())
            if err <= TOL:
                break
        errors.append(err)
        iters.append(used)
    return _summary(errors, iters, seconds, sum(iters))


def bench_dm_control(targets: np.ndarray, max_iters: int) -> dict | None:
    try:
        from dm_control import mujoco as dm_mujoco
        from dm_control.utils import inverse_kinematics
    except ImportError as missing:
        print(f"(dm_control skipped: {missing})", file=sys.stderr)
        return None
    from hand_env.sim.hand import HAND_XML, assets_dir

    physics = dm_mujoco.Physics.from_xml_path(str(assets_dir() / HAND_XML))
    model = physics.model.ptr
    hand = HandIndex(model)
    world_targets = _world_targets(model, targets)
    errors, iters, seconds, total = [], [], 0.0, 0
    for world in world_targets:
        physics.data.qpos[hand.qpos_adr] = hand.relaxed_posture
        used = 0
        for f, finger in enumerate(FINGERS):
            joints = [f"rh_{finger}_{j}" for j in FINGER_JOINTS[finger]]
            t0 = time.perf_counter()
            result = inverse_kinematics.qpos_from_site_pose(
                physics,
                f"rh_{finger}_tip",
                target_pos=world[f],
                joint_names=joints,
                tol=TOL * 1e-3,
                max_steps=max_iters,
                inplace=True,
            )
            seconds += time.perf_counter() - t0
            used += result.steps
        physics.forward()
        tips = physics.data.site_xpos[hand.fingertip_site_ids]
        errors.append(float(np.linalg.norm(tips - world, axis=1).max()))
        iters.append(used)
        total += used
    out = _summary(errors, iters, seconds, total)
    out["note"] = "one fingertip at a time; an iteration updates one finger"
    return out


def bench_env_step(steps: int) -> dict[str, float] | None:
    """Env control step in fingertip mode against raw physics of the same step."""
    import gymnasium as gym

    import hand_env  # noqa: F401
    from policies.benchmark.timing import time_env_against_physics

    env = gym.make("ToolGrasp-v0", action_mode="fingertip", tools="train")
    try:
        return time_env_against_physics(env, steps, seed=0)
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=500, help="random target sets")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-iters", type=int, default=200, help="per solve (per restart)")
    parser.add_argument("--env-steps", type=int, default=2000, help="0 skips the env timing")
    parser.add_argument("--no-compare", action="store_true", help="skip mink and dm_control")
    parser.add_argument("--json", type=Path, help="write the numbers to this JSON file")
    args = parser.parse_args(argv)
    started = time.time()
    if args.targets < 10:
        parser.error(f"--targets {args.targets}: use at least 10")

    model = load_hand_model()
    targets = _targets(FingertipIK(model), args.targets, args.seed)
    result: dict[str, Any] = bench_ours(model, targets, args.max_iters)
    rows = [("FingertipIK", result)]
    if not args.no_compare:
        for name, fn in (
            ("mink", lambda: bench_mink(model, targets, args.max_iters)),
            ("dm_control", lambda: bench_dm_control(targets, args.max_iters)),
        ):
            r = fn()
            if r is not None:
                result[name] = r
                rows.append((name, r))
    print(f"{args.targets} random reachable target sets (5 fingertips each), tolerance 1 mm\n")
    print(
        "| solver | within 1 mm | iters median | iters p95 | us/iter | us/solve "
        "| error p50 / p95 / p99 / max (mm) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, r in rows:
        print(
            f"| {name} | {r['success_rate']:.1%} | {r['iterations_median']:.0f} "
            f"| {r['iterations_p95']:.0f} | {r['us_per_iter']:.1f} | {r['us_per_solve']:.0f} "
            f"| {r['error_p50_mm']:.3f} / {r['error_p95_mm']:.3f} / {r['error_p99_mm']:.3f} "
            f"/ {r['error_max_mm']:.3f} |"
        )
    print(
        f"\nFingertipIK control-step update (1 iteration): {result['us_per_control_step']:.1f} us"
    )
    if "mink" in result:
        ratio = result["mink"]["us_per_iter"] / result["us_per_iter"]
        print(f"speed per iteration vs mink: {ratio:.1f}x")
        result["speedup_vs_mink"] = ratio
    if args.env_steps > 0:
        env = bench_env_step(args.env_steps)
        if env is not None:
            result["env_fingertip"] = env
            print(
                f"env step, fingertip mode: {env['step_us_median']:.0f} us vs raw physics "
                f"{env['raw_us_median']:.0f} us: ratio {env['env_over_raw']:.3f}"
            )
    if args.json:
        result["provenance"] = provenance({"seed": getattr(args, "seed", None)}, started)
        write_json(args.json, result)
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
