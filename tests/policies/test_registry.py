"""The benchmark's policies rebuilt from specs: the table's, and what a bad spec gets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hand_env import Stick, ToolGraspEnv
from policies.baselines.centre_grasp import CentreGraspPolicy
from policies.bpnn.table import BPNNTablePolicy
from policies.registry import PolicyError, PolicySpec, build_policy, build_table_policy

HANDLE = Stick(variant="handle", radius=0.015, length=0.14)


def test_the_table_specs_build_the_table_policies_in_joint_mode() -> None:
    policy, env = build_policy(PolicySpec("scripted", task="table"))
    assert isinstance(policy, CentreGraspPolicy) and (
        isinstance(env, ToolGraspEnv) and env.config.task == "table"
    )
    policy, env = build_policy(PolicySpec("random", seed=3, task="table"))
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(policy.predict(obs)[0].astype(np.float32))
    assert policy.predict(obs)[0].shape == (27,)  # the wrist's six, then the 21 joints


def test_bad_table_specs_are_refused_naming_what_is_missing(tmp_path: Path) -> None:
    from tests.policies.test_table_bpnn import _policy_and_head

    env = ToolGraspEnv(task="table", tools=[HANDLE])
    with pytest.raises(PolicyError, match="needs a BPNN checkpoint and its wrist head"):
        build_table_policy(PolicySpec("bpnn", task="table"), env)
    _, bpnn_path, head_path = _policy_and_head(tmp_path)
    spec = PolicySpec("bpnn", bpnn=str(bpnn_path), head=str(head_path), task="table")
    policy, same_env = build_table_policy(spec, env)
    assert isinstance(policy, BPNNTablePolicy) and same_env is env
    (tmp_path / "old.json").write_text('{"format": "toolgrasp-wrist-head", "version": 1}')
    with pytest.raises(PolicyError, match=r"version 1; this ToolGrasp reads versions \[2, 3\]"):
        build_table_policy(
            PolicySpec("bpnn", bpnn=str(bpnn_path), head=str(tmp_path / "old.json"), task="table"),
            env,
        )
    missing = PolicySpec("ppo", agent=str(tmp_path / "none.zip"), task="table")
    with pytest.raises(PolicyError, match="is not a file"):
        build_table_policy(missing, env)
    no_scale = PolicySpec(
        "bpnn+ppo", bpnn=str(bpnn_path), head=str(head_path), agent="x.zip", task="table"
    )
    with pytest.raises(PolicyError, match="residual_scale 0.0"):
        build_table_policy(no_scale, env)
    with pytest.raises(PolicyError, match="joint mode"):
        build_table_policy(
            PolicySpec("random", task="table"),
            ToolGraspEnv(task="table", tools=[HANDLE], action_mode="fingertip"),
        )
    with pytest.raises(ValueError, match="stored plans replay in-hand"):
        PolicySpec("stored_plans", task="table")
    with pytest.raises(ValueError, match="PolicySpec.task = 'desk'"):
        PolicySpec("random", task="desk")


def test_an_in_hand_ppo_agent_needs_no_bpnn_and_a_missing_checkpoint_is_named(
    tmp_path: Path,
) -> None:
    from stable_baselines3 import PPO

    from hand_env import ToolGraspEnv

    agent = tmp_path / "ppo.zip"
    env = ToolGraspEnv(tools="paper", action_mode="fingertip")
    PPO("MlpPolicy", env, n_steps=64, batch_size=64, device="cpu").save(agent)
    policy, built = build_policy(PolicySpec("ppo", agent=str(agent)))
    obs, _ = built.reset(seed=0)
    assert policy.predict(obs, deterministic=True)[0].shape == (15,)
    with pytest.raises(PolicyError, match=r"bpnn: no BPNN checkpoint at .*none\.pt"):
        build_policy(PolicySpec("bpnn", bpnn=str(tmp_path / "none.pt")))


def test_a_split_evaluated_in_parts_gets_the_episodes_it_gets_whole() -> None:
    from hand_env.tools import tool_split
    from policies.benchmark.jobs import EvaluationJob, evaluation_part, run_evaluation

    split = tool_split("paper", 5)  # its two clamps fourth and fifth: commands to balance
    tools = tuple(t.to_dict() for t in split)
    spec = PolicySpec("scripted")  # the same action always: the seeds make the episodes
    whole = run_evaluation(EvaluationJob(("whole",), spec, tools, 5, 2))[1]
    tail = run_evaluation(evaluation_part(("tail",), spec, split, 4, 5, 5, 2))[1]
    unshifted = run_evaluation(EvaluationJob(("tail",), spec, tools[4:], 5, 2))[1]
    uncounted = EvaluationJob(("tail",), spec, tools[4:], 5, 2, first_tool=4, offsets=())

    def outcome(results: list) -> list[tuple]:
        return [(r.use_condition, r.steps, round(r.episode_return, 9)) for r in results]

    assert outcome(tail) == outcome(whole[8:])
    assert outcome(unshifted) != outcome(whole[8:])  # (the seeds matter)
    # the first clamp's commands matter too: without it the second is commanded as the first
    assert outcome(run_evaluation(uncounted)[1]) != outcome(whole[8:])
    with pytest.raises(ValueError, match="first_tool = 1 without offsets"):
        run_evaluation(EvaluationJob(("tail",), spec, tools[1:], 5, 2, first_tool=1))
    spec_plans = PolicySpec("stored_plans", dataset="kb.npz", task="hold")
    with pytest.raises(ValueError, match="first_tool > 0"):
        EvaluationJob(("x",), spec_plans, tools, 0, 1, first_tool=1)
