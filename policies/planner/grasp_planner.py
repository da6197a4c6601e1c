"""The grasp planner that builds the knowledge base: gesture templates refined in simulation.

For a tool the planner

1. picks the gesture from the tool's features (:func:`policies.planner.gestures.gesture_for`);
2. lays out fingertip targets by the gesture's template (:mod:`policies.planner.templates`);
3. refines the template's five parameters by the cross-entropy method, scoring each
   :class:`Candidate` by full episodes of ToolGrasp-v0 in joint mode with the IK's joint
   targets held constant (held through release and perturb, least displacement, operation
   done), less a small penalty for straying from the template's defaults;
4. validates the successful candidates, the least changed first (the template itself
   whenever it works), on further presentation seeds; the first that passes is the plan, and
   when none does the search goes on.

The presentations of steps 3 and 4 alternate between the tool and its feature siblings
(:func:`policies.planner.siblings.feature_siblings`: tools of the same three features that
differ in what the features do not say, a square bar for a round one, a plate of another
thickness), and the template is laid out on whichever of them sits nearest the palm. A plan is
then one that grasps every tool the network will see with these features.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from hand_env.control.ik import FingertipIK
from hand_env.env import ToolGraspEnv
from hand_env.sim.hand import HandIndex, load_hand_model
from hand_env.tasks import IN_HAND_TASKS, HoldConfig, commanded_states, default_target_state
from hand_env.tools.base import ToolFeatures, ToolSpec, ToolSpecError, palm_side_extent
from policies.planner.gestures import Gesture, gesture_for
from policies.planner.servo import TriggerServo
from policies.planner.siblings import feature_siblings
from policies.planner.templates import (
    PARAMETER_HIGH,
    PARAMETER_LOW,
    SEARCH_STD,
    TemplateGeometry,
    template_defaults,
    template_targets,
    use_variant,
)

__all__ = [
    "PLANNING_SEEDS",
    "Candidate",
    "Plan",
    "Teacher",
    "TeacherConfig",
    "can_still_succeed",
]

PLANNING_SEEDS = 10**12
"""The planner's presentation seeds start here (see TeacherConfig)."""


@dataclass(frozen=True)
class TeacherConfig:
    """Search settings. Attributes:
    population: candidates per CEM iteration (the mean is always one of them).
    elites: candidates the next distribution is fitted to.
    iterations: CEM iterations at most.
    search_seeds: presentation seeds every candidate is scored on (mean score; success on
        all of them).
    validation_seeds: further seeds the best candidate must also pass.
    seed: base seed of the search.
    command_population, command_iterations: the same, for a tool under a use-task command (a
        clamp's opening, a trigger's, a switch's), whose state must also stay within its
        tolerance: a longer search.
    siblings: spread the presentations over the tool and its feature siblings, and lay the
        template out on the one nearest the palm, so that the knowledge base is a function of
        the features (what the network can learn).
    servo: score the use task's candidates as the benchmark executes them, through the
        trigger servo (:class:`~policies.planner.servo.TriggerServo`, which acts on guns
        commanded to a pull only).
    stop_at_failure: end a scoring episode at the first step after which it cannot succeed
        (the pose left its tolerance, the tool dropped, or, in the use task, the state or a
        gate failed after the close phase) and grade it on the steps run: most scoring
        episodes fail, and stopping them saves their remaining physics.

    The presentation seeds of a plan with base seed ``b`` are ``PLANNING_SEEDS + 10 * b + k``
    (k = 0, 1, ...): far from the small seeds evaluations use, so that a plan is never
    evaluated on a presentation it was chosen on."""

    population: int = 8
    elites: int = 3
    iterations: int = 4
    search_seeds: int = 2
    validation_seeds: int = 2
    seed: int = 0
    command_population: int = 12
    command_iterations: int = 10
    siblings: bool = True
    servo: bool = True
    stop_at_failure: bool = True

    def __post_init__(self) -> None:
        if self.search_seeds < 1 or self.validation_seeds < 0:
            raise ValueError(
                f"TeacherConfig search_seeds = {self.search_seeds}, validation_seeds = "
                f"{self.validation_seeds}: expected >= 1 and >= 0"
            )
        if self.command_population < 2 or self.command_iterations < 1:
            raise ValueError(
                f"TeacherConfig command_population = {self.command_population}, "
                f"command_iterations = {self.command_iterations}: expected >= 2 and >= 1"
            )
        if self.search_seeds + self.validation_seeds > 10:
            raise ValueError("TeacherConfig: at most 10 presentation seeds per plan")


