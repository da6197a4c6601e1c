"""Side-by-side timing of an environment against the raw MuJoCo physics it steps."""

from __future__ import annotations

import statistics
import time
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

__all__ = ["time_env_against_physics"]


def _controls(base: Any, action: np.ndarray, data: mujoco.MjData) -> np.ndarray:
    """The ctrl vector the env's step will write for ``action``: ToolGrasp's
    ``action_to_ctrl``, Adroit's ``act_mean + clip(a) * act_rng``, else the current ctrl."""
    if hasattr(base, "action_to_ctrl"):
        return base.action_to_ctrl(action)
    if hasattr(base, "act_mean") and hasattr(base, "act_rng"):
        return base.act_mean + np.clip(action, -1.0, 1.0) * base.act_rng
    return data.ctrl.copy()


def time_env_against_physics(env: gym.Env, steps: int, seed: int) -> dict[str, float]:
    """Time ``env`` (random actions, resets included) against raw ``mj_step`` physics of the
    same model: before each env step, a copy of the env's state with the controls the step
    will set is advanced by ``mj_step(model, copy, nstep=frame_skip)``, so both run identical
    physics from memory the copy has just touched. Returns medians and rates.

    A ToolGrasp env's physics skips the sensors of the physics steps whose values the next
    step overwrites (:func:`~hand_env.sim.physics.advance_physics`), which ``mj_step`` computes at
    every step: the ratio counts that saving for the env."""
    base: Any = env.unwrapped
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
        "reset_ms_mean": 1e3 * statistics.fmean(reset_times),
        "sim_speed": sim_time / env_total,
        "control_dt": float(base.model.opt.timestep) * frame_skip,
    }
