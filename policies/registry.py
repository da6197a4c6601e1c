"""The one place that builds a named policy: :func:`build_policy` from a small picklable spec.

A :class:`PolicySpec` names a policy by its kind, the task it acts in and the files it is
loaded from; :func:`build_policy` builds it and the env it acts in, in any process (the
benchmark's jobs, :mod:`policies.benchmark.jobs`, rebuild their policies where they run).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from hand_env import ToolGraspEnv
from policies.base import Policy

__all__ = [
    "POLICY_KINDS",
    "PolicyError",
    "PolicySpec",
    "build_policy",
    "build_table_policy",
]

POLICY_KINDS = ("random", "scripted", "planner", "stored_plans", "bpnn", "bpnn+ppo", "ppo")


class PolicyError(ValueError):
    """A policy that cannot be built as specified: a file it needs missing or unreadable, an
    agent trained on other observations or actions than its env's."""


@dataclass(frozen=True)
class PolicySpec:
    """How to rebuild one policy.

    Attributes:
        kind: one of POLICY_KINDS (``stored_plans``: the planner's plans from a knowledge
            base, replayed).
        seed: the random policy's seed.
        bpnn: BPNN checkpoint (``bpnn``, ``bpnn+ppo``).
        agent: SB3 model zip (``bpnn+ppo``, ``ppo``).
        residual_scale: the residual agent's scale (its run's).
        dataset: knowledge-base file (``stored_plans``).
        task: the env's task (``table``: ToolGraspTable-v0, where ``scripted`` is the centre
            grasp, ``planner`` the table planner and its motion executor, and the BPNN's
            policies also need ``head``).
        head: the BPNN's wrist head (``bpnn`` and ``bpnn+ppo`` on the table).
    """

    kind: str
    seed: int = 0
    bpnn: str = ""
    agent: str = ""
    residual_scale: float = 0.0
    dataset: str = ""
    task: str = "use"
    head: str = ""

    def __post_init__(self) -> None:
        from hand_env.tasks import TASK_NAMES

        if self.kind not in POLICY_KINDS:
            raise ValueError(f"PolicySpec.kind = {self.kind!r}: expected one of {POLICY_KINDS}")
        if self.task not in TASK_NAMES:
            raise ValueError(f"PolicySpec.task = {self.task!r}: expected one of {TASK_NAMES}")
        if self.kind == "stored_plans" and self.task == "table":
            raise ValueError(
                "PolicySpec(kind='stored_plans', task='table'): stored plans replay in-hand "
                "knowledge-base plans; the table planner plans each episode's tool"
            )


def _load_agent(spec: PolicySpec, env: gym.Env) -> Any:
    """The SB3 agent of ``spec.agent``, refused when it acts on other spaces than ``env``."""
    from pathlib import Path

    from stable_baselines3 import PPO

    if not Path(spec.agent).is_file():
        raise PolicyError(f"{spec.kind}: agent {spec.agent!r} is not a file (an SB3 model zip)")
    agent = PPO.load(spec.agent, device="cpu")
    spaces = [
        (agent.observation_space, env.observation_space),
        (agent.action_space, env.action_space),
    ]
    for what, (theirs, ours) in zip(("observation", "action"), spaces, strict=True):
        if theirs.shape != ours.shape:
            raise PolicyError(
                f"agent {spec.agent} acts on {what}s of shape {theirs.shape}; {spec.kind} on "
                f"the {spec.task} task has {ours.shape} (a residual run's agent for bpnn+ppo, "
                "a run in the env's action mode for ppo)"
            )
    return agent


