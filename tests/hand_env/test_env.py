"""ToolGrasp-v0: the Gymnasium contract, determinism, rewards, errors, vector envs, rendering."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import hand_env
from hand_env import Clamp, Cylinder, Gun, PhysicsWarning, Stick, ToolGraspEnv
from hand_env.registration import ENV_ID, HOLD_ENV_ID, MAX_EPISODE_STEPS
from hand_env.sim.diagnostics import install_mujoco_warning_handler
from hand_env.sim.observation import ObservationBuilder
from hand_env.sim.physics import advance_physics
from hand_env.tasks import HoldConfig, HoldTask, TaskConfigError, UseConfig
from policies.baselines.fist import ScriptedClosePolicy, closed_hand_action


def make(**kwargs: object) -> ToolGraspEnv:
    """An env of the hold task unless told (these tests are the hold task's and the env's
    shared ones; tests/hand_env/test_use_task.py has the use task's)."""
    return ToolGraspEnv(**{"task": "hold", **kwargs})  # type: ignore[arg-type]


def run_episode(env: ToolGraspEnv, action: np.ndarray, seed: int = 0, **options: object) -> dict:
    env.reset(seed=seed, options=options or None)
    while True:
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            info["terminated"] = terminated
            return info


def test_registration() -> None:
    env = gym.make(ENV_ID)
    assert env.spec is not None and env.spec.max_episode_steps == MAX_EPISODE_STEPS
    assert env.unwrapped.schedule.length == MAX_EPISODE_STEPS
    assert env.unwrapped.dt == pytest.approx(0.04)
    assert env.unwrapped.config.task == "use"  # the default task
    env.close()
    prefixed = gym.make(f"hand_env:{ENV_ID}", tools="paper")
    assert isinstance(prefixed.unwrapped, ToolGraspEnv)
    hold = gym.make(HOLD_ENV_ID, tools="paper")
    assert hold.unwrapped.config.task == "hold" and isinstance(hold.unwrapped.task, HoldTask)
    with pytest.raises(TaskConfigError, match=r"task = 'juggle': expected one of \('hold',"):
        gym.make(ENV_ID, task="juggle")


def test_observation_structure_and_bounds() -> None:
    env = make(tools="test")
    structure = env.observation_structure
    covered = sorted((s.start, s.stop) for s in structure.values())
    assert covered[0][0] == 0 and covered[-1][1] == env.observation_space.shape[0] == 82
    assert all(a[1] == b[0] for a, b in zip(covered, covered[1:], strict=False))
    space = env.observation_space
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    assert np.all(space.low < space.high)
    obs, _ = env.reset(seed=3)
    for _ in range(MAX_EPISODE_STEPS):
        assert space.contains(obs)
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    assert obs.dtype == np.float32


def test_observation_reads_the_state() -> None:
    env = make(tools=[Clamp(open_angle=math.radians(12))])
    obs, info = env.reset(seed=0)
    s = env.observation_structure
    m, d = env.model, env.data
    hand = env.world.hand
    np.testing.assert_allclose(obs[s["qpos"]], d.qpos[hand.qpos_adr], atol=1e-6)
    wrist = d.xmat[hand.wrist_body_id].reshape(3, 3)
    tips = (d.site_xpos[hand.fingertip_site_ids] - d.xpos[hand.wrist_body_id]) @ wrist
    np.testing.assert_allclose(env.fingertip_positions(), tips, atol=1e-12)
    np.testing.assert_allclose(obs[s["fingertips"]], tips.reshape(-1), atol=1e-6)
    site = d.site_xmat[hand.grasp_site_id].reshape(3, 3)
    tool = env.world.tool_body
    pos = site.T @ (d.xpos[tool] - d.site_xpos[hand.grasp_site_id])
    np.testing.assert_allclose(obs[s["tool_pos"]], pos, atol=1e-6)
    assert obs[s["tool_type"]].tolist() == [1.0, 0.0, 0.0]
    assert obs[s["open_state"]][0] == pytest.approx(12 / 30, abs=1e-6)
    assert obs[s["tool_state"]][0] == pytest.approx(12 / 30, abs=1e-4)
    assert obs[s["target_state"]][0] == 0.0  # clamps: squeezed shut by default
    assert obs[s["phase"]].tolist() == [1.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(info["tool_features"], env.tool.features().as_array())
    assert m.nq == 21 + 7 + 1  # hand, tool free joint, clamp hinge


def test_the_sensed_slices_are_the_sensors_gathered_in_order() -> None:
    for env in (make(tools="test"), ToolGraspEnv(task="table", tools="test")):
        env.reset(seed=3)
        fist = np.zeros(env.action_space.shape, np.float32)
        fist[-21:] = closed_hand_action(env.joint_names)
        for _ in range(20):
            obs, *_ = env.step(fist)
        read, space = env.readouts, env.observation_space
        index = read.observation_index
        gathered = np.clip(
            env.data.sensordata[index], space.low[: len(index)], space.high[: len(index)]
        )
        np.testing.assert_array_equal(obs[: len(index)], gathered.astype(np.float32))
        assert len(read.observation_runs) > 1  # the touch sensors come first in sensordata
        gap = ((slice(0, 10), slice(0, 10)), (slice(11, len(index)), slice(11, len(index))))
        builder = ObservationBuilder(env.world.hand.joint_range, env.task.observation)
        with pytest.raises(ValueError, match="expected consecutive runs"):
            builder.check_sensor_runs(gap)


def test_advance_physics_is_frame_skip_mj_steps_bit_for_bit() -> None:
    """The control step's physics, with the sensors off on the physics steps whose values
    the next one overwrites, ends in the state and the sensor values of plain ``mj_step``
    calls (then ``mj_step1``), at every frame skip; the model's own flags come back, also
    after an error inside the steps."""
    env = ToolGraspEnv(tools="test", task="use")
    env.reset(seed=5)
    fist = closed_hand_action(env.joint_names)  # contacts: touch and contact-count sensors
    for _ in range(15):
        env.step(fist)
    m, start = env.model, env.data
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_WARMSTART)  # a user's own flag
    flags = m.opt.disableflags
    for frame_skip in (1, 2, 3, 10):
        plain, ours = mujoco.MjData(m), mujoco.MjData(m)
        for d in (plain, ours):
            mujoco.mj_copyData(d, m, start)
        for _ in range(3):
            mujoco.mj_step(m, plain, nstep=frame_skip)
            mujoco.mj_step1(m, plain)
            advance_physics(m, ours, frame_skip)
            assert m.opt.disableflags == flags
        assert ours.ncon > 0 and np.any(ours.sensordata[env.readouts.touch_slice] > 0)
        for field in ("qpos", "qvel", "act", "qacc_warmstart", "sensordata"):
            np.testing.assert_array_equal(getattr(ours, field), getattr(plain, field), field)
        assert ours.time == plain.time
    with pytest.raises(TypeError):
        advance_physics(m, None, 10)  # type: ignore[arg-type]
    assert m.opt.disableflags == flags


def test_fingertip_positions_returns_a_copy() -> None:
    env = make(tools="paper")
    env.reset(seed=0)
    tips = env.fingertip_positions()
    assert tips.shape == (5, 3)
    tips[:] = 0.0
    assert not np.allclose(env.fingertip_positions(), 0.0)


def test_observations_do_not_alias_internal_buffers() -> None:
    env = make(tools="paper")
    obs0, info0 = env.reset(seed=0)
    kept, kept_features = obs0.copy(), info0["tool_features"].copy()
    obs1, _, _, _, info1 = env.step(np.ones(21, dtype=np.float32))
    np.testing.assert_array_equal(obs0, kept)
    obs1[:] = 7.0
    info1["tool_features"][:] = 7.0
    info1["contacts"][:] = 7
    obs2, _, _, _, info2 = env.step(np.ones(21, dtype=np.float32))
    assert not np.any(obs2 == 7.0)
    np.testing.assert_array_equal(info2["tool_features"], kept_features)


def test_reward_is_the_sum_of_its_terms() -> None:
    env = make(tools="test", reward_type="dense")
    env.reset(seed=4)
    policy_action = closed_hand_action(env.joint_names)
    seen = set()
    for _ in range(MAX_EPISODE_STEPS):
        _, reward, terminated, truncated, info = env.step(policy_action)
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        assert len(terms) == 6
        assert reward == pytest.approx(sum(terms))
        assert info["reward_gate"] == 0.0  # the hold task has no contact gates
        seen.update(k for k, v in info.items() if k.startswith("reward_") and v != 0)
        if terminated or truncated:
            break
    assert {"reward_contact", "reward_stability"} <= seen


def test_sparse_reward_is_success_alone() -> None:
    env = make(tools=[Stick(radius=0.015)], reward_type="sparse", success_reward_weight=1.0)
    env.reset(seed=0)
    action = closed_hand_action(env.joint_names)
    for _ in range(MAX_EPISODE_STEPS):
        _, reward, terminated, truncated, info = env.step(action)
        assert reward == (1.0 if info["is_success"] else 0.0)
        assert info["reward_contact"] == info["reward_stability"] == 0.0
        if terminated or truncated:
            break
    assert info["is_success"]


def test_phases_follow_the_schedule() -> None:
    env = make(tools=[Stick(radius=0.015)])
    env.reset(seed=0)
    action = closed_hand_action(env.joint_names)
    phases = []
    for _ in range(MAX_EPISODE_STEPS):
        *_, terminated, truncated, info = env.step(action)
        phases.append(info["phase"])
        if terminated or truncated:
            break
    assert truncated and not terminated
    expected = ["close"] * 25 + ["release"] * 10 + ["perturb"] * 30 + ["operate"] * 25
    assert phases == expected


def test_bad_actions_are_refused_clearly() -> None:
    env = make(tools="paper")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action has shape \(20,\): expected \(21,\)"):
        env.step(np.zeros(20))
    bad = np.zeros(21)
    bad[3] = np.nan
    with pytest.raises(ValueError, match=r"non-finite values at indices \[3\]"):
        env.step(bad)
    bad[3] = np.inf
    with pytest.raises(ValueError, match="non-finite"):
        env.step(bad)
    env.step(np.full(21, 5.0))  # clipped to the upper limits
    np.testing.assert_allclose(env.data.ctrl, env.model.actuator_ctrlrange[:, 1])


def test_step_before_reset_is_refused() -> None:
    with pytest.raises(RuntimeError, match="call reset"):
        make(tools="paper").step(np.zeros(21))


def test_bad_reset_options_are_refused_clearly() -> None:
    env = make(tools="paper")
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['color'\]"):
        env.reset(options={"color": "red"})
    with pytest.raises(ValueError, match="options\\['tool'\\] = 'spoon'"):
        env.reset(options={"tool": "spoon"})
    with pytest.raises(ValueError, match="options\\['target_state'\\] = 2"):
        env.reset(options={"target_state": 2})
    obs, info = env.reset(options={"tool": Gun(), "target_state": 0.5})
    assert info["target_state"] == 0.5 and info["tool_kind"] == "gun"
    obs, info = env.reset(options={"tool": "ood"})
    assert isinstance(env.tool, hand_env.ToolSpec)


def test_bad_constructor_arguments_are_refused_clearly() -> None:
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'colour'"):
        make(colour="red")
    with pytest.raises(TaskConfigError, match="action_mode = 'torque'"):
        make(action_mode="torque")
    with pytest.raises(TaskConfigError, match="close_time = -1"):
        make(close_time=-1)
    with pytest.raises(TaskConfigError, match="tools = 'validation'"):
        make(tools="validation")
    with pytest.raises(TaskConfigError, match="render_mode = 'ascii'"):
        make(render_mode="ascii")


def test_new_tool_of_a_seen_topology_reuses_the_world() -> None:
    env = make(tools="paper")
    env.reset(options={"tool": Cylinder(radius=0.012)})
    model = env.model
    env.reset(options={"tool": Cylinder(radius=0.02)})
    assert env.model is model
    assert env.model.geom_size[env.world.tool_geoms[0], 0] == pytest.approx(0.02)


def test_dropping_terminates_with_a_penalty() -> None:
    env = make(tools=[Cylinder(radius=0.015)])
    open_hand = -np.ones(21, dtype=np.float32)
    info = run_episode(env, open_hand, seed=0)
    assert info["terminated"] and info["phase"] == "release"
    assert info["reward_drop"] == -env.config.drop_penalty_weight
    assert not info["is_success"]


def test_physics_warning_truncates_warns_once_and_writes_no_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    env = make(tools="paper")
    env.reset(seed=0)
    env.data.qvel[:] = 1e12  # an exploding state
    mujoco.mj_forward(env.model, env.data)
    with pytest.warns(PhysicsWarning) as caught:
        *_, terminated, truncated, info = env.step(np.zeros(21))
    assert len(caught) == 1
    assert truncated and not terminated
    assert "BADQ" in info["physics_warning"]
    assert "Nan, Inf or huge value" in info["physics_warning"]  # MuJoCo's own text
    assert repr(env.tool) in str(caught[0].message)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    obs, _ = env.reset(seed=1)
    assert np.all(np.isfinite(obs))
    *_, info = env.step(np.zeros(21))
    assert info["physics_warning"] == ""


def test_gymnasium_async_vector_env() -> None:
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make(ENV_ID, tools="paper")] * 2)
    try:
        obs, _ = envs.reset(seed=0)
        assert obs.shape == (2, 82)
        obs, reward, *_ = envs.step(envs.action_space.sample())
        assert obs.shape == (2, 82) and reward.shape == (2,)
    finally:
        envs.close()


