"""Run a policy on ToolGrasp episodes and summarise success per tool kind.

A policy is anything with an SB3-style ``predict(observation, state, episode_start, deterministic)
-> (action, state)`` (:class:`policies.base.Policy`; its ``reset``, where it has one, is called
before each episode). Success is the env's ``info["is_success"]`` at the episode's last step.
Confidence intervals are Wilson score intervals (95 %), which stay inside [0, 1] and behave at 0 %
and 100 %. The use task's headline, the mean of the conditions' rates, gets the MOVER interval built
from the conditions' Wilson intervals (:func:`mean_over_groups_interval`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from hand_env.tasks import commanded_states
from hand_env.tools.base import ToolSpec
from policies.base import Policy

__all__ = [
    "EpisodeResult",
    "condition_summary",
    "command_offsets",
    "KindSummary",
    "evaluate",
    "mean_over_groups",
    "mean_over_groups_interval",
    "mean_rate_interval",
    "summarise",
    "wilson_interval",
]


@dataclass(frozen=True)
class EpisodeResult:
    tool_kind: str
    success: bool
    episode_return: float
    steps: int
    dropped: bool
    seconds_per_plan: float  # wall time of the episode's first predict() call (s)
    use_condition: str = "hold"  # the use task's condition (info["use_condition"])
    rest_pose: str = ""  # the table task's (info["rest_pose"]); "" in the hand


@dataclass(frozen=True)
class KindSummary:
    episodes: int
    successes: int
    success_rate: float
    ci95: tuple[float, float]
    mean_return: float
    seconds_per_plan: float
    extra: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "episodes": self.episodes,
            "successes": self.successes,
            "success_rate": self.success_rate,
            "ci95": list(self.ci95),
            "mean_return": self.mean_return,
            "seconds_per_plan": self.seconds_per_plan,
        }


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate (0, 0 for n = 0)."""
    if n == 0:
        return (0.0, 0.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def command_offsets(tools: Sequence[ToolSpec]) -> dict[str, int]:
    """How many of ``tools`` have each kind of command (``commanded_states``): what
    :func:`evaluate` needs of the tools of a split before the part it evaluates."""
    counts: dict[str, int] = {}
    for tool in tools:
        kind = commanded_states(tool)
        counts[kind] = counts.get(kind, 0) + 1
    return counts


def evaluate(
    policy: Policy,
    env: gym.Env,
    tools: Sequence[ToolSpec],
    seed: int = 0,
    episodes_per_tool: int = 1,
    first_tool: int = 0,
    offsets: Mapping[str, int] | None = None,
) -> list[EpisodeResult]:
    """One (or more) seeded episode per tool, the policy reset before each and told on its
    first step (``episode_start``, SB3's convention); episode k of tool i uses seed
    ``seed + (first_tool + i) * episodes_per_tool + k`` (``first_tool``: the index of
    ``tools[0]`` in its split, and ``offsets`` the :func:`command_offsets` of the split's
    tools before it, so that a split evaluated in parts gets the episodes it gets whole).

    The env's task commands each episode's tool state (``options["target_state"]``) through
    its ``evaluation_commands``: in the use and table tasks the presentations of the tools
    of one kind of command, in split order, fall in runs that hold each use condition once
    (a gun's three presentations: carry, half and full, in a seeded order; one presentation
    of each of three guns in a row: the same), so that each condition is measured on about
    as many episodes as every other of its tool kind."""
    if first_tool and offsets is None:
        raise ValueError(
            f"first_tool = {first_tool} without offsets: pass command_offsets() of the "
            "split's tools before the part"
        )
    task = getattr(env.unwrapped, "task", None)
    reset = getattr(policy, "reset", None)  # an SB3 model has none: it keeps no episode state
    reset = reset if callable(reset) else None
    counts = dict(offsets or {})
    results = []
    for i, tool in enumerate(tools, start=first_tool):
        kind = commanded_states(tool)
        ordinal = counts.get(kind, 0)
        counts[kind] = ordinal + 1
        commands: list[float | None] = (
            task.evaluation_commands(tool, ordinal, episodes_per_tool, seed)
            if task is not None
            else [None] * episodes_per_tool
        )
        for k in range(episodes_per_tool):
            options: dict[str, Any] = {"tool": tool}
            if commands[k] is not None:
                options["target_state"] = commands[k]
            obs, _ = env.reset(seed=seed + i * episodes_per_tool + k, options=options)
            if reset is not None:
                reset()
            total, steps, plan_time = 0.0, 0, 0.0
            while True:
                t0 = time.perf_counter()
                start = np.array([steps == 0])
                action, _ = policy.predict(obs, episode_start=start, deterministic=True)
                if steps == 0:  # the first decision of the episode: the plan
                    plan_time = time.perf_counter() - t0
                obs, reward, terminated, truncated, info = env.step(action)
                total += float(reward)
                steps += 1
                if terminated or truncated:
                    break
            results.append(
                EpisodeResult(
                    tool_kind=tool.topology,
                    success=bool(info["is_success"]),
                    episode_return=total,
                    steps=steps,
                    dropped=bool(terminated),
                    seconds_per_plan=plan_time,
                    use_condition=str(info.get("use_condition", "hold")),
                    rest_pose=str(info.get("rest_pose", "")),
                )
            )
    return results


def summarise(results: Sequence[EpisodeResult], by: str = "tool_kind") -> dict[str, KindSummary]:
    """Per group, and ``all`` (every episode pooled); ``by`` is ``"tool_kind"`` or
    ``"use_condition"``."""
    if by not in ("tool_kind", "use_condition"):
        raise ValueError(f"by = {by!r}: expected 'tool_kind' or 'use_condition'")
    groups: dict[str, list[EpisodeResult]] = {}
    for r in results:
        groups.setdefault(getattr(r, by), []).append(r)
    groups = dict(sorted(groups.items()))
    groups["all"] = list(results)
    out = {}
    for kind, rs in groups.items():
        wins = sum(r.success for r in rs)
        out[kind] = KindSummary(
            episodes=len(rs),
            successes=wins,
            success_rate=wins / max(1, len(rs)),
            ci95=wilson_interval(wins, len(rs)),
            mean_return=float(np.mean([r.episode_return for r in rs])) if rs else 0.0,
            seconds_per_plan=float(np.mean([r.seconds_per_plan for r in rs])) if rs else 0.0,
        )
    return out


def mean_over_groups(summary: dict[str, KindSummary]) -> float:
    """The mean of the groups' success rates (``all`` left out): each use condition counts
    once however many episodes it has."""
    rates = [s.success_rate for name, s in summary.items() if name != "all"]
    return float(np.mean(rates)) if rates else 0.0


def mean_over_groups_interval(summary: dict[str, KindSummary]) -> tuple[float, float]:
    """An approximate 95 % interval for :func:`mean_over_groups` (``all`` left out):
    :func:`mean_rate_interval` of the groups' counts."""
    groups = [s for name, s in summary.items() if name != "all"]
    return mean_rate_interval([s.successes for s in groups], [s.episodes for s in groups])


def mean_rate_interval(successes: Sequence[int], episodes: Sequence[int]) -> tuple[float, float]:
    """An approximate 95 % interval for the mean of K independent success rates (group i:
    ``successes[i]`` of ``episodes[i]``): the MOVER limits (Zou and Donner, "method of
    variance estimates recovery") of their sum, built from each group's Wilson interval
    ``(l_i, u_i)`` about its rate ``p_i``, then divided by K::

        lower = (sum p_i - sqrt(sum (p_i - l_i)^2)) / K
        upper = (sum p_i + sqrt(sum (u_i - p_i)^2)) / K

    Unlike a bootstrap of the episodes, it stays wide where a group's episodes all agree (a
    condition held 7 of 7 times is not known to be held always). Its coverage on a run's
    episode counts is simulated by ``scripts/dev/headline_coverage.py``
    (``docs/notes/measurements.md``). ``(0, 0)`` when there is no group."""
    if len(successes) != len(episodes):
        raise ValueError(
            f"{len(successes)} success counts for {len(episodes)} episode counts: expected one "
            "of each per group"
        )
    if not episodes:
        return (0.0, 0.0)
    rates = np.array([w / max(1, n) for w, n in zip(successes, episodes, strict=True)])
    bounds = np.array(
        [wilson_interval(int(w), int(n)) for w, n in zip(successes, episodes, strict=True)]
    )
    total = float(rates.sum())
    lower = total - math.sqrt(float(np.sum((rates - bounds[:, 0]) ** 2)))
    upper = total + math.sqrt(float(np.sum((bounds[:, 1] - rates) ** 2)))
    return (max(0.0, lower / len(rates)), min(1.0, upper / len(rates)))


def condition_summary(results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """The use-condition entry of ``benchmark.json`` for ``results``: the mean over the
    conditions (the headline), its interval and each condition's summary."""
    groups = summarise(results, by="use_condition")
    return {
        "mean_over_conditions": mean_over_groups(groups),
        "mean_over_conditions_ci95": list(mean_over_groups_interval(groups)),
        "groups": {k: v.as_dict() for k, v in groups.items()},
    }
