"""The benchmark's jobs: one policy on one list of tools, or one training run, anywhere.

An evaluation job names a policy by a :class:`~policies.registry.PolicySpec`, a tool list and
seeds; :func:`run_evaluation` rebuilds the policy and its env where the job runs (this
process, a local worker, a Ray worker) and evaluates it exactly as
:func:`policies.benchmark.evaluation.evaluate` would here: a job is one policy on one whole
split, so a policy that carries state across episodes (the random policy's generator) sees the
same episodes in the same order wherever it runs.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hand_env.tools import from_dict
from hand_env.tools.base import ToolSpec
from policies.benchmark.evaluation import EpisodeResult, command_offsets, evaluate
from policies.registry import PolicySpec, build_policy
from policies.rl.training import RunConfig, train

__all__ = [
    "EvaluationJob",
    "evaluation_part",
    "no_setup",
    "run_evaluation",
    "run_timed_evaluation",
    "train_run",
    "with_plan_times",
]


def with_plan_times(results: list[EpisodeResult], seconds: np.ndarray) -> list[EpisodeResult]:
    """Each episode's plan time set to its tool's planning time (episodes in tool order)."""
    per_tool = len(results) // len(seconds)
    return [
        dataclasses.replace(r, seconds_per_plan=float(seconds[i // per_tool]))
        for i, r in enumerate(results)
    ]


@dataclass(frozen=True)
class EvaluationJob:
    """One policy on one list of tools. ``key`` names the job for the caller; ``first_tool``
    is the index of the first tool in its split and ``offsets`` what the split's tools before
    it command (see :func:`~policies.benchmark.evaluation.evaluate`: a split evaluated in
    several jobs gets the episodes it gets in one; :func:`evaluation_part` makes such a job)."""

    key: tuple[str, ...]
    spec: PolicySpec
    tools: tuple[dict[str, Any], ...]  # ToolSpec.to_dict() of each tool
    seed: int
    episodes_per_tool: int
    first_tool: int = 0
    offsets: tuple[tuple[str, int], ...] | None = None
    """``command_offsets`` of the split's tools before ``tools`` (as sorted pairs; needed
    with a ``first_tool`` above 0)."""

    def __post_init__(self) -> None:
        if self.first_tool < 0:
            raise ValueError(f"EvaluationJob.first_tool = {self.first_tool}: expected >= 0")
        if self.first_tool and self.spec.kind == "stored_plans":
            raise ValueError(
                "EvaluationJob(first_tool > 0) with stored plans: they replay a whole split's "
                "knowledge base from its first tool"
            )


def evaluation_part(
    key: tuple[str, ...],
    spec: PolicySpec,
    split_tools: Sequence[ToolSpec],
    first: int,
    stop: int,
    seed: int,
    episodes_per_tool: int,
) -> EvaluationJob:
    """The job of ``split_tools[first:stop]``, with the seeds and commands of that part of
    the whole split's evaluation."""
    offsets = tuple(sorted(command_offsets(split_tools[:first]).items()))
    return EvaluationJob(
        key,
        spec,
        tuple(t.to_dict() for t in split_tools[first:stop]),
        seed,
        episodes_per_tool,
        first_tool=first,
        offsets=offsets,
    )


def run_evaluation(job: EvaluationJob) -> tuple[tuple[str, ...], list[EpisodeResult]]:
    """Rebuild the job's policy and evaluate it on the job's tools; plan times are the
    planner's per tool (the knowledge base's for stored plans)."""
    policy, env = build_policy(job.spec, job.episodes_per_tool)
    tools = [from_dict(t) for t in job.tools]
    results = evaluate(
        policy,
        env,
        tools,
        seed=job.seed,
        episodes_per_tool=job.episodes_per_tool,
        first_tool=job.first_tool,
        offsets=None if job.offsets is None else dict(job.offsets),
    )
    per_episode = getattr(policy, "episode_plan_seconds", None)
    if per_episode is not None:  # the live planner; later episodes may reuse a plan
        results = [
            dataclasses.replace(r, seconds_per_plan=float(t))
            for r, t in zip(results, per_episode, strict=True)
        ]
    elif job.spec.kind == "stored_plans":
        from policies.planner.knowledge_base import GraspDataset

        results = with_plan_times(results, GraspDataset.load(job.spec.dataset)["seconds"])
    return job.key, results


def run_timed_evaluation(
    job: EvaluationJob,
) -> tuple[tuple[str, ...], list[EpisodeResult], float]:
    """:func:`run_evaluation`, and the seconds it took where it ran (for the estimate of
    what is left)."""
    start = time.perf_counter()
    key, results = run_evaluation(job)
    return key, results, time.perf_counter() - start


def no_setup() -> None:
    """The workers' initializer for evaluation and training jobs: each job builds what it
    needs."""


def train_run(config: RunConfig) -> tuple[str, dict[str, Any]]:
    """One training run as a job: (its folder, its summary)."""
    return config.out, train(config)
