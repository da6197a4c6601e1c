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

- ``opposition`` (clamps): the thumb or the palm on one handle, at least two of the other
  fingers on the other;
- ``index_on_trigger`` (guns with a target above 0): the index finger touches the trigger, the
  only contact through which a trigger counts as pulled;
- ``thumb_on_switch`` (flashlights switched on): the thumb touches the switch;
- ``lens_free``, ``head_free``, ``shaft_free`` (flashlight, hammer, screwdriver): no finger and
  no palm on the lens end, the hammer's head, the screwdriver's shaft and tip.

``is_success`` is true on each step of the operate phase while all of that has held at every
step so far.

The loads scale with the tool as a hand's use of it would: the twist is ``twist_force``
(12.5 N) tangent to the handle's surface, a torque of 0.2 N m on a 16 mm handle; the strike
takes ``strike_speed`` (1.2 m/s) off the head, 0.5 N s on a 0.42 kg head. Both are what this
hand's grasps resist on every screwdriver and hammer of the test split, about half of where
the planner's grasps start to slip (0.4 N m, 1.0 N s); docs/use_task.md gives the
measurements and the real tools' figures.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hand_env.sim.readouts import N_CONTACT_GROUPS, Readouts
from hand_env.sim.scene import ToolWorld
from hand_env.tasks.base import RewardTerms, StepOutcome
from hand_env.tasks.config import TaskConfig
from hand_env.tasks.hold import HoldTask
from hand_env.tasks.schedule import Phase
from hand_env.tools.base import ToolFeatures, ToolSpec
from hand_env.tools.clamp import CLAMP_MAX_OPEN, Clamp
from hand_env.tools.gun import Gun
from hand_env.tools.stick import Stick

__all__ = [
    "CARRY_BELOW",
    "SWITCH_TARGETS",
    "TRIGGER_TARGETS",
    "USE_CONDITIONS",
    "UseTask",
    "commanded_states",
    "use_condition",
]

TRIGGER_TARGETS = (0.0, 0.5, 1.0)
"""A gun's commanded trigger states: carry, half, full."""
CARRY_BELOW = 0.25
"""A gun commanded below this is carried: the trigger finger off the trigger."""
SWITCH_TARGETS = (0.0, 1.0)
"""A flashlight's commanded switch states: off, on."""
USE_CONDITIONS = (
    "clamp shut",
    "clamp half",
    "clamp open",
    "trigger carry",
    "trigger half",
    "trigger full",
    "switch off",
    "switch on",
    "twist",
    "strike",
    "hold",
)
"""The benchmark's use conditions (:func:`use_condition`), in the order it reports them."""
_THUMB, _INDEX, _PALM = 0, 1, 5  # columns of Readouts.part_contacts
_CONDITIONS_OF = {"opening": 3, "trigger": len(TRIGGER_TARGETS), "switch": len(SWITCH_TARGETS)}
"""How many use conditions each kind of command (commanded_states' values but "") has: a
clamp's opening in thirds (use_condition), a gun's and a flashlight's targets."""


def commanded_states(tool: ToolSpec) -> str:
    """What ``target_state`` commands for ``tool``: ``"opening"`` (clamps, any value in
    [0, 1]), ``"trigger"`` (guns, any value in [0, 1]), ``"switch"`` (flashlights, 0 or 1) or
    ``""`` (no commanded state)."""
    if isinstance(tool, Clamp):
        return "opening"
    if isinstance(tool, Gun):
        return "trigger"
    if isinstance(tool, Stick) and tool.variant == "flashlight":
        return "switch"
    return ""


def use_condition(tool: ToolSpec, target_state: float) -> str:
    """The benchmark's use condition of an episode: ``clamp shut`` / ``half`` / ``open``
    (thirds of the opening), ``trigger carry`` / ``half`` / ``full``, ``switch off`` / ``on``,
    ``twist``, ``strike``, or ``hold`` (everything else)."""
    states = commanded_states(tool)
    if states == "opening":
        return "clamp " + (
            "shut" if target_state < 1 / 3 else "half" if target_state < 2 / 3 else "open"
        )
    if states == "trigger":
        label = "carry" if target_state < CARRY_BELOW else "half" if target_state < 0.75 else "full"
        return "trigger " + label
    if states == "switch":
        return "switch " + ("on" if target_state >= 0.5 else "off")
    if isinstance(tool, Stick) and tool.variant == "screwdriver":
        return "twist"
    if isinstance(tool, Stick) and tool.variant == "hammer":
        return "strike"
    return "hold"


