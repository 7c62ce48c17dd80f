"""The rule base on scenes: weights from the scene, acyclic S, the docs' table is the code's."""

import numpy as np

from tamp.dag import find_cycle
from tamp.generator import generate_scene
from tamp.relations import get_relations
from tamp.scene import scene_from_dict


def test_weight_over_load_capacity_blocks_support():
    doc = {
        "format": "tamp-scene/1",
        "objects": [
            {"id": "cup_0", "category": "cup", "position": [0, 0], "weight": 0.2},
            {"id": "lid_0", "category": "lid", "position": [1, 0], "weight": 0.06},
            {"id": "lid_1", "category": "lid", "position": [2, 0], "weight": 0.5},
        ],
    }
    rel = get_relations(scene_from_dict(doc))
    assert rel.support[0] == (0, 1, 0)
    assert rel.semantic == (("cup_0", "lid_0"),)


def test_generated_relations_are_acyclic_and_one_directional():
    for seed in range(10):
        s = get_relations(generate_scene(40, 7, seed)).support_array()
        assert find_cycle(s) is None
        assert not np.any(s & s.T)
        assert not np.any(np.diag(s))


def test_docs_hold_the_rule_table_the_code_generates():
    from pathlib import Path

    from tamp.relations.rule_table import catalogue_table

    docs = (Path(__file__).resolve().parents[2] / "docs" / "relations.md").read_text(encoding="utf-8")
    assert catalogue_table() in docs
