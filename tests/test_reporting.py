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
