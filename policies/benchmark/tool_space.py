"""Every policy on every tool the API accepts: episodes over the tool space, and what raised.

:mod:`hand_env.tools.space` lists the tool space (each class's bound corners, uniform draws);
:func:`sweep` runs one benchmark-protocol episode of a policy per tool
(:func:`~policies.benchmark.evaluation.evaluate`, the tool's first use condition in its seeded
order) and records each exception instead of stopping, so that one run finds every tool a policy
cannot act on. The property tests and ``scripts/dev/policy_sweep.py`` use it.
"""

from __future__ import annotations

import traceback
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hand_env import PhysicsWarning
from hand_env.tools import KINDS
from hand_env.tools.base import ToolSpec
from hand_env.tools.space import bound_corners, sample_tool
from policies.base import Policy
from policies.benchmark.evaluation import EpisodeResult, evaluate
from policies.planner.grasp_planner import TeacherConfig
from policies.planner.table_planner import TablePlannerConfig

__all__ = [
    "SHORT_TABLE_SEARCH",
    "SHORT_SEARCH",
    "PolicyCrash",
    "SweepResult",
    "shorten_search",
    "space_tools",
    "sweep",
]

SHORT_SEARCH = TeacherConfig(
    population=2,
    elites=1,
    iterations=1,
    command_population=2,
    command_iterations=1,
    search_seeds=1,
    validation_seeds=0,
)
"""The in-hand planner's code with the smallest search: two candidates, one presentation."""
SHORT_TABLE_SEARCH = TablePlannerConfig(
    population=1, elites=1, iterations=1, search_seeds=1, validation_seeds=0
)
"""The table planner's smallest search (its coarse pass over yaws still runs)."""


@dataclass(frozen=True)
class PolicyCrash:
    """An episode that raised: the tool, the episode's seed, the exception and where."""

    tool: ToolSpec
    seed: int
    error: str  # the exception's type and message
    where: str  # the innermost frames, innermost first

    def __str__(self) -> str:
        return f"{self.tool!r} (seed {self.seed}): {self.error} at {self.where}"


@dataclass(frozen=True)
class SweepResult:
    """What one policy did over a list of tools: the episodes that ran, the ones that raised,
    and the physics warnings (each truncated its episode, which still counts as run)."""

    results: tuple[EpisodeResult, ...]
    crashes: tuple[PolicyCrash, ...]
    physics_warnings: tuple[str, ...] = ()

    @property
    def episodes(self) -> int:
        return len(self.results) + len(self.crashes)


def shorten_search(policy: Any) -> None:
    """Give a planner policy built by the registry (``planner``, in any task) the short
    search, so that a sweep over thousands of tools runs the planner's code in minutes."""
    table_planner = getattr(policy, "planner", None)
    if table_planner is not None:
        table_planner.config = SHORT_TABLE_SEARCH
        table_planner.teacher.config = SHORT_SEARCH
    else:  # the in-hand planner, behind its servo
        policy.teacher.config = SHORT_SEARCH


def space_tools(
    kinds: Iterable[str] = tuple(KINDS),
    corners: bool = True,
    draws: int = 0,
    seed: int = 0,
    corner_stride: int = 1,
) -> list[ToolSpec]:
    """Tools of the tool space, kind by kind (``KINDS`` names): every ``corner_stride``-th
    corner of each class's bounds (with ``corners``), then ``draws`` uniform draws per class
    (seeded by ``seed`` and the kind)."""
    if corner_stride < 1 or draws < 0:
        raise ValueError(
            f"corner_stride = {corner_stride}, draws = {draws}: expected >= 1 and >= 0"
        )
    tools: list[ToolSpec] = []
    for index, kind in enumerate(kinds):
        if kind not in KINDS:
            raise ValueError(f"tool kind {kind!r}: expected one of {tuple(KINDS)}")
        cls = KINDS[kind]
        if corners:
            tools.extend(list(bound_corners(cls))[::corner_stride])
        rng = np.random.default_rng([seed, index])
        tools.extend(sample_tool(cls, rng) for _ in range(draws))
    return tools


def sweep(policy: Policy, env: gym.Env, tools: Sequence[ToolSpec], seed: int = 0) -> SweepResult:
    """One episode of ``policy`` in ``env`` per tool (tool i on seed ``seed + i``), each
    exception recorded as a :class:`PolicyCrash` and each :class:`~hand_env.PhysicsWarning`
    kept, and the sweep carried on."""
    results: list[EpisodeResult] = []
    crashes: list[PolicyCrash] = []
    physics: list[str] = []
    for i, tool in enumerate(tools):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PhysicsWarning)
            try:
                results.extend(evaluate(policy, env, [tool], seed=seed + i))
            except Exception as err:  # the sweep's job: every failure, named, not the first
                frames = traceback.extract_tb(err.__traceback__)[-3:][::-1]
                where = " <- ".join(
                    f"{f.name} ({Path(f.filename).name}:{f.lineno})" for f in frames
                )
                crashes.append(PolicyCrash(tool, seed + i, f"{type(err).__name__}: {err}", where))
        physics.extend(str(w.message) for w in caught if issubclass(w.category, PhysicsWarning))
    return SweepResult(tuple(results), tuple(crashes), tuple(physics))