def test_sb3_subproc_vec_env() -> None:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # a fresh (forkserver) process has not imported hand_env: the module-qualified id does
    envs = SubprocVecEnv([lambda: gym.make(f"hand_env:{ENV_ID}", tools="paper")] * 2)
    try:
        obs = envs.reset()
        assert obs.shape == (2, 82)
        obs, reward, done, infos = envs.step(np.zeros((2, 21), dtype=np.float32))
        assert obs.shape == (2, 82) and "is_success" in infos[0]
    finally:
        envs.close()


@pytest.mark.parametrize("radius", [0.012, 0.016, 0.020])
@pytest.mark.parametrize("variant", ["handle", "flashlight", "screwdriver"])
def test_scripted_policy_holds_medium_sticks(variant: str, radius: float) -> None:
    env = make(tools=[Stick(variant=variant, radius=radius, length=0.14)])
    policy = ScriptedClosePolicy(env.joint_names)
    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        while True:
            action, _ = policy.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        assert info["is_success"], (variant, radius, seed, info)


def test_scripted_policy_squeezes_an_open_clamp_shut() -> None:
    env = make(tools=[Clamp(open_angle=math.radians(20))])
    info = run_episode(env, closed_hand_action(env.joint_names), seed=0)
    assert info["operated"] and info["is_success"]
    assert info["tool_state"] * 30 < 3.0  # (deg)


