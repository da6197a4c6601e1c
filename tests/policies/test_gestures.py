"""The gesture classes and the rule from features to gestures."""

from __future__ import annotations

import pytest

from hand_env.tools import ToolFeatures, ToolType, tool_split
from policies.planner.gestures import GESTURES, OPEN_THRESHOLD, HumanMode, gesture_for


def features(style: ToolType, state: float, r_mm: float) -> ToolFeatures:
    return ToolFeatures(style, state, r_mm / 1000.0)


def test_seventeen_gestures_over_the_six_modes() -> None:
    assert [g.number for g in GESTURES] == list(range(1, 18))
    assert {g.mode for g in GESTURES} == set(HumanMode)
    assert len({g.name for g in GESTURES}) == 17
    for g in GESTURES:
        assert g.contacts and set(g.contacts) <= {"thumb", "index", "middle", "ring", "little"}
    assert "thumb" not in GESTURES[9].contacts  # the hook
    assert "index" not in GESTURES[15].contacts  # the carried gun


@pytest.mark.parametrize(
    ("style", "state", "r_mm", "number"),
    [
        (ToolType.CLAMP, 0.0, 8.0, 3),
        (ToolType.CLAMP, 0.0, 11.0, 5),
        (ToolType.CLAMP, 0.0, 20.0, 1),
        (ToolType.CLAMP, 0.7, 12.0, 4),
        (ToolType.CLAMP, 0.7, 20.0, 2),
        (ToolType.CLAMP, 0.7, 30.0, 2),
        (ToolType.STICK, 0.0, 3.0, 9),
        (ToolType.STICK, 0.0, 5.0, 11),
        (ToolType.STICK, 0.0, 8.0, 8),
        (ToolType.STICK, 0.0, 15.0, 7),
        (ToolType.STICK, 0.0, 20.0, 6),
        (ToolType.STICK, 0.0, 26.0, 12),
        (ToolType.STICK, 0.0, 32.0, 10),
        (ToolType.GUN, 0.0, 22.0, 15),
        (ToolType.GUN, 0.0, 28.0, 13),
        (ToolType.GUN, 1.0, 28.0, 14),
    ],
)
def test_rule(style: ToolType, state: float, r_mm: float, number: int) -> None:
    gesture = gesture_for(features(style, state, r_mm), "hold")
    assert gesture.number == number and gesture.style == style


@pytest.mark.parametrize(
    ("style", "state", "r_mm", "number"),
    [
        (ToolType.GUN, 0.0, 28.0, 16),  # carried
        (ToolType.GUN, 0.0, 22.0, 16),
        (ToolType.GUN, 0.5, 28.0, 14),
        (ToolType.GUN, 1.0, 22.0, 15),
        (ToolType.STICK, 1.0, 15.0, 17),  # a flashlight switched on
        (ToolType.STICK, 1.0, 6.0, 17),
        (ToolType.STICK, 0.0, 15.0, 7),
        (ToolType.CLAMP, 0.7, 20.0, 2),
    ],
)
def test_use_task_rule(style: ToolType, state: float, r_mm: float, number: int) -> None:
    assert gesture_for(features(style, state, r_mm), "use").number == number
    with pytest.raises(
        ValueError, match=r"task = 'lift': expected one of \('hold', 'use', 'table'\)"
    ):
        gesture_for(features(style, state, r_mm), "lift")


def test_open_threshold_splits_clamps() -> None:
    just_closed = gesture_for(features(ToolType.CLAMP, OPEN_THRESHOLD - 0.01, 12.0))
    just_open = gesture_for(features(ToolType.CLAMP, OPEN_THRESHOLD, 12.0))
    assert just_closed.number == 5 and just_open.number == 4


def test_every_tool_gets_a_gesture_of_its_style() -> None:
    for tool in tool_split("train") + tool_split("ood") + tool_split("paper"):
        feats = tool.features()
        assert gesture_for(feats).style == feats.tool_type
