"""Footprints at their yaws: the overlap test of scene files and the generator's clearance test."""

import math
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scenes.footprints import (
    Circle,
    Rect,
    boxes_clear,
    extent,
    footprint_parts,
    footprints_overlap,
    gap_box,
    placed,
    shapes_overlap,
)
from scenes.layout_sim import footprint_box, generate_sim_scene, scene_from_categories
from scenes.sim_validation import check_footprints, validate_sim_scene
from scenes.world_static import parse_sim_layout
from tamp.catalogue import CATALOGUE
from tamp.errors import TampInputError


@pytest.mark.parametrize("category", sorted(CATALOGUE))
def test_footprint_shapes_span_the_body_geometry(category):
    """At yaw 0 the footprint's shapes reach exactly the body compound's x/y extents."""
    assert extent(footprint_parts(category)) == pytest.approx(footprint_box(category), abs=1e-6)


def _at(category, x, y, yaw=0.0):
    return placed(footprint_parts(category), x, y, yaw)


def test_turned_towels_whose_boxes_overlap_do_not_overlap():
    # two towels turned 45 deg, side by side along their short axes: their axis-aligned boxes
    # (0.354 m wide each) overlap by 13 cm, the towels themselves are 2 cm apart
    yaw = math.pi / 4
    step = 0.22  # along the towel's short axis (0.20 m) + 2 cm
    a = _at("towel", 0.0, 0.0, yaw)
    b = _at("towel", -math.sin(yaw) * step, math.cos(yaw) * step, yaw)
    ax, bx = extent(a), extent(b)
    assert ax[2] > bx[0] and bx[2] > ax[0] and ax[3] > bx[1] and bx[3] > ax[1]  # the boxes overlap
    assert not footprints_overlap(a, b)
    c = _at("towel", -math.sin(yaw) * 0.18, math.cos(yaw) * 0.18, yaw)  # 2 cm of real overlap
    assert footprints_overlap(a, c)


@pytest.mark.parametrize(("d", "overlap"), [(0.27, False), (0.2699, True), (0.3, False)])
def test_round_plates_overlap_by_their_radius(d, overlap):
    # two plates (0.27 m) on a diagonal: the boxes overlap at 0.27 m * 0.8, the discs do not
    a, b = _at("plate", 0.0, 0.0), _at("plate", d * math.cos(0.6), d * math.sin(0.6))
    assert footprints_overlap(a, b) is overlap


def test_plate_near_a_turned_tray_corner():
    tray = _at("tray", 0.0, 0.0, 0.3)
    corner = max(tray[0].corners(), key=lambda c: c[0] + c[1])  # the corner towards (+x, +y)
    r = CATALOGUE["plate"].size[0] / 2
    away = (corner[0] + r * 1.01 / math.sqrt(2), corner[1] + r * 1.01 / math.sqrt(2))
    assert not footprints_overlap(tray, _at("plate", *away))
    into = (corner[0] + r * 0.9 / math.sqrt(2), corner[1] + r * 0.9 / math.sqrt(2))
    assert footprints_overlap(tray, _at("plate", *into))


def test_mug_handle_counts_on_its_side_only():
    mug = _at("mug", 0.0, 0.0, math.pi / 2)  # handle towards +y, out to y = 0.075
    assert footprints_overlap(mug, _at("cup", 0.0, 0.075 + 0.035))  # the cup's rim over the handle
    assert not footprints_overlap(mug, _at("cup", 0.0, -(0.045 + 0.041)))  # the body side: 1 mm apart
    assert not footprints_overlap(mug, _at("cup", 0.0, 0.075 + 0.041))


shape = st.one_of(
    st.builds(Circle, st.floats(-1, 1), st.floats(-1, 1), st.floats(0.01, 0.5)),
    st.builds(Rect, st.floats(-1, 1), st.floats(-1, 1), st.floats(0.01, 0.5), st.floats(0.01, 0.5),
              st.floats(-math.pi, math.pi)),
)


@settings(max_examples=200, deadline=None)
@given(shape, shape, st.floats(-2, 2), st.floats(-2, 2), st.floats(-math.pi, math.pi))
def test_overlap_is_symmetric_and_invariant_under_a_common_motion(a, b, x, y, yaw):
    base = shapes_overlap(a, b, tol=1e-7)
    assert shapes_overlap(b, a, tol=1e-7) is base
    # moving both by the same rigid motion changes nothing unless the pair is within rounding of touching
    ma, mb = placed((a,), x, y, yaw)[0], placed((b,), x, y, yaw)[0]
    if shapes_overlap(ma, mb, tol=1e-6) == shapes_overlap(ma, mb, tol=-1e-6):
        assert shapes_overlap(ma, mb, tol=1e-7) is base


def test_generator_gap_test_at_yaw_0_is_the_axis_aligned_one():
    box = footprint_box("box")
    a = gap_box(box, 0.0, 0.0, 0.0, 0.05)
    assert boxes_clear(a, gap_box(box, 0.25, 0.0, 0.0, 0.05))  # 0.20 wide + 0.05 gap: touching
    assert not boxes_clear(a, gap_box(box, 0.249, 0.0, 0.0, 0.05))
    assert not boxes_clear(a, gap_box(box, 0.249, 0.0, 1e-3, 0.05))  # the turned (SAT) branch agrees
    assert boxes_clear(a, gap_box(box, 0.252, 0.0, 1e-3, 0.05))


@pytest.mark.parametrize(("n", "h", "seed"), [(15, 6, 11), (30, 5, 12), (9, 4, 13)])
def test_random_yaw_scenes_pass_the_world_checks(n, h, seed):
    scene = generate_sim_scene(n, h, seed)
    assert any(abs(o.yaw) > 0.1 for o in scene.objects)
    validate_sim_scene(scene, "generated")
    assert generate_sim_scene(n, h, seed) == scene  # same seed, same scene
    assert all(o.yaw == 0.0 for o in generate_sim_scene(n, h, seed, yaw="zero").objects)


def test_scene_whose_turned_boxes_overlap_passes_but_real_overlap_is_refused():
    scene = scene_from_categories(["towel", "towel"])
    table = parse_sim_layout(scene.layout, scene.ids).table
    yaw = math.pi / 4
    objs = [replace(scene.objects[0], position=(0.0, 0.0), yaw=yaw),
            replace(scene.objects[1], position=(-math.sin(yaw) * 0.22, math.cos(yaw) * 0.22), yaw=yaw)]
    check_footprints(replace(scene, objects=tuple(objs)), table)  # the old box test refused this
    objs[1] = replace(objs[1], position=(-math.sin(yaw) * 0.18, math.cos(yaw) * 0.18))
    with pytest.raises(TampInputError, match=r"objects\[1\] \(towel_1\) overlaps objects\[0\] \(towel_0\)"):
        check_footprints(replace(scene, objects=tuple(objs)), table)
    objs[1] = replace(objs[1], position=(table.size[0] / 2 - 0.1, 0.0), yaw=0.0)  # the towel's edge off the table
    with pytest.raises(TampInputError, match="does not lie on the table"):
        check_footprints(replace(scene, objects=tuple(objs)), table)
