"""A new task is one module (its config, schedule and rules) plus one line of registration."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hand_env import Cylinder, ToolGraspEnv
from hand_env.sim.readouts import Readouts
from hand_env.sim.scene import ToolWorld
from hand_env.tasks import (
    TASKS,
    EnvConfig,
    RewardTerms,
    Schedule,
    StepOutcome,
    Task,
    register_task,
)
from hand_env.tasks.schedule import PhaseSchedule
from hand_env.tools import ToolSpec


# -- the module a user would write ----------------------------------------------------------
@dataclass(frozen=True)
class TouchConfig(EnvConfig):
    task: str = "touch"
    """which episode's rules apply."""
    fingers_needed: int = 3
    """how many fingers must touch the tool."""


class TouchTask(Task):
    """Touch the tool hanging at the palm with ``fingers_needed`` fingers by the end."""

    name = "touch"
    config_type = TouchConfig
    config: TouchConfig

    def _make_schedule(self) -> PhaseSchedule:
        return Schedule(close=10, release=1, pulse=1, operate=1)

    def target_state(
        self, tool: ToolSpec, requested: float | None, rng: np.random.Generator
    ) -> float:
        return 0.0

    def initialize_episode(
        self, world: ToolWorld, readouts: Readouts, target_state: float, rng: np.random.Generator
    ) -> StepOutcome:
        world.present_tool()
        mujoco.mj_forward(world.model, world.data)
        return StepOutcome(self.phases[0])

    def before_step(self, world: ToolWorld, readouts: Readouts, step: int) -> None:
        pass

    def after_step(
        self, world: ToolWorld, readouts: Readouts, step: int, contacts: np.ndarray, state: float
    ) -> StepOutcome:
        touching = int(np.count_nonzero(contacts[:5]))
        success = touching >= self.config.fingers_needed
        terms = RewardTerms(contact=touching / 5.0, success=float(success))
        return StepOutcome(self.phases[step], success, False, terms, {"touching": touching})


# -- the one line of registration ----------------------------------------------------------
@pytest.fixture(scope="module", autouse=True)
def _registered() -> object:
    register_task(TouchTask)
    yield
    TASKS.pop("touch")


def test_a_registered_task_runs_in_the_env_with_its_own_keywords() -> None:
    env = ToolGraspEnv(task="touch", tools=[Cylinder()], fingers_needed=2)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert obs.shape == (82,) and env.task.length == 10 + 1 + 6 + 1
    closed = np.ones(env.action_space.shape, np.float32)
    for _ in range(env.task.length):
        obs, reward, terminated, truncated, info = env.step(closed)
    assert truncated and "touching" in info
    assert info["reward_contact"] + info["reward_success"] == pytest.approx(reward)
    with pytest.raises(TypeError, match="unexpected keyword argument 'twist_force'"):
        ToolGraspEnv(task="touch", twist_force=1.0)


def test_a_task_is_refused_unless_its_config_names_it() -> None:
    class Misnamed(TouchTask):
        name = "misnamed"

    with pytest.raises(TypeError, match="defaults task to 'touch': expected 'misnamed'"):
        register_task(Misnamed)
    with pytest.raises(ValueError, match="already registered"):
        register_task(type("Other", (TouchTask,), {}))