class UseTask(HoldTask):
    """Commanded states, use loads and contact gates (see the module docstring)."""

    name = "use"
    POSE_CHECKED = (Phase.RELEASE, Phase.PERTURB, Phase.OPERATE)
    support_yield_time = 0.2  # (s)

    def __init__(self, config: TaskConfig, dt: float) -> None:
        super().__init__(config, dt)
        self._states = ""
        self._condition = "hold"
        self._gates: dict[str, bool] = {}
        self._state_held = True
        self._gates_held = True
        self._load_size = 0.0
        self._state_tolerance = self._tolerance_of(self._states)
        self._gate_kind = "none"  # opposition, trigger, switch, free or none
        self._gate_rows: tuple[int, ...] = ()  # where each gated part's counts start
        self._free_names: tuple[str, ...] = ()  # the free gates, in _gate_rows' order
        self._switch_row = -1

    # -- the command ----------------------------------------------------------------------

    def target_state(
        self, tool: ToolSpec, requested: float | None, rng: np.random.Generator
    ) -> float:
        states = commanded_states(tool)
        if requested is not None:
            if not states:
                raise ValueError(
                    f"options['target_state'] = {requested!r}: {type(tool).__name__} "
                    f"({tool.topology}) has no commanded state in the use task; only clamps "
                    "(opening), guns (trigger) and flashlights (switch) have one"
                )
            if states == "switch" and requested not in SWITCH_TARGETS:
                raise ValueError(
                    f"options['target_state'] = {requested!r}: a flashlight's switch is "
                    "commanded off (0) or on (1)"
                )
            return requested
        if states == "opening":
            return float(rng.uniform(0.0, 1.0))
        if states == "trigger":
            return TRIGGER_TARGETS[int(rng.integers(len(TRIGGER_TARGETS)))]
        if states == "switch":
            return SWITCH_TARGETS[int(rng.integers(len(SWITCH_TARGETS)))]
        return 0.0

    def evaluation_commands(
        self, tool: ToolSpec, ordinal: int, presentations: int, seed: int
    ) -> list[float | None]:
        """Commands balanced over the use conditions of the split's tools of one kind of
        command: their presentations, counted in split order (presentation k of the tool of
        ``ordinal`` is number ``ordinal * presentations + k``), fall in runs of as many as
        the kind has conditions (a clamp's and a gun's 3, a flashlight's 2), and each run
        holds each condition once, in an order drawn from ``seed``, the kind and the run. With
        3 presentations a gun is carried, half and fully pulled; with one, three guns in a
        row are. A clamp's opening is drawn uniformly within its condition's third of the
        range. A tool without a commanded state gets None (nothing to command)."""
        states = commanded_states(tool)
        if not states:
            return [None] * presentations
        if ordinal < 0 or presentations < 0:
            raise ValueError(
                f"ordinal = {ordinal}, presentations = {presentations}: expected >= 0 each"
            )
        n = _CONDITIONS_OF[states]
        kind = list(_CONDITIONS_OF).index(states)
        commands: list[float | None] = []
        for k in range(presentations):
            run, slot = divmod(ordinal * presentations + k, n)
            rng = np.random.default_rng([seed, kind, run])
            condition = int(rng.permutation(n)[slot])
            if states == "opening":  # thirds: shut, half, open (use_condition)
                commands.append((condition + float(rng.uniform(0.0, 1.0, n)[slot])) / 3.0)
            elif states == "trigger":
                commands.append(TRIGGER_TARGETS[condition])
            else:
                commands.append(SWITCH_TARGETS[condition])
        return commands

    def presented_tool(self, tool: ToolSpec, target_state: float) -> ToolSpec:
        if isinstance(tool, Clamp):
            spring = tool.spring_torque or self.config.clamp_spring_torque
            return dataclasses.replace(
                tool, open_angle=target_state * CLAMP_MAX_OPEN, spring_torque=spring
            )
        if isinstance(tool, Gun):
            return dataclasses.replace(tool, trigger=0.0)
        return tool

    def features(self, presented: ToolSpec, target_state: float) -> ToolFeatures:
        return dataclasses.replace(presented.features(), open_state=target_state)

    # -- the episode ----------------------------------------------------------------------

    def _begin(self, world: ToolWorld, readouts: Readouts, target_state: float) -> StepOutcome:
        tool = world.tool
        self._states = commanded_states(tool)
        self._condition = use_condition(tool, target_state)
        self._state_held = True
        self._gates_held = True
        self._head_offset = np.zeros(3)  # (m, tool frame) where the strike acts
        self._load_size = 0.0  # twist torque (N m) or strike impulse (N s)
        if self._condition == "twist" and isinstance(tool, Stick):
            self._load_size = self.config.twist_force * tool.radius
        elif self._condition == "strike" and isinstance(tool, Stick):
            m = world.model
            head = m.geom("tool/head").id  # a box: its volume is 8 x the half-sizes' product
            self._head_offset = m.geom_pos[head].copy()
            head_mass = float(m.geom_size[head].prod()) * 8.0 * tool.head_density  # (kg)
            self._load_size = head_mass * self.config.strike_speed
        outcome = super()._begin(world, readouts, target_state)
        self._state_tolerance = self._tolerance_of(self._states)
        self._plan_gates(readouts, tool)
        self._gates = self._gate_values(readouts)
        self._add_use_info(outcome.info, True, 0.0)
        return outcome

    def before_step(self, world: ToolWorld, readouts: Readouts, step: int) -> None:
        super().before_step(world, readouts, step)
        sched = self.schedule
        if step < sched.operate_start or not self._load_size:
            return
        d = world.data
        xfrc = d.xfrc_applied[world.tool_body]
        rot = d.xmat[world.tool_body].reshape(3, 3)  # tool frame -> world
        if self._condition == "twist":
            first_half = step < sched.operate_start + sched.operate // 2
            sign = 1.0 if first_half else -1.0
            xfrc[:3] = 0.0
            xfrc[3:] = rot[:, 0] * (sign * self._load_size)  # about the shaft (x)
        elif step == sched.operate_start:
            # the reaction of a blow struck with the head's +y face, in one control step,
            # applied at the head: a force at the centre of mass and its moment
            force = -rot[:, 1] * (self._load_size / self.dt)
            arm = d.xpos[world.tool_body] + rot @ self._head_offset - d.xipos[world.tool_body]
            xfrc[:3] = force
            xfrc[3:] = np.cross(arm, force)
        else:
            xfrc[:] = 0.0

    def after_step(
        self, world: ToolWorld, readouts: Readouts, step: int, contacts: np.ndarray, state: float
    ) -> StepOutcome:
        c = self.config
        phase = self.phases[step]
        displacement, rotation, dropped = self._track_pose(readouts, phase)
        state_ok, state_error, success = self._judge_use(
            world, readouts, step, state, checked=phase != Phase.CLOSE
        )
        terms = self._common_terms(phase, contacts, displacement, rotation, success, dropped)
        if c.reward_type == "dense":
            # the operation term every step, so that the close phase learns the command
            self._use_terms(terms, state_error, gates=phase != Phase.CLOSE)
        info = self._add_use_info(
            self._info(displacement, rotation, state_ok), state_ok, state_error
        )
        return StepOutcome(phase, success, dropped, terms, info)

    def _use_terms(self, terms: RewardTerms, state_error: float, gates: bool) -> None:
        """The dense use terms: ``reward_operation`` (1 at the command, 0 at five
        tolerances) for a tool with a commanded state, and, with ``gates``, ``reward_gate``
        (the fraction of the tool's gates holding)."""
        c = self.config
        if gates and self._gates:
            terms.gate = c.gate_reward_weight * sum(self._gates.values()) / len(self._gates)
        if self._states:
            scaled = state_error / (5.0 * self._state_tolerance)
            terms.operation = c.operation_reward_weight * max(0.0, 1.0 - scaled)

    def _judge_use(
        self, world: ToolWorld, readouts: Readouts, step: int, state: float, checked: bool
    ) -> tuple[bool, float, bool]:
        """This step's commanded-state error and gates; while ``checked``, whether they held.
        Returns (state_ok, state_error, success): success once the operate phase has begun
        and the pose, the state and every gate have held at every checked step."""
        state_error = abs(state - self._target) if self._states else 0.0
        state_ok = state_error <= self._state_tolerance
        self._gates = self._gate_values(readouts)
        if checked:
            self._state_held = self._state_held and state_ok
            self._gates_held = self._gates_held and all(self._gates.values())
        success = (
            step + 1 >= self.schedule.operate_start
            and self._held
            and not self._dropped
            and self._state_held
            and self._gates_held
        )
        return state_ok, state_error, success

    @property
    def load_size(self) -> float:
        """This episode's use load: the twist's torque (N m) or the strike's impulse (N s);
        0 without one."""
        return self._load_size

    # -- judgements -----------------------------------------------------------------------

    @property
    def state_tolerance(self) -> float:
        """The accepted error of this episode's commanded state (0..1 units)."""
        return self._state_tolerance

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
            self._gate_kind = "trigger" if self._target else "none"
            self._gate_rows = (row["trigger"],)
        else:
            free = [name for name in ("lens", "head", "shaft") if name in row]
            self._free_names = tuple(f"{name}_free" for name in free)
            self._gate_rows = tuple(row[name] for name in free)
            on = self._states == "switch" and bool(self._target)
            self._gate_kind = "switch" if on else "free"
            if on:
                self._switch_row = row["switch"]

    def _add_use_info(
        self, info: dict[str, object], state_ok: bool, state_error: float
    ) -> dict[str, object]:
        """``info`` (the hold task's entries) with the use task's added."""
        info["use_condition"] = self._condition
        info["gates"] = self._gates  # a new dict each step (_gate_values), never changed after
        info["state_ok"] = state_ok
        info["state_error"] = state_error
        info["state_held"] = self._state_held
        info["gates_held"] = self._gates_held
        return info