@dataclass(frozen=True)
class Plan:
    """A planned grasp.

    Attributes:
        gesture: the gesture class.
        fingertips: (5, 3) fingertip targets (m, wrist frame), thumb first.
        joint_targets: (21,) the IK's joint angles for them (rad).
        action: (21,) the env's normalized joint action for ``joint_targets``.
        params: the template parameters (PARAMETERS order).
        score: the best candidate's score.
        success: the best candidate succeeded on every search and validation presentation
            (the tool and its feature siblings).
        episodes: simulated episodes spent.
        seconds: wall time of the plan.
        notes: what the plan could not take into account, and why (a feature sibling
            outside the tool space, say).
    """

    gesture: Gesture
    fingertips: np.ndarray
    joint_targets: np.ndarray
    action: np.ndarray
    params: np.ndarray
    score: float
    success: bool
    episodes: int
    seconds: float
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Candidate:
    """One set of template parameters as the search scored it.

    Attributes:
        params: the PARAMETERS values.
        targets: (5, 3) the template's fingertip targets (m, wrist frame).
        joint_targets: (21,) the IK's joint angles for them (rad).
        action: (21,) the env's normalized joint action for ``joint_targets``.
        score: mean episode score over the search presentations, less ``deviation``.
        success: it succeeded on every search presentation.
        deviation: half the sum of squared steps (in SEARCH_STD) from the template's
            defaults.
    """

    params: np.ndarray
    targets: np.ndarray
    joint_targets: np.ndarray
    action: np.ndarray
    score: float
    success: bool
    deviation: float


