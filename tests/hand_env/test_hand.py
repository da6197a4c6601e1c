"""The hand model: structure pinned, physics stable, actuators sized like a human hand."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hand_env.sim.hand import FINGERS, HandError, HandIndex, assets_dir, load_hand_model


@pytest.fixture(scope="module")
def hand_model() -> mujoco.MjModel:
    return load_hand_model()


def test_hand_structure_is_pinned(hand_model: mujoco.MjModel) -> None:
    # an accidental change of the model shows here first
    assert (hand_model.nq, hand_model.nv, hand_model.nu) == (21, 21, 21)
    assert hand_model.ngeom == 36
    assert hand_model.nsensor == 6
    assert hand_model.nmocap == 1
    assert hand_model.opt.timestep == pytest.approx(0.004)
    assert int(hand_model.opt.integrator) == int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)


def test_index_finds_every_part(hand_model: mujoco.MjModel) -> None:
    index = HandIndex(hand_model)
    assert len(index.joint_names) == 21
    assert len(set(index.actuator_ids.tolist())) == 21
    assert index.fingertip_site_ids.shape == (5,)
    assert index.touch_sensor_adr.shape == (6,)
    # every finger joint is a hinge (compare int values: enum == numpy int is False)
    hinge = int(mujoco.mjtJoint.mjJNT_HINGE)
    assert all(int(hand_model.jnt_type[j]) == hinge for j in index.joint_ids)
    # each actuator drives the joint of the same name, with the joint's range as ctrlrange
    for joint, act in zip(index.joint_ids, index.actuator_ids, strict=True):
        assert hand_model.actuator_trnid[act, 0] == joint
        np.testing.assert_allclose(hand_model.actuator_ctrlrange[act], hand_model.jnt_range[joint])


def test_index_rejects_a_model_without_the_hand() -> None:
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(HandError, match="no joint named 'rh_thumb_cmc_abd'"):
        _ = HandIndex(model).joint_ids


def test_human_ranges_of_motion(hand_model: mujoco.MjModel) -> None:
    index = HandIndex(hand_model)
    deg = dict(zip(index.joint_names, np.degrees(index.joint_range), strict=True))
    for finger in FINGERS[1:]:
        assert deg[f"rh_{finger}_mcp"].tolist() == pytest.approx([-30, 90])
        assert deg[f"rh_{finger}_pip"].tolist() == pytest.approx([0, 100])
        assert deg[f"rh_{finger}_dip"].tolist() == pytest.approx([0, 85])
        assert deg[f"rh_{finger}_abd"].tolist() == pytest.approx([-20, 20])
    assert deg["rh_thumb_mcp"].tolist() == pytest.approx([-10, 55])
    assert deg["rh_thumb_ip"].tolist() == pytest.approx([-15, 80])


def test_hand_length_is_human(hand_model: mujoco.MjModel) -> None:
    data = mujoco.MjData(hand_model)
    mujoco.mj_forward(hand_model, data)
    index = HandIndex(hand_model)
    wrist = data.xpos[index.wrist_body_id]
    rot = data.xmat[index.wrist_body_id].reshape(3, 3)
    middle_tip = rot.T @ (data.site_xpos[index.fingertip_site_ids[2]] - wrist)
    # wrist crease to the tip of the extended middle finger: about 190 mm
    tip_reach = (
        middle_tip[1] + hand_model.geom_size[hand_model.geom("rh_middle_distal_collision").id, 0]
    )
    assert tip_reach == pytest.approx(0.19, abs=0.005)


def test_visual_and_collision_geoms_are_apart(hand_model: mujoco.MjModel) -> None:
    for g in range(hand_model.ngeom):
        name = hand_model.geom(g).name
        if name.endswith("_visual"):
            assert hand_model.geom_contype[g] == 0 and hand_model.geom_conaffinity[g] == 0
            assert hand_model.geom_group[g] == 2
        else:
            assert name.endswith("_collision"), name
            assert hand_model.geom_group[g] == 3
            assert int(hand_model.geom_type[g]) in (
                int(mujoco.mjtGeom.mjGEOM_CAPSULE),
                int(mujoco.mjtGeom.mjGEOM_BOX),
            )
            # hand geoms never collide with each other (adjacent links included)
            assert hand_model.geom_contype[g] & hand_model.geom_conaffinity[g] == 0


def test_fingertip_pads(hand_model: mujoco.MjModel) -> None:
    for finger in FINGERS:
        g = hand_model.geom(f"rh_{finger}_distal_collision")
        assert g.condim[0] >= 4
        assert g.friction[0] == pytest.approx(1.0)


def test_fingertips_press_10_to_20_newtons(hand_model: mujoco.MjModel) -> None:
    """In a mid-grasp posture the actuator force limits let each fingertip press its pad
    normal with 10-20 N (the weakest joint of the chain sets the limit)."""
    data = mujoco.MjData(hand_model)
    index = HandIndex(hand_model)
    posture = {"mcp": 45, "pip": 45, "dip": 30, "cmc_abd": 40, "cmc_flex": 10, "ip": 30}
    for joint, name in zip(index.joint_ids, index.joint_names, strict=True):
        suffix = name.split("_", 2)[2]
        data.qpos[hand_model.jnt_qposadr[joint]] = np.radians(posture.get(suffix, 0.0))
    mujoco.mj_forward(hand_model, data)
    torque_limit = hand_model.actuator_forcerange[index.actuator_ids, 1]
    for i, site in enumerate(index.fingertip_site_ids):
        jac = np.zeros((3, hand_model.nv))
        mujoco.mj_jacSite(hand_model, data, jac, None, site)
        normal = data.site_xmat[site].reshape(3, 3)[:, 2]
        mine = index.finger_of_joint == i
        torque_per_newton = np.abs(jac[:, index.dof_adr[mine]].T @ normal)
        force = np.min(torque_limit[mine] / np.maximum(torque_per_newton, 1e-9))
        assert 10.0 <= force <= 20.0, f"{FINGERS[i]} presses {force:.1f} N"


@pytest.mark.parametrize("scene", [False, True], ids=["hand", "scene"])
def test_steps_one_second_under_noisy_control(scene: bool) -> None:
    model = load_hand_model(scene=scene)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    for step in range(int(1.0 / model.opt.timestep)):
        if step % 25 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]
    assert np.all(np.isfinite(data.qpos))


def test_assets_dir_holds_the_models() -> None:
    folder = assets_dir() / "hand"
    for name in ("hand.xml", "scene.xml", "README.md"):
        assert (folder / name).is_file()