def build_table_policy(spec: PolicySpec, env: ToolGraspEnv) -> tuple[Policy, gym.Env]:
    """The table policy ``spec`` names on ``env`` (joint mode), and the env it acts in (the
    residual agent's: ``env`` wrapped)."""
    if env.config.action_mode != "joint":
        raise PolicyError(f"{env!r}: the table policies act in joint mode")
    if spec.kind == "random":
        from policies.baselines.random_actions import RandomPolicy

        return RandomPolicy(int(np.prod(env.action_space.shape or (1,))), spec.seed), env
    if spec.kind == "scripted":
        from policies.baselines.centre_grasp import CentreGraspPolicy

        return CentreGraspPolicy.for_env(env), env
    if spec.kind == "planner":
        from policies.planner.table_planner import TablePlanner, TablePlannerPolicy

        return TablePlannerPolicy(TablePlanner(), env), env
    if spec.kind == "ppo":
        return _load_agent(spec, env), env
    if not spec.bpnn or not spec.head:
        raise PolicyError(
            f"{spec.kind} on the table needs a BPNN checkpoint and its wrist head (got bpnn "
            f"{spec.bpnn!r}, head {spec.head!r}; scripts/make_table_head.py builds a head)"
        )
    from policies.bpnn.network import BPNNError, BPNNPolicy
    from policies.bpnn.table import BPNNTablePolicy, HeadError, WristHead

    try:
        base = BPNNTablePolicy(BPNNPolicy.load(spec.bpnn), WristHead.load(spec.head), env)
    except (BPNNError, HeadError) as err:
        raise PolicyError(str(err)) from None
    if spec.kind == "bpnn":
        return base, env
    from policies.rl.residual import BPNNResidualWrapper

    if not spec.residual_scale > 0:
        raise PolicyError(
            f"bpnn+ppo: residual_scale {spec.residual_scale!r}: expected the agent's run's "
            "positive scale (its config.json)"
        )
    wrapped = BPNNResidualWrapper(env, base, spec.residual_scale)
    return _load_agent(spec, wrapped), wrapped


def build_policy(spec: PolicySpec, episodes_per_tool: int = 1) -> tuple[Policy, gym.Env]:
    """The policy ``spec`` names and the env it acts in (joint mode for the planner and the
    floor baselines, fingertip mode for the BPNN and the agents; on the table, joint mode for
    every policy, see :func:`build_table_policy`)."""
    if spec.task == "table":
        return build_table_policy(spec, ToolGraspEnv(task="table", tools="paper"))
    if spec.kind in ("random", "scripted", "planner", "stored_plans"):
        env = ToolGraspEnv(tools="paper", task=spec.task)
        if spec.kind == "random":
            from policies.baselines.random_actions import RandomPolicy

            return RandomPolicy(21, spec.seed), env
        if spec.kind == "scripted":
            from policies.baselines.fist import ScriptedClosePolicy

            return ScriptedClosePolicy(env.joint_names), env
        if spec.kind == "planner":  # its plans executed with the trigger servo
            from policies.planner.grasp_planner import Teacher
            from policies.planner.policy import PlannerPolicy
            from policies.planner.servo import ServoedPolicy

            planner = PlannerPolicy(Teacher(env=ToolGraspEnv(tools="paper", task=spec.task)), env)
            return ServoedPolicy.for_env(planner, env), env
        from policies.planner.knowledge_base import GraspDataset, StoredPlans

        data = GraspDataset.load(spec.dataset)
        return StoredPlans(
            env.codec.joints_to_action(data["joint_targets"]), episodes_per_tool
        ), env
    from policies.bpnn.network import BPNNError, BPNNPolicy
    from policies.planner.servo import ServoedPolicy

    tip_env = ToolGraspEnv(tools="paper", action_mode="fingertip", task=spec.task)
    if spec.kind == "ppo":  # from scratch: no network under it
        return _load_agent(spec, tip_env), tip_env
    try:
        network = BPNNPolicy.load(spec.bpnn)
    except BPNNError as err:
        raise PolicyError(f"{spec.kind}: {err}") from None
    # the BPNN's fingertips executed with the trigger servo (alone and under the residual)
    bpnn = ServoedPolicy.for_env(network, tip_env)
    if spec.kind == "bpnn":
        return bpnn, tip_env
    if spec.kind == "bpnn+ppo":
        from policies.rl.residual import BPNNResidualWrapper

        wrapped = BPNNResidualWrapper(tip_env, bpnn, spec.residual_scale)
        return _load_agent(spec, wrapped), wrapped
    raise AssertionError(f"PolicySpec.kind {spec.kind!r} not built")  # __post_init__ checks it
