"""The sim layout writes valid tamp-scene/1 files with real-size, non-overlapping placements."""

import numpy as np
import pytest

from scenes.layout_sim import footprint_box, generate_sim_scene, sim_layout
from tamp.errors import TampInputError
from tamp.generator import generate_scene
from tamp.scene import load_scene, save_scene, scene_to_dict


def _rects(positions, categories, gap=0.0):
    out = []
    for (x, y), cat in zip(positions, categories, strict=True):
        x0, y0, x1, y1 = footprint_box(cat)
        out.append((x + x0 - gap / 2, y + y0 - gap / 2, x + x1 + gap / 2, y + y1 + gap / 2))
    return out


def _turned_corners(scene, gap=0.0):
    """Corners of every object's footprint box grown by gap / 2, turned by its yaw (numpy, not scenes.footprints)."""
    out = []
    for o in scene.objects:
        x0, y0, x1, y1 = footprint_box(o.category)
        box = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]) + np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * gap / 2
        c, s = np.cos(o.yaw), np.sin(o.yaw)
        out.append(box @ np.array([[c, s], [-s, c]]) + np.array(o.position))
    return out


def _polygons_disjoint(polys, tol=1e-6):
    """Separating axes over every pair of convex quadrilaterals (touching within tol counts as disjoint)."""
    for i, a in enumerate(polys):
        for b in polys[i + 1 :]:
            separated = False
            for poly in (a, b):
                for k in range(4):
                    edge = poly[(k + 1) % 4] - poly[k]
                    axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
                    pa, pb = a @ axis, b @ axis
                    if pa.max() <= pb.min() + tol or pb.max() <= pa.min() + tol:
                        separated = True
            if not separated:
                return False
    return True


def _disjoint(rects):
    for i, a in enumerate(rects):
        for b in rects[i + 1 :]:
            if not (a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]):
                return False
    return True


@pytest.mark.parametrize(("n", "h", "seed"), [(15, 6, 0), (30, 5, 3), (50, 8, 1)])
def test_generated_sim_scene_is_valid_and_non_overlapping(tmp_path, n, h, seed):
    scene = generate_sim_scene(n, h, seed)
    path = save_scene(scene, tmp_path / "s.json")
    again = load_scene(path)  # the file passes tamp-scene/1 validation
    assert again.layout["kind"] == "sim" and again.layout["units"] == "m"
    cats = [o.category for o in again.objects]
    table = again.layout["table"]
    assert len({o.yaw for o in again.objects}) == again.m  # random yaws by default
    assert all(-np.pi <= o.yaw < np.pi for o in again.objects)
    assert _polygons_disjoint(_turned_corners(again, gap=again.layout["gap"]), tol=2e-4)  # positions are rounded to 0.1 mm
    half = np.array(table["size"]) / 2
    for corners in _turned_corners(again):
        assert np.all(np.abs(corners) <= half + 1e-9)
    slots = again.layout["slots"]
    assert set(slots) == set(again.ids)
    assert _disjoint(_rects([slots[i] for i in again.ids], cats))
    cab = again.layout["cabinet"]
    assert cab["center"][1] == again.params.L1  # the target area L1 = 7 m from the table
    for x0, y0, x1, y1 in _rects([slots[i] for i in again.ids], cats):
        assert abs(x0) <= cab["size"][0] / 2 and abs(x1) <= cab["size"][0] / 2
        assert abs(y0 - cab["center"][1]) <= cab["size"][1] / 2 and abs(y1 - cab["center"][1]) <= cab["size"][1] / 2


def test_same_objects_as_the_abstract_generator():
    sim = generate_sim_scene(20, 5, 9)
    abstract = generate_scene(20, 5, 9)
    assert [(o.id, o.category, o.weight) for o in sim.objects] == [(o.id, o.category, o.weight) for o in abstract.objects]


def test_sim_layout_is_deterministic():
    a, b = generate_sim_scene(15, 4, 5), generate_sim_scene(15, 4, 5)
    assert scene_to_dict(a) == scene_to_dict(b)
    assert scene_to_dict(a) != scene_to_dict(generate_sim_scene(15, 4, 6))


def test_abstract_scene_is_refused_by_the_world():
    from scenes.world import World

    with pytest.raises(TampInputError, match="--layout sim"):
        World(generate_scene(10, 3, 0))


def test_overlapping_objects_are_refused(tmp_path):
    from dataclasses import replace

    from scenes.world import World

    scene = sim_layout(generate_scene(6, 3, 2), 2)
    objs = list(scene.objects)
    objs[1] = replace(objs[1], position=objs[0].position)
    with pytest.raises(TampInputError, match=r"overlaps objects\[0\]"):
        World(replace(scene, objects=tuple(objs)))
    objs = list(scene.objects)
    objs[0] = replace(objs[0], position=(50.0, 0.0))
    with pytest.raises(TampInputError, match="does not lie on the table"):
        World(replace(scene, objects=tuple(objs)))
