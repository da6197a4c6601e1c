"""The one place that builds a named policy: :func:`build_policy` from a small picklable spec.

A :class:`PolicySpec` names a policy by its kind, the task it acts in, the files it is loaded
from and the env's keywords; :func:`build_policy` builds it and the env it acts in, in any
process (the benchmark's jobs, :mod:`policies.benchmark.jobs`, rebuild their policies where
they run). :func:`residual_base` builds the network a residual agent acts on, for an env made
elsewhere (the training's).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Union

import gymnasium as gym
import numpy as np

from hand_env import ToolGraspEnv
from policies.base import Policy

if TYPE_CHECKING:
    from policies.bpnn.network import BPNNPolicy
    from policies.bpnn.table import BPNNTablePolicy
    from policies.planner.servo import ServoedPolicy

ResidualBase = Union["BPNNPolicy", "ServoedPolicy", "BPNNTablePolicy"]
"""The policies a residual agent acts on."""

__all__ = [
    "POLICY_KINDS",
    "PolicyError",
    "PolicySpec",
    "build_policy",
    "build_table_policy",
    "policy_action_mode",
    "load_sb3",
    "residual_base",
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
        servo: in the in-hand tasks, the planner's and the BPNN's grasps with the trigger
            servo (:mod:`policies.planner.servo`), as the benchmark runs them; False:
            open-loop.
        env_kwargs: keywords of the env the policy acts in (the task's config fields but
            ``task`` and ``action_mode``, which the spec decides; ``render_mode``); ``tools``
            defaults to ``"paper"`` (evaluations choose each episode's tool).
    """

    kind: str
    seed: int = 0
    bpnn: str = ""
    agent: str = ""
    residual_scale: float = 0.0
    dataset: str = ""
    task: str = "use"
    head: str = ""
    servo: bool = True
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from hand_env.tasks import TASK_NAMES

        decided = sorted({"task", "action_mode"} & set(self.env_kwargs))
        if decided:
            raise ValueError(
                f"PolicySpec.env_kwargs sets {decided}: the spec's task and kind decide them"
            )
        if self.kind not in POLICY_KINDS:
            raise ValueError(f"PolicySpec.kind = {self.kind!r}: expected one of {POLICY_KINDS}")
        if self.task not in TASK_NAMES:
            raise ValueError(f"PolicySpec.task = {self.task!r}: expected one of {TASK_NAMES}")
        if self.kind == "stored_plans" and self.task == "table":
            raise ValueError(
                "PolicySpec(kind='stored_plans', task='table'): stored plans replay in-hand "
                "knowledge-base plans; the table planner plans each episode's tool"
            )


SB3_ALGORITHMS = ("PPO", "SAC", "TD3", "A2C", "DDPG")
"""The SB3 algorithms an agent's ``.zip`` may hold (its own metadata names the policy class
only)."""


def load_sb3(path: str) -> Any:
    """The SB3 model in the ``.zip`` at ``path``, whichever of :data:`SB3_ALGORITHMS` made it
    (each refuses another's), on the CPU."""
    import stable_baselines3

    errors = []
    for name in SB3_ALGORITHMS:
        try:
            return getattr(stable_baselines3, name).load(path, device="cpu")
        except Exception as err:  # noqa: BLE001  (each algorithm refuses another's zip)
            errors.append(f"{name}: {type(err).__name__}")
    raise PolicyError(f"{path}: not an SB3 model of {SB3_ALGORITHMS} ({'; '.join(errors)})")


def _load_agent(spec: PolicySpec, env: gym.Env) -> Any:
    """The SB3 agent of ``spec.agent`` (any of :data:`SB3_ALGORITHMS`), refused when it acts
    on other spaces than ``env``."""
    from pathlib import Path

    if not Path(spec.agent).is_file():
        raise PolicyError(f"{spec.kind}: agent {spec.agent!r} is not a file (an SB3 model zip)")
    agent = load_sb3(spec.agent)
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


def policy_action_mode(kind: str, task: str) -> str:
    """The action mode the policy ``kind`` acts in: joint for every table policy, the planner
    and the floor baselines; fingertip for the in-hand BPNN and agents."""
    if task == "table" or kind in ("random", "scripted", "planner", "stored_plans"):
        return "joint"
    return "fingertip"


def make_env(spec: PolicySpec) -> ToolGraspEnv:
    """The env ``spec``'s policy acts in (before any residual wrapper)."""
    kwargs = {"tools": "paper", **spec.env_kwargs}
    return ToolGraspEnv(
        task=spec.task, action_mode=policy_action_mode(spec.kind, spec.task), **kwargs
    )


