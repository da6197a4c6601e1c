"""What a benchmark run is: its configuration, its envs, and what its training stages made."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hand_env.registration import ENV_ID, HOLD_ENV_ID, TABLE_V1_ENV_ID
from policies.rl.training import ALGOS, RunConfig

__all__ = [
    "FIXED_POLICIES",
    "BenchmarkConfig",
    "BenchmarkError",
    "EnvPlan",
    "Trained",
    "agent_names",
    "env_plans",
]

FIXED_POLICIES = ("random", "scripted", "planner", "bpnn")
"""The policies every env evaluates before its RL agents, in the order they are reported."""


def agent_names(algo: str) -> tuple[str, str]:
    """The benchmark's names of an algorithm's two agents: its residual on the BPNN
    (``bpnn+ppo``) and the same algorithm from scratch (``ppo``)."""
    return f"bpnn+{algo}", algo


class BenchmarkError(RuntimeError):
    """A stage that cannot go on (a saved file of another run, a wrist head with no plan)."""


@dataclass(frozen=True)
class BenchmarkConfig:
    """One benchmark run (``scripts/benchmark.py`` documents each as a flag)."""

    out: Path
    data: Path
    task: str = "use"
    with_table: bool = True
    steps: int = 20_000
    seeds: tuple[int, ...] = (0, 1, 2)
    seed: int = 0
    train_tools: int | None = None
    test_tools: int | None = None
    ood_tools: int | None = 30
    head_tools: int = 40
    episodes_per_tool: int = 3
    table_episodes_per_tool: int = 3
    use_saved: bool = False
    workers: int = 1
    json_path: Path | None = None
    algos: tuple[str, ...] = ("ppo",)

    def __post_init__(self) -> None:
        algos = self.algos
        if (
            not isinstance(algos, tuple)
            or not algos
            or len(set(algos)) != len(algos)
            or not set(algos) <= set(ALGOS)
        ):
            raise BenchmarkError(
                f"BenchmarkConfig.algos = {algos!r}: expected a tuple of distinct names "
                f"among {ALGOS}"
            )

    @property
    def split_sizes(self) -> dict[str, int | None]:
        """The evaluated splits and how many tools of each (None: all)."""
        return {"test": self.test_tools, "ood": self.ood_tools, "paper": None}


@dataclass(frozen=True)
class EnvPlan:
    """One env of the run: its id, task, its RL agents (each name's ``RunConfig.mode`` and
    ``RunConfig.algo``), where its files go, how many presentations of each tool it is
    evaluated on, and how many evaluations each agent's learning curve has (20 episodes each,
    on training tools: ``RunConfig.eval_tools``)."""

    env_id: str
    task: str
    agents: dict[str, tuple[str, str]]  # RL policy -> (RunConfig.mode, RunConfig.algo)
    runs_dir: Path
    episodes_per_tool: int
    plot_prefix: str
    curve_points: int

    @property
    def policies(self) -> tuple[str, ...]:
        """Every policy the env evaluates, in the order they are reported."""
        return (*FIXED_POLICIES, *self.agents)

    @property
    def seeded(self) -> tuple[str, ...]:
        """The learned policies: trained with every seed, evaluated once per seed."""
        return ("bpnn", *self.agents)

    @property
    def residuals(self) -> tuple[str, ...]:
        """The agents that act on the BPNN (at their run's residual scale)."""
        return tuple(name for name, (mode, _) in self.agents.items() if mode == "residual")


@dataclass
class Trained:
    """What the training stages made: the knowledge bases, the networks, the head, the
    agents' runs and the residuals' scales."""

    dataset_paths: dict[str, Path]
    checkpoints: dict[int, Path]
    head_path: Path
    head_summary: dict[str, Any] = field(default_factory=dict)
    runs: dict[tuple[str, str, int], RunConfig] = field(default_factory=dict)
    residual_scale: dict[tuple[str, str, int], float] = field(default_factory=dict)
    """(env id, residual agent, seed) -> the scale its run trained at."""


def _agents(algos: tuple[str, ...], scratch_mode: str) -> dict[str, tuple[str, str]]:
    """Each algorithm's residual and its agent from scratch (in ``scratch_mode``)."""
    agents = {}
    for algo in algos:
        residual, scratch = agent_names(algo)
        agents[residual] = ("residual", algo)
        agents[scratch] = (scratch_mode, algo)
    return agents


def env_plans(config: BenchmarkConfig) -> list[EnvPlan]:
    """The envs of the run: the in-hand task's, and the table's with ``with_table``."""
    envs = [
        EnvPlan(
            ENV_ID if config.task == "use" else HOLD_ENV_ID,
            config.task,
            _agents(config.algos, "fingertip"),
            config.out / "runs",
            config.episodes_per_tool,
            "",
            curve_points=8,
        )
    ]
    if config.with_table:
        envs.append(
            EnvPlan(
                TABLE_V1_ENV_ID,
                "table",
                _agents(config.algos, "joint"),
                config.out / "runs" / "table",
                config.table_episodes_per_tool,
                "table_",
                # a table episode is twice as long: at 8 points the curve's 20-episode
                # evaluations would cost more steps than the training itself
                curve_points=4,
            )
        )
    return envs
