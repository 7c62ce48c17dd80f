"""Hand reach: support edges that would put a low object deep into a pot are left out for execution."""

import numpy as np
import pytest

from robots.kinematics import FINGERTIP_Z
from scenes.layout_sim import scene_from_categories
from scenes.objects import RestHeights
from tamp.catalogue import CATALOGUE
from tamp.execution.hand_reach import hand_can_place, restrict_to_hand
from tamp.relations import get_relations
from tamp.scene import scene_from_dict


@pytest.fixture(scope="module")
def rest():
    heights = RestHeights()
    yield heights
    heights.close()


@pytest.mark.parametrize(
    ("lower", "upper", "ok"),
    [
        ("pot", "salad_plate", False),  # the palm would have to go 10 cm below the pot's rim
        ("pot", "small_bowl", False),
        ("pot", "saucer", False),
        ("pot", "bowl", False),
        ("pot", "cup", True),  # a cup stands tall enough in a pot for the fingers
        ("pot", "mug", True),
        ("plate", "salad_plate", True),  # shallow containers never block the hand
        ("bowl", "small_bowl", True),  # the palm clears the bowl's rim (the fingers do not: hand_fits_well)
        ("tray", "pot", True),  # flat tops: not a container
    ],
)
def test_hand_can_place(lower, upper, ok, rest):
    assert hand_can_place(lower, upper, rest) is ok


def test_restrict_drops_only_the_deep_edges_and_says_so():
    scene = scene_from_categories(["pot", "small_bowl", "cup", "plate"])
    rel = get_relations(scene)
    ids = scene.ids
    s = rel.support_array()
    assert s[ids.index("pot_0"), ids.index("small_bowl_0")] == 1  # the rule base allows it
    restricted, removed = restrict_to_hand(scene, rel)
    r = restricted.support_array()
    assert removed == [("pot_0", "small_bowl_0")]
    assert r[ids.index("pot_0"), ids.index("small_bowl_0")] == 0
    assert r[ids.index("pot_0"), ids.index("cup_0")] == 1
    assert np.array_equal(np.delete(r.ravel(), ids.index("pot_0") * 4 + ids.index("small_bowl_0")),
                          np.delete(s.ravel(), ids.index("pot_0") * 4 + ids.index("small_bowl_0")))
    assert restricted.notes[-1].startswith("hand reach: removed 1 support edge")


def test_scenes_without_deep_edges_and_unknown_categories_are_unchanged():
    scene = scene_from_categories(["plate", "bowl", "cup"])
    rel = get_relations(scene)
    assert restrict_to_hand(scene, rel) == (rel, [])
    custom = scene_from_dict({
        "format": "tamp-scene/1", "name": "custom",
        "objects": [{"id": "crate", "category": "crate", "position": [0, 0], "weight": 1.0},
                    {"id": "jar", "category": "jar", "position": [1, 0], "weight": 0.5}],
        "support": [[0, 1], [0, 0]],
    })
    rel = get_relations(custom)
    assert restrict_to_hand(custom, rel) == (rel, [])


def test_tamp_run_plans_never_put_a_salad_plate_into_a_pot(capsys):
    from tamp.execution.runner import plan_scene

    scene = scene_from_categories(["pot", "salad_plate", "cup"])
    plan, _ = plan_scene(scene, "exact", 0)
    for group in plan.groups:
        assert ("pot_0", "salad_plate_0") not in list(zip(group, group[1:], strict=False))
    assert "pot_0 > salad_plate_0" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("lower", "upper", "ok"),
    [
        ("pot", "box", False),  # 25 cm diagonal on a 22 cm well floor: the corners rest on the wall
        ("plate", "box", False),
        ("saucer", "sponge", False),
        ("large_plate", "box", True),  # 27 cm floor: the box lies flat
        ("bowl", "sponge", True),
        ("tray", "box", True),  # flat tops: no wall
        ("pot", "salad_plate", True),  # round objects fit by their diameter (the rule base's check)
    ],
)
def test_sits_flat(lower, upper, ok):
    from tamp.execution.hand_reach import sits_flat

    assert sits_flat(lower, upper) is ok


def test_restrict_drops_a_box_on_a_pot_that_the_rule_base_allows():
    scene = scene_from_categories(["pot", "box", "large_plate"])
    rel = get_relations(scene)
    ids = scene.ids
    assert rel.support_array()[ids.index("pot_0"), ids.index("box_0")] == 1
    restricted, removed = restrict_to_hand(scene, rel)
    assert ("pot_0", "box_0") in removed and ("large_plate_0", "box_0") not in removed
    assert restricted.support_array()[ids.index("large_plate_0"), ids.index("box_0")] == 1


@pytest.fixture(scope="module")
def hull():
    from robots.hand_hull import HandHull

    return HandHull.load()


@pytest.mark.parametrize(
    ("lower", "upper", "ok"),
    [
        ("bowl", "lid", False),  # the lid rests 4.5 cm deep: the 20 cm palm over its knob meets the rim
        ("bowl", "small_bowl", False),  # the finger outside the held rim meets the bowl's wall
        ("bowl", "sponge", False),
        ("large_plate", "plate", True),  # the tightest edge the skills build (9.7 mm)
        ("shallow_bowl", "saucer", True),
        ("small_bowl", "lid", True),  # the narrow knob grasp fits a small bowl
        ("pot", "cup", True),  # chord pinches keep the palm inside the pot's opening
        ("bowl", "cup", True),  # a tall cup: the hand stays above the rim
        ("tray", "pot", True),  # flat tops: no well
    ],
)
def test_hand_fits_well(lower, upper, ok, rest, hull):
    from tamp.execution.hand_reach import hand_fits_well, well_clearance

    assert hand_fits_well(lower, upper, rest, hull) is ok
    if CATALOGUE[lower].top_surface == "recessed":
        assert (well_clearance(lower, upper, rest, hull) >= 0.005) is ok


def test_hand_hull_fingers_open_symmetrically(hull):
    closed, opened = hull.points(0.0), hull.points(0.08)
    n = len(hull.palm)
    assert np.array_equal(closed[:n], opened[:n])  # the palm does not move
    fingers = opened[n:]
    assert fingers[:, 1].max() == pytest.approx(-fingers[:, 1].min())
    assert fingers[:, 1].max() - closed[n:, 1].max() == pytest.approx(0.04)
    assert fingers[:, 2].max() == pytest.approx(FINGERTIP_Z, abs=1e-4)  # the fingertips, as robots.kinematics says


def test_restrict_drops_the_edges_into_the_bowl_that_leave_the_hand_no_room():
    scene = scene_from_categories(["bowl", "lid", "small_bowl", "sponge", "shallow_bowl", "saucer"])
    restricted, removed = restrict_to_hand(scene, get_relations(scene))
    assert {("bowl_0", "lid_0"), ("bowl_0", "small_bowl_0"), ("bowl_0", "sponge_0")} <= set(removed)
    assert ("shallow_bowl_0", "saucer_0") not in removed and ("small_bowl_0", "lid_0") not in removed
    ids = scene.ids
    assert restricted.support_array()[ids.index("shallow_bowl_0"), ids.index("saucer_0")] == 1


@pytest.mark.slow
def test_the_tightest_edge_the_well_rule_keeps_is_built_by_the_skills():
    # the edges it drops fail in the coverage sweep (scripts/coverage_sweep.py), after minutes of
    # exhaustive search each: too slow for the suite
    from tamp.skills.coverage import sweep_edge

    cases = sweep_edge("large_plate", "plate", yaws=2)
    assert all(c.ok for c in cases), [c.reason for c in cases]
