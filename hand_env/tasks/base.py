"""What every ToolGrasp task object provides, dm_control-style, and one step's outcome.

A task owns its episode: its keywords (``config_type``), its worlds (``make_worlds``), its
observation's layout (``observation``), its action (``make_controller``) and its rules: how an
episode starts (``initialize_episode``), what acts on the tool before each control step's
physics (``before_step``: the support, pulses, loads) and what is judged after it
(``after_step``: tolerances, gates, success, reward terms, episode end). The env glues a task
to the world, the readouts and the controller; it never judges and never asks which task it
runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import mujoco
import numpy as np

from hand_env.control.controllers import Controller
from hand_env.sim.hand import HandIndex
from hand_env.sim.observation import ObservationLayout
from hand_env.sim.readouts import Readouts
from hand_env.sim.scene import ToolWorld, WorldCache
from hand_env.tasks.config import EnvConfig
from hand_env.tasks.schedule import EpisodePhase, Phase, PhaseSchedule
from hand_env.tools.base import ToolFeatures, ToolSpec

__all__ = [
    "IN_HAND_OBSERVATION",
    "OBSERVATION_STRUCTURE",
    "RewardTerms",
    "StepOutcome",
    "Task",
]

IN_HAND_OBSERVATION = ObservationLayout(phases=len(Phase))
"""The observation of the tasks whose tool is presented in the palm (hold, use): 82 values."""
OBSERVATION_STRUCTURE: dict[str, slice] = IN_HAND_OBSERVATION.structure
"""Slices of the in-hand observation (``ToolGrasp-v0``, ``ToolGraspHold-v0``) by name."""


@dataclass(slots=True)
class RewardTerms:
    """One step's reward terms; ``total`` is their sum."""

    contact: float = 0.0
    stability: float = 0.0
    operation: float = 0.0
    gate: float = 0.0
    success: float = 0.0
    drop: float = 0.0

    @property
    def total(self) -> float:
        return self.contact + self.stability + self.operation + self.gate + self.success + self.drop

    def write_info(self, info: dict[str, Any]) -> None:
        """Add the terms to ``info`` as its ``reward_*`` entries."""
        info["reward_contact"] = self.contact
        info["reward_stability"] = self.stability
        info["reward_operation"] = self.operation
        info["reward_gate"] = self.gate
        info["reward_success"] = self.success
        info["reward_drop"] = self.drop


@dataclass(slots=True)
class StepOutcome:
    """What a task judged about one control step (or the start of an episode)."""

    phase: EpisodePhase
    success: bool = False
    terminated: bool = False
    terms: RewardTerms = field(default_factory=RewardTerms)
    info: dict[str, Any] = field(default_factory=dict)
    """The task's own ``info`` entries, a new dict each step (the env adds the readouts and
    the reward terms to it)."""

    def env_info(
        self,
        features: np.ndarray,
        tool_kind: str,
        contacts: np.ndarray,
        tool_state: float,
        target_state: float,
        warning: str,
    ) -> dict[str, Any]:
        """The step's whole ``info``: the task's entries, the episode's and the readouts',
        and the reward terms."""
        info = self.info
        info["phase"] = self.phase.label
        info["is_success"] = bool(self.success)
        info["tool_features"] = features.copy()
        info["tool_kind"] = tool_kind
        info["contacts"] = contacts
        info["tool_state"] = tool_state
        info["target_state"] = target_state
        info["physics_warning"] = warning
        self.terms.write_info(info)
        return info


