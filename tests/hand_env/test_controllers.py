"""The action codec and the two controllers: every part converts actions the same way."""

from __future__ import annotations

import numpy as np
import pytest

from hand_env import Cylinder, ToolGraspEnv
from hand_env.control.controllers import ActionCodec, FingertipController, JointController
from hand_env.sim.hand import HandIndex, load_hand_model
from policies.planner.grasp_planner import Teacher


def test_joint_actions_span_each_actuators_control_range() -> None:
    codec = ActionCodec.for_hand()
    lo, hi = HandIndex(load_hand_model()).ctrl_range.T
    np.testing.assert_allclose(codec.action_to_joints(-np.ones(21)), lo, atol=1e-12)
    np.testing.assert_allclose(codec.action_to_joints(np.ones(21)), hi, atol=1e-12)
    q = np.random.default_rng(0).uniform(lo, hi, (50, 21))
    np.testing.assert_allclose(codec.action_to_joints(codec.joints_to_action(q)), q, atol=1e-6)


def test_fingertip_units_span_each_fingers_box() -> None:
    codec = ActionCodec.for_hand()
    box = codec.workspace  # (5, 2, 3)
    np.testing.assert_allclose(codec.units_to_targets(-np.ones(15)), box[:, 0])
    np.testing.assert_allclose(codec.units_to_targets(np.ones((4, 15))), np.stack([box[:, 1]] * 4))
    t = np.random.default_rng(1).uniform(box[:, 0], box[:, 1], (7, 5, 3))
    np.testing.assert_allclose(codec.units_to_targets(codec.targets_to_units(t)), t, atol=1e-12)


def test_env_steps_the_codecs_joint_targets() -> None:
    env = ToolGraspEnv(tools=[Cylinder()])
    assert isinstance(env.controller, JointController) and env.codec is ActionCodec.for_hand()
    env.reset(seed=0)
    a = np.random.default_rng(2).uniform(-1, 1, 21).astype(np.float32)
    expected = env.codec.action_to_joints(a)
    np.testing.assert_array_equal(env.action_to_ctrl(a), expected)
    env.step(a)
    np.testing.assert_array_equal(env.data.ctrl[env.unwrapped.world.hand.actuator_ids], expected)


def test_fingertip_controller_holds_a_settled_command_and_resets() -> None:
    env = ToolGraspEnv(tools=[Cylinder()], action_mode="fingertip")
    assert isinstance(env.controller, FingertipController)
    env.reset(seed=0)
    a = env.targets_to_action(env.fingertip_positions() + [0.0, 0.0, 0.01])
    env.step(a)
    first = env.controller.joint_command.copy()
    env.step(a)  # the same targets: the full solve is held
    np.testing.assert_array_equal(env.controller.joint_command, first)
    clipped = np.clip(a, -1.0, 1.0)  # the env clips actions to the box
    np.testing.assert_allclose(env.controller.targets, env.codec.units_to_targets(clipped))
    env.reset(seed=1)
    assert np.all(np.isnan(env.controller.targets))


def test_the_planners_actions_are_the_codecs() -> None:
    teacher = Teacher()
    targets = teacher.targets(Cylinder())
    q, action = teacher.joint_action(targets)
    np.testing.assert_array_equal(action, ActionCodec.for_hand().joints_to_action(q))


def test_bad_codec_shapes_are_refused() -> None:
    with pytest.raises(ValueError, match=r"expected \(21, 2\) and \(5, 2, 3\)"):
        ActionCodec(np.zeros((20, 2)), np.zeros((5, 2, 3)))