def _load_bpnn(spec: PolicySpec) -> BPNNPolicy:
    from policies.bpnn.network import BPNNError, BPNNPolicy

    try:
        return BPNNPolicy.load(spec.bpnn)
    except BPNNError as err:
        raise PolicyError(f"{spec.kind}: {err}") from None


def residual_base(spec: PolicySpec, env: gym.Env) -> ResidualBase:
    """The network a residual agent acts on in ``env`` (wrapped or not): the BPNN with its
    trigger servo (unless ``spec.servo`` is False) in the in-hand tasks, the BPNN with its
    wrist head and motion executor on the table."""
    base = env.unwrapped
    if not isinstance(base, ToolGraspEnv) or base.config.task != spec.task:
        raise PolicyError(f"{env!r}: expected a ToolGrasp env of the {spec.task!r} task")
    bpnn = _load_bpnn(spec)
    if spec.task != "table":  # the network reads its inputs where this env puts them
        bpnn.observation_structure = base.observation_structure
    if spec.task == "table":
        if not spec.head:
            raise PolicyError(
                f"{spec.kind} on the table needs the BPNN's wrist head (got head "
                f"{spec.head!r}; scripts/make_table_head.py builds one)"
            )
        from policies.bpnn.table import BPNNTablePolicy, HeadError, WristHead

        try:
            return BPNNTablePolicy(bpnn, WristHead.load(spec.head), base)
        except HeadError as err:
            raise PolicyError(str(err)) from None
    if not spec.servo:
        return bpnn
    from policies.planner.servo import ServoedPolicy

    return ServoedPolicy.for_env(bpnn, env)


def _with_residual(spec: PolicySpec, env: gym.Env, base: ResidualBase) -> tuple[Policy, gym.Env]:
    from policies.rl.residual import BPNNResidualWrapper

    if not spec.residual_scale > 0:
        raise PolicyError(
            f"bpnn+ppo: residual_scale {spec.residual_scale!r}: expected the agent's run's "
            "positive scale (its config.json)"
        )
    wrapped = BPNNResidualWrapper(env, base, spec.residual_scale)
    return _load_agent(spec, wrapped), wrapped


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

        return TablePlannerPolicy(TablePlanner.for_env(env), env), env
    if spec.kind == "ppo":
        return _load_agent(spec, env), env
    if not spec.bpnn or not spec.head:
        raise PolicyError(
            f"{spec.kind} on the table needs a BPNN checkpoint and its wrist head (got bpnn "
            f"{spec.bpnn!r}, head {spec.head!r}; scripts/make_table_head.py builds a head)"
        )
    base = residual_base(spec, env)
    if spec.kind == "bpnn":
        return base, env
    return _with_residual(spec, env, base)


def build_policy(spec: PolicySpec, episodes_per_tool: int = 1) -> tuple[Policy, gym.Env]:
    """The policy ``spec`` names and the env it acts in (:func:`policy_action_mode`; a
    residual agent's env is wrapped by :class:`~policies.rl.residual.BPNNResidualWrapper`).
    ``episodes_per_tool``: stored plans replay each plan that many times."""
    env = make_env(spec)
    if spec.task == "table":
        return build_table_policy(spec, env)
    if spec.kind == "random":
        from policies.baselines.random_actions import RandomPolicy

        return RandomPolicy(21, spec.seed), env
    if spec.kind == "scripted":
        from policies.baselines.fist import ScriptedClosePolicy

        return ScriptedClosePolicy(env.joint_names), env
    if spec.kind == "planner":
        from policies.planner.grasp_planner import Teacher
        from policies.planner.policy import PlannerPolicy
        from policies.planner.servo import ServoedPolicy

        planner = PlannerPolicy(Teacher(env=ToolGraspEnv(tools="paper", task=spec.task)), env)
        return (ServoedPolicy.for_env(planner, env) if spec.servo else planner), env
    if spec.kind == "stored_plans":
        from policies.planner.knowledge_base import GraspDataset, StoredPlans

        data = GraspDataset.load(spec.dataset)
        actions = env.codec.joints_to_action(data["joint_targets"])
        return StoredPlans(actions, episodes_per_tool), env
    if spec.kind == "ppo":  # from scratch: no network under it
        return _load_agent(spec, env), env
    base = residual_base(spec, env)
    if spec.kind == "bpnn":
        return base, env
    return _with_residual(spec, env, base)
