"""ToolGrasp's tasks: each owns its keywords, worlds, observation, action and episode rules.

``TASKS`` maps each ``task=`` name to its class. A task is composed of rules
(:mod:`hand_env.tasks.rules`: the support, pulses and pose check; :mod:`hand_env.tasks.tool_use`:
commanded states, loads and contact gates); :mod:`hand_env.tasks.schedule` holds the phase
schedules, :mod:`hand_env.tasks.config` the keywords.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hand_env.tasks.base import (
    IN_HAND_OBSERVATION,
    OBSERVATION_STRUCTURE,
    RewardTerms,
    StepOutcome,
    Task,
)
from hand_env.tasks.commands import (
    CARRY_BELOW,
    SWITCH_TARGETS,
    TRIGGER_TARGETS,
    USE_CONDITIONS,
    commanded_states,
    is_operable,
    use_condition,
)
from hand_env.tasks.config import (
    ACTION_MODES,
    IN_HAND_TASKS,
    TASK_NAMES,
    EnvConfig,
    HoldConfig,
    TableConfig,
    TaskConfigError,
    UseConfig,
)
from hand_env.tasks.hold import HoldTask, default_target_state
from hand_env.tasks.schedule import (
    PERTURB_DIRECTIONS,
    EpisodePhase,
    Phase,
    Schedule,
    TablePhase,
    TableSchedule,
)
from hand_env.tasks.table import (
    TABLE_OBSERVATION,
    TABLE_OBSERVATION_STRUCTURE,
    TableRewardTerms,
    TableTask,
)
from hand_env.tasks.use import UseTask

__all__ = [
    "ACTION_MODES",
    "CARRY_BELOW",
    "IN_HAND_OBSERVATION",
    "IN_HAND_TASKS",
    "OBSERVATION_STRUCTURE",
    "PERTURB_DIRECTIONS",
    "SWITCH_TARGETS",
    "TABLE_OBSERVATION",
    "TABLE_OBSERVATION_STRUCTURE",
    "TASKS",
    "TASK_NAMES",
    "TRIGGER_TARGETS",
    "USE_CONDITIONS",
    "EnvConfig",
    "EpisodePhase",
    "HoldConfig",
    "HoldTask",
    "Phase",
    "RewardTerms",
    "Schedule",
    "StepOutcome",
    "TableConfig",
    "TablePhase",
    "TableRewardTerms",
    "TableSchedule",
    "TableTask",
    "Task",
    "TaskConfigError",
    "UseConfig",
    "UseTask",
    "commanded_states",
    "config_for",
    "default_target_state",
    "is_operable",
    "register_task",
    "task_type",
    "use_condition",
]

TASKS: dict[str, type[Task]] = {}
"""Each ``task=`` name and its class (:func:`register_task` adds one)."""


def register_task(task: type[Task]) -> type[Task]:
    """Make ``task`` available as ``ToolGraspEnv(task=task.name)`` (usable as a class
    decorator). Its ``config_type`` must default ``task`` to its name."""
    if not (isinstance(task, type) and issubclass(task, Task)) or not task.name:
        raise TypeError(f"{task!r}: expected a Task subclass with a name")
    default = task.config_type.__dataclass_fields__["task"].default
    if default != task.name:
        raise TypeError(
            f"{task.__name__}.config_type = {task.config_type.__name__} defaults task to "
            f"{default!r}: expected {task.name!r}"
        )
    if TASKS.get(task.name, task) is not task:
        raise ValueError(f"task {task.name!r} is already registered ({TASKS[task.name]!r})")
    TASKS[task.name] = task
    return task


for _task in (HoldTask, UseTask, TableTask):
    register_task(_task)
if tuple(TASKS) != TASK_NAMES:
    raise RuntimeError(f"task classes {tuple(TASKS)} do not match TASK_NAMES {TASK_NAMES}")


def task_type(name: str) -> type[Task]:
    """The task class registered as ``name`` (a clear error for an unknown one)."""
    if name not in TASKS:
        raise TaskConfigError(f"task = {name!r}: expected one of {tuple(TASKS)}")
    return TASKS[name]


def config_for(task: str, keywords: Mapping[str, Any], owner: str) -> EnvConfig:
    """The config of ``task`` from its ``keywords``. A keyword the task does not take raises
    TypeError in Python's wording, as ``owner``'s (the class taking them) own would: clients
    such as TorchRL retry without a keyword when the error says "unexpected keyword
    argument"."""
    cls = task_type(task).config_type
    unknown = sorted(set(keywords) - set(cls.field_names()))
    if unknown:
        takers = [
            name
            for name, other in TASKS.items()
            if name != task and set(unknown) <= set(other.config_type.field_names())
        ]
        hint = f"; the {' and '.join(map(repr, takers))} task takes it" if takers else ""
        raise TypeError(
            f"{owner}.__init__() got an unexpected keyword argument {unknown[0]!r} "
            f"(unknown to the {task!r} task: {unknown}{hint}); expected render_mode or one "
            f"of {sorted(cls.field_names())}"
        )
    return cls(**{**keywords, "task": task})
