"""Every benchmark policy acts on every tool the API accepts: property tests over the policies.

As ``tests/hand_env/test_tool_space.py`` does for the env, each policy, built as the benchmark
builds it (:func:`policies.registry.build_policy`), runs episodes on tools drawn from each class's
``BOUNDS`` in each task, and none may raise. The BPNN is fitted to the planner's templates
(no search) over the training tools, and the agents are untrained SB3 models: what is checked
is that every policy acts, not how well. The planners search with a short budget (the same
code, fewer candidates). The fast suite draws a tool per class; ``pytest -m slow`` runs every
corner of every class's bounds and 200 draws per class.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given

from hand_env import (
    Box,
    Clamp,
    Cylinder,
    Plate,
    ToolGraspEnv,
    ToolSpec,
    ToolSpecError,
)
from hand_env.tools import KINDS, from_dict, tool_split
from hand_env.tools.base import ENVELOPE_RADIUS_MAX
from policies.benchmark.evaluation import evaluate
from policies.benchmark.tool_space import shorten_search, space_tools, sweep
from policies.bpnn.network import BPNNPolicy
from policies.bpnn.table import WristHead
from policies.planner.grasp_planner import Teacher
from policies.planner.knowledge_base import knowledge_base_commands
from policies.planner.siblings import feature_siblings
from policies.registry import PolicySpec, build_policy
from tests.hand_env.test_tool_space import _FAST, tools

POLICIES = ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo")
TASKS = ("hold", "use", "table")


@cache
def _template_bpnn(task: str) -> BPNNPolicy:
    """A BPNN fitted to the planner's template targets of 36 training tools (every tool kind
    and command), in ``task`` (``use`` for the table)."""
    teacher = Teacher(env=ToolGraspEnv(tools="paper", task=task))
    features, gestures, tips = [], [], []
    for tool in tool_split("train", 36):
        for command in knowledge_base_commands(tool, task):
            shown = tool if command is None else teacher.env.task.presented_tool(tool, command)
            features.append(teacher.env.task.observed_features(tool, command).as_array())
            gestures.append(teacher.gesture(shown, command).number)
            tips.append(teacher.targets(tool, target_state=command))
    return BPNNPolicy.fit(np.array(features), np.array(gestures), np.array(tips))[0]


def _spec(name: str, task: str, folder: Path) -> PolicySpec:
    """The spec of policy ``name`` in ``task``, with the files it needs written to ``folder``."""
    from stable_baselines3 import PPO

    if name in ("random", "scripted", "planner"):
        return PolicySpec(name, task=task)
    if name == "ppo":  # from scratch: an untrained agent on the env the spec builds
        env = (
            ToolGraspEnv(task="table", tools="paper")
            if task == "table"
            else ToolGraspEnv(tools="paper", task=task, action_mode="fingertip")
        )
        agent = folder / f"ppo_{task}.zip"
        PPO("MlpPolicy", env, n_steps=64, batch_size=64, device="cpu").save(agent)
        return PolicySpec("ppo", agent=str(agent), task=task)
    bpnn_path = folder / f"bpnn_{task}.pt"
    _template_bpnn("use" if task == "table" else task).save(bpnn_path)
    head = ""
    if task == "table":  # a palm-down grasp 45 deg to the tool, for every gesture
        row = [[0.785, 0.0, 0.0, 0.0, 0.5, 0.6]]
        head = str(WristHead.fit(np.array([0]), np.array(row)).save(folder / "head.json"))
    spec = PolicySpec("bpnn", bpnn=str(bpnn_path), task=task, head=head)
    if name == "bpnn":
        return spec
    from policies.rl.residual import BPNNResidualWrapper

    base, env = build_policy(spec)  # the residual agent acts on the wrapped env
    agent = folder / f"residual_{task}.zip"
    wrapped = BPNNResidualWrapper(env, base, 0.2)
    PPO("MlpPolicy", wrapped, n_steps=64, batch_size=64, device="cpu").save(agent)
    return PolicySpec(
        name, bpnn=str(bpnn_path), agent=str(agent), residual_scale=0.2, task=task, head=head
    )


def crashes_over(name: str, task: str, tool_list: list[ToolSpec], folder: Path) -> list[str]:
    """What raised when policy ``name`` ran one episode per tool in ``task``."""
    policy, env = build_policy(_spec(name, task, folder))
    if name == "planner":
        shorten_search(policy)
    outcome = sweep(policy, env, tool_list)
    assert outcome.episodes == len(tool_list)
    return [str(c) for c in outcome.crashes]


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("name", POLICIES)
def test_every_policy_acts_on_drawn_tools_of_every_class(
    name: str, task: str, tmp_path: Path
) -> None:
    drawn = space_tools(corners=False, draws=1, seed=TASKS.index(task))
    assert crashes_over(name, task, drawn, tmp_path) == []


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("name", POLICIES)
def test_every_policy_acts_on_every_corner_and_many_drawn_tools(
    name: str, task: str, tmp_path: Path
) -> None:
    everything = space_tools(corners=True, draws=200, seed=TASKS.index(task))
    assert crashes_over(name, task, everything, tmp_path) == []


@pytest.mark.parametrize("cls", list(KINDS.values()), ids=list(KINDS))
def test_feature_siblings_are_tools_of_the_same_features_or_skipped_with_a_reason(
    cls: type[ToolSpec],
) -> None:
    @_FAST
    @given(tool=tools(cls))
    def check(tool: ToolSpec) -> None:
        siblings = feature_siblings(tool)
        for sibling in siblings.tools:
            assert from_dict(sibling.to_dict()) == sibling  # the API accepts it as it is
            assert 0 < sibling.features().envelope_radius <= ENVELOPE_RADIUS_MAX
            ours, theirs = tool.features().as_array(), sibling.features().as_array()
            if isinstance(tool, Clamp):  # a closed clamp's sibling is a plate: open state 0
                ours[1] = 0.0
            if isinstance(sibling, Plate) and sibling.width == sibling.thickness:
                ours[2] = max(ours[2], theirs[2])  # no plate of its thickness is narrower
            np.testing.assert_allclose(theirs, ours, atol=2e-4)
        for reason in siblings.skipped:
            assert reason.startswith("feature sibling ") and " skipped: " in reason

    check()


@pytest.mark.parametrize(
    "tool, skipped",
    [
        (Box(side=0.06), "Cylinder.radius"),  # wider than any cylinder
        (Cylinder(radius=0.002), "Box.side"),  # thinner than any box
        (Plate(width=0.12, thickness=0.04), "Plate.width"),  # wider than any plate
        (Clamp(size_x=0.004, size_y=0.004), "Plate.width"),  # narrower than any plate
    ],
    ids=["60 mm box", "2 mm cylinder", "widest plate", "narrowest clamp"],
)
def test_a_sibling_outside_the_tool_space_is_skipped_and_named(
    tool: ToolSpec, skipped: str
) -> None:
    siblings = feature_siblings(tool)
    assert any(skipped in reason for reason in siblings.skipped), siblings.skipped


def test_the_planner_plans_a_60_mm_box_and_says_which_sibling_it_left_out() -> None:
    policy, env = build_policy(PolicySpec("planner", task="use"))  # the default search
    (result,) = evaluate(policy, env, [Box(side=0.06)])
    assert result.steps == env.unwrapped.task.length
    (note,) = policy.last_plan.notes
    assert "Cylinder" in note and "outside the allowed range" in note


def test_a_tool_the_planner_cannot_derive_gets_a_failed_plan(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import policies.planner.grasp_planner

    def refuse(tool: ToolSpec) -> object:
        raise ToolSpecError("Box.side = 0.5 is outside the allowed range [0.004, 0.08]")

    monkeypatch.setattr(policies.planner.grasp_planner, "feature_siblings", refuse)
    policy, env = build_policy(PolicySpec("planner", task="use"))
    (result,) = evaluate(policy, env, [Cylinder(radius=0.015)])
    plan = policy.last_plan
    assert not plan.success and not result.success
    assert plan.episodes == 0 and "no plan for Cylinder" in plan.notes[0]


def test_the_space_split_draws_every_class_inside_its_bounds() -> None:
    split = tool_split("space", 12, seed=3)
    assert [t.kind for t in split] == list(KINDS) * 2
    assert split == tool_split("space", 12, seed=3) != tool_split("space", 12, seed=4)


@pytest.mark.slow
def test_a_knowledge_base_over_the_whole_tool_space_is_built(tmp_path: Path) -> None:
    from policies.planner.knowledge_base import build_dataset

    data = build_dataset("space", 12, tmp_path / "space.npz", task="use")
    tools = tool_split("space", 12)
    assert len(data["success"]) == sum(len(knowledge_base_commands(t, "use")) for t in tools)
    assert np.all(np.isfinite(data["fingertips"])) and np.all(np.isfinite(data["joint_targets"]))


def test_the_evaluator_resets_each_policy_and_marks_each_episodes_first_step() -> None:
    from policies.base import PolicyBase

    class Recorder(PolicyBase):
        def __init__(self) -> None:
            self.resets, self.starts = 0, []

        def reset(self) -> None:
            self.resets += 1

        def predict(self, observation, state=None, episode_start=None, deterministic=True):  # type: ignore[no-untyped-def]
            self.starts.append(self.episode_begins(observation, episode_start))
            return np.zeros(21, np.float32), None

    policy = Recorder()
    env = ToolGraspEnv(tools="paper", task="hold")
    results = evaluate(policy, env, tool_split("paper", 2), episodes_per_tool=2)
    assert policy.resets == len(results) == 4
    assert sum(policy.starts) == 4 and len(policy.starts) == sum(r.steps for r in results)
    assert PolicyBase.episode_begins(np.ones(82), episode_start=np.array([True]))
    assert not PolicyBase.episode_begins(np.zeros(82), episode_start=np.array([False]))
    assert PolicyBase.episode_begins(np.zeros(82))  # no episode_start: the phase progress
