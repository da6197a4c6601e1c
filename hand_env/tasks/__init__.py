"""ToolGrasp's task objects: the rules of each kind of episode, apart from the env's glue.

``TASKS`` maps each ``task=`` name to its class; :mod:`hand_env.tasks.schedule` holds the phase
schedule, :mod:`hand_env.tasks.config` the env's keywords.
"""

from __future__ import annotations

from hand_env.tasks.base import RewardTerms, StepOutcome, Task
from hand_env.tasks.config import (
    ACTION_MODES,
    IN_HAND_TASKS,
    TASK_NAMES,
    TaskConfig,
    TaskConfigError,
)
from hand_env.tasks.hold import HoldTask, default_target_state, is_operable
from hand_env.tasks.schedule import (
    PERTURB_DIRECTIONS,
    Phase,
    Schedule,
    TablePhase,
    TableSchedule,
)
from hand_env.tasks.table import TableRewardTerms, TableTask
from hand_env.tasks.use import (
    CARRY_BELOW,
    SWITCH_TARGETS,
    TRIGGER_TARGETS,
    USE_CONDITIONS,
    UseTask,
    commanded_states,
    use_condition,
)

__all__ = [
    "CARRY_BELOW",
    "ACTION_MODES",
    "PERTURB_DIRECTIONS",
    "TASKS",
    "TASK_NAMES",
    "TRIGGER_TARGETS",
    "USE_CONDITIONS",
    "HoldTask",
    "IN_HAND_TASKS",
    "Phase",
    "RewardTerms",
    "Schedule",
    "TablePhase",
    "TableRewardTerms",
    "TableSchedule",
    "TableTask",
    "SWITCH_TARGETS",
    "StepOutcome",
    "Task",
    "TaskConfig",
    "TaskConfigError",
    "UseTask",
    "commanded_states",
    "default_target_state",
    "is_operable",
    "use_condition",
]

TASKS: dict[str, type[Task]] = {task.name: task for task in (HoldTask, UseTask, TableTask)}
if tuple(TASKS) != TASK_NAMES:
    raise RuntimeError(f"task classes {tuple(TASKS)} do not match TASK_NAMES {TASK_NAMES}")
