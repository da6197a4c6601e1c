"""The table task's planner and motion executor: where the wrist goes, what the fingers do.

A :class:`TableGrasp` is a wrist pose in the tool's frame plus the fingers' closed grasp
(a normalized joint action) and when they close. The :class:`MotionExecutor` runs it:

1. pregrasp: the wrist above the grasp pose (``approach_height``), the hand flat and open,
   through the first half of the grasp phase before ``close_at``;
2. approach: down onto the grasp pose (both follow the tool's observed pose);
3. close: at ``close_at`` the fingers take the grasp's action, the wrist stays;
4. squeeze and lift: the fingers keep squeezing (position servos against their force limits;
   the grasp's ``lift_fingers`` instead, where it has them) while the wrist rises
   ``lift_target`` through the lift phase, without turning;
5. from the hold phase on the wrist stays where it is.

A grasp of a standing tool (``approach="side"``) comes from the side instead: the wrist first
goes to its pregrasp pose raised to ``clear_height`` (over the tool's top), then down beside the
tool, ``approach_distance`` back from the grasp along the palm's normal, then in along it, in a
straight line, the thumb swung partly out of the palm's plane so that it passes the tool. Its
actions go through the table's trigger and clamp servos (:mod:`policies.planner.servo`),
which pull a standing gun's trigger and squeeze a standing clamp to its command,
closed-loop, once the fingers have closed.

The wrist is driven by feedback on the observed wrist pose (``wrist_pos``, ``wrist_quat``):
each step's wrist action is the pose error in units of the arm's largest step, clipped.

The :class:`TablePlanner` plans a grasp for a tool and a command by search in simulation, in the
manner of the in-hand planner (:class:`~policies.planner.grasp_planner.Teacher`). Its grasps bring
the palm down onto the tool lying at rest (:mod:`hand_env.sim.rest`): the hand turned by a yaw
relative to the tool's heading, the palm's grasp site above the tool's centre of mass and at its top
(both offset), the fingers closing to a blend of the in-hand planner's action for the same tool and
command (its contacts: an index on a trigger, a thumb on a switch) and the closed fist. The search
runs a coarse pass over eight yaws and the two ends of the blend, and over the eight yaws with the
grasp site moved along the tool's axis to either side of its centre of mass (``along_axis``),
then a cross-entropy search about the best of them (:data:`PARAMETERS`), scoring each candidate on
table episodes of its own seeds (never the benchmark's: :data:`TABLE_PLANNING_SEEDS`). A hand
turned about 45 deg from a stick's axis lifts most sticks; square to it, the closing fingers push a
stick off; a grasp site off the centre of mass, along the axis, lifts more boxes, cylinders and
plates than one over it. A tool presented standing (``rest_pose="standing"``: a gun on its
grip's end, a clamp on its handles' ends) is taken from the side in the pose ``ToolGrasp-v0``
holds it in, palm vertical, searched about it (:data:`SIDE_PARAMETERS`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from hand_env.env import ToolGraspEnv
from hand_env.sim.arm import home_wrist_rotation
from hand_env.sim.readouts import quat_to_matrix
from hand_env.sim.rest import RestPose
from hand_env.sim.rest import rest_pose as find_rest_pose
from hand_env.tasks import TABLE_OBSERVATION_STRUCTURE, EnvConfig, TableConfig, commanded_states
from hand_env.tasks.schedule import TablePhase
from hand_env.tools.base import ToolSpec, palm_side_extent
from policies.base import PolicyBase
from policies.baselines.fist import closed_hand_action
from policies.planner.grasp_planner import Plan, Teacher, can_still_succeed
from policies.planner.servo import ClampServo, ServoConfig, TriggerServo

__all__ = [
    "ALONG_AXIS",
    "TABLE_PLANNER_VERSION",
    "TABLE_PLANNING_SEEDS",
    "MotionExecutor",
    "TableGrasp",
    "TablePlan",
    "TablePlanner",
    "TablePlannerConfig",
    "TablePlannerPolicy",
    "planning_env",
    "side_grasp",
]

TABLE_PLANNER_VERSION = 2
"""What the table planner plans, beyond its :class:`TablePlannerConfig` (2: the coarse pass's
grasps along the tool's axis, ``along_axis``); a wrist head names it in its source."""

TABLE_PLANNING_SEEDS = 7_000_000
"""The first seed of the table planner's own episodes (evaluation uses small seeds)."""

S = TABLE_OBSERVATION_STRUCTURE

# the searched parameters of a palm-down grasp: the hand's yaw relative to the tool (rad),
# the grasp site's offset from above the tool's centre of mass along the hand's x and y axes
# (m), its height above the tool's top (m: below 0 the palm presses), how much harder than the
# in-hand plan the fingers squeeze (0: the plan's action, 1: the fist), when they close
PARAMETERS = ("yaw", "dx", "dy", "dz", "squeeze", "close_at")
_STD = np.array([0.25, 0.01, 0.01, 0.005, 0.25, 0.08])
_LOW = np.array([-math.pi, -0.04, -0.04, -0.012, 0.0, 0.45])
_HIGH = np.array([2.0 * math.pi, 0.04, 0.04, 0.02, 1.0, 0.9])
_GRID_YAWS = tuple(k * math.pi / 4.0 for k in range(8))
_GRID_SQUEEZE = (1.0, 0.0)
ALONG_AXIS = (0.007, 0.6, 0.57)
"""The coarse pass's grasps with the site moved along a lying tool's axis
(``TablePlannerConfig.along_axis``): the site's height above the tool's top (m), the squeeze
and the close step."""
_GAIN = 0.5  # of the wrist's feedback: half the pose error per step (the servos lag a step)

# the searched parameters of a side grasp of a standing tool: the hand's tilt about its distal
# axis from the in-hand pose (rad, at most 0: the arm's roll ends at 90 deg, where the palm is
# vertical, so the hand can only tilt its palm toward the table from there), the grasp
# site's offset from the in-hand pose along the wrist's x, y, z (m), the squeeze, when the
# fingers close
SIDE_PARAMETERS = ("tilt", "dx", "dy", "dz", "squeeze", "close_at")
_SIDE_STD = np.array([0.1, 0.01, 0.01, 0.005, 0.2, 0.05])
_SIDE_LOW = np.array([-0.45, -0.04, -0.04, -0.02, 0.0, 0.6])
_SIDE_HIGH = np.array([0.0, 0.04, 0.04, 0.02, 1.0, 0.9])
_SIDE_GRID_TILTS = tuple(math.radians(a) for a in (-12.0, 0.0, -20.0))
_SIDE_GRID_SQUEEZE = (0.0, 0.3, 0.6)
_SIDE_CLOSE_AT = 0.6
_OVER_TOP = 0.06  # (m) the side approach's wrist travels this far above the tool's top
_SIDE_OVER_UNTIL = 0.6  # of the way to closing: the side approach's wrist over the tool
_SIDE_DOWN_UNTIL = 0.8  # then beside it, then in
_SERVO_START = 0.95  # of the grasp phase: the trigger servo acts once the fingers have closed
# (deg) the thumb's CMC abduction as a side approach comes in: between the flat hand's (in the
# palm's plane, where it sweeps into a standing tool) and the open hand's (palmar)
_SIDE_THUMB_ABDUCTION = 15.0


@dataclass(frozen=True)
class TableGrasp:
    """A grasp on the table.

    Attributes:
        wrist_pos: (3,) the wrist frame's origin in the tool frame (m).
        wrist_rot: (3, 3) the wrist frame's axes in the tool frame.
        finger_action: (21,) the fingers' closed grasp (normalized joint action).
        close_at: fraction of the grasp phase after which the fingers close.
        approach: ``"above"`` (down onto the grasp) or ``"side"`` (in along the palm's
            normal, for a standing tool).
        clear_height: (m, table frame) a side approach's wrist stays this high until it
            is above its pregrasp pose.
        lift_fingers: (21,) the fingers' action from the lift phase on (a firmer squeeze
            once the tool is held); None: ``finger_action`` throughout.
    """

    wrist_pos: np.ndarray
    wrist_rot: np.ndarray
    finger_action: np.ndarray
    close_at: float
    approach: str = "above"
    clear_height: float = 0.0
    lift_fingers: np.ndarray | None = None


def _tilted(tilt: float) -> np.ndarray:
    """(3, 3) a turn by ``tilt`` (rad) about the wrist's distal axis (y)."""
    c, s = math.cos(tilt), math.sin(tilt)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def side_grasp(
    site: np.ndarray,
    tilt: float,
    hand_site: np.ndarray,
    fingers: np.ndarray,
    close_at: float,
    clear_height: float,
) -> TableGrasp:
    """The side grasp that puts the palm's grasp site ``hand_site`` (m, wrist frame) at
    ``site`` (m, tool frame), the wrist's axes the tool's tilted by ``tilt`` (rad) about the
    wrist's distal axis (y), passing over the tool at ``clear_height`` (m, table frame)."""
    rot = _tilted(tilt)
    return TableGrasp(
        site - rot @ hand_site,
        rot,
        np.asarray(fingers, dtype=np.float32),
        close_at,
        approach="side",
        clear_height=clear_height,
    )


def planning_env(config: EnvConfig, **overrides: object) -> ToolGraspEnv:
    """A table env for planning in (joint mode, the paper's tools; each scoring episode names
    its tool) with ``config``'s other table keywords, ``overrides`` on top."""
    if not isinstance(config, TableConfig):
        raise ValueError(f"the table planner plans the table task: got {config.task!r}")
    keywords = {k: getattr(config, k) for k in TableConfig.field_names() if k != "tools"}
    keywords.update(action_mode="joint", tools="paper", **overrides)
    return ToolGraspEnv(**keywords)


@dataclass(frozen=True)
class TablePlan:
    """A planned table grasp: the grasp, the in-hand plan it started from, and the search's
    record (``success``: it succeeded on every planning episode)."""

    grasp: TableGrasp
    hand_plan: Plan
    params: np.ndarray
    score: float
    success: bool
    episodes: int
    seconds: float


class MotionExecutor:
    """Pregrasp, approach, close, squeeze, lift (see the module docstring) for one env.

    Args:
        env: the ``ToolGraspEnv`` (joint mode) the actions are for.
        approach_height: (m) how far above the grasp pose the pregrasp waits.
        lift_target: (m) how far the wrist rises through the lift phase.
        approach_distance: (m) how far back along the palm's normal a side approach's
            pregrasp waits.
    """

    def __init__(
        self,
        env: ToolGraspEnv,
        approach_height: float = 0.06,
        lift_target: float = 0.18,
        approach_distance: float = 0.07,
    ) -> None:
        if (
            not (isinstance(env, ToolGraspEnv) and env.config.task == "table")
            or env.config.action_mode != "joint"
        ):
            raise ValueError(
                f"{env!r}: the motion executor drives a ToolGraspTable-v0 env in joint mode"
            )
        wrist = env.controller.wrist  # type: ignore[attr-defined]
        self.max_step, self.max_turn = float(wrist.max_step), float(wrist.max_turn)
        hand = env.world.hand
        self.flat = env.codec.joints_to_action(env.task.start_posture(hand))
        side = hand.flat_posture.copy()
        side[hand.joint_names.index("rh_thumb_cmc_abd")] = math.radians(_SIDE_THUMB_ABDUCTION)
        self.side_open = env.codec.joints_to_action(side)  # a side approach's open hand
        self.approach_height = approach_height
        self.approach_distance = approach_distance
        # a side grasp pulls a standing gun's trigger and squeezes a standing clamp to its
        # command, closed-loop
        servo = ServoConfig(start=_SERVO_START)
        self.servos = (
            TriggerServo.for_table(env, servo),
            ClampServo.for_table(env, servo),
        )
        sched = env.task.schedule
        lift_steps = sched.phase_steps(TablePhase.LIFT)  # type: ignore[attr-defined]
        self._lift_action = min(1.0, lift_target / (lift_steps * self.max_step))

    def wrist_action(
        self, observation: np.ndarray, pos: np.ndarray, rot: np.ndarray, straight: bool = False
    ) -> np.ndarray:
        """(6,) the wrist action toward the world pose ``pos`` (m, table frame), ``rot``.
        ``straight``: a move or turn too large for one step is scaled down as a whole, so the
        wrist keeps its direction (else each axis is clipped on its own)."""
        now_pos = observation[S["wrist_pos"]].astype(np.float64)
        now_rot = quat_to_matrix(observation[S["wrist_quat"]])
        error = np.zeros(4)
        mujoco.mju_mat2Quat(error, (rot @ now_rot.T).reshape(-1))
        if error[0] < 0.0:
            error = -error
        angle = 2.0 * math.acos(min(1.0, float(error[0])))
        axis = error[1:] / max(1e-12, float(np.linalg.norm(error[1:])))
        move = _GAIN * (pos - now_pos) / self.max_step
        turn = _GAIN * axis * angle / self.max_turn
        if straight:
            move = move / max(1.0, float(np.abs(move).max()))
            turn = turn / max(1.0, float(np.abs(turn).max()))
        return np.clip(np.concatenate([move, turn]), -1.0, 1.0)

    def act(self, observation: np.ndarray, grasp: TableGrasp) -> np.ndarray:
        """(27,) the action for one table observation."""
        obs = np.asarray(observation)
        phase = TablePhase(int(np.argmax(obs[S["phase"]])))
        wrist = np.zeros(6)
        fingers = grasp.finger_action
        if phase == TablePhase.GRASP:
            progress = float(obs[S["phase_progress"]][0])
            tool_rot = quat_to_matrix(obs[S["tool_table_quat"]])
            tool_pos = obs[S["tool_table_pos"]].astype(np.float64)
            rot = tool_rot @ grasp.wrist_rot
            pos = tool_pos + tool_rot @ grasp.wrist_pos
            if progress < grasp.close_at:
                fingers = self.flat
                if grasp.approach == "side":
                    fingers = self.side_open
                    pos = self._side_waypoint(pos, rot, progress / grasp.close_at, grasp)
                elif progress < 0.5 * grasp.close_at:  # the first half: above the grasp
                    pos = pos + [0.0, 0.0, self.approach_height]
                wrist = self.wrist_action(obs, pos, rot, straight=grasp.approach == "side")
        else:
            if grasp.lift_fingers is not None:
                fingers = grasp.lift_fingers
            if phase == TablePhase.LIFT:
                wrist[2] = self._lift_action
        action = np.concatenate([wrist, fingers]).astype(np.float32)
        if grasp.approach != "side":
            return action
        first = phase == TablePhase.GRASP and float(obs[S["phase_progress"]][0]) == 0.0
        for servo in self.servos:  # each acts on its own kind of tool alone
            if first:
                servo.reset()
            action = servo.correct(obs, action)
        return action

    def _side_waypoint(
        self, pos: np.ndarray, rot: np.ndarray, done: float, grasp: TableGrasp
    ) -> np.ndarray:
        """Where a side approach's wrist heads, ``done`` of the way to closing: over the
        pregrasp (the first 60 %: time to turn the palm vertical), down to it (to 80 %), then
        in to the grasp."""
        pregrasp = pos - rot[:, 2] * self.approach_distance  # back along the palm's normal
        if done < _SIDE_OVER_UNTIL:
            pregrasp[2] = max(float(pregrasp[2]), grasp.clear_height)
            return pregrasp
        return pregrasp if done < _SIDE_DOWN_UNTIL else pos


@dataclass(frozen=True)
class TablePlannerConfig:
    """Search settings of the table planner.

    Attributes:
        population: candidates per iteration (the first is the search's mean).
        elites: best candidates the next mean and spread come from.
        iterations: at most this many iterations (the search stops at the first candidate
            that succeeds on every search and validation episode).
        search_seeds: table episodes scoring each candidate.
        validation_seeds: further episodes a successful candidate must also pass.
        seed: the search's random seed.
        stop_at_failure: end a scoring episode at the first step after which it cannot
            succeed (from the hold phase on: the tool below the lift height or off its pose
            in the palm, its state or a gate failed), its score counting the lifted steps
            run.
        along_axis: (m) the coarse pass also tries, at each of its yaws, the grasp site this
            far along a lying tool's axis either way from above its centre of mass
            (:data:`ALONG_AXIS`); 0: it does not.
    """

    population: int = 6
    elites: int = 2
    iterations: int = 3
    search_seeds: int = 2
    validation_seeds: int = 1
    seed: int = 0
    stop_at_failure: bool = True
    along_axis: float = 0.03

    def __post_init__(self) -> None:
        along = self.along_axis
        if isinstance(along, bool) or not isinstance(along, int | float) or not 0 <= along <= 0.04:
            raise ValueError(
                f"TablePlannerConfig.along_axis = {along!r}: expected a distance in [0, 0.04] m "
                "(the search's bounds on the site's offset)"
            )
        for name in ("population", "elites", "iterations", "search_seeds"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"TablePlannerConfig.{name} = {value!r}: expected an int >= 1")
        if self.elites > self.population or self.validation_seeds < 0:
            raise ValueError(
                f"TablePlannerConfig elites = {self.elites}, population = {self.population}, "
                f"validation_seeds = {self.validation_seeds}: expected elites <= population "
                "and validation_seeds >= 0"
            )


class TablePlanner:
    """Plans table grasps by search in simulation (see the module docstring).

    Args:
        config: search settings.
        teacher: the in-hand planner (a ``ToolGrasp-v0`` use-task one is made).
        env: a ``ToolGraspTable-v0`` env in joint mode to score candidates in (default:
            :func:`planning_env` of the default table config).
    """

    def __init__(
        self,
        config: TablePlannerConfig | None = None,
        teacher: Teacher | None = None,
        env: ToolGraspEnv | None = None,
    ) -> None:
        from hand_env import ToolGraspEnv

        self.config = config or TablePlannerConfig()
        self.teacher = teacher or Teacher(env=ToolGraspEnv(tools="paper", task="use"))
        if self.teacher.env.config.task != "use":
            raise ValueError("the table planner starts from a use-task in-hand planner")
        self.env = env or planning_env(TableConfig())
        if not isinstance(self.env.config, TableConfig):
            raise ValueError(
                f"the table planner plans the table task: got {self.env.config.task!r}"
            )
        self.table: TableConfig = self.env.config
        self.executor = MotionExecutor(self.env)
        self.fist = closed_hand_action(self.env.joint_names)
        self.home = home_wrist_rotation()
        self.site = self.env.world.hand.grasp_site_position  # (m, wrist frame)

    @classmethod
    def for_env(cls, env: ToolGraspEnv, config: TablePlannerConfig | None = None) -> TablePlanner:
        """A planner that scores its candidates in an env of ``env``'s table keywords (its
        physics, schedule and rules, on tools of its own), so that it plans in the episodes
        it acts in."""
        return cls(config, env=planning_env(env.config))

    def grasp_of(self, rest: RestPose, plan: Plan, params: np.ndarray) -> TableGrasp:
        """The grasp of ``params`` (:data:`PARAMETERS`) for a tool lying in ``rest``: the
        palm down, the hand turned by ``yaw`` from the tool's heading, the grasp site above
        the tool's centre of mass (offset) at the tool's top (offset), expressed in the tool
        frame (so the same grasp serves every yaw and place the tool is laid at)."""
        yaw, dx, dy, dz, squeeze, close_at = params.tolist()
        rest_rot = quat_to_matrix(np.array(rest.quat))
        c, s = math.cos(yaw), math.sin(yaw)
        turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        wrist_world = turn @ self.home  # the wrist's axes for a tool laid at yaw 0
        site = np.array([rest.centre[0], rest.centre[1], rest.top - rest.height])
        site = site + wrist_world[:, 0] * dx + wrist_world[:, 1] * dy + [0.0, 0.0, dz]
        wrist_pos = rest_rot.T @ (site - wrist_world @ self.site)
        fingers = (1.0 - squeeze) * plan.action + squeeze * self.fist
        return TableGrasp(wrist_pos, rest_rot.T @ wrist_world, fingers.astype(np.float32), close_at)

    def _in_hand_clearance(self, tool: ToolSpec, target_state: float | None) -> float:
        """(m) from the palm's grasp site to the tool's origin where ``ToolGrasp-v0``
        presents the tool in the palm (the in-hand planner's env presents it so)."""
        state = 0.0 if target_state is None else target_state
        presented = self.teacher.env.task.presented_tool(tool, state)
        return palm_side_extent(presented) + self.teacher.presentation.clearance

    def _in_hand_params(
        self, tool: ToolSpec, target_state: float | None, rest: RestPose
    ) -> np.ndarray | None:
        """The parameters of the in-hand grasp's pose (the tool where ``ToolGrasp-v0``
        presents it in the palm), with the in-hand plan's fingers; None when that pose is
        not palm-down for the tool as it lies (a clamp lying flat)."""
        rest_rot = quat_to_matrix(np.array(rest.quat))
        turn = rest_rot @ self.home.T  # in-hand: the wrist's axes are the tool's
        if abs(turn[2, 2] - 1.0) > 1e-6:
            return None
        wrist_world = rest_rot
        lift = self._in_hand_clearance(tool, target_state)  # site to tool origin
        to_origin = -np.array([rest.centre[0], rest.centre[1], 0.0])
        return np.array(
            [
                math.atan2(turn[1, 0], turn[0, 0]) % (2.0 * math.pi),
                float(to_origin @ wrist_world[:, 0]),
                float(to_origin @ wrist_world[:, 1]),
                lift - (rest.top - rest.height),
                0.0,
                0.6,
            ]
        )

    def _along_axis_params(self, rest: RestPose) -> list[np.ndarray]:
        """The coarse pass's parameters (:data:`PARAMETERS`) with the grasp site
        ``config.along_axis`` along the tool's x axis (as it lies, in the table's plane)
        either way from above its centre of mass, at each of the eight yaws (none for 0)."""
        distance = float(self.config.along_axis)
        if distance == 0.0:
            return []
        dz, squeeze, close_at = ALONG_AXIS
        axis = quat_to_matrix(np.array(rest.quat))[:2, 0]
        axis = axis / max(1e-9, float(np.linalg.norm(axis)))
        grid = []
        for yaw in _GRID_YAWS:
            c, s = math.cos(yaw), math.sin(yaw)
            hand_axes = (np.array([[c, -s], [s, c]]) @ self.home[:2, :2]).T  # rows: x, y
            for sign in (1.0, -1.0):
                dx, dy = hand_axes @ (sign * distance * axis)
                grid.append(np.array([yaw, dx, dy, dz, squeeze, close_at]))
        return grid

    def side_grasp_of(
        self,
        tool: ToolSpec,
        target_state: float | None,
        rest: RestPose,
        plan: Plan,
        params: np.ndarray,
    ) -> TableGrasp:
        """The side grasp of ``params`` (:data:`SIDE_PARAMETERS`) for a standing tool: the
        wrist in the pose ``ToolGrasp-v0`` holds the tool in (its axes the tool's, the grasp
        site the presentation's clearance from the grip), tilted about the wrist's distal
        axis and offset, approached along the palm's normal."""
        tilt, dx, dy, dz, squeeze, close_at = params.tolist()
        clearance = self._in_hand_clearance(tool, target_state)
        fingers = (1.0 - squeeze) * plan.action + squeeze * self.fist
        site = np.array([0.0, 0.0, -clearance]) + _tilted(tilt) @ np.array([dx, dy, dz])
        return side_grasp(site, tilt, self.site, fingers, close_at, rest.top + _OVER_TOP)

    def score(
        self,
        tool: ToolSpec,
        command: float | None,
        grasp: TableGrasp,
        seed: int,
        rest_pose: str = "lying",
    ) -> tuple[float, bool]:
        """One table episode of ``grasp`` with the tool in ``rest_pose``: (score, success).
        The score counts the steps the tool was held lifted, plus a large bonus for success."""
        env = self.env
        options: dict[str, object] = {"tool": tool, "rest_pose": rest_pose}
        if command is not None:
            options["target_state"] = command
        obs, _ = env.reset(seed=seed, options=options)
        lifted_steps = 0
        info: dict[str, object] = {}
        stop = self.config.stop_at_failure
        while True:
            obs, _, terminated, truncated, info = env.step(self.executor.act(obs, grasp))
            lifted_steps += float(info["lift"]) >= self.table.lift_height  # type: ignore[arg-type]
            if terminated or truncated:
                break
            if stop and not can_still_succeed(info):
                break
        success = bool(info["is_success"])
        return lifted_steps / env.task.length + 10.0 * success, success

    def plan(
        self,
        tool: ToolSpec,
        target_state: float | None = None,
        seed: int | None = None,
        rest_pose: str = "lying",
    ) -> TablePlan:
        """Plan a table grasp for ``tool`` lying (or standing: ``rest_pose``) under the use
        task's ``target_state`` (None: a tool without a commanded state): a coarse pass over
        the hand's yaw and the two finger closures (standing: the tilt and three squeezes)
        on one planning episode, then a cross-entropy search about the best of it, each
        candidate scored on ``search_seeds`` episodes, the first that succeeds on all of
        them and on ``validation_seeds`` more kept."""
        t0 = time.perf_counter()
        c = self.config
        if (target_state is None) != (not commanded_states(tool)):
            raise ValueError(
                f"target_state = {target_state!r} for {type(tool).__name__} "
                f"({tool.topology}): expected a command exactly for tools with a commanded "
                "state (clamps, guns, flashlights)"
            )
        hand_plan = self.teacher.plan(tool, target_state=target_state)
        base = c.seed if seed is None else seed
        rng = np.random.default_rng([base, 17])
        seeds = [TABLE_PLANNING_SEEDS + 100 * base + k for k in range(c.search_seeds)]
        checks = [
            TABLE_PLANNING_SEEDS + 100 * base + c.search_seeds + k
            for k in range(c.validation_seeds)
        ]
        options: dict[str, object] = {"tool": tool, "rest_pose": rest_pose}
        if target_state is not None:
            options["target_state"] = target_state
        self.env.reset(seed=seeds[0], options=options)
        rest = find_rest_pose(self.env.world, rest_pose)
        side = rest_pose != "lying"
        low, high, spread = (_SIDE_LOW, _SIDE_HIGH, _SIDE_STD) if side else (_LOW, _HIGH, _STD)
        episodes = 0

        def evaluate(params: np.ndarray, on: list[int]) -> tuple[float, bool, TableGrasp]:
            nonlocal episodes
            if side:
                grasp = self.side_grasp_of(tool, target_state, rest, hand_plan, params)
            else:
                grasp = self.grasp_of(rest, hand_plan, params)
            results = []
            for s in on:
                results.append(self.score(tool, target_state, grasp, s, rest_pose))
                episodes += 1
                if not results[-1][1]:
                    break
            ok = len(results) == len(on) and all(r[1] for r in results)
            value = float(np.mean([r[0] for r in results])) - 10.0 * (len(results) < len(on))
            return value, ok, grasp

        if side:
            grid = [
                np.array([tilt, 0.0, 0.0, 0.0, squeeze, _SIDE_CLOSE_AT])
                for squeeze in _SIDE_GRID_SQUEEZE
                for tilt in _SIDE_GRID_TILTS
            ]
        else:
            grid = [
                np.array([yaw, 0.0, 0.0, 0.0, squeeze, 0.6])
                for squeeze in _GRID_SQUEEZE
                for yaw in _GRID_YAWS
            ]
            in_hand = self._in_hand_params(tool, target_state, rest)
            if in_hand is not None:
                grid.append(in_hand)
            grid.extend(self._along_axis_params(rest))
        coarse = sorted(
            ((evaluate(p, seeds[:1])[0], k) for k, p in enumerate(grid)), key=lambda v: -v[0]
        )
        mean, std = grid[coarse[0][1]].copy(), spread.copy()
        best: tuple[float, bool, np.ndarray, TableGrasp] | None = None
        for _ in range(c.iterations):
            samples = [mean] + [
                np.clip(rng.normal(mean, std), low, high) for _ in range(c.population - 1)
            ]
            scored = [(*evaluate(p, seeds), p) for p in samples]
            scored.sort(key=lambda item: -item[0])
            for value, ok, grasp, params in scored:
                if ok and (not checks or evaluate(params, checks)[1]):
                    best = (value, True, params, grasp)
                    break
            if best is not None and best[1]:
                break
            if best is None or scored[0][0] > best[0]:
                best = (scored[0][0], False, scored[0][3], scored[0][2])
            elites = np.array([item[3] for item in scored[: c.elites]])
            mean = elites.mean(axis=0)
            std = np.maximum(elites.std(axis=0), 0.3 * spread)
        assert best is not None
        value, success, params, grasp = best
        return TablePlan(
            grasp=grasp,
            hand_plan=hand_plan,
            params=np.asarray(params, dtype=float),
            score=float(value),
            success=success,
            episodes=episodes,
            seconds=time.perf_counter() - t0,
        )


class TablePlannerPolicy(PolicyBase):
    """The table planner and the executor as one policy (SB3-like ``predict``): when the env's tool
    or command changes it plans for them (privileged access to the ToolSpec, as
    :class:`~policies.planner.policy.PlannerPolicy` has), then executes the plan's grasp from
    the observations. ``plans`` lists the plans made; ``episode_plan_seconds`` each episode's."""

    def __init__(self, planner: TablePlanner, env: ToolGraspEnv) -> None:
        self.planner = planner
        self.env = env
        self.executor = MotionExecutor(env)
        self.plans: list[TablePlan] = []
        self.episode_plan_seconds: list[float] = []
        self._planned_for: tuple[ToolSpec, float | None, str] | None = None

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        tool = self.env.tool
        command = self.env.target_state if commanded_states(tool) else None
        pose = str(self.env.task.rest_pose)  # type: ignore[attr-defined]
        if not self.plans or (tool, command, pose) != self._planned_for:
            self._planned_for = (tool, command, pose)
            self.plans.append(self.planner.plan(tool, target_state=command, rest_pose=pose))
        if first:
            self.episode_plan_seconds.append(self.plans[-1].seconds)
        return self.executor.act(observation, self.plans[-1].grasp)
