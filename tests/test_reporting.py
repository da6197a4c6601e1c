"""The benchmark's tables, rendered from a benchmark.json dict."""

from __future__ import annotations

from policies.evaluation import EpisodeResult, mean_over_groups, summarise
from policies.reporting import render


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
