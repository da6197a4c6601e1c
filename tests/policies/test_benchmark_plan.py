"""What a benchmark run trains and evaluates follows from its config: each algorithm's two
agents in every env, named by the algorithm."""

from __future__ import annotations

from pathlib import Path

import pytest

from policies.benchmark.plan import BenchmarkConfig, BenchmarkError, env_plans
from policies.benchmark.reporting import headline_table


def test_the_default_run_trains_ppo_as_a_residual_and_from_scratch_in_both_envs() -> None:
    use, table = env_plans(BenchmarkConfig(out=Path("out"), data=Path("data")))
    assert (use.env_id, table.env_id) == ("ToolGrasp-v0", "ToolGraspTable-v1")
    assert use.agents == {"bpnn+ppo": ("residual", "ppo"), "ppo": ("fingertip", "ppo")}
    assert table.agents == {"bpnn+ppo": ("residual", "ppo"), "ppo": ("joint", "ppo")}
    assert use.policies == ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo")
    assert use.seeded == ("bpnn", "bpnn+ppo", "ppo") and use.residuals == ("bpnn+ppo",)


def test_each_algorithm_adds_its_residual_and_its_agent_from_scratch_under_its_name() -> None:
    config = BenchmarkConfig(out=Path("out"), data=Path("data"), algos=("ppo", "sac"))
    use, table = env_plans(config)
    assert use.policies[4:] == ("bpnn+ppo", "ppo", "bpnn+sac", "sac")
    assert use.agents["bpnn+sac"] == ("residual", "sac")
    assert use.agents["sac"] == ("fingertip", "sac") and table.agents["sac"] == ("joint", "sac")
    assert use.residuals == ("bpnn+ppo", "bpnn+sac")
    assert set(use.seeded) == {"bpnn", "bpnn+ppo", "ppo", "bpnn+sac", "sac"}


@pytest.mark.parametrize("algos", [(), ("td3",), ("ppo", "ppo"), ["ppo"]])
def test_a_run_refuses_algorithms_it_cannot_train(algos: object) -> None:
    with pytest.raises(BenchmarkError, match=r"BenchmarkConfig.algos = .*expected a tuple"):
        BenchmarkConfig(out=Path("out"), data=Path("data"), algos=algos)  # type: ignore[arg-type]


def test_the_headline_labels_every_agents_budget_and_no_baselines() -> None:
    def entry(rate: float) -> dict[str, object]:
        return {"all": {"success_rate": rate, "ci95": [rate, rate], "episodes": 4}}

    names = ("random", "planner", "bpnn", "bpnn+sac", "sac")
    part = {
        "policies": {name: {"test": entry(0.5)} for name in names},
        "conditions": {},
        "seeds": {name: {"test": {"seeds": [0, 1]}} for name in ("bpnn", "bpnn+sac", "sac")},
    }
    lines = headline_table({"envs": {"ToolGrasp-v0": part}, "steps": 20_000}).splitlines()
    budget = {line.split(" | ")[0].strip("| "): line.split(" | ")[-1] for line in lines[2:]}
    assert budget["random"] == "none |" and budget["planner"] == "none |"
    assert budget["bpnn"] == "the knowledge base, 2 seeds |"
    assert budget["bpnn+sac"] == budget["sac"] == "20k steps (smoke), 2 seeds |"
