"""ToolGraspEnv: the Gymnasium environment (glue between the world, the readouts and the task)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from hand_env.diagnostics import (
    PhysicsWarning,
    install_mujoco_warning_handler,
    recent_mujoco_messages,
)
from hand_env.hand import FINGERS, load_hand_model
from hand_env.ik import FingertipIK
from hand_env.readouts import Readouts, quat_angle_between
from hand_env.scene import CAMERA, ToolWorld, WorldCache
from hand_env.task import (
    PERTURB_DIRECTIONS,
    Phase,
    RewardTerms,
    Schedule,
    TaskConfig,
    TaskConfigError,
    default_target_state,
    is_operable,
)
from hand_env.tools.base import ENVELOPE_RADIUS_MAX, ToolSpec, ToolType, compiled_tool
from hand_env.tools.clamp import CLAMP_MAX_OPEN
from hand_env.tools.splits import SPLITS, tool_split

__all__ = ["OBSERVATION_STRUCTURE", "ToolGraspEnv", "features_from_observation"]

_RESET_OPTIONS = ("tool", "target_state")
_N_JOINTS = 21
_QPOS_MARGIN = 0.1  # (rad) contacts can push a joint slightly past its limit
_FINGERTIP_BOUND = 0.25  # (m) every fingertip stays inside this box around the wrist
_TOOL_POS_BOUND = 0.5  # (m) tool positions relative to the palm are clipped to this box
_QVEL_BOUND = 100.0  # (rad/s) far above what the damped finger servos reach; clipped
_TOUCH_BOUND = 200.0  # (N) ten times a fingertip's force; clipped


def _observation_layout() -> dict[str, int]:
    """Observation slices in order; the first six come straight from MuJoCo sensors."""
    return {
        "qpos": _N_JOINTS,
        "qvel": _N_JOINTS,
        "fingertips": 3 * len(FINGERS),
        "tool_pos": 3,
        "tool_quat": 4,
        "touch": len(FINGERS) + 1,
        "tool_state": 1,
        "target_state": 1,
        "tool_type": 3,
        "open_state": 1,
        "envelope_radius": 1,
        "phase": len(Phase),
        "phase_progress": 1,
    }


_SENSED = ("qpos", "qvel", "fingertips", "tool_pos", "tool_quat", "touch")


def _slices(layout: dict[str, int]) -> dict[str, slice]:
    out, start = {}, 0
    for name, size in layout.items():
        out[name] = slice(start, start + size)
        start += size
    return out


OBSERVATION_STRUCTURE: dict[str, slice] = _slices(_observation_layout())
"""Slices of ToolGrasp-v0's observation by name (the same as each env's
``observation_structure``)."""


def features_from_observation(observation: np.ndarray) -> np.ndarray:
    """(n, 3) or (3,) [tool type 1-3, open state, envelope radius] read from observations."""
    obs = np.asarray(observation, dtype=np.float64)
    s = OBSERVATION_STRUCTURE
    if obs.shape[-1] != s["phase_progress"].stop:
        raise ValueError(
            f"observation of shape {obs.shape}: expected (..., {s['phase_progress'].stop}) "
            "ToolGrasp-v0 observations"
        )
    tool_type = obs[..., s["tool_type"]].argmax(axis=-1) + 1.0
    return np.stack(
        [tool_type, obs[..., s["open_state"]][..., 0], obs[..., s["envelope_radius"]][..., 0]],
        axis=-1,
    )


class ToolGraspEnv(gym.Env[np.ndarray, np.ndarray]):
    """A human-sized five-finger hand grasps a tool, holds it through release and
    perturbation, and operates it (clamps, guns).

    ## Description
    A right hand on a fixed wrist mount, palm facing down, is presented a tool at the palm's
    grasp site (with small seeded random offsets: ``position_noise`` per axis,
    ``rotation_noise`` in angle). The tool hangs on a support while the policy closes the
    fingers; then the support lets go, six force pulses push the tool, and clamps must be
    squeezed / triggers pulled. Tools are procedural (:mod:`hand_env.tools`): clamps, sticks
    (handle, flashlight, screwdriver, hammer), guns, cylinders, square boxes and plates.

    ## Episode phases (control steps at ``1 / dt`` Hz; ``dt = frame_skip * 0.004`` s)
    | phase | default length | what happens |
    |---|---|---|
    | ``close`` | 1.0 s (25 steps) | the tool hangs on the support; the fingers close |
    | ``release`` | 0.4 s (10 steps) | the support lets go; gravity acts |
    | ``perturb`` | 6 x 0.2 s (30 steps) | pulses of the tool's weight, palm +x -x +y -y +z -z |
    | ``operate`` | 1.0 s (25 steps) | squeeze the clamp / pull the trigger; others: hold |

    ## Action space
    ``action_mode="joint"``: ``Box(-1, 1, (21,), float32)``, absolute position targets of the
    21 finger actuators normalized to their control ranges (= joint ranges): -1 the lower
    limit, +1 the upper. The order is ``env.unwrapped.joint_names`` (thumb CMC abduction, CMC
    flexion, MCP abduction, MCP, IP; then index, middle, ring, little: abduction, MCP, PIP,
    DIP).

    ``action_mode="fingertip"``: ``Box(-1, 1, (15,), float32)``, the five fingertip targets
    (thumb first, x y z, wrist frame), each normalized to its finger's workspace box
    ``env.unwrapped.fingertip_workspace`` ((5, 2, 3): low, high in m; the box of the fingertip
    over every joint-range corner and 4096 random in-limit configurations, widened by 5 mm).
    Every control step the differential-IK controller (:mod:`hand_env.ik`) turns the targets
    into joint angles, and they become the actuator targets: on an episode's first step a full
    solve from the relaxed posture (:meth:`~hand_env.ik.FingertipIK.solve_command`: to 1 mm, 60
    iterations per start, restarts), held while the targets stay unchanged; when they change,
    ``ik_iterations`` warm-started iterations from the previous command per step
    (:meth:`~hand_env.ik.FingertipIK.track`: kept only when they bring the fingertips closer, so
    noise of a fraction of a millimetre or out-of-reach targets leave the command alone). The
    servos then move the fingers along joint-space paths, so held fingertip targets behave
    exactly like the planner's joint targets in joint mode. There is no separate grip channel: a
    target placed a few millimetres inside a tool's surface makes the position servos squeeze
    (up to their force limits), which is how clamps are squeezed and triggers pulled.
    ``targets_to_action`` / ``action_to_targets`` convert between metres and actions (in joint
    mode they go through the IK and the forward kinematics).

    In both modes the wrist mount is not actuated by the policy. Values outside [-1, 1] are
    clipped; NaN, inf or a wrong shape raise ``ValueError``.

    ## Observation space
    A flat ``Box(float32)`` of 82 values; ``env.unwrapped.observation_structure`` maps each
    name to its slice:

    | slice | size | meaning (units) | bounds |
    |---|---|---|---|
    | ``qpos`` | 21 | finger joint angles (rad) | joint range +- 0.1 (clipped) |
    | ``qvel`` | 21 | finger joint velocities (rad/s) | +- 100 (clipped) |
    | ``fingertips`` | 15 | fingertips, wrist frame (m), thumb first, xyz | +- 0.25 (clipped) |
    | ``tool_pos`` | 3 | tool frame origin in the palm frame (m) | +- 0.5 (clipped) |
    | ``tool_quat`` | 4 | tool orientation in the palm frame (w, x, y, z) | +- 1 |
    | ``touch`` | 6 | normal force on the distal phalanges and the palm (N) | 0 .. 200 (clipped) |
    | ``tool_state`` | 1 | clamp opening / 30 deg, or trigger travel fraction | 0 .. 1 (clipped) |
    | ``target_state`` | 1 | the operation's target state | 0 .. 1 |
    | ``tool_type`` | 3 | one-hot clamp, stick, gun | 0 .. 1 |
    | ``open_state`` | 1 | the tool's initial open state (BPNN input) | 0 .. 1 |
    | ``envelope_radius`` | 1 | minimum envelope radius (m) | 0 .. 0.1 |
    | ``phase`` | 4 | one-hot close, release, perturb, operate | 0 .. 1 |
    | ``phase_progress`` | 1 | fraction of the current phase elapsed | 0 .. 1 |

    Wrist frame: x radial, y distal, z palmar; the palm frame has the same axes, its origin at
    the palm's grasp site. The first six slices are MuJoCo sensors of the world
    (``toolgrasp/*``), evaluated for the state reached at the end of the control step.

    ## Rewards (``reward_type="dense"``; every weight is a keyword)
    ``reward = reward_contact + reward_stability + reward_operation + reward_success +
    reward_drop``, each term also in ``info``:

    - ``reward_contact``: ``contact_reward_weight`` x fraction of the five fingers touching
      the tool, every step;
    - ``reward_stability``: after release, ``stability_reward_weight`` x
      ``(1 - d / position_tolerance)+ * (1 - a / rotation_tolerance)+`` for displacement ``d``
      and rotation ``a`` relative to the pose at release;
    - ``reward_operation``: in the operate phase of clamps and guns,
      ``operation_reward_weight`` x ``(1 - |tool_state - target_state|)``;
    - ``reward_success``: ``success_reward_weight`` on every step that counts as a success;
    - ``reward_drop``: ``-drop_penalty_weight`` on the step the tool drops.

    ``reward_type="sparse"`` gives ``reward_success`` alone (the other terms are reported 0).

    ## Success (``info["is_success"]``, every step)
    True once the perturb phase is over, when through release and perturb the tool stayed
    within ``position_tolerance`` (2 cm) and ``rotation_tolerance`` (15 deg) of its pose
    relative to the palm at the moment of release, it has not dropped, and, for clamps and
    guns, the operation is at its target now (clamp opening within ``clamp_tolerance`` of
    the target, trigger state within ``trigger_tolerance``).

    ## Starting state
    The hand in its open posture (:data:`hand_env.hand.OPEN_POSTURE_DEG`) at rest, the
    actuators holding it; the tool at the grasp site with its seeded random offset, its
    internal joint at the tool's state, welded to the support.

    ## Episode end
    - ``terminated``: the tool dropped (farther than ``drop_distance``, 6 cm, from the grasp
      site).
    - ``truncated``: the phase schedule ended (90 steps by default; registration also sets
      ``max_episode_steps`` to it), or a MuJoCo warning or a non-finite state occurred
      (``info["physics_warning"]`` then names it, a :class:`~hand_env.diagnostics.PhysicsWarning`
      is raised once, naming the tool; the next ``reset`` starts cleanly). MuJoCo's own
      messages go to the ``hand_env.mujoco`` logger, not to ``MUJOCO_LOG.TXT``.

    ## Info
    ``phase`` (str), ``is_success`` (bool), ``tool_features`` (float32 [type, open state,
    envelope radius]), ``tool_kind``, ``displacement`` (m) and ``rotation`` (rad) relative
    to the pose at release (0 before release), ``contacts`` (int (6,): contacts with the
    thumb, index, middle, ring, little, palm), ``tool_state``, ``target_state``,
    ``held`` (bool: within tolerance so far), ``operated`` (bool), the ``reward_*`` terms,
    and ``physics_warning`` (str, empty when none).

    ## Reset options
    ``options={"tool": ToolSpec or split name, "target_state": float in [0, 1]}``; the target
    defaults to 0 for clamps (squeezed shut) and 1 for guns (fully pulled).

    ## Arguments
    ``render_mode`` (None, ``"rgb_array"``, ``"human"``) and every field of
    :class:`hand_env.task.TaskConfig` as a keyword: ``tools`` (split name or list of
    ToolSpec, default ``"train"``), ``action_mode`` (``"joint"`` or ``"fingertip"``),
    ``ik_iterations`` (1, fingertip mode), ``frame_skip`` (10),
    ``close_time`` (1.0 s), ``release_time`` (0.4 s), ``pulse_time`` (0.2 s),
    ``operate_time`` (1.0 s), ``reward_type`` (``"dense"``), ``contact_reward_weight``
    (0.2), ``stability_reward_weight`` (0.5), ``operation_reward_weight`` (0.5),
    ``success_reward_weight`` (1.0), ``drop_penalty_weight`` (10.0), ``position_tolerance``
    (0.02 m), ``rotation_tolerance`` (15 deg), ``drop_distance`` (0.06 m),
    ``clamp_tolerance`` (3 deg), ``trigger_tolerance`` (0.2), ``perturb_scale`` (1.0),
    ``position_noise`` (0.003 m), ``rotation_noise`` (5 deg), ``clearance`` (0.002 m),
    ``width`` / ``height`` (480 x 360 px).

    ``env.unwrapped.model`` / ``data`` are the ``MjModel`` / ``MjData`` being stepped. One
    world is compiled per tool topology (kind and variant) and reused, so these objects change
    when a reset brings a tool of another topology.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        unknown = sorted(set(kwargs) - set(TaskConfig.field_names()))
        if unknown:
            raise TypeError(
                f"ToolGraspEnv got unknown keyword(s) {unknown}; expected render_mode or one "
                f"of {sorted(TaskConfig.field_names())}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise TaskConfigError(
                f"render_mode = {render_mode!r}: expected None or one of "
                f"{self.metadata['render_modes']}"
            )
        self.config = TaskConfig(**kwargs)
        self.render_mode = render_mode
        install_mujoco_warning_handler()  # MuJoCo's warnings reach info and PhysicsWarning
        self._tools = self._resolve_tools(self.config.tools, "tools")
        for tool in self._tools:
            # compile each tool of the pool once now (its small model, its envelope), so that
            # a reset only copies numbers into a world: about 1 ms per tool, here
            compiled_tool(tool)
            tool.features()
        self._split_cache: dict[str, list[ToolSpec]] = {}
        self._worlds = WorldCache()
        self._readouts: dict[str, Readouts] = {}
        self._renderers: dict[str, mujoco.Renderer] = {}
        self._viewer: Any = None
        self._viewer_model: mujoco.MjModel | None = None
        self._world = self._worlds.get(self._tools[0])
        self._read = self._readouts_for(self._world)

        timestep = float(self._world.model.opt.timestep)
        self.frame_skip = self.config.frame_skip
        self.dt = self.frame_skip * timestep  # (s) control period
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}
        self.schedule = Schedule.from_config(self.config, self.dt)
        # per control step: its phase, its pulse (-1 none), the phase fraction done after it
        steps = range(self.schedule.length)
        self._phases = [self.schedule.phase(t) for t in steps]
        self._pulses = [self.schedule.pulse_index(t) for t in steps]
        self._progress = [self.schedule.progress(t) for t in steps]

        hand = self._world.hand
        self.joint_names: tuple[str, ...] = hand.joint_names
        self._ctrl_lo, self._ctrl_hi = hand.ctrl_range.T.copy()
        self._ctrl_mid = (self._ctrl_lo + self._ctrl_hi) / 2
        self._ctrl_half = (self._ctrl_hi - self._ctrl_lo) / 2
        self._actuators = hand.actuator_ids
        self._open_posture = hand.open_posture

        layout = _observation_layout()
        self.observation_structure: dict[str, slice] = dict(OBSERVATION_STRUCTURE)
        start = sum(layout.values())
        self._obs = np.zeros(start)
        self._obs_clipped = np.zeros(start)
        self._n_sensed = sum(layout[name] for name in _SENSED)
        self._i_tool_state = self.observation_structure["tool_state"].start
        self._i_progress = self.observation_structure["phase_progress"].start
        self._phase_slice = self.observation_structure["phase"]
        self._sensor_index = self._read.observation_index
        lo, hi = self._observation_bounds(hand.joint_range)
        self.observation_space = spaces.Box(lo.astype(np.float32), hi.astype(np.float32))
        self._obs_lo, self._obs_hi = lo, hi
        # the IK runs on the hand alone: the fingers' kinematics are the same in every world
        self._ik = FingertipIK(load_hand_model())
        self._q_cmd = np.zeros(_N_JOINTS)  # fingertip mode: the IK's current solution (rad)
        self._last_targets = np.full((len(FINGERS), 3), np.nan)
        self._started = False
        self._settled = False
        self.fingertip_workspace = self._ik.workspace()  # (5, 2, 3) (m, wrist frame)
        self._box_lo = self.fingertip_workspace[:, 0].reshape(-1)
        self._box_half = (self.fingertip_workspace[:, 1] - self.fingertip_workspace[:, 0]).reshape(
            -1
        ) / 2
        self._fingertip_mode = self.config.action_mode == "fingertip"
        self._action_dim = 3 * len(FINGERS) if self._fingertip_mode else _N_JOINTS
        self.action_space = spaces.Box(-1.0, 1.0, (self._action_dim,), dtype=np.float32)

        self._step = 0
        self._needs_reset = True
        self._target_state = 0.0
        self._ref_pose: list[float] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]  # at release
        self._action_buffer = np.zeros(self._action_dim)
        self._held = True
        self._dropped = False
        self._warnings = 0

    # -- construction helpers ---------------------------------------------------------------

    def _resolve_tools(self, tools: object, what: str) -> list[ToolSpec]:
        if isinstance(tools, str):
            if tools not in SPLITS:
                raise TaskConfigError(f"{what} = {tools!r}: expected a split name {SPLITS}")
            return tool_split(tools)
        if isinstance(tools, ToolSpec):
            return [tools]
        if isinstance(tools, Sequence) and tools and all(isinstance(t, ToolSpec) for t in tools):
            return list(tools)
        raise TaskConfigError(
            f"{what} = {tools!r}: expected a split name {SPLITS}, a ToolSpec or a non-empty "
            "list of ToolSpec"
        )

    def _observation_bounds(self, joint_range: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.observation_structure
        lo = np.zeros(self._obs.shape)
        hi = np.zeros(self._obs.shape)
        lo[s["qpos"]], hi[s["qpos"]] = (
            joint_range[:, 0] - _QPOS_MARGIN,
            joint_range[:, 1] + _QPOS_MARGIN,
        )
        lo[s["fingertips"]], hi[s["fingertips"]] = -_FINGERTIP_BOUND, _FINGERTIP_BOUND
        lo[s["tool_pos"]], hi[s["tool_pos"]] = -_TOOL_POS_BOUND, _TOOL_POS_BOUND
        lo[s["tool_quat"]], hi[s["tool_quat"]] = -1.0, 1.0
        for name in (
            "tool_type",
            "open_state",
            "tool_state",
            "target_state",
            "phase",
            "phase_progress",
        ):
            lo[s[name]], hi[s[name]] = 0.0, 1.0
        lo[s["envelope_radius"]], hi[s["envelope_radius"]] = 0.0, ENVELOPE_RADIUS_MAX
        lo[s["qvel"]], hi[s["qvel"]] = -_QVEL_BOUND, _QVEL_BOUND
        lo[s["touch"]], hi[s["touch"]] = 0.0, _TOUCH_BOUND
        return lo, hi

    def _fingertip_command(self, a: np.ndarray, commit: bool) -> np.ndarray:
        """Joint targets for normalized fingertip action ``a``. The first command of an
        episode is solved in full (``FingertipIK.solve_command``, as the planner solves its
        joint targets) and held while the targets stay unchanged; later, changed targets are
        tracked from the current command by ``config.ik_iterations`` iterations per step
        (``FingertipIK.track``), and held again once tracking stops making progress."""
        goal = self._box_targets(a)  # (5, 3)
        if self._settled and np.array_equal(goal, self._last_targets):
            return self._q_cmd
        if self._started:
            q = self._ik.track(goal, self._q_cmd, self.config.ik_iterations)
            # tracking is deterministic: once it makes no progress it never will for these
            # targets, so the command is held like a full solve's
            settled = np.array_equal(q, self._q_cmd)
        else:
            q, settled = self._ik.solve_command(goal).qpos, True
        if commit:
            self._started = True
            self._last_targets = goal
            self._q_cmd = q
            self._settled = settled
        return q

    def _readouts_for(self, world: ToolWorld) -> Readouts:
        read = self._readouts.get(world.topology)
        if read is None or read.world is not world:
            read = Readouts(world)
            self._readouts[world.topology] = read
        return read

    # -- the MuJoCo objects -----------------------------------------------------------------

    @property
    def model(self) -> mujoco.MjModel:
        return self._world.model

    @property
    def data(self) -> mujoco.MjData:
        return self._world.data

    @property
    def tool(self) -> ToolSpec:
        """The tool of the current episode."""
        return self._world.tool

    def fingertip_positions(self) -> np.ndarray:
        """(5, 3) fingertip positions (m) in the wrist frame, thumb first."""
        return self._read.fingertip_positions().copy()

    # -- reset ------------------------------------------------------------------------------

    def _pick_tool(self, options: dict[str, Any]) -> ToolSpec:
        choice = options.get("tool")
        if choice is None:
            pool = self._tools
        elif isinstance(choice, ToolSpec):
            return choice
        elif isinstance(choice, str) and choice in SPLITS:
            if choice not in self._split_cache:
                self._split_cache[choice] = tool_split(choice)
            pool = self._split_cache[choice]
        else:
            raise ValueError(
                f"options['tool'] = {choice!r}: expected a ToolSpec or a split name {SPLITS}"
            )
        return pool[int(self.np_random.integers(len(pool)))]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = {} if options is None else options
        if not isinstance(options, dict):
            raise ValueError(f"options = {options!r}: expected a dict or None")
        unknown = sorted(set(options) - set(_RESET_OPTIONS))
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {unknown}: expected any of {list(_RESET_OPTIONS)}"
            )
        tool = self._pick_tool(options)
        target = options.get("target_state", default_target_state(tool))
        if (
            isinstance(target, bool)
            or not isinstance(target, (int, float, np.floating))
            or not 0.0 <= float(target) <= 1.0
        ):
            raise ValueError(f"options['target_state'] = {target!r}: expected a number in [0, 1]")
        self._target_state = float(target)

        self._world = self._worlds.get(tool)
        self._read = self._readouts_for(self._world)
        self._read.refresh()
        self._q_cmd = self._open_posture.copy()
        self._last_targets[:] = np.nan
        self._started = False
        self._settled = False
        self._sensor_index = self._read.observation_index
        m, d = self._world.model, self._world.data
        mujoco.mj_resetData(m, d)
        d.qpos[self._world.hand.qpos_adr] = self._open_posture
        d.ctrl[self._actuators] = self._open_posture
        c = self.config
        offset = self.np_random.uniform(-c.position_noise, c.position_noise, 3)
        axis = self.np_random.normal(size=3)
        norm = float(np.linalg.norm(axis))
        axis *= self.np_random.uniform(0.0, c.rotation_noise) / max(norm, 1e-12)
        self._world.present_tool(c.clearance, offset, axis)
        mujoco.mj_forward(m, d)

        self._step = 0
        self._needs_reset = False
        self._held = True
        self._dropped = False
        self._ref_pose = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        self._warning_counts = d.warning.number  # a live view of mjData.warning[].number
        self._warnings = int(self._warning_counts.sum())
        self._features = tool.features()
        self._features_array = self._features.as_array()
        self._tool_weight = self._world.tool_mass * float(np.linalg.norm(m.opt.gravity))
        self._operable = is_operable(tool)
        self._set_episode_constants()
        state = self._read.tool_state()
        obs = self._observation(Phase.CLOSE, 0.0, state)
        info = self._info(
            Phase.CLOSE,
            0.0,
            0.0,
            self._read.contacts_per_finger(),
            RewardTerms(),
            False,
            self._operation_done(Phase.CLOSE, state),
            "",
            state,
        )
        if self.render_mode == "human":
            self.render()
        return obs, info

    # -- step -------------------------------------------------------------------------------

    def _check_action(self, action: np.ndarray) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (self._action_dim,):
            what = "fingertip targets" if self._fingertip_mode else "joint targets"
            raise ValueError(
                f"action has shape {a.shape}: expected ({self._action_dim},) normalized {what} "
                f"in [-1, 1] (action_mode={self.config.action_mode!r})"
            )
        # a finite sum rules out NaN and inf cheaply; only then look element by element
        if not math.isfinite(float(a.sum())) and not bool(np.all(np.isfinite(a))):
            bad = np.flatnonzero(~np.isfinite(a)).tolist()
            raise ValueError(f"action has non-finite values at indices {bad}: {a[bad].tolist()}")
        return np.clip(a, -1.0, 1.0, out=self._action_buffer)

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        """The actuator targets (rad, in ``joint_names`` order) that ``action`` would command
        now (in fingertip mode: the IK step from the last solution; nothing is changed)."""
        a = self._check_action(action)
        if self._fingertip_mode:
            return self._fingertip_command(a, commit=False).copy()
        return self._ctrl_mid + a * self._ctrl_half

    def _box_targets(self, a: np.ndarray) -> np.ndarray:
        """(5, 3) fingertip targets (m, wrist frame) of normalized fingertip action ``a``."""
        return (self._box_lo + (a + 1.0) * self._box_half).reshape(len(FINGERS), 3)

    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        """(5, 3) fingertip targets (m, wrist frame) that ``action`` commands: the workspace
        box point in fingertip mode, the forward kinematics of the joint targets in joint
        mode."""
        a = self._check_action(action).copy()
        if self._fingertip_mode:
            return self._box_targets(a)
        return self._ik.fingertips(self._ctrl_mid + a * self._ctrl_half)

    def targets_to_action(self, targets: np.ndarray) -> np.ndarray:
        """The action (float32) commanding fingertip ``targets`` ((5, 3), m, wrist frame).

        Fingertip mode: the targets' normalized box coordinates (a target outside its
        finger's box gives values outside [-1, 1], which ``step`` clips to the box). Joint
        mode: the normalized joint angles of the IK solution from the relaxed posture."""
        t = np.asarray(targets, dtype=np.float64)
        if t.shape != (len(FINGERS), 3) or not np.all(np.isfinite(t)):
            raise ValueError(
                f"targets of shape {t.shape}: expected finite (5, 3) fingertip positions (m, "
                "wrist frame), thumb first"
            )
        if self._fingertip_mode:
            return ((t.reshape(-1) - self._box_lo) / self._box_half - 1.0).astype(np.float32)
        q = self._ik.solve_command(t).qpos
        return ((q - self._ctrl_mid) / self._ctrl_half).astype(np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (the episode has ended or not begun)")
        a = self._check_action(action)
        world, d, sched = self._world, self._world.data, self.schedule
        t = self._step
        phase = self._phases[t]
        if self._fingertip_mode:
            d.ctrl[self._actuators] = self._fingertip_command(a, commit=True)
        else:
            np.multiply(a, self._ctrl_half, out=a)
            d.ctrl[self._actuators] = a + self._ctrl_mid  # as action_to_ctrl, without copies
        if t == sched.release_start:
            # the moment of release: the reference pose, then the support lets go
            self._ref_pose = self._read.tool_pose_list()
            d.eq_active[world.support_eq] = 0
        pulse = self._pulses[t]
        xfrc = d.xfrc_applied[world.tool_body]
        if pulse >= 0:
            rot = d.site_xmat[world.hand.grasp_site_id].reshape(3, 3)
            force = rot @ PERTURB_DIRECTIONS[pulse]
            xfrc[:3] = force * (self._tool_weight * self.config.perturb_scale)
        elif t == sched.operate_start:
            xfrc[:] = 0.0

        # mj_step2 + (frame_skip - 1) x mj_step + mj_step1 does exactly the work of frame_skip
        # mj_steps (bit-identical states), and leaves the position/velocity stage, sensors
        # included, computed for the state the step ends in.
        mujoco.mj_step2(world.model, d)
        if self.frame_skip > 1:
            mujoco.mj_step(world.model, d, nstep=self.frame_skip - 1)
        mujoco.mj_step1(world.model, d)
        self._step = t + 1

        warning = self._physics_warning()
        contacts = self._read.contacts_per_finger()
        state = self._read.tool_state()
        obs = self._observation(phase, self._progress[t], state)
        pose = self._read.tool_pose_list()  # [x, y, z, qw, qx, qy, qz], palm frame
        displacement = rotation = 0.0
        dropped = False
        if phase != Phase.CLOSE:
            ref = self._ref_pose
            displacement = math.dist(pose[:3], ref[:3])
            rotation = quat_angle_between(pose[3:], ref[3:])
            if phase in (Phase.RELEASE, Phase.PERTURB) and (
                displacement > self.config.position_tolerance
                or rotation > self.config.rotation_tolerance
            ):
                self._held = False
            dropped = math.hypot(*pose[:3]) > self.config.drop_distance
            self._dropped = self._dropped or dropped

        operated = self._operation_done(phase, state)
        success = (
            self._step >= sched.operate_start and self._held and not self._dropped and operated
        )
        terms = self._reward_terms(phase, contacts, displacement, rotation, success, dropped, state)
        terminated = dropped
        truncated = bool(warning) or self._step >= sched.length
        if terminated or truncated:
            self._needs_reset = True
        info = self._info(
            phase, displacement, rotation, contacts, terms, success, operated, warning, state
        )
        if self.render_mode == "human":
            self.render()
        return obs, terms.total, terminated, truncated, info

    def _physics_warning(self) -> str:
        """A new MuJoCo warning since the last check, or "". MuJoCo's own checks of qpos,
        qvel and qacc (NaN, inf or huge values: mjWARN_BADQPOS / BADQVEL / BADQACC) reset the
        state and count a warning, so a non-finite state shows here too."""
        count = int(self._warning_counts.sum())
        if count == self._warnings:
            return ""
        self._warnings = count
        names = [mujoco.mjtWarning(i).name for i, n in enumerate(self._warning_counts) if n > 0]
        texts = recent_mujoco_messages()
        message = "MuJoCo warning: " + ", ".join(names)
        if texts:
            message += f" ({texts[-1]})"
        warnings.warn(
            f"{message} at t = {self._step * self.dt:.2f} s of an episode with {self.tool!r}; "
            "the episode is truncated (info['physics_warning'])",
            PhysicsWarning,
            stacklevel=3,
        )
        return message

    def _operation_done(self, phase: Phase, state: float) -> bool:
        if not self._operable:
            return True
        if phase != Phase.OPERATE:
            return False
        error = abs(state - self._target_state)
        if self.tool.tool_type == ToolType.CLAMP:
            return error * CLAMP_MAX_OPEN <= self.config.clamp_tolerance
        return error <= self.config.trigger_tolerance

    def _reward_terms(
        self,
        phase: Phase,
        contacts: np.ndarray,
        displacement: float,
        rotation: float,
        success: bool,
        dropped: bool,
        state: float,
    ) -> RewardTerms:
        c = self.config
        terms = RewardTerms()
        terms.success = c.success_reward_weight if success else 0.0
        if c.reward_type == "sparse":
            return terms
        terms.contact = c.contact_reward_weight * float(np.count_nonzero(contacts[:5])) / 5.0
        if phase != Phase.CLOSE:
            keep = max(0.0, 1.0 - displacement / c.position_tolerance) * max(
                0.0, 1.0 - rotation / c.rotation_tolerance
            )
            terms.stability = c.stability_reward_weight * keep
        if phase == Phase.OPERATE and self._operable:
            error = abs(state - self._target_state)
            terms.operation = c.operation_reward_weight * max(0.0, 1.0 - error)
        if dropped:
            terms.drop = -c.drop_penalty_weight
        return terms

    def _observation(self, phase: Phase, progress: float, state: float) -> np.ndarray:
        """A fresh float32 observation (never a view of an internal buffer)."""
        o = self._obs
        np.take(self._world.data.sensordata, self._sensor_index, out=o[: self._n_sensed])
        o[self._i_tool_state] = state
        o[self._phase_slice] = 0.0
        o[self._phase_slice.start + int(phase)] = 1.0
        o[self._i_progress] = min(1.0, progress)
        np.clip(o, self._obs_lo, self._obs_hi, out=self._obs_clipped)
        return self._obs_clipped.astype(np.float32)

    def _set_episode_constants(self) -> None:
        """Observation entries that stay fixed through an episode."""
        s, o = self.observation_structure, self._obs
        o[s["tool_type"]] = 0.0
        o[s["tool_type"].start + int(self._features.tool_type) - 1] = 1.0
        o[s["open_state"]] = self._features.open_state
        o[s["envelope_radius"]] = self._features.envelope_radius
        o[s["target_state"]] = self._target_state

    def _info(
        self,
        phase: Phase,
        displacement: float,
        rotation: float,
        contacts: np.ndarray,
        terms: RewardTerms,
        success: bool,
        operated: bool,
        warning: str,
        state: float,
    ) -> dict[str, Any]:
        info: dict[str, Any] = {
            "phase": phase.label,
            "is_success": bool(success),
            "tool_features": self._features_array.copy(),
            "tool_kind": self.tool.topology,
            "displacement": displacement,
            "rotation": rotation,
            "contacts": contacts,
            "tool_state": state,
            "target_state": self._target_state,
            "held": self._held,
            "operated": operated,
            "physics_warning": warning,
        }
        info.update(terms.as_info())
        return info

    # -- rendering --------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to make()")
            return None
        if self.render_mode == "human":
            self._render_human()
            return None
        world = self._world
        renderer = self._renderers.get(world.topology)
        if renderer is None or renderer.model is not world.model:
            try:
                renderer = mujoco.Renderer(world.model, self.config.height, self.config.width)
            except Exception as err:  # mujoco.FatalError and GL errors
                raise RuntimeError(
                    f"could not create an OpenGL context for rendering ({err}); on a machine "
                    "without a display set MUJOCO_GL=egl (or osmesa) before importing mujoco"
                ) from err
            self._renderers[world.topology] = renderer
        renderer.update_scene(world.data, camera=CAMERA)
        return renderer.render()

    def _render_human(self) -> None:
        import mujoco.viewer

        world = self._world
        if self._viewer is not None and self._viewer_model is not world.model:
            self._viewer.close()
            self._viewer = None
        if self._viewer is None:
            self._viewer = mujoco.viewer.launch_passive(world.model, world.data)
            self._viewer_model = world.model
        self._viewer.sync()
        return None

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # -- pickling: the configuration and the random state; the worlds are rebuilt ----------

    def __getstate__(self) -> dict[str, Any]:
        kwargs = {f: getattr(self.config, f) for f in TaskConfig.field_names()}
        return {
            "render_mode": self.render_mode,
            "kwargs": kwargs,
            "rng_state": self.np_random.bit_generator.state if self._np_random else None,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(render_mode=state["render_mode"], **state["kwargs"])  # type: ignore[misc]
        if state["rng_state"] is not None:
            self.np_random.bit_generator.state = state["rng_state"]
