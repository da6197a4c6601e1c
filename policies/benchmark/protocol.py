"""The benchmark's protocol for any policy: ``toolgrasp-eval`` and :func:`evaluate_protocol`.

The protocol is the main job's: the test split's 60 tools (seeded by ``seed``), the ood split's
30 and the paper's 5; ``episodes_per_tool`` presentations of each (3, in the hand and on the
table), presentation ``j`` of tool ``i`` on seed ``seed + i * k + j``, each tool's commands
balanced over its use conditions. A policy is a name the registry builds (``random``,
``scripted``, ``planner``; ``bpnn``, ``bpnn+ppo`` and ``ppo`` are the shipped baselines of
seed 0, or ``bpnn`` with ``--bpnn`` a checkpoint of yours), an SB3 model ``.zip`` of any algorithm
(a residual run's, found by the run's ``config.json``, acts on the network it was trained on),
or ``module:factory``, a callable that takes the env and returns an object with SB3's
``predict``. The result is one row of ``benchmark.json``'s schema and the leaderboard's line.

    toolgrasp-eval --env ToolGrasp-v0 --policy runs/sac/best_model.zip --json row.json
    toolgrasp-eval --env ToolGrasp-v0 --policy mypackage.agents:make_policy --splits test
"""

from __future__ import annotations

import argparse
import importlib
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from hand_env.registration import ENV_IDS, id_keywords
from hand_env.tools import tool_split
from policies.base import Policy
from policies.benchmark.evaluation import condition_summary, evaluate, summarise
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance
from policies.benchmark.reporting import headline_cell
from policies.registry import PolicyError, PolicySpec, build_policy, load_sb3
from policies.shipped import BASELINE_NAMES, load_baseline

__all__ = ["Protocol", "evaluate_protocol", "load_policy", "main"]


@dataclass(frozen=True)
class Protocol:
    """Which tools and presentations a policy is evaluated on (the main job's by default)."""

    env_id: str = "ToolGrasp-v0"
    splits: tuple[str, ...] = ("test", "ood", "paper")
    episodes_per_tool: int | None = None  # None: 3
    seed: int = 0
    split_sizes: tuple[tuple[str, int | None], ...] = (("test", None), ("ood", 30), ("paper", None))

    def __post_init__(self) -> None:
        if self.env_id not in ENV_IDS:
            raise ValueError(f"env_id = {self.env_id!r}: expected one of {list(ENV_IDS)}")
        sizes = dict(self.split_sizes)
        unknown = [s for s in self.splits if s not in sizes]
        if unknown:
            raise ValueError(f"splits {unknown}: expected any of {list(sizes)}")

    @property
    def task(self) -> str:
        return ENV_IDS[self.env_id].get("task", "use")

    @property
    def presentations(self) -> int:
        return 3 if self.episodes_per_tool is None else self.episodes_per_tool


def _training_run(model: Path) -> dict[str, Any] | None:
    """The configuration of the training run a model ``.zip`` comes from: the run's
    ``config.json`` beside it (``best_model.zip``, ``model.zip``) or above its folder
    (``eval/models/<steps>.zip``, ``checkpoints/latest.zip``); None for a model of no run."""
    from policies.rl.training import saved_run_config

    for folder in (model.parent, model.parent.parent, model.parent.parent.parent):
        saved = saved_run_config(folder)
        if saved is not None:
            return saved
    return None


def _residual_run(
    path: Path, run: dict[str, Any], protocol: Protocol, bpnn: str, head: str
) -> tuple[Any, gym.Env]:
    """A residual run's agent on the network it was trained on (``--bpnn``, ``--head``: on
    another), at the run's scale."""
    if run.get("task", "use") != protocol.task:
        raise PolicyError(
            f"{path} is a residual run's agent on the {run.get('task')!r} task; "
            f"{protocol.env_id} runs the {protocol.task!r} task"
        )
    spec = PolicySpec(
        "bpnn+ppo",
        bpnn=bpnn or str(run.get("bpnn") or ""),
        head=head or str(run.get("head") or ""),
        agent=str(path),
        residual_scale=float(run["residual_scale"]),
        task=protocol.task,
        env_kwargs=id_keywords(protocol.env_id),
    )
    try:
        return build_policy(spec)
    except ValueError as err:
        raise PolicyError(f"--policy {path} (a residual run's agent): {err}") from None