class Teacher:
    """Plans grasps for tools by template and search in simulation.

    Args:
        config: search settings.
        env: a ToolGrasp-v0 instance in joint mode to score candidates in (one is made).
    """

    def __init__(self, config: TeacherConfig | None = None, env: ToolGraspEnv | None = None):
        self.config = config or TeacherConfig()
        if self.config.elites > self.config.population or self.config.population < 2:
            raise ValueError(
                f"TeacherConfig population = {self.config.population}, elites = "
                f"{self.config.elites}: expected population >= 2 and elites <= population"
            )
        self.env = env or ToolGraspEnv(tools="paper")
        if self.env.config.action_mode != "joint":
            raise ValueError("the teacher scores candidates in action_mode='joint'")
        if not isinstance(self.env.config, HoldConfig):
            raise ValueError(
                f"the teacher plans the in-hand tasks {IN_HAND_TASKS}: got task = "
                f"{self.env.config.task!r}"
            )
        self.presentation: HoldConfig = self.env.config
        """The in-hand env's keywords (its clearance and tolerances)."""
        model = load_hand_model()
        self.ik = FingertipIK(model)
        hand = HandIndex(model)
        self.site = hand.grasp_site_position  # (m, wrist frame)
        closed = np.where(
            [n.endswith("_abd") for n in hand.joint_names], 0.0, hand.joint_range[:, 1]
        )
        self.curled_tips = self.ik.fingertips(closed)  # fingers without contact curl in
        self.open_posture = hand.open_posture
        self.straight_tips = self.ik.fingertips(hand.open_posture)  # the open hand's
        self.use = self.env.config.task == "use"
        self._servo = TriggerServo.for_env(self.env) if self.use and self.config.servo else None

    def presentation_of(
        self, tool: ToolSpec, target_state: float | None
    ) -> tuple[ToolSpec, float | None]:
        """The tool as presented and the commanded state (None: the hold task, or a tool
        without a commanded state)."""
        if not self.use or not commanded_states(tool):
            if target_state is not None and self.use:
                raise ValueError(f"{tool!r} has no commanded state in the use task")
            return tool, None
        command = default_target_state(tool) if target_state is None else float(target_state)
        return self.env.task.presented_tool(tool, command), command

    def _features(self, tool: ToolSpec, command: float | None) -> ToolFeatures:
        return tool.features() if command is None else self.env.task.features(tool, command)

    def targets(
        self, tool: ToolSpec, params: np.ndarray | None = None, target_state: float | None = None
    ) -> np.ndarray:
        """The template's (5, 3) targets for ``tool`` (default parameters unless given;
        ``target_state``: the use task's command)."""
        tool, command = self.presentation_of(tool, target_state)
        gesture = self.gesture(tool, command)
        layout = self._scored_tools(tool, gesture)[1]
        geometry = TemplateGeometry(layout, self.presentation.clearance, command=command)
        p = template_defaults(gesture, command, self.use) if params is None else params
        return template_targets(
            gesture,
            geometry,
            p,
            self.site,
            self.curled_tips,
            use_variant(gesture),
            self.straight_tips,
        )

    def gesture(self, tool: ToolSpec, command: float | None) -> Gesture:
        """The gesture planned for ``tool`` as presented under ``command``."""
        return gesture_for(self._features(tool, command), self.env.config.task)

    def _scored_tools(
        self, tool: ToolSpec, gesture: Gesture
    ) -> tuple[list[ToolSpec], ToolSpec, tuple[str, ...]]:
        """The tools a plan for ``tool`` is scored on, the one its template is laid out on
        (the nearest the palm), and why any feature sibling was left out. A switched-on
        flashlight has none: no other tool has a stick's features with a state of 1."""
        if use_variant(gesture) == "switch_on" or not self.config.siblings:
            return [tool], tool, ()
        siblings = feature_siblings(tool)
        family = [tool, *siblings.tools]
        return family, min(family, key=palm_side_extent), siblings.skipped

    def joint_action(self, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = self.ik.solve_command(targets).qpos
        return q, self.env.codec.joints_to_action(q)

    def score(
        self, tool: ToolSpec, seed: int, action: np.ndarray, command: float | None = None
    ) -> tuple[float, bool]:
        """Run one episode holding ``action`` (in the use task, a tool with a commanded state
        under ``command``, 0 when None; through the trigger servo with ``config.servo``);
        (score, success)."""
        env = self.env
        options: dict[str, object] = {"tool": tool}
        if self.use and commanded_states(tool):
            # a tool's own command, or, for a feature sibling of a tool without one (the shut
            # clamp of a plate), the state its features say: 0
            options["target_state"] = 0.0 if command is None else command
        obs, _ = env.reset(seed=seed, options=options)
        servo = self._servo
        if servo is not None:
            servo.reset()
        max_disp = max_rot = max_state_error = 0.0
        stop = self.config.stop_at_failure
        while True:
            step_action = action if servo is None else servo.correct(obs, action)
            obs, _, terminated, truncated, info = env.step(step_action)
            if info["phase"] in ("release", "perturb"):
                max_disp = max(max_disp, info["displacement"])
                max_rot = max(max_rot, info["rotation"])
            if info["phase"] != "close":
                max_state_error = max(max_state_error, info.get("state_error", 0.0))
            if terminated or truncated:
                break
            if stop and not can_still_succeed(info):
                break
        c = self.presentation
        success = bool(info["is_success"])
        score = (
            10.0 * success
            + 4.0 * info["held"]
            + 2.0 * info["operated"]
            + 2.0 * (not terminated)
            - min(max_disp / c.position_tolerance, 3.0)
            - min(max_rot / c.rotation_tolerance, 3.0)
        )
        if self.use:  # the commanded state and the gates, held from release on; the state's
            # worst error graded, so that the search can tell a near miss from a far one
            tolerance = getattr(env.task, "state_tolerance", 1.0)
            score += 2.0 * info["state_held"] + 2.0 * info["gates_held"]
            score -= min(max_state_error / tolerance, 3.0)
        return score, success

    def plan(
        self, tool: ToolSpec, seed: int | None = None, target_state: float | None = None
    ) -> Plan:
        """Plan a grasp for ``tool`` (seconds of simulation); in a use-task env, for the
        commanded ``target_state`` (default: the hold task's target). A tool the planner
        cannot plan for (one it would derive lies outside the tool space) gets a failed plan
        that holds the hand open, the reason in its ``notes``."""
        t0 = time.perf_counter()
        base_seed = self.config.seed if seed is None else seed
        tool, command = self.presentation_of(tool, target_state)
        gesture = self.gesture(tool, command)
        try:
            return self._search(tool, command, gesture, base_seed, t0)
        except ToolSpecError as err:
            return self._unplanned(gesture, f"no plan for {tool!r}: {err}", t0)

    def _unplanned(self, gesture: Gesture, reason: str, t0: float) -> Plan:
        """A failed plan that holds the open hand (the episode runs, and fails)."""
        q = self.open_posture.copy()
        return Plan(
            gesture=gesture,
            fingertips=self.straight_tips.copy(),
            joint_targets=q,
            action=self.env.codec.joints_to_action(q),
            params=template_defaults(gesture, use_task=self.use),
            score=float("-inf"),
            success=False,
            episodes=0,
            seconds=time.perf_counter() - t0,
            notes=(reason,),
        )

    def _search(
        self, tool: ToolSpec, command: float | None, gesture: Gesture, base_seed: int, t0: float
    ) -> Plan:
        """The template laid out and refined by the cross-entropy search (the module's
        steps 2-4)."""
        c = self.config
        rng = np.random.default_rng(base_seed)
        scored_on, layout, notes = self._scored_tools(tool, gesture)
        geometry = TemplateGeometry(layout, self.presentation.clearance, command=command)
        # presentation k: one of the scored tools (the tool first) on planning seed k
        shown = [
            (scored_on[k % len(scored_on)], PLANNING_SEEDS + 10 * base_seed + k)
            for k in range(c.search_seeds + c.validation_seeds)
        ]
        default = template_defaults(gesture, command, use_task=self.use)
        mean, std = default.copy(), SEARCH_STD.copy()
        episodes = 0
        best: Candidate | None = None
        commanded = command is not None
        iterations = c.command_iterations if commanded else c.iterations
        population = c.command_population if commanded else c.population
        for _ in range(iterations):
            samples = [mean] + [
                np.clip(rng.normal(mean, std), PARAMETER_LOW, PARAMETER_HIGH)
                for _ in range(population - 1)
            ]
            # the kept candidate is the least deviating from the template (so the template
            # itself wherever it works) of those that succeed and pass validation: trying
            # them in that order, the search stops at the first such, and scores the rest
            # (for the next distribution) only when none is
            validated = None
            tried: dict[int, Candidate] = {}
            order = sorted(range(len(samples)), key=lambda k: _deviation(samples[k], default))
            for k in order:
                candidate, spent = self._candidate(
                    samples[k], gesture, geometry, shown[: c.search_seeds], command, default
                )
                tried[k] = candidate
                episodes += spent
                if candidate.success:
                    passed, spent = self._validated(candidate, shown[c.search_seeds :], command)
                    episodes += spent
                    if passed:
                        validated = candidate
                        break
            if validated is not None:
                best = validated
                break
            # successes (none passed validation) first, the least deviation first among
            # them, then the rest by score
            scored = sorted(
                (tried[k] for k in range(len(samples))),
                key=lambda k: (not k.success, k.deviation if k.success else -k.score),
            )
            if best is None or scored[0].score > best.score:
                best = dataclasses.replace(scored[0], success=False)
            elites = np.array([k.params for k in scored[: c.elites]])
            mean = elites.mean(axis=0)
            std = np.maximum(elites.std(axis=0), 0.1 * SEARCH_STD)
        assert best is not None
        return Plan(
            gesture=gesture,
            fingertips=best.targets,
            joint_targets=best.joint_targets,
            action=best.action,
            params=np.asarray(best.params, dtype=float),
            score=float(best.score),
            success=best.success,
            episodes=episodes,
            seconds=time.perf_counter() - t0,
            notes=notes,
        )

    def _candidate(
        self,
        params: np.ndarray,
        gesture: Gesture,
        geometry: TemplateGeometry,
        presentations: list[tuple[ToolSpec, int]],
        command: float | None,
        default: np.ndarray,
    ) -> tuple[Candidate, int]:
        """``params`` scored on the search presentations (stopping at the first failure),
        and the episodes spent."""
        targets = template_targets(
            gesture,
            geometry,
            params,
            self.site,
            self.curled_tips,
            use_variant(gesture),
            self.straight_tips,
        )
        q, action = self.joint_action(targets)
        results = []
        for shown_tool, seed in presentations:
            results.append(self.score(shown_tool, seed, action=action, command=command))
            if not results[-1][1]:
                break  # failed on one seed: no need to try the others
        missed = len(results) < len(presentations)
        score = float(np.mean([r[0] for r in results])) - 10.0 * missed
        # stay near the template: the knowledge base then varies smoothly with the tool,
        # which is what the network can learn (0.5 per squared sigma)
        deviation = _deviation(params, default)
        success = not missed and all(r[1] for r in results)
        return Candidate(params, targets, q, action, score - deviation, success, deviation), len(
            results
        )

    def _validated(
        self, candidate: Candidate, presentations: list[tuple[ToolSpec, int]], command: float | None
    ) -> tuple[bool, int]:
        """Whether ``candidate`` succeeds on every validation presentation (stopping at the
        first failure), and the episodes spent."""
        for spent, (shown_tool, seed) in enumerate(presentations, start=1):
            if not self.score(shown_tool, seed, action=candidate.action, command=command)[1]:
                return False, spent
        return True, len(presentations)


def _deviation(params: np.ndarray, default: np.ndarray) -> float:
    """How far ``params`` stray from the template's ``default``: half the sum of squared
    steps in SEARCH_STD."""
    return 0.5 * float(np.sum(((params - default) / SEARCH_STD) ** 2))


def can_still_succeed(info: dict[str, object]) -> bool:
    """Whether an episode whose last ``info`` this is can still end in success: its running
    judgements (the pose held; in the use and table tasks, the state and the gates held),
    which the tasks begin to check after the close phase (the table task: from its hold
    phase), have not failed. (A drop ends the episode by itself.)"""
    return (
        bool(info["held"])
        and bool(info.get("state_held", True))
        and bool(info.get("gates_held", True))
    )