class Task:
    """The rules of one kind of ToolGrasp episode.

    Args:
        config: the env's configuration (an instance of the task's ``config_type``).
        dt: the control period (s).
    """

    name: ClassVar[str] = ""
    """The ``task=`` name this task is registered under."""
    config_type: ClassVar[type[EnvConfig]] = EnvConfig
    """The dataclass of the keywords the task takes."""
    observation: ClassVar[ObservationLayout] = IN_HAND_OBSERVATION
    """The layout of the task's observation."""
    reset_options: ClassVar[tuple[str, ...]] = ()
    """The ``reset(options=)`` keys this task takes beyond ``tool`` and ``target_state``."""

    def __init__(self, config: EnvConfig, dt: float) -> None:
        if type(config) is not self.config_type:
            raise TypeError(
                f"{type(self).__name__} takes a {self.config_type.__name__}: got "
                f"{type(config).__name__}"
            )
        self.config = config
        self.dt = dt
        self.schedule: PhaseSchedule = self._make_schedule()
        steps = range(self.schedule.length)
        # per control step: its phase and the fraction of the phase done after it
        self.phases = [self.schedule.phase(t) for t in steps]
        self.progress = [self.schedule.progress(t) for t in steps]

    def _make_schedule(self) -> PhaseSchedule:
        raise NotImplementedError

    @classmethod
    def make_worlds(cls, config: EnvConfig) -> WorldCache:
        """The cache of the worlds the task's episodes run in (one per tool topology) under
        ``config``."""
        return WorldCache()

    def make_controller(self, fingers: Controller) -> Controller:
        """The task's action: here the fingers' alone."""
        return fingers

    @property
    def length(self) -> int:
        """Control steps in a full episode."""
        return self.schedule.length

    def target_state(
        self, tool: ToolSpec, requested: float | None, rng: np.random.Generator
    ) -> float:
        """The episode's commanded tool state: ``requested`` when given (checked), else the
        task's choice for ``tool``."""
        raise NotImplementedError

    def evaluation_commands(
        self, tool: ToolSpec, ordinal: int, presentations: int, seed: int
    ) -> list[float | None]:
        """The commands of ``presentations`` evaluation episodes of ``tool``, for
        ``options["target_state"]`` (None: the task's default); ``ordinal``: how many tools
        with the same kind of command (:func:`~hand_env.tasks.use.commanded_states`) come
        before it in the evaluated split. This task commands nothing."""
        return [None] * presentations

    def take_options(self, options: dict[str, Any]) -> None:
        """Take the episode's own reset options (keys of :attr:`reset_options`; checked, and
        the next episode set up by them); this task takes none."""

    def presented_tool(self, tool: ToolSpec, target_state: float) -> ToolSpec:
        """The tool as the episode starts (a use task opens a clamp to its commanded
        opening); the world loads this one."""
        return tool

    def features(self, presented: ToolSpec, target_state: float) -> ToolFeatures:
        """The episode's BPNN features (observed as ``tool_type``, ``open_state``,
        ``envelope_radius``)."""
        return presented.features()

    def observed_features(self, tool: ToolSpec, target_state: float | None) -> ToolFeatures:
        """The features an episode of ``tool`` under ``target_state`` observes, before it is
        presented (None: a tool without a commanded state, observed as 0)."""
        state = 0.0 if target_state is None else target_state
        return self.features(self.presented_tool(tool, state), state)

    def start_posture(self, hand: HandIndex) -> np.ndarray:
        """(21,) the finger joint angles (rad) the episode starts in, and holds until the
        first action: the open hand."""
        return hand.open_posture

    def start_episode(
        self, world: ToolWorld, readouts: Readouts, target_state: float, rng: np.random.Generator
    ) -> StepOutcome:
        """Reset the world, put the hand in :meth:`start_posture` (its actuators holding it)
        and :meth:`initialize_episode`."""
        m, d = world.model, world.data
        mujoco.mj_resetData(m, d)
        posture = self.start_posture(world.hand)
        d.qpos[world.hand.qpos_adr] = posture
        d.ctrl[world.hand.actuator_ids] = posture
        return self.initialize_episode(world, readouts, target_state, rng)

    def initialize_episode(
        self, world: ToolWorld, readouts: Readouts, target_state: float, rng: np.random.Generator
    ) -> StepOutcome:
        """Set the world up for a new episode (the world is reset and the hand already in
        :meth:`start_posture`); returns the judgement of the starting state."""
        raise NotImplementedError

    def before_step(self, world: ToolWorld, readouts: Readouts, step: int) -> None:
        """Act on the world before control step ``step``'s physics (0-based)."""
        raise NotImplementedError

    def after_step(
        self, world: ToolWorld, readouts: Readouts, step: int, contacts: np.ndarray, state: float
    ) -> StepOutcome:
        """Judge control step ``step`` once its physics has run."""
        raise NotImplementedError
