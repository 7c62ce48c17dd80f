"""scripts/hand_edge_ceiling.py: the planned reduction against Standard under three support-edge sets."""

import json

import numpy as np

from scenes.layout_sim import generate_sim_scene
from tamp.execution.hand_reach import restrict_to_hand, sits_flat
from tamp.relations import get_relations


def _scene_with_a_pot_edge():
    """A generated sim scene where the hand loses an edge that would sit flat (an object deep in a pot)."""
    for seed in range(20000, 20100):
        scene = generate_sim_scene(12, 5, seed)
        cats = {o.id: o.category for o in scene.objects}
        _, removed = restrict_to_hand(scene, get_relations(scene))
        if any(sits_flat(cats[lo], cats[up]) for lo, up in removed) and any(
                not sits_flat(cats[lo], cats[up]) for lo, up in removed):
            return scene
    raise AssertionError("no scene with both kinds of removed edge")


def test_edge_sets_nest_and_differ_where_the_hand_rules_say(load_script):
    mod = load_script("hand_edge_ceiling")
    scene = _scene_with_a_pot_edge()
    rel = get_relations(scene)
    sets = {k: v.support_array().astype(bool) for k, v in mod.edge_sets(scene, rel).items()}
    assert set(sets) == set(mod.EDGE_SETS)
    assert (sets["hand"] <= sets["hand+depth"]).all() and (sets["hand+depth"] <= sets["all"]).all()
    assert sets["hand"].sum() < sets["hand+depth"].sum() < sets["all"].sum()  # both kinds of removal seen
    cats = [o.category for o in scene.objects]
    for i, j in zip(*np.nonzero(sets["all"] & ~sets["hand+depth"]), strict=True):
        assert not sits_flat(cats[i], cats[j])  # only the edges that would not sit flat stay out


def test_more_edges_never_plan_slower_and_the_cli_writes_its_rows(load_script, tmp_path, capsys):
    mod = load_script("hand_edge_ceiling")
    out = tmp_path / "rows.json"
    assert mod.main(["--objects", "9", "--max-height", "4", "--scenes", "3", "--seed", "20000", "--json", str(out)]) == 0
    rows = {r["edges"]: r for r in json.loads(out.read_text())}
    assert rows["all"]["planned_s"] <= rows["hand+depth"]["planned_s"] + 1e-9 <= rows["hand"]["planned_s"] + 2e-9  # exact
    assert all(0.0 < r["reduction"] < 1.0 and r["scenes"] == 3 for r in rows.values())
    assert "| hand |" in capsys.readouterr().out
    assert mod.main(["--objects", "3", "--max-height", "5", "--scenes", "1"]) == 2
    assert mod.main(["--objects", "12", "--max-height", "9", "--scenes", "1"]) == 2  # beyond the catalogue
    assert mod.main(["--objects", "6", "--max-height", "3", "--scenes", "1", "--method", "bogus"]) == 2
    assert capsys.readouterr().err.count("error:") == 3
