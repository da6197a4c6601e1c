"""The procedural tools: validation, envelope radius, splits, and physics in the world."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

import hand_env
from hand_env.sim.scene import WorldCache, build_world
from hand_env.tools import (
    KINDS,
    STICK_VARIANTS,
    Box,
    Clamp,
    Cylinder,
    Gun,
    Plate,
    SplitError,
    Stick,
    ToolSpec,
    ToolSpecError,
    ToolType,
    from_dict,
    tool_split,
)
from hand_env.tools.geometry import smallest_enclosing_circle

ONE_OF_EACH: list[ToolSpec] = [
    Clamp(),
    Clamp(open_angle=math.radians(21)),
    *(Stick(variant=v) for v in STICK_VARIANTS),
    Gun(),
    Gun(trigger=1.0),
    Cylinder(),
    Box(),
    Plate(),
]


def test_every_kind_is_a_toolspec() -> None:
    for cls in KINDS.values():
        assert issubclass(cls, hand_env.ToolSpec)
        assert dataclasses.is_dataclass(cls)
        with pytest.raises(dataclasses.FrozenInstanceError):
            cls().density = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("cls", list(KINDS.values()), ids=list(KINDS))
def test_each_bound_is_enforced_with_a_clear_message(cls: type[ToolSpec]) -> None:
    for name, (lo, hi) in cls.all_bounds().items():
        for bad in (lo - abs(lo) - 1.0, hi + abs(hi) + 1.0, float("nan"), float("inf")):
            with pytest.raises(ToolSpecError) as err:
                cls(**{name: bad})
            message = str(err.value)
            assert f"{cls.__name__}.{name}" in message
            assert f"[{lo:g}, {hi:g}]" in message
            assert repr(bad) in message


def test_non_numbers_are_rejected() -> None:
    with pytest.raises(ToolSpecError, match=r"Cylinder.radius = '2 cm'"):
        Cylinder(radius="2 cm")  # type: ignore[arg-type]
    with pytest.raises(ToolSpecError, match="Stick.radius = True"):
        Stick(radius=True)


def test_cross_field_checks() -> None:
    with pytest.raises(ToolSpecError, match="Stick.variant = 'sword' is not one of"):
        Stick(variant="sword")
    with pytest.raises(ToolSpecError, match="at least 4 x radius"):
        Stick(radius=0.03, length=0.1)
    with pytest.raises(
        ToolSpecError,
        match=r"Stick.radius = 0.003 is outside the range \[0.005, 0.04\] of a variant = "
        "'flashlight'",
    ):
        Stick(variant="flashlight", radius=0.003)
    assert Stick(variant="handle", radius=0.003).radius == 0.003  # other sticks may be thin
    assert Stick.bounds_for({"variant": "flashlight"})["radius"] == (0.005, 0.04)
    with pytest.raises(ToolSpecError, match="Plate.thickness = 0.035 must not exceed width"):
        Plate(width=0.03, thickness=0.035)


@pytest.mark.parametrize("radius", [0.005, 0.016, 0.03])
def test_envelope_of_a_cylinder_is_its_radius(radius: float) -> None:
    assert Cylinder(radius=radius).features().envelope_radius == pytest.approx(radius, rel=1e-9)
    stick = Stick(radius=radius, length=max(0.14, 4 * radius))
    assert stick.features().envelope_radius == pytest.approx(radius, rel=1e-9)


@pytest.mark.parametrize("side", [0.01, 0.03])
def test_envelope_of_a_square_box_is_half_its_diagonal(side: float) -> None:
    assert Box(side=side).features().envelope_radius == pytest.approx(side / math.sqrt(2))


def test_envelope_of_a_plate_and_a_gun_grip() -> None:
    plate = Plate(width=0.05, thickness=0.01)
    assert plate.features().envelope_radius == pytest.approx(math.hypot(0.05, 0.01) / 2)
    gun = Gun(grip_depth=0.05, grip_width=0.03)
    assert gun.features().envelope_radius == pytest.approx(math.hypot(0.05, 0.03) / 2)


def test_clamp_envelope_grows_with_its_open_angle() -> None:
    closed = Clamp(size_x=0.01, size_y=0.014, open_angle=0.0)
    # closed: the two handles stacked, 2 size_x by size_y
    assert closed.features().envelope_radius == pytest.approx(math.hypot(0.02, 0.014) / 2)
    radii = [
        Clamp(size_x=0.01, size_y=0.014, open_angle=math.radians(a)).features().envelope_radius
        for a in (0, 5, 10, 20, 30)
    ]
    assert all(b > a for a, b in zip(radii, radii[1:], strict=False))


def test_smallest_enclosing_circle() -> None:
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(200, 2))
    centre, radius = smallest_enclosing_circle(pts)
    dist = np.linalg.norm(pts - centre, axis=1)
    assert dist.max() == pytest.approx(radius)
    assert np.sum(np.isclose(dist, radius, atol=1e-9)) >= 2  # it touches its support points
    with pytest.raises(ValueError, match=r"\(k, 2\)"):
        smallest_enclosing_circle(np.zeros((3, 3)))


def test_features() -> None:
    feats = Clamp(open_angle=math.radians(15)).features()
    assert feats.tool_type is ToolType.CLAMP
    assert feats.open_state == pytest.approx(0.5)
    assert Gun(trigger=0.25).features().open_state == pytest.approx(0.25)
    assert Gun().features().tool_type == 3
    assert Cylinder().features().tool_type == ToolType.STICK
    assert Plate().features().tool_type == ToolType.CLAMP
    arr = Box().features().as_array()
    assert arr.dtype == np.float32 and arr.shape == (3,)


def test_to_dict_round_trip() -> None:
    for tool in ONE_OF_EACH:
        assert from_dict(tool.to_dict()) == tool
    with pytest.raises(ToolSpecError, match="unknown tool kind 'spoon'"):
        from_dict({"kind": "spoon"})


def test_splits_are_seeded_and_sized() -> None:
    assert len(tool_split("train")) == 240
    assert len(tool_split("test", n=30)) == 30
    assert tool_split("test", seed=1) == tool_split("test", seed=1)
    assert tool_split("test", seed=1) != tool_split("test", seed=2)
    paper = tool_split("paper")
    assert [t.kind for t in paper] == ["cylinder", "box", "plate", "clamp", "clamp"]
    closed, opened = paper[3], paper[4]
    assert isinstance(closed, Clamp) and isinstance(opened, Clamp)
    assert (closed.size_x, closed.size_y) == (0.0083, 0.0147)
    assert math.degrees(closed.open_angle) == pytest.approx(0.9)
    assert (opened.size_x, opened.size_y) == (0.014, 0.014)
    assert math.degrees(opened.open_angle) == pytest.approx(21.0)
    kinds = {t.topology for t in tool_split("train")}
    assert kinds == {"clamp", "gun", "cylinder", "box", "plate"} | {
        f"stick/{v}" for v in STICK_VARIANTS
    }


def _primary(tool: ToolSpec) -> tuple[str, float]:
    if isinstance(tool, Clamp):
        return tool.topology, tool.size_x
    if isinstance(tool, Gun):
        return tool.topology, tool.grip_depth
    if isinstance(tool, Box):
        return tool.topology, tool.side
    if isinstance(tool, Plate):
        return tool.topology, tool.width
    assert isinstance(tool, (Stick, Cylinder))
    return tool.topology, tool.radius


def test_test_sizes_are_held_out_and_ood_sizes_outside() -> None:
    train: dict[str, list[float]] = {}
    for tool in tool_split("train", n=600):
        key, size = _primary(tool)
        train.setdefault(key, []).append(size)
    for tool in tool_split("test", n=200):
        key, size = _primary(tool)
        sizes = np.array(train[key])
        lo, hi = sizes.min(), sizes.max()
        assert lo < size < hi  # inside the train range
        gap = np.abs(sizes - size).min()
        assert gap > 0.01 * (hi - lo)  # ...but in a band no train tool uses
    for tool in tool_split("ood", n=200):
        key, size = _primary(tool)
        sizes = np.array(train[key])
        assert size < sizes.min() or size > sizes.max()


def test_bad_split_arguments() -> None:
    with pytest.raises(SplitError, match="unknown split 'val'"):
        tool_split("val")
    with pytest.raises(SplitError, match="n = 0 must be a positive integer"):
        tool_split("train", n=0)


def test_reloading_a_tool_matches_a_fresh_compile() -> None:
    cache = WorldCache()
    for tool in tool_split("train", n=44, seed=5):
        world = cache.get(tool)
        fresh = build_world(tool)
        for name in (
            "body_mass",
            "body_inertia",
            "body_ipos",
            "body_pos",
            "body_subtreemass",
            "geom_size",
            "geom_pos",
            "geom_aabb",
            "geom_rbound",
            "jnt_range",
            "qpos_spring",
            "dof_frictionloss",
            "jnt_stiffness",
            "dof_invweight0",
        ):
            np.testing.assert_allclose(
                getattr(world.model, name), getattr(fresh.model, name), atol=1e-9, err_msg=name
            )
    assert len(cache) == 9  # one world per topology


@pytest.mark.parametrize("tool", ONE_OF_EACH, ids=lambda t: t.topology)
def test_each_kind_steps_one_second_in_the_world(tool: ToolSpec) -> None:
    world = build_world(tool)
    model, data = world.model, world.data
    world.present_tool()
    rng = np.random.default_rng(1)
    lo, hi = model.actuator_ctrlrange.T
    for step in range(int(1.0 / model.opt.timestep)):
        if step == 250:
            data.eq_active[world.support_eq] = 0  # let go: the tool falls or stays held
        if step % 25 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]
    assert np.all(np.isfinite(data.qpos))


def test_tool_mass_follows_density() -> None:
    light = build_world(Cylinder(radius=0.02, length=0.1, density=500.0))
    expected = 500.0 * math.pi * 0.02**2 * 0.1
    assert light.tool_mass == pytest.approx(expected, rel=1e-6)
