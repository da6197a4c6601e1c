"""ToolGraspTableEnv: the table task's Gymnasium environment (``ToolGraspTable-v0``)."""

from __future__ import annotations

from typing import Any

from hand_env.env import ToolGraspEnv

__all__ = ["ToolGraspTableEnv"]


class ToolGraspTableEnv(ToolGraspEnv):
    """The hand, on an arm, reaches a tool lying on a table, picks it up, holds it lifted
    through six pulses and uses it (:mod:`hand_env.tasks.table`).

    The world, the tools, the use task's commands, loads and contact gates, the finger
    controllers and the readouts are those of ``ToolGrasp-v0``
    (:class:`~hand_env.env.ToolGraspEnv`, whose docstring gives what is not repeated here).

    ## Scene
    A table (box geom ``table``): a 1 x 1 m top, :data:`~hand_env.sim.scene.TABLE_TOP` = 10 cm above
    the floor, its centre :data:`~hand_env.sim.scene.TABLE_CENTRE` under the palm when the arm is at
    home; friction 0.8 sliding, 10 mm torsional, 2 mm rolling (condim 6: round tools come to
    rest); its contacts take these and its stiffness alone (a higher geom priority than the
    hand's and the tools'), and act from :data:`~hand_env.sim.scene.TABLE_CONTACT_MARGIN` = 2 mm
    above its face, so that a finger driven fast onto it stops within a physics step, and a tool
    at rest lies that far above the face. The tool lies on it in a stable rest pose of its own
    (:mod:`hand_env.sim.rest`: a clamp flat, its hinge axis vertical; a gun on its side; a
    flashlight along the table, its switch on top; every other tool along the table, its z axis
    down), found by letting it settle once per tool. Each episode turns it by a yaw drawn
    uniformly over the full circle and places its centre of mass uniformly within
    ``table_position_range`` (5 cm) of the table's centre per horizontal axis.

    ## The arm
    The wrist is not a mocap body here: it sits on six joints (slides along world x, y, z;
    hinges about the wrist's palmar, radial and distal axes: :data:`~hand_env.sim.arm.ARM_JOINTS`)
    driven by position servos with finite force, 50 N per slide and 5 N m per hinge
    (:class:`~hand_env.sim.arm.ArmServo`), damped and with the arm's mass as armature, the
    hand's weight carried by gravity compensation. The hand can push on the table and the
    tool only as hard as an arm would. Travel from home: x, y +-25 cm, z -25..+15 cm, yaw
    +-180 deg, pitch +-60 deg, roll +-90 deg. The episode starts with the hand open, the arm
    at a random pose about home (:data:`~hand_env.tasks.table.HAND_START_RANGE`: +-3 cm in x
    and y, +-2 cm in z, +-30 deg yaw, +-6 deg pitch and roll; the palm 16-20 cm above the
    table top).

    ## Action space
    ``Box(-1, 1, (6 + n,), float32)``: the wrist's motion, then the fingers exactly as in
    ``ToolGrasp-v0`` (``n`` = 21 joint targets or 15 fingertip targets, ``action_mode``).
    The wrist part moves the arm servos' target: values 0-2 by up to ``wrist_speed x dt``
    (1 cm at the defaults) along world x, y, z; values 3-5 turn it by a rotation vector of
    up to ``wrist_turn_speed x dt`` (0.1 rad) per component about world x, y, z. Targets stop
    at the ends of the arm's travel. ``env.unwrapped.controller.wrist.target`` is the current
    target (the arm's six joint coordinates).

    ## Observation space
    A flat ``Box(float32)`` of 97 values (``env.unwrapped.observation_structure``): the
    ``ToolGrasp-v0`` slices, with four sensed ones after ``touch``:

    | slice | size | meaning (units) | bounds |
    |---|---|---|---|
    | ``wrist_pos`` | 3 | wrist frame origin in the table frame (m) | +- 0.5 (clipped) |
    | ``wrist_quat`` | 4 | wrist orientation in the table frame (w, x, y, z) | +- 1 |
    | ``tool_table_pos`` | 3 | tool frame origin in the table frame (m) | +- 0.5 (clipped) |
    | ``tool_table_quat`` | 4 | tool orientation in the table frame | +- 1 |

    and ``phase`` has five entries (grasp, lift, hold, perturb, operate). The table frame
    has the world's axes (z up), its origin at the centre of the table top. ``tool_pos`` and
    ``tool_quat`` remain the tool's pose in the palm frame.

    ## Episode phases (control steps at 25 Hz)
    ``grasp`` 3.0 s (75: reach and close), ``lift`` 1.0 s (25), ``hold`` 1.0 s (25: lifted),
    ``perturb`` 6 x 0.2 s (30: the pulses, as in ``ToolGrasp-v0``), ``operate`` 1.0 s (25:
    the use task's twist and strike): 180 steps (``grasp_time``, ``lift_time``, ``hold_time``,
    ``pulse_time``, ``operate_time``).

    ## Rewards (``reward_type="dense"``)
    ``reward = reward_reach + reward_contact + reward_lift + reward_stability +
    reward_operation + reward_gate + reward_success + reward_drop``, each term in ``info``:

    - ``reward_reach``: ``reach_reward_weight`` (0.2) x ``1 - tanh(10 d)``, ``d`` (m) the
      distance from the palm's grasp site to the tool's centre of mass, every step;
    - ``reward_contact``: ``contact_reward_weight`` x the fraction of the five fingers on the
      tool, every step;
    - ``reward_lift``: while at least two of the fingers and palm touch the tool,
      ``lift_reward_weight`` (0.5) x the lift as a fraction of ``lift_height`` (at most 1);
    - from the hold phase on: ``reward_stability`` (``stability_reward_weight`` x
      ``(1 - d / table_position_tolerance)+ (1 - a / rotation_tolerance)+`` while lifted),
      ``reward_gate`` (``gate_reward_weight`` x the fraction of gates holding) and
      ``reward_operation`` (the use task's closeness to the commanded state);
    - ``reward_success``: ``success_reward_weight`` on each step that counts as a success;
    - ``reward_drop``: ``-drop_penalty_weight`` on the step the tool drops.

    ## Success (``info["is_success"]``)
    True on each step of the operate phase while, at every step since the hold phase began,
    the tool stayed at least ``lift_height`` (10 cm) above its rest height, within
    ``table_position_tolerance`` (5 cm) and ``rotation_tolerance`` (15 deg) of its pose
    relative to the palm at the start of the hold phase, its state at the command and every
    contact gate of the use task holding.

    ## Episode end
    ``terminated`` when the tool drops: it leaves the table (its frame 2 cm below the table
    top) or, from the hold phase on, sinks below half of ``lift_height``. ``truncated`` at the
    end of the schedule (180 steps), or on a MuJoCo warning (as in ``ToolGrasp-v0``).

    ## Info
    That of ``ToolGrasp-v0``'s use task, plus ``lift`` (m, the tool frame above its rest
    height), ``reach_distance`` (m) and ``reward_reach``, ``reward_lift``. ``displacement`` and
    ``rotation`` are relative to the pose at the start of the hold phase (0 before).

    ## Arguments
    Those of :class:`~hand_env.env.ToolGraspEnv` (``task`` is ``"table"``, the only one
    accepted), and the table task's: ``grasp_time`` (3.0 s), ``lift_time`` (1.0 s),
    ``hold_time`` (1.0 s), ``lift_height`` (0.10 m), ``table_position_range`` (0.05 m),
    ``table_position_tolerance`` (0.05 m), ``wrist_speed`` (0.25 m/s), ``wrist_turn_speed``
    (2.5 rad/s), ``reach_reward_weight`` (0.2), ``lift_reward_weight`` (0.5).
    """

    _on_table = True

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        kwargs.setdefault("task", "table")
        super().__init__(render_mode=render_mode, **kwargs)
