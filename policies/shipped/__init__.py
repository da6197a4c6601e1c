"""The baselines that ship with ToolGrasp: the main job's knowledge base, BPNN checkpoints,
the table's wrist head and the SB3 agents' kept models, with a manifest (``manifest.json``)
naming each file's env id, seed, sha256 and the benchmark numbers it gave.

    policy, env = load_baseline("bpnn", "ToolGrasp-v0", seed=0)

A baseline is loaded only for the env id it was made on: another id, or another version of
it, is refused, as is a file whose checksum differs from the manifest's.
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from pathlib import Path
from typing import Any

import gymnasium as gym

from policies.base import Policy

__all__ = [
    "BASELINE_NAMES",
    "QUICK_TOOLS",
    "SHIPPED",
    "BaselineError",
    "baseline_file",
    "compare_quick",
    "load_baseline",
    "manifest",
    "quick_check",
]

SHIPPED = Path(__file__).resolve().parent
BASELINE_NAMES = ("bpnn", "bpnn+ppo", "ppo")
"""The policies :func:`load_baseline` builds (``knowledge_base`` and ``wrist_head`` are files
:func:`baseline_file` gives)."""


class BaselineError(ValueError):
    """A baseline that is not shipped for what was asked, or a file that does not match its
    manifest."""


@cache
def manifest() -> dict[str, Any]:
    """The shipped manifest (``files``: one entry per file; ``package``, ``mujoco``,
    ``commit``: what made them)."""
    path = SHIPPED / "manifest.json"
    if not path.is_file():
        raise BaselineError(f"{path} is missing: this install ships no baselines")
    data: dict[str, Any] = json.loads(path.read_text())
    return data


def _entry(kind: str, env_id: str, seed: int) -> dict[str, Any]:
    files = manifest()["files"]
    found = [e for e in files if e["kind"] == kind and e["env_id"] == env_id and e["seed"] == seed]
    if found:
        return found[0]
    shipped = sorted({(e["kind"], e["env_id"], e["seed"]) for e in files})
    ids = sorted({e["env_id"] for e in files})
    other = env_id.rpartition("-v")[0]
    hint = (
        f"; the baselines were made on {[i for i in ids if i.startswith(other + '-v')]}: an id "
        "of another version simulates other episodes, so they are not loaded for it"
        if env_id not in ids and any(i.startswith(other + "-v") for i in ids)
        else ""
    )
    raise BaselineError(
        f"no shipped {kind!r} for {env_id} seed {seed}{hint}; shipped (kind, env id, seed): "
        f"{shipped}"
    )


def baseline_file(kind: str, env_id: str = "ToolGrasp-v0", seed: int = 0) -> Path:
    """The shipped file of ``kind`` (``knowledge_base``, ``bpnn``, ``wrist_head``,
    ``bpnn+ppo``, ``ppo``) for ``env_id`` and ``seed``, its checksum checked."""
    entry = _entry(kind, env_id, seed)
    path = SHIPPED / entry["file"]
    digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else "missing"
    if digest != entry["sha256"]:
        raise BaselineError(
            f"{path}: sha256 {digest} differs from the manifest's {entry['sha256']} "
            "(a damaged or replaced file; reinstall ToolGrasp)"
        )
    return path


def load_baseline(name: str, env_id: str = "ToolGrasp-v0", seed: int = 0) -> tuple[Policy, gym.Env]:
    """The shipped baseline ``name`` (:data:`BASELINE_NAMES`) for ``env_id``, built by the
    registry as the benchmark evaluates it, and the env it acts in."""
    from hand_env.registration import ENV_IDS, id_keywords
    from policies.registry import PolicySpec, build_policy

    if name not in BASELINE_NAMES:
        raise BaselineError(f"baseline {name!r}: expected one of {BASELINE_NAMES}")
    if env_id not in ENV_IDS:
        raise BaselineError(f"env_id {env_id!r}: expected one of {list(ENV_IDS)}")
    task = ENV_IDS[env_id].get("task", "use")
    bpnn_id = "ToolGrasp-v0" if task == "table" else env_id  # the table's BPNN is the use task's
    head = str(baseline_file("wrist_head", env_id, 0)) if task == "table" else ""
    bpnn = str(baseline_file("bpnn", bpnn_id, seed)) if name != "ppo" else ""
    agent, scale = "", 0.0
    if name != "bpnn":
        entry = _entry(name, env_id, seed)
        agent = str(baseline_file(name, env_id, seed))
        scale = float(entry.get("residual_scale", 0.0))
    spec = PolicySpec(
        name,
        bpnn=bpnn,
        head=head,
        agent=agent,
        residual_scale=scale,
        task=task,
        env_kwargs=id_keywords(env_id),
    )
    return build_policy(spec)


QUICK_TOOLS = {"test": 4, "ood": 2, "paper": 2}
"""The quick check's tools per split: the first of each split as the benchmark draws it."""
QUICK_RUNS = (
    ("bpnn", "ToolGrasp-v0"),
    ("bpnn+ppo", "ToolGrasp-v0"),
    ("ppo", "ToolGrasp-v0"),
    ("bpnn", "ToolGraspTable-v1"),
)
"""The shipped policies (seed 0) the quick check evaluates."""


def quick_check() -> dict[str, dict[str, Any]]:
    """Each of :data:`QUICK_RUNS` on :data:`QUICK_TOOLS` (one presentation of each, seed 0,
    the benchmark's protocol): ``"policy env"`` -> successes, episodes, mean return."""
    from hand_env.tools import tool_split
    from policies.benchmark.evaluation import evaluate

    out: dict[str, dict[str, Any]] = {}
    for name, env_id in QUICK_RUNS:
        policy, env = load_baseline(name, env_id, seed=0)
        results = []
        for split, n in QUICK_TOOLS.items():
            tools = tool_split(split, n=30 if split == "ood" else None, seed=0)  # the benchmark's
            results += evaluate(policy, env, tools[:n], seed=0, episodes_per_tool=1)
        out[f"{name} {env_id}"] = {
            "successes": sum(r.success for r in results),
            "episodes": len(results),
            "mean_return": round(sum(r.episode_return for r in results) / len(results), 6),
        }
    return out


def compare_quick(got: dict[str, dict[str, Any]]) -> list[str]:
    """How ``got`` (:func:`quick_check`) differs from the manifest's reference (empty: the
    same successes and episodes, and mean returns within 1e-3 of the reference's size: a
    network's last digits differ between CPUs, and contact physics carries them on)."""
    reference = manifest().get("quick")
    if reference is None:
        raise BaselineError("the manifest has no quick-check reference")
    problems = []
    for key, ref in reference.items():
        mine = got.get(key)
        if mine is None:
            problems.append(f"{key}: not evaluated")
        elif (mine["successes"], mine["episodes"]) != (ref["successes"], ref["episodes"]) or abs(
            mine["mean_return"] - ref["mean_return"]
        ) > 1e-3 * max(1.0, abs(ref["mean_return"])):
            problems.append(f"{key}: {mine} where the shipped run gave {ref}")
    return problems
