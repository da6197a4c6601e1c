"""The behaviour fingerprint of every registered env id: seeded episodes under fixed actions.

For each id of :data:`hand_env.registration.ENV_IDS` and each action mode, a few seeded
episodes run under two fixed action streams (seeded uniform actions, and every action at
+1, which closes the hand in joint mode); each episode's success flag, return, length, use
condition and final tool pose (the last observation's ``tool_pos`` and ``tool_quat``, and on
the table ``tool_table_pos``) are its fingerprint. ``tests/hand_env/test_fingerprint.py``
compares them with the committed ``tests/hand_env/fingerprint.json``: a change of what an id
simulates, observes, rewards or counts as success shows there, and calls for a new version of
the id.

    python -m tests.hand_env.fingerprint --write   # after bumping the ids whose behaviour changed
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import hand_env  # noqa: F401  (registers the ids)
from hand_env.registration import ENV_IDS, TABLE_ENV_ID, TABLE_V1_ENV_ID
from hand_env.tasks import ACTION_MODES
from policies.baselines.centre_grasp import CentreGraspPolicy

FINGERPRINT_PATH = Path(__file__).parent / "fingerprint.json"
SEEDS = (0, 1, 2, 3, 4)
ACTIONS = ("uniform", "ones")
POSE_KEYS = ("tool_pos", "tool_quat", "tool_table_pos")
DECIMALS = 6


def episode_fingerprint(env_id: str, action_mode: str, seed: int, actions: str) -> dict[str, Any]:
    """One seeded episode of ``env_id`` under the ``actions`` stream (see the module)."""
    env = gym.make(env_id, action_mode=action_mode)
    rng = np.random.default_rng(seed)
    shape = env.action_space.shape
    obs, _ = env.reset(seed=seed)
    centre = CentreGraspPolicy.for_env(env) if actions == "centre" else None
    total, steps = 0.0, 0
    while True:
        if centre is not None:
            action = centre.predict(obs, episode_start=np.array([steps == 0]))[0]
        elif actions == "uniform":
            action = rng.uniform(-1.0, 1.0, shape).astype(np.float32)
        else:
            action = np.ones(shape, dtype=np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    structure = env.unwrapped.observation_structure
    pose = {k: np.round(obs[structure[k]], DECIMALS).tolist() for k in POSE_KEYS if k in structure}
    env.close()
    return {
        "success": bool(info["is_success"]),
        "return": round(total, DECIMALS),
        "steps": steps,
        "terminated": bool(terminated),
        "use_condition": str(info.get("use_condition", "")),
        "pose": pose,
    }


TABLE_IDS = (TABLE_ENV_ID, TABLE_V1_ENV_ID)


def episode_key(env_id: str, action_mode: str, seed: int, actions: str) -> str:
    return f"{env_id}/{action_mode}/seed{seed}/{actions}"


def fingerprint() -> dict[str, dict[str, Any]]:
    """Every id's episodes, by :func:`episode_key`; the table's also under the centre grasp
    (fixed actions never bring its hand to the tool, so they alone would miss a change of
    what touching it does)."""
    cases = [
        (env_id, mode, seed, actions)
        for env_id in ENV_IDS
        for mode in ACTION_MODES
        for seed in SEEDS
        for actions in ACTIONS
    ] + [(table, "joint", seed, "centre") for table in TABLE_IDS for seed in SEEDS]
    return {episode_key(*case): episode_fingerprint(*case) for case in cases}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Print or write the envs' fingerprint.")
    parser.add_argument("--write", action="store_true", help=f"write {FINGERPRINT_PATH}")
    args = parser.parse_args(argv)
    values = fingerprint()
    text = json.dumps(values, indent=1, sort_keys=True) + "\n"
    if args.write:
        FINGERPRINT_PATH.parent.mkdir(parents=True, exist_ok=True)
        FINGERPRINT_PATH.write_text(text)
        print(f"wrote {len(values)} episodes to {FINGERPRINT_PATH}")
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
