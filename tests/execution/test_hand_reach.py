"""Hand reach: support edges that would put a low object deep into a pot are left out for execution."""

import numpy as np
import pytest

from scenes.layout_sim import scene_from_categories
from scenes.objects import RestHeights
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
        ("bowl", "small_bowl", True),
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
