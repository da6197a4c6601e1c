"""The tool's use as an episode rule (the use and table tasks compose it): the commanded
state and its tolerance, the loads of the operate phase and the contact gates.

Gates, by tool:

- ``opposition`` (clamps): the thumb or the palm on one handle, at least two of the other
  fingers on the other;
- ``index_on_trigger`` (guns with a target above 0): the index finger touches the trigger, the
  only contact through which a trigger counts as pulled;
- ``thumb_on_switch`` (flashlights switched on): the thumb touches the switch;
- ``lens_free``, ``head_free``, ``shaft_free`` (flashlight, hammer, screwdriver): no finger and
  no palm on the lens end, the hammer's head, the screwdriver's shaft and tip.

Loads: a screwdriver is twisted about its shaft, one way for the first half of the operate
phase and the other way after (a torque of ``twist_force`` x the handle's radius); a hammer is
struck once as the operate phase begins (an impulse of its head's mass x ``strike_speed`` on
the head's +y face, in one control step).
"""

from __future__ import annotations

import numpy as np

from hand_env.sim.readouts import N_CONTACT_GROUPS, Readouts
from hand_env.sim.scene import ToolWorld
from hand_env.tasks.base import RewardTerms
from hand_env.tasks.commands import (
    balanced_commands,
    choose_command,
    commanded_states,
    use_condition,
)
from hand_env.tasks.config import TableConfig, UseConfig
from hand_env.tasks.schedule import PhaseSchedule
from hand_env.tools.base import ToolSpec
from hand_env.tools.clamp import CLAMP_MAX_OPEN, Clamp
from hand_env.tools.gun import Gun
from hand_env.tools.stick import Stick

__all__ = ["ToolUse", "UsesTool"]

_THUMB, _INDEX, _PALM = 0, 1, 5  # columns of Readouts.part_contacts


