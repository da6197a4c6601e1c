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
    """The planner as a policy for evaluation: it plans for the env's tool (privileged
    access to the ToolSpec, which only the knowledge-base builder has) and holds the plan's
    joint action. A plan depends on the tool and, in the use task, the command alone, so
    every later episode of the same tool and command reuses it. Use it with a joint-mode
    env. ``plans`` lists every plan made, in order; ``episode_plan_seconds`` the planning
    time of the plan each episode held, episode by episode."""

    def __init__(self, teacher: Teacher, env: ToolGraspEnv) -> None:
        self.teacher = teacher
        self.env = env
        self._plan: Plan | None = None
        self._planned_for: tuple[ToolSpec, float | None] | None = None
        self._made: dict[tuple[ToolSpec, float | None], Plan] = {}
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
        key = (tool, command)
        if self._plan is None or key != self._planned_for:
            # a plan depends on the tool and the command alone: one made for them is reused
            plan = self._made.get(key)
            if plan is None:
                plan = self._made[key] = self.teacher.plan(tool, target_state=command)
                self.plans.append(plan)
            self._plan, self._planned_for = plan, key
        if first:
            self.episode_plan_seconds.append(self._plan.seconds)
        return self._plan.action.copy()
