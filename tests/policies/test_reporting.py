"""The benchmark's tables, rendered from a benchmark.json dict."""

from __future__ import annotations

import numpy as np
import pytest

from policies.benchmark.evaluation import (
    EpisodeResult,
    mean_over_groups,
    mean_over_groups_interval,
    mean_rate_interval,
    summarise,
    wilson_interval,
)
from policies.benchmark.reporting import render


def episode(condition: str, success: bool) -> EpisodeResult:
    return EpisodeResult(
        tool_kind="gun",
        success=success,
        episode_return=1.0,
        steps=90,
        dropped=False,
        seconds_per_plan=0.0,
        use_condition=condition,
    )


def test_the_condition_table_orders_the_conditions_and_heads_with_their_mean() -> None:
    results = [episode("hold", True)] * 3 + [episode("trigger carry", False)]
    results += [episode("clamp shut", True), episode("clamp shut", False)]
    groups = summarise(results, by="use_condition")
    report = {
        "conditions": {
            "planner": {
                "test": {
                    "mean_over_conditions": mean_over_groups(groups),
                    "groups": {k: v.as_dict() for k, v in groups.items()},
                }
            }
        }
    }
    lines = render(report, "use-test").splitlines()
    # the conditions in the use task's order, not alphabetical; only those with episodes
    assert lines[0] == (
        "| policy | mean over conditions | pooled | clamp shut | trigger carry | hold |"
    )
    # (100 + 0 + 50) / 3 = 50 % over conditions; 4 of 6 episodes pooled
    assert lines[2].startswith("| planner | **50.0%** | 67% (")
    assert lines[2].endswith("| 50% (2) | 0% (1) | 100% (3) |")
    # with the headline's interval, where the run reported one
    entry = report["conditions"]["planner"]["test"]
    entry["mean_over_conditions_ci95"] = list(mean_over_groups_interval(groups))
    lo, hi = entry["mean_over_conditions_ci95"]
    line = render(report, "use-test").splitlines()[2]
    assert line.startswith(f"| planner | **50.0%** ({100 * lo:.0f}-{100 * hi:.0f}) | 67% (")


def counts(per_group: list[tuple[int, int]]) -> list[EpisodeResult]:
    """(successes, episodes) per group, as episodes of conditions named g0, g1, ..."""
    out = []
    for g, (wins, n) in enumerate(per_group):
        out += [episode(f"g{g}", True)] * wins + [episode(f"g{g}", False)] * (n - wins)
    return out


def test_the_headline_interval_of_one_condition_is_its_wilson_interval() -> None:
    groups = summarise(counts([(5, 7)]), by="use_condition")
    assert mean_over_groups_interval(groups) == pytest.approx(wilson_interval(5, 7))


def test_the_headline_interval_mirrors_narrows_with_episodes_and_holds_the_mean() -> None:
    few = summarise(counts([(7, 7), (3, 7), (0, 10)]), by="use_condition")
    lo, hi = mean_over_groups_interval(few)
    assert lo < mean_over_groups(few) < hi
    # successes and failures swapped: the interval of 1 - the mean
    mirrored = summarise(counts([(0, 7), (4, 7), (10, 10)]), by="use_condition")
    assert mean_over_groups_interval(mirrored) == pytest.approx((1 - hi, 1 - lo))
    # the same rates on four times the episodes: narrower, still about the mean
    many = summarise(counts([(28, 28), (12, 28), (0, 40)]), by="use_condition")
    lo4, hi4 = mean_over_groups_interval(many)
    assert lo < lo4 < mean_over_groups(many) < hi4 < hi
    assert mean_over_groups_interval({}) == (0.0, 0.0)
    with pytest.raises(ValueError, match="2 success counts for 3 episode counts"):
        mean_rate_interval([1, 2], [3, 4, 5])


def test_the_headline_interval_covers_the_true_mean_about_as_often_as_it_says() -> None:
    # the test split's episodes per condition, at rates like the planner's: seeded draws
    episodes = np.array([7, 7, 7, 7, 7, 7, 10, 11, 21, 21, 75])
    rates = np.array([0.71, 1.0, 0.86, 1.0, 0.57, 0.86, 1.0, 0.64, 1.0, 1.0, 0.99])
    rng = np.random.default_rng(0)
    runs, covered = 400, 0
    for _ in range(runs):
        wins = rng.binomial(episodes, rates)
        groups = summarise(counts(list(zip(wins, episodes, strict=True))), by="use_condition")
        lo, hi = mean_over_groups_interval(groups)
        covered += lo <= rates.mean() <= hi
    assert 0.88 <= covered / runs <= 0.99


def test_a_file_of_several_envs_renders_each_envs_tables_by_its_id() -> None:
    in_hand = summarise([episode("hold", True)] * 2, by="use_condition")
    table = summarise([episode("hold", True), episode("hold", False)], by="use_condition")

    def part(groups: dict) -> dict:
        entry = {"mean_over_conditions": mean_over_groups(groups)}
        entry["groups"] = {k: v.as_dict() for k, v in groups.items()}
        return {"conditions": {"planner": {"test": entry}}}

    report = {"envs": {"ToolGrasp-v0": part(in_hand), "ToolGraspTable-v0": part(table)}}
    assert "**100.0%**" in render(report, "ToolGrasp-v0:use-test")
    assert "**50.0%**" in render(report, "ToolGraspTable-v0:use-test")
    for which, expected in (
        ("use-test", "expected one of the file's envs"),  # no id: which env is ambiguous
        ("ToolGraspHold-v0:use-test", "ToolGrasp-v0, ToolGraspTable-v0"),
    ):
        try:
            render(report, which)
        except KeyError as err:
            assert expected in str(err)
        else:
            raise AssertionError(f"{which} rendered from a file without that env")
    try:
        render(part(in_hand), "ToolGrasp-v0:use-test")  # a one-env file takes no id
    except KeyError as err:
        assert "holds one env" in str(err)
    else:
        raise AssertionError("an env id was accepted for a one-env file")


def test_the_seed_table_rows_each_learned_policy_and_only_agents_keep_a_model() -> None:
    from policies.benchmark.reporting import seed_spread

    bpnn = seed_spread([0, 1, 2], [0.9, 0.8, 1.0])
    agent = seed_spread([0, 1, 2], [0.5, 0.25, 0.75]) | {"kept_steps": [0, 500, 1000]}
    rows = render({"seeds": {"bpnn": {"test": bpnn}, "ppo": {"test": agent}}}, "seeds")
    lines = rows.splitlines()
    assert lines[0].endswith("| model kept at (steps) |")
    bpnn_row = next(line for line in lines if line.startswith("| bpnn |"))
    assert "90.0%" in bpnn_row and "80.0-100.0" in bpnn_row and bpnn_row.endswith("| - |")
    assert next(line for line in lines if line.startswith("| ppo |")).endswith("0, 500, 1000 |")
    # a file written before the BPNN had seeds names the table rl_seeds: the same rows
    assert render({"rl_seeds": {"ppo": {"test": agent}}}, "seeds") == "\n".join(
        line for line in lines if not line.startswith("| bpnn |")
    )