class ToolUse:
    """One episode's use: its command, loads and gates, and whether they have held."""

    def __init__(self, config: UseConfig | TableConfig, schedule: PhaseSchedule, dt: float):
        self.config = config
        self.dt = dt
        self.operate_start = schedule.operate_start
        self.twist_turns = schedule.operate_start + schedule.operate // 2  # the twist reverses
        self.states = ""
        self.condition = "hold"
        self.target = 0.0
        self.gates: dict[str, bool] = {}
        self.state_held = True
        self.gates_held = True
        self.load_size = 0.0
        """This episode's use load: the twist's torque (N m) or the strike's impulse (N s); 0
        without one."""
        self.state_tolerance = self._tolerance_of("")
        """The accepted error of this episode's commanded state (0..1 units)."""
        self._head_offset = np.zeros(3)  # (m, tool frame) where the strike acts
        self._gate_kind = "none"  # opposition, trigger, switch, free or none
        self._gate_rows: tuple[int, ...] = ()  # where each gated part's counts start
        self._free_names: tuple[str, ...] = ()  # the free gates, in _gate_rows' order
        self._switch_row = -1

    @property
    def held(self) -> bool:
        """Whether the state and every gate have held at every checked step so far."""
        return self.state_held and self.gates_held

    def begin(self, world: ToolWorld, readouts: Readouts, target_state: float) -> None:
        tool = world.tool
        self.states = commanded_states(tool)
        self.condition = use_condition(tool, target_state)
        self.target = target_state
        self.state_held = True
        self.gates_held = True
        self._head_offset = np.zeros(3)
        self.load_size = 0.0
        if self.condition == "twist" and isinstance(tool, Stick):
            self.load_size = self.config.twist_force * tool.radius
        elif self.condition == "strike" and isinstance(tool, Stick):
            m = world.model
            head = m.geom("tool/head").id  # a box: its volume is 8 x the half-sizes' product
            self._head_offset = m.geom_pos[head].copy()
            head_mass = float(m.geom_size[head].prod()) * 8.0 * tool.head_density  # (kg)
            self.load_size = head_mass * self.config.strike_speed
        self.state_tolerance = self._tolerance_of(self.states)
        self._plan_gates(readouts, tool)
        self.gates = self._gate_values(readouts)

    def apply_loads(self, world: ToolWorld, step: int) -> None:
        """The operate phase's twist or strike (after the pulses' forces are written)."""
        if step < self.operate_start or not self.load_size:
            return
        d = world.data
        xfrc = d.xfrc_applied[world.tool_body]
        rot = d.xmat[world.tool_body].reshape(3, 3)  # tool frame -> world
        if self.condition == "twist":
            sign = 1.0 if step < self.twist_turns else -1.0
            xfrc[:3] = 0.0
            xfrc[3:] = rot[:, 0] * (sign * self.load_size)  # about the shaft (x)
        elif step == self.operate_start:
            # the reaction of a blow struck with the head's +y face, in one control step,
            # applied at the head: a force at the centre of mass and its moment
            force = -rot[:, 1] * (self.load_size / self.dt)
            arm = d.xpos[world.tool_body] + rot @ self._head_offset - d.xipos[world.tool_body]
            xfrc[:3] = force
            xfrc[3:] = np.cross(arm, force)
        else:
            xfrc[:] = 0.0

    def judge(self, readouts: Readouts, state: float, checked: bool) -> tuple[bool, float]:
        """This step's commanded-state error and gates; while ``checked``, whether they held.
        Returns (state_ok, state_error)."""
        state_error = abs(state - self.target) if self.states else 0.0
        state_ok = state_error <= self.state_tolerance
        self.gates = self._gate_values(readouts)
        if checked:
            self.state_held = self.state_held and state_ok
            self.gates_held = self.gates_held and all(self.gates.values())
        return state_ok, state_error

    def add_terms(self, terms: RewardTerms, state_error: float, gates: bool) -> None:
        """The dense use terms: ``reward_operation`` (1 at the command, 0 at five
        tolerances) for a tool with a commanded state, and, with ``gates``, ``reward_gate``
        (the fraction of the tool's gates holding)."""
        c = self.config
        if gates and self.gates:
            terms.gate = c.gate_reward_weight * sum(self.gates.values()) / len(self.gates)
        if self.states:
            scaled = state_error / (5.0 * self.state_tolerance)
            terms.operation = c.operation_reward_weight * max(0.0, 1.0 - scaled)

    def add_info(
        self, info: dict[str, object], state_ok: bool, state_error: float
    ) -> dict[str, object]:
        """``info`` with the use's entries added."""
        info["use_condition"] = self.condition
        info["gates"] = self.gates  # a new dict each step (_gate_values), never changed after
        info["state_ok"] = state_ok
        info["state_error"] = state_error
        info["state_held"] = self.state_held
        info["gates_held"] = self.gates_held
        return info

    # -- gates ----------------------------------------------------------------------------

    def _tolerance_of(self, states: str) -> float:
        c = self.config
        if states == "opening":
            return c.clamp_tolerance / CLAMP_MAX_OPEN
        if states == "trigger":
            return c.trigger_tolerance
        return c.switch_tolerance

    def _gate_values(self, readouts: Readouts) -> dict[str, bool]:
        """This step's contact gates of the episode's tool, by name (every step: plain Python
        over the few contact counts, which costs less than array operations on them; the rows
        each gate reads are found once per episode, by :meth:`_plan_gates`)."""
        # contacts of each gated part with the thumb, index..little, palm: 6 per part
        counts = readouts.data.sensordata[readouts.parts].tolist()
        kind = self._gate_kind
        if kind == "opposition":
            fixed, moving = self._gate_rows[0], self._gate_rows[1]

            def holds(one: int, other: int) -> bool:
                # counts are never negative: a count is 0 or touching
                fingers = 4 - counts[other + _INDEX : other + _PALM].count(0.0)
                return (counts[one + _THUMB] > 0 or counts[one + _PALM] > 0) and fingers >= 2

            return {"opposition": holds(fixed, moving) or holds(moving, fixed)}
        if kind == "trigger":
            return {"index_on_trigger": counts[self._gate_rows[0] + _INDEX] > 0}
        if kind == "none":
            return {}
        gates = {
            name: not any(counts[row : row + N_CONTACT_GROUPS])
            for name, row in zip(self._free_names, self._gate_rows, strict=True)
        }
        if kind == "switch":
            gates["thumb_on_switch"] = counts[self._switch_row + _THUMB] > 0
        return gates

    def _plan_gates(self, readouts: Readouts, tool: ToolSpec) -> None:
        """Which gates this episode's tool has, and where each reads its contact counts."""
        # where each gated part's contact counts start in the readouts' block (6 per part)
        row = {n: N_CONTACT_GROUPS * i for i, n in enumerate(readouts.part_names)}
        self._free_names = ()
        self._switch_row = -1
        if isinstance(tool, Clamp):
            self._gate_kind = "opposition"
            self._gate_rows = (row["fixed_handle"], row["moving_handle"])
        elif isinstance(tool, Gun):
            # a carried gun (a target of 0) has no gate
            self._gate_kind = "trigger" if self.target else "none"
            self._gate_rows = (row["trigger"],)
        else:
            free = [name for name in ("lens", "head", "shaft") if name in row]
            self._free_names = tuple(f"{name}_free" for name in free)
            self._gate_rows = tuple(row[name] for name in free)
            on = self.states == "switch" and bool(self.target)
            self._gate_kind = "switch" if on else "free"
            if on:
                self._switch_row = row["switch"]


class UsesTool:
    """What a task that composes :class:`ToolUse` (``self.use``) answers through it: the
    episode's command, the evaluation's balanced commands, the state's tolerance and the load.
    Listed before the task base, so that these take the place of its defaults."""

    use: ToolUse

    @property
    def state_tolerance(self) -> float:
        """The accepted error of this episode's commanded state (0..1 units)."""
        return self.use.state_tolerance

    @property
    def load_size(self) -> float:
        """This episode's use load: the twist's torque (N m) or the strike's impulse (N s)."""
        return self.use.load_size

    def target_state(
        self, tool: ToolSpec, requested: float | None, rng: np.random.Generator
    ) -> float:
        return choose_command(tool, requested, rng)

    def evaluation_commands(
        self, tool: ToolSpec, ordinal: int, presentations: int, seed: int
    ) -> list[float | None]:
        """Commands balanced over the use conditions
        (:func:`~hand_env.tasks.commands.balanced_commands`)."""
        return balanced_commands(tool, ordinal, presentations, seed)