def load_policy(
    ref: str, protocol: Protocol, bpnn: str = "", head: str = ""
) -> tuple[Any, gym.Env]:
    """The policy ``ref`` names and the env it acts in (see the module docstring)."""
    task = protocol.task
    if ref.endswith(".zip"):
        path = Path(ref)
        if not path.is_file():
            raise PolicyError(f"--policy {ref}: no such file (an SB3 model .zip)")
        run = _training_run(path)
        if run is not None and run.get("mode") == "residual":
            return _residual_run(path, run, protocol, bpnn, head)
        agent = load_sb3(str(path))
        shape = agent.action_space.shape
        fingertip = shape is not None and shape[-1] == (21 if task == "table" else 15)
        env = gym.make(protocol.env_id, action_mode="fingertip" if fingertip else "joint")
        if agent.observation_space.shape != env.observation_space.shape:
            raise PolicyError(
                f"{ref} observes {agent.observation_space.shape}; {protocol.env_id} gives "
                f"{env.observation_space.shape}"
            )
        return agent, env
    if ":" in ref:
        module_name, _, factory_name = ref.partition(":")
        try:
            factory = getattr(importlib.import_module(module_name), factory_name)
        except (ImportError, AttributeError) as err:
            raise PolicyError(f"--policy {ref}: {err}") from None
        env = gym.make(protocol.env_id)
        policy = factory(env)
        if not callable(getattr(policy, "predict", None)):
            raise PolicyError(f"--policy {ref}: {factory_name}(env) has no predict method")
        return policy, env
    if ref in BASELINE_NAMES and not bpnn:  # the shipped baseline (seed 0)
        return load_baseline(ref, protocol.env_id, seed=0)
    env_kwargs = id_keywords(protocol.env_id)
    try:
        return build_policy(PolicySpec(ref, bpnn=bpnn, head=head, task=task, env_kwargs=env_kwargs))
    except ValueError as err:  # PolicyError, or an unknown kind
        raise PolicyError(f"--policy {ref}: {err}") from None


def evaluate_protocol(
    policy: Policy, env: gym.Env, protocol: Protocol, name: str
) -> dict[str, Any]:
    """``policy`` on every split of ``protocol``: its row of ``benchmark.json``'s schema
    (``policies`` per split and tool kind, ``conditions`` per split and use condition)."""
    sizes = dict(protocol.split_sizes)
    per_kind: dict[str, Any] = {}
    conditions: dict[str, Any] = {}
    for split in protocol.splits:
        seed = protocol.seed if split == "test" else 0
        tools = tool_split(split, n=sizes[split], seed=seed)
        results = evaluate(policy, env, tools, protocol.seed, protocol.presentations)
        per_kind[split] = {k: v.as_dict() for k, v in summarise(results).items()}
        conditions[split] = condition_summary(results)
    return {"policies": {name: per_kind}, "conditions": {name: conditions}}


def leaderboard_line(row: dict[str, Any], name: str, split: str = "test") -> str:
    """The leaderboard's line of ``name`` on ``split``: the mean over use conditions, its
    interval and the pooled rate."""
    pooled = row["policies"][name][split]["all"]["success_rate"]
    return (
        f"| {name} | {headline_cell(row['conditions'][name][split])} | {100 * pooled:.0f}% pooled |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="ToolGrasp-v0", choices=list(ENV_IDS))
    parser.add_argument("--policy", help="a name, an SB3 .zip or module:factory")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="evaluate the shipped baselines on a few tools and compare with the shipped "
        "reference: the way to know an install works",
    )
    parser.add_argument("--name", help="the row's name (default: --policy)")
    parser.add_argument("--bpnn", default="", help="BPNN checkpoint (--policy bpnn)")
    parser.add_argument("--head", default="", help="the BPNN's wrist head (the table)")
    parser.add_argument("--splits", nargs="+", default=["test", "ood", "paper"])
    parser.add_argument("--episodes-per-tool", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="write the row (and provenance) here")
    args = parser.parse_args(argv)
    import hand_env  # noqa: F401  (registers the ids)

    if args.quick:
        return _quick()
    if args.policy is None:
        parser.error("--policy is required (or --quick)")
    try:
        protocol = Protocol(args.env, tuple(args.splits), args.episodes_per_tool, args.seed)
        policy, env = load_policy(args.policy, protocol, args.bpnn, args.head)
    except (ValueError, PolicyError) as err:
        parser.error(str(err))
    name = args.name or args.policy
    row = evaluate_protocol(policy, env, protocol, name)
    for split in protocol.splits:
        print(f"{args.env} {split}: {leaderboard_line(row, name, split)}")
    if args.json is not None:
        record = provenance(seeds={"seed": args.seed, "evaluation": "seed + i * k + j"})
        write_json(args.json, {"envs": {args.env: row}, "provenance": record})
        print(f"wrote {args.json}")
    return 0


def _quick() -> int:
    from policies import shipped

    got = shipped.quick_check()
    for key, value in got.items():
        print(
            f"{key}: {value['successes']}/{value['episodes']}, mean return {value['mean_return']}"
        )
    problems = shipped.compare_quick(got)
    if problems:
        print("the install differs from the shipped run:\n  " + "\n  ".join(problems))
        return 1
    print("the install reproduces the shipped baselines' quick check")
    return 0


if __name__ == "__main__":
    sys.exit(main())
