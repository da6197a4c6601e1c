"""The planner as a policy: it plans for each episode's tool and holds the plan's action."""

from __future__ import annotations

import numpy as np

from hand_env.env import ToolGraspEnv
from hand_env.tasks import commanded_states
from hand_env.tools.base import ToolSpec
from policies.base import PolicyBase
from policies.planner.grasp_planner import Plan, Teacher

__all__ = ["PlannerPolicy"]


class PlannerPolicy(PolicyBase):
    """The planner as a policy for evaluation: when the env's tool changes it plans for it
    (privileged access to the ToolSpec, which only the knowledge-base builder has; the plan
    depends on the tool alone, so further episodes of the same tool reuse it) and holds the
    plan's joint action (in the use task, a plan per tool and command). Use it with a
    joint-mode env. ``plans`` lists every plan made, in order; ``episode_plan_seconds`` the
    planning time of the plan each episode held, episode by episode."""

    def __init__(self, teacher: Teacher, env: ToolGraspEnv) -> None:
        self.teacher = teacher
        self.env = env
        self._action: np.ndarray | None = None
        self._planned_for: tuple[ToolSpec, float | None] | None = None
        self.plans: list[Plan] = []
        self.episode_plan_seconds: list[float] = []

    @property
    def last_plan(self) -> Plan | None:
        """The plan made most recently (None before the first)."""
        return self.plans[-1] if self.plans else None

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        tool = self.env.tool
        # the use task's command is part of what is planned for (None: the hold task's)
        command = self.env.target_state if self.teacher.use and commanded_states(tool) else None
        if self._action is None or (tool, command) != self._planned_for:
            self._planned_for = (tool, command)
            plan = self.teacher.plan(tool, target_state=command)
            self.plans.append(plan)
            self._action = plan.action
        if first:
            self.episode_plan_seconds.append(self.plans[-1].seconds)
        return self._action.copy()
