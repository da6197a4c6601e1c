"""ToolGraspEnv: the Gymnasium environment (glue between the world, the readouts, the task and
the controller)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from hand_env.control.controllers import ActionCodec, ActionGuard, finger_controller
from hand_env.control.ik import FingertipIK
from hand_env.reset_options import parse_reset_options
from hand_env.sim.diagnostics import WarningWatch, install_mujoco_warning_handler
from hand_env.sim.hand import load_hand_model
from hand_env.sim.observation import ObservationBuilder
from hand_env.sim.physics import advance_physics, index_or_slice
from hand_env.sim.readouts import Readouts
from hand_env.sim.rendering import WorldRenderer
from hand_env.sim.scene import ToolWorld
from hand_env.tasks import StepOutcome, TaskConfigError, config_for, task_type
from hand_env.tools.base import ToolSpec
from hand_env.tools.pool import ToolPool

__all__ = ["ToolGraspEnv"]


class ToolGraspEnv(gym.Env[np.ndarray, np.ndarray]):
    """A human-sized five-finger hand grasps a tool, holds it through release and
    perturbation, and uses it: the use commands the tool's state, its loads and which finger
    may touch which part.

    ## Tasks (``task=``)
    - ``"use"`` (the default of ``ToolGrasp-v0``): the tool's use commands its state and
      loads and decides which finger may touch which part (:mod:`hand_env.tasks.use`): a
      clamp held at a commanded opening (presented at it, with a return spring:
      ``clamp_spring_torque``), a trigger held at 0 (carry), 0.5 or 1, a flashlight's push
      switch held off or on, a screwdriver twisted both ways and a hammer struck in the
      operate phase, with contact gates (the thumb or palm against two fingers across a
      clamp's handles, the index on a pulled trigger, the thumb on a pressed switch, no hand
      on a lens, a hammer's head or a screwdriver's shaft); the state, the gates and the pose
      at release must hold at every step from the end of the close phase. ``info`` adds
      ``use_condition``, ``gates`` (this step's, by name), ``state_ok``, ``state_error``,
      ``state_held``, ``gates_held``; the reward adds ``reward_gate`` (``gate_reward_weight``
      x the fraction of gates holding) and ``reward_operation`` acts from the first step.
      The observation's ``open_state`` is the command (the BPNN's second input).
    - ``"hold"`` (``ToolGraspHold-v0``, the default of ToolGrasp 0.1.0): grasp, hold through
      release and the pulses, then squeeze clamps shut and pull triggers fully (by default);
      the pose is checked through release and the pulses. In it a fist is a good grasp.

    - ``"table"`` (``ToolGraspTable-v0``): the hand, on an arm, picks the tool up from a
      table and uses it; :mod:`hand_env.tasks.table` gives its scene, action, observation,
      phases, rewards and success.

    The sections below give the rules the in-hand tasks (use, hold) share, and where they
    differ.

    ## Description
    A right hand on a fixed wrist mount, palm facing down, is presented a tool at the palm's
    grasp site (with small seeded random offsets: ``position_noise`` per axis,
    ``rotation_noise`` in angle). The tool hangs on a support while the policy closes the
    fingers; then the support lets go, six force pulses push the tool, and in the operate
    phase the use acts (the use task) or clamps must be squeezed / triggers pulled (the hold
    task). Tools are procedural (:mod:`hand_env.tools`): clamps, sticks
    (handle, flashlight, screwdriver, hammer), guns, cylinders, square boxes and plates.

    ## Episode phases (control steps at ``1 / dt`` Hz; ``dt = frame_skip * 0.004`` s)
    | phase | default length | what happens |
    |---|---|---|
    | ``close`` | 1.0 s (25 steps) | the tool hangs on the support (below); the fingers close |
    | ``release`` | 0.4 s (10 steps) | the support lets go; gravity acts |
    | ``perturb`` | 6 x 0.2 s (30 steps) | pulses of the tool's weight, palm +x -x +y -y +z -z |
    | ``operate`` | 1.0 s (25 steps) | use: the twist, the strike; hold: squeeze, pull |

    In the use task the support yields over the close phase's last ``support_yield_time``
    (0.2 s): its weld softens, so that the grasp has taken the tool's weight at release.

    ## Action space
    ``action_mode="joint"``: ``Box(-1, 1, (21,), float32)``, absolute position targets of the
    21 finger actuators normalized to their control ranges (= joint ranges): -1 the lower
    limit, +1 the upper. The order is ``env.unwrapped.joint_names`` (thumb CMC abduction, CMC
    flexion, MCP abduction, MCP, IP; then index, middle, ring, little: abduction, MCP, PIP,
    DIP).

    ``action_mode="fingertip"``: ``Box(-1, 1, (15,), float32)``, the five fingertip targets
    (thumb first, x y z, wrist frame), each normalized to its finger's workspace box
    ``env.unwrapped.fingertip_workspace`` ((5, 2, 3): low, high in m; the box of the fingertip over
    every joint-range corner and 4096 random in-limit configurations, widened by 5 mm). Every
    control step the differential-IK controller (:mod:`hand_env.control.ik`) turns the targets into
    joint angles, and they become the actuator targets
    (:class:`~hand_env.control.controllers.FingertipController`): on an episode's first step a full
    solve from the relaxed posture (:meth:`~hand_env.control.ik.FingertipIK.solve_command`: to 1 mm,
    60 iterations per start, restarts), held while the targets stay unchanged; when they change,
    ``ik_iterations`` warm-started iterations from the previous command per step
    (:meth:`~hand_env.control.ik.FingertipIK.track`: kept only when they bring the fingertips
    closer, so noise of a fraction of a millimetre or out-of-reach targets leave the command alone).
    The servos then move the fingers along joint-space paths, so held fingertip targets behave
    exactly like the planner's joint targets in joint mode. There is no separate grip channel: a
    target placed a few millimetres inside a tool's surface makes the position servos squeeze (up to
    their force limits), which is how clamps are squeezed and triggers pulled. ``targets_to_action``
    / ``action_to_targets`` convert between metres and actions (in joint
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
    | ``target_state`` | 1 | the commanded (use) or the operation's target state (hold) | 0 .. 1 |
    | ``tool_type`` | 3 | one-hot clamp, stick, gun | 0 .. 1 |
    | ``open_state`` | 1 | BPNN input: the command (use), the initial open state (hold) | 0 .. 1 |
    | ``envelope_radius`` | 1 | minimum envelope radius (m) | 0 .. 0.1 |
    | ``phase`` | 4 | one-hot close, release, perturb, operate | 0 .. 1 |
    | ``phase_progress`` | 1 | fraction of the current phase elapsed | 0 .. 1 |

    Wrist frame: x radial, y distal, z palmar; the palm frame has the same axes, its origin at
    the palm's grasp site. The first six slices are MuJoCo sensors of the world
    (``toolgrasp/*``), evaluated for the state reached at the end of the control step.

    ## Rewards (``reward_type="dense"``; every weight is a keyword)
    ``reward = reward_contact + reward_stability + reward_operation + reward_gate +
    reward_success + reward_drop``, each term also in ``info`` (``reward_gate`` is 0 in the
    hold task):

    - ``reward_contact``: ``contact_reward_weight`` x fraction of the five fingers touching
      the tool, every step;
    - ``reward_stability``: after release, ``stability_reward_weight`` x
      ``(1 - d / position_tolerance)+ * (1 - a / rotation_tolerance)+`` for displacement ``d``
      and rotation ``a`` relative to the pose at release;
    - ``reward_operation``: hold task: in the operate phase of clamps and guns,
      ``operation_reward_weight`` x ``(1 - |tool_state - target_state|)``; use task: from the
      first step for tools with a commanded state, ``operation_reward_weight`` x
      ``(1 - |tool_state - target_state| / (5 x tolerance))+``;
    - ``reward_gate`` (use task): after close, ``gate_reward_weight`` x the fraction of the
      tool's contact gates that hold;
    - ``reward_success``: ``success_reward_weight`` on every step that counts as a success;
    - ``reward_drop``: ``-drop_penalty_weight`` on the step the tool drops.

    ``reward_type="sparse"`` gives ``reward_success`` alone (the other terms are reported 0).

    ## Success (``info["is_success"]``, every step)
    Use task: true on each step of the operate phase while, at every step from the end of the
    close phase, the tool stayed within ``position_tolerance`` (2 cm) and
    ``rotation_tolerance`` (15 deg) of its pose relative to the palm at the moment of
    release, it has not dropped, its state stayed at the command (a clamp within
    ``clamp_tolerance``, a trigger within ``trigger_tolerance``, a switch within
    ``switch_tolerance``) and every contact gate of the tool held. Hold task: true once the
    perturb phase is over, when through release and perturb the tool stayed within the same
    tolerances, it has not dropped, and, for clamps and guns, the operation is at its target
    now (clamp opening within ``clamp_tolerance`` of the target, trigger state within
    ``trigger_tolerance``).

    ## Starting state
    The hand in its open posture (:data:`hand_env.sim.hand.OPEN_POSTURE_DEG`) at rest, the
    actuators holding it; the tool at the grasp site with its seeded random offset, its
    internal joint at the tool's state, welded to the support.

    ## Episode end
    - ``terminated``: the tool dropped (farther than ``drop_distance``, 6 cm, from the grasp
      site).
    - ``truncated``: the phase schedule ended (90 steps by default; registration also sets
      ``max_episode_steps`` to it), or a MuJoCo warning or a non-finite state occurred
      (``info["physics_warning"]`` then names it, a
      :class:`~hand_env.sim.diagnostics.PhysicsWarning` is raised once, naming the tool; the next
      ``reset`` starts cleanly). MuJoCo's own messages go to the ``hand_env.mujoco`` logger, not to
      ``MUJOCO_LOG.TXT``.

    ## Info
    ``phase`` (str), ``is_success`` (bool), ``tool_features`` (float32 [type, open state,
    envelope radius]), ``tool_kind``, ``displacement`` (m) and ``rotation`` (rad) relative
    to the pose at release (0 before release), ``contacts`` (int (6,): contacts with the
    thumb, index, middle, ring, little, palm), ``tool_state``, ``target_state``,
    ``held`` (bool: within tolerance so far), ``operated`` (bool), the ``reward_*`` terms,
    and ``physics_warning`` (str, empty when none).

    ## Reset options
    ``options={"tool": ToolSpec or split name, "target_state": float in [0, 1]}``. Hold task:
    the target defaults to 0 for clamps (squeezed shut) and 1 for guns (fully pulled). Use
    task: it is drawn per episode (seeded), and a target for a tool without a commanded state,
    or a switch target other than 0 or 1, is refused. The table task also takes
    ``"rest_pose"`` (its docstring says which).

    ## Arguments
    ``render_mode`` (None, ``"rgb_array"``, ``"human"``), ``task`` (``"use"``) and every field
    of the task's config (``hand_env.tasks.TASKS[task].config_type``: :class:`UseConfig`,
    :class:`HoldConfig`, :class:`TableConfig` in :mod:`hand_env.tasks.config`) as a keyword; a
    keyword the task does not take raises ``TypeError``. The in-hand tasks': ``tools`` (split
    name or list of ToolSpec, default ``"train"``), ``action_mode`` (``"joint"`` or
    ``"fingertip"``), ``ik_iterations`` (1, fingertip mode), ``frame_skip`` (10),
    ``close_time`` (1.0 s), ``release_time`` (0.4 s), ``pulse_time`` (0.2 s),
    ``operate_time`` (1.0 s), ``support_yield_time`` (None: 0.2 s in the use task, 0 in
    the hold task), ``reward_type`` (``"dense"``), ``contact_reward_weight``
    (0.2), ``stability_reward_weight`` (0.5), ``operation_reward_weight`` (0.5),
    ``success_reward_weight`` (1.0), ``drop_penalty_weight`` (10.0), ``position_tolerance``
    (0.02 m), ``rotation_tolerance`` (15 deg), ``drop_distance`` (0.06 m),
    ``clamp_tolerance`` (3 deg), ``trigger_tolerance`` (0.2), ``switch_tolerance`` (0.25,
    use task), ``gate_reward_weight`` (0.3, use task), ``twist_force`` (12.5 N, use task),
    ``strike_speed`` (1.2 m/s, use task), ``clamp_spring_torque`` (0.25 N m, use task: the
    return spring of a clamp without one), ``perturb_scale`` (1.0),
    ``position_noise`` (0.003 m), ``rotation_noise`` (5 deg), ``clearance`` (0.002 m),
    ``width`` / ``height`` (480 x 360 px). The table task's keywords are given in
    :mod:`hand_env.tasks.table`.

    ``env.unwrapped.model`` / ``data`` are the ``MjModel`` / ``MjData`` being stepped. One
    world is compiled per tool topology (kind and variant) and reused, so these objects change
    when a reset brings a tool of another topology.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        task = kwargs.pop("task", "use")
        self.config = c = config_for(task, kwargs, type(self).__name__)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise TaskConfigError(
                f"render_mode = {render_mode!r}: expected None or one of "
                f"{self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        install_mujoco_warning_handler()  # MuJoCo's warnings reach info and PhysicsWarning
        self.frame_skip = c.frame_skip
        self._pool = ToolPool(c.tools)
        rules = task_type(c.task)
        self._worlds = rules.make_worlds(c)
        self._renderer = WorldRenderer(c.width, c.height)
        self._world = self._worlds.get(self._pool.tools[0])
        self.dt = c.frame_skip * float(self._world.model.opt.timestep)  # (s) control period
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}
        self.task = rules(c, self.dt)
        self.schedule = self.task.schedule
        self._obs = ObservationBuilder(self._world.hand.joint_range, self.task.observation)
        self._read = self._obs.readouts(self._world)

        hand = self._world.hand
        self.joint_names: tuple[str, ...] = hand.joint_names
        # the fingers' actuators, then the arm's (a world with an arm)
        self._actuators = index_or_slice(
            np.concatenate([hand.actuator_ids, self._world.arm_actuators])
        )
        self.codec = ActionCodec.for_hand()
        self.fingertip_workspace = self.codec.workspace  # (5, 2, 3) (m, wrist frame)
        # the IK runs on the hand alone: the fingers' kinematics are the same in every world
        self._ik = FingertipIK(load_hand_model())
        self.finger_controller = finger_controller(
            c.action_mode, self.codec, self._ik, hand.open_posture, c.ik_iterations
        )
        self.controller = self.task.make_controller(self.finger_controller)
        dim = self.controller.action_dim
        self.action_space = spaces.Box(-1.0, 1.0, (dim,), dtype=np.float32)
        what = f"{self.controller.what} (action_mode={c.action_mode!r})"
        self._check_action = ActionGuard(dim, what)
        self.observation_structure: dict[str, slice] = dict(self._obs.structure)
        self.observation_space = spaces.Box(
            self._obs.low.astype(np.float32), self._obs.high.astype(np.float32)
        )
        self._step = 0
        self._needs_reset = True
        self._target_state = 0.0
        self._tool_kind = ""
        self._watch = WarningWatch()

    @property
    def world(self) -> ToolWorld:
        """The world being stepped (one per tool topology: it changes when a reset brings a
        tool of another topology)."""
        return self._world

    @property
    def readouts(self) -> Readouts:
        """The current world's named readouts."""
        return self._read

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

    @property
    def target_state(self) -> float:
        """The current episode's commanded (use task) or default (hold task) tool state."""
        return self._target_state

    def fingertip_positions(self) -> np.ndarray:
        """(5, 3) fingertip positions (m) in the wrist frame, thumb first."""
        return self._read.fingertip_positions().copy()

    # -- actions ----------------------------------------------------------------------------

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        """The actuator targets (rad, in ``joint_names`` order; on the table followed by the
        arm's six, m and rad) that ``action`` would command now (in fingertip mode: the IK
        step from the last solution; nothing is changed)."""
        return self.controller.command(self._check_action(action), commit=False).copy()

    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        """(5, 3) fingertip targets (m, wrist frame) that ``action`` commands: the workspace
        box point in fingertip mode, the forward kinematics of the joint targets in joint
        mode (on the table: of the action's finger part)."""
        return self.controller.action_to_targets(self._check_action(action).copy())

    def targets_to_action(self, targets: np.ndarray) -> np.ndarray:
        """The action (float32) commanding fingertip ``targets`` ((5, 3), m, wrist frame).

        Fingertip mode: the targets' normalized box coordinates (a target outside its
        finger's box gives values outside [-1, 1], which ``step`` clips to the box). Joint
        mode: the normalized joint angles of the IK solution from the relaxed posture. On the
        table the action's wrist part is 0 (the wrist's target stays where it is)."""
        return self.controller.targets_to_action(targets)

    # -- reset and step ---------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._needs_reset = True  # until this reset has succeeded
        requested_tool, requested, task_options = parse_reset_options(
            options, self.task.reset_options
        )
        tool = self._pool.pick(requested_tool, self.np_random)
        self._target_state = self.task.target_state(tool, requested, self.np_random)
        self.task.take_options(task_options)
        presented = self.task.presented_tool(tool, self._target_state)

        self._world = world = self._worlds.get(presented)
        self._read = read = self._obs.readouts(world)
        read.refresh()
        self.controller.reset()
        outcome = self.task.start_episode(world, read, self._target_state, self.np_random)
        self.controller.start(world.data.qpos[world.arm_qpos])
        self._step = 0
        self._needs_reset = False
        self._watch.start(world.data)
        features = self.task.features(presented, self._target_state)
        self._features_array = features.as_array()
        self._tool_kind = world.tool.topology
        self._obs.set_episode_constants(features, self._target_state)
        state = read.tool_state()
        obs = self._obs.build(read, state, outcome.phase, 0.0)
        info = self._info(outcome, read.contacts_per_finger(), "", state)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (the episode has ended or not begun)")
        a = self._check_action(action)
        world, read, d, t = self._world, self._read, self._world.data, self._step
        d.ctrl[self._actuators] = self.controller.command(a, commit=True)
        self.task.before_step(world, read, t)
        advance_physics(world.model, d, self.frame_skip)
        self._step = t + 1

        warning = self._watch.check(self._step * self.dt, world.tool)
        contacts = read.contacts_per_finger()
        state = read.tool_state()
        obs = self._obs.build(read, state, self.task.phases[t], self.task.progress[t])
        outcome = self.task.after_step(world, read, t, contacts, state)
        truncated = bool(warning) or self._step >= self.task.length
        if outcome.terminated or truncated:
            self._needs_reset = True
        info = self._info(outcome, contacts, warning, state)
        if self.render_mode == "human":
            self.render()
        return obs, outcome.terms.total, outcome.terminated, truncated, info

    def _info(
        self, outcome: StepOutcome, contacts: np.ndarray, warning: str, state: float
    ) -> dict[str, Any]:
        return outcome.env_info(
            self._features_array, self._tool_kind, contacts, state, self._target_state, warning
        )

    # -- rendering --------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to make()")
            return None
        if self.render_mode == "human":
            self._renderer.show(self._world)
            return None
        return self._renderer.rgb(self._world)

    def close(self) -> None:
        self._renderer.close()

    # -- pickling: the configuration and the random state; the worlds are rebuilt ----------

    def __getstate__(self) -> dict[str, Any]:
        kwargs = {f: getattr(self.config, f) for f in self.config.field_names()}
        return {
            "render_mode": self.render_mode,
            "kwargs": kwargs,
            "rng_state": self.np_random.bit_generator.state if self._np_random else None,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(render_mode=state["render_mode"], **state["kwargs"])  # type: ignore[misc]
        if state["rng_state"] is not None:
            self.np_random.bit_generator.state = state["rng_state"]