def test_rgb_array_rendering() -> None:
    env = make(tools="paper", render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    try:
        image = env.render()
    except RuntimeError as err:
        if "OpenGL" in str(err):
            pytest.skip(f"no OpenGL here: {err}")
        raise
    assert image is not None and image.shape == (120, 160, 3) and image.dtype == np.uint8
    assert image.std() > 5  # not a blank frame
    env.reset(options={"tool": Gun()})  # another topology: another renderer
    assert env.render().shape == (120, 160, 3)
    env.close()


def test_named_readouts_match_the_simulator() -> None:
    env = make(tools=[Cylinder(radius=0.015)])
    env.reset(seed=0)
    action = closed_hand_action(env.joint_names)
    for _ in range(20):
        env.step(action)
    read, d, hand = env.readouts, env.data, env.world.hand
    np.testing.assert_allclose(read.joint_positions(), d.qpos[hand.qpos_adr], atol=1e-12)
    np.testing.assert_allclose(read.joint_velocities(), d.qvel[hand.dof_adr], atol=1e-12)
    np.testing.assert_allclose(read.touch(), d.sensordata[hand.touch_sensor_adr])
    contacts = read.contacts_per_finger()
    assert contacts.shape == (6,) and contacts.sum() > 0  # the closed hand touches the tool
    tool_geoms = set(env.world.tool_geoms.tolist())
    touching = sum(
        1
        for i in range(d.ncon)
        if (int(d.contact.geom[i][0]) in tool_geoms) != (int(d.contact.geom[i][1]) in tool_geoms)
        and env.model.geom_bodyid[d.contact.geom[i]].min() > 0
    )
    assert contacts.sum() == touching  # every hand-tool contact, counted once (floor excluded)
    pos, quat = read.tool_pose_in_palm()
    assert np.linalg.norm(quat) == pytest.approx(1.0)


def test_a_warning_handler_of_the_users_own_is_left_alone() -> None:
    ours = mujoco.get_mju_user_warning()
    seen: list[str] = []

    def users_handler(message: str) -> None:
        seen.append(message)

    mujoco.set_mju_user_warning(users_handler)
    try:
        assert not install_mujoco_warning_handler()
        env = make(tools="paper")  # building an env does not take the handler over either
        env.reset(seed=0)
        env.data.qvel[:] = 1e12
        mujoco.mj_forward(env.model, env.data)
        with pytest.warns(PhysicsWarning):
            *_, info = env.step(np.zeros(21))
        assert "BADQ" in info["physics_warning"]
        assert any("Nan, Inf or huge value" in m for m in seen)
    finally:
        mujoco.set_mju_user_warning(ours)


def test_the_docstring_names_every_in_hand_keyword() -> None:
    doc = ToolGraspEnv.__doc__ or ""
    names = set(UseConfig.field_names()) | set(HoldConfig.field_names())
    missing = [name for name in sorted(names) if f"``{name}``" not in doc]
    assert not missing, f"ToolGraspEnv's docstring does not document {missing}"


def test_each_task_refuses_the_keywords_of_another_in_pythons_words() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'twist_force'"):
        ToolGraspEnv(task="hold", twist_force=1.0)
    with pytest.raises(TypeError, match="the 'table' task takes it"):
        gym.make(ENV_ID, wrist_speed=0.1)
    with pytest.raises(TaskConfigError, match="task = 'use' in HoldConfig: expected 'hold'"):
        HoldConfig(task="use")
