"""The use task (``task="use"``, the default of ``ToolGrasp-v0``): the tool's use commands its
state and loads, and decides which fingers may touch which part.

Each episode commands a use condition, sampled at reset (seeded; ``options["target_state"]``
fixes the state) and observed as ``target_state`` (and, as the BPNN's second input, as
``open_state``):

| tool | command (target state) | the tool starts | what acts in the operate phase |
|---|---|---|---|
| clamp | an opening drawn uniformly from shut (0) to its widest (1 = 30 deg) | at it, sprung | |
| gun | the trigger at 0 (carry), 0.5 or 1 | released | |
| flashlight | the switch off (0) or on (1) | released | |
| screwdriver | | | a twist about the shaft, one way then the other (``twist_force``) |
| hammer | | | a strike on the head, in one control step (``strike_speed``) |
| others | | | (held, as in the hold task) |

The support yields over the close phase's last ``support_yield_time`` (0.2 s; the hold
task's lets go at once): the grasp takes the tool's weight before the checks begin. From the
end of the close phase on (release, the six pulses, the operate phase), at every step: the
tool keeps its pose at release within ``position_tolerance`` and ``rotation_tolerance``; its
state stays at the target (a clamp within ``clamp_tolerance``, a trigger within
``trigger_tolerance``, a switch within ``switch_tolerance``); and every contact gate of the
tool holds:

``opposition`` (clamps), ``index_on_trigger`` (a pulled trigger), ``thumb_on_switch`` (a
switch on), ``lens_free``, ``head_free``, ``shaft_free`` (:mod:`hand_env.tasks.tool_use`).

``is_success`` is true on each step of the operate phase while all of that has held at every
step so far.

The loads scale with the tool as a hand's use of it would: the twist is ``twist_force``
(12.5 N) tangent to the handle's surface, a torque of 0.2 N m on a 16 mm handle; the strike
takes ``strike_speed`` (1.2 m/s) off the head, 0.5 N s on a 0.42 kg head. Both are what this
hand's grasps resist on every screwdriver and hammer of the test split, about half of where
the planner's grasps start to slip (0.4 N m, 1.0 N s); docs/notes/use_task.md gives the
measurements and the real tools' figures.
"""

from __future__ import annotations

import numpy as np

from hand_env.sim.readouts import Readouts
from hand_env.sim.scene import ToolWorld
from hand_env.tasks.base import StepOutcome
from hand_env.tasks.commands import is_operable, presented_for_use, use_features
from hand_env.tasks.config import UseConfig
from hand_env.tasks.hold import InHandEpisode
from hand_env.tasks.rules import in_hand_terms
from hand_env.tasks.schedule import Phase
from hand_env.tasks.tool_use import ToolUse, UsesTool
from hand_env.tools.base import ToolFeatures, ToolSpec

__all__ = ["UseTask"]


class UseTask(UsesTool, InHandEpisode):
    """Commanded states, use loads and contact gates (see the module docstring)."""

    name = "use"
    config_type = UseConfig
    config: UseConfig
    pose_checked = (Phase.RELEASE, Phase.PERTURB, Phase.OPERATE)
    own_yield_time = 0.2  # (s)

    def __init__(self, config: UseConfig, dt: float) -> None:
        super().__init__(config, dt)
        self.use = ToolUse(config, self.schedule, dt)

    def presented_tool(self, tool: ToolSpec, target_state: float) -> ToolSpec:
        return presented_for_use(tool, target_state, self.config.clamp_spring_torque)

    def features(self, presented: ToolSpec, target_state: float) -> ToolFeatures:
        return use_features(presented, target_state)

    def _begin(self, world: ToolWorld, readouts: Readouts, target_state: float) -> StepOutcome:
        self.use.begin(world, readouts, target_state)
        info = self._info(0.0, 0.0, not is_operable(world.tool))
        return StepOutcome(self.phases[0], info=self.use.add_info(info, True, 0.0))

    def before_step(self, world: ToolWorld, readouts: Readouts, step: int) -> None:
        super().before_step(world, readouts, step)
        self.use.apply_loads(world, step)

    def after_step(
        self, world: ToolWorld, readouts: Readouts, step: int, contacts: np.ndarray, state: float
    ) -> StepOutcome:
        c = self.config
        phase = self.phases[step]
        checked = phase != Phase.CLOSE
        displacement, rotation, dropped = self._track_pose(readouts, step, phase)
        state_ok, state_error = self.use.judge(readouts, state, checked)
        success = (
            step + 1 >= self.schedule.operate_start
            and self._held
            and not self._dropped
            and self.use.held
        )
        terms = in_hand_terms(
            c, self.pose, checked, contacts, displacement, rotation, success, dropped
        )
        if c.reward_type == "dense":
            # the operation term every step, so that the close phase learns the command
            self.use.add_terms(terms, state_error, gates=checked)
        info = self.use.add_info(
            self._info(displacement, rotation, state_ok), state_ok, state_error
        )
        return StepOutcome(phase, success, dropped, terms, info)
