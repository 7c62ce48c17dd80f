"""Property test: random mutations of valid scene files never crash `validate`, `group`, `task` or `view --png`.

Each example takes a valid scene document (abstract or sim layout), applies one or two mutations
(a deleted key, a renamed key, a value of the wrong type, an extreme number, a bad id) and runs
the CLI in process: the result is exit 0, or exit 2 with exactly one `error:` line; never a
traceback or another exit code.
"""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scenes.layout_sim import generate_sim_scene
from tamp.generator import generate_scene
from tamp.scene import scene_to_dict

ABSTRACT = scene_to_dict(generate_scene(6, 3, 4))
SIM = scene_to_dict(generate_sim_scene(4, 2, 3))
SIM_WITH_SUPPORT = {**SIM, "support": [[0] * 4 for _ in range(4)], "semantic": []}

EXTREME = [0, -0.0, -1, 1e-300, 1e308, -1e308, math.nan, math.inf, -math.inf, 10**400, 2**63, 0.5]
WRONG = [None, True, "text", "", [], [1, 2, 3], {}, {"x": 1}, [[0]], "plate_0"]
BAD_IDS = ["", "a\nb", "\x1b[31mred", "x" * 100, "tab\there", "é", " ", "-lead", "plate_0"]


def _paths(node, prefix=()):
    """Every (container, key) path in a JSON document, depth first."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        out.append((*prefix, key))
        out.extend(_paths(value, (*prefix, key)))
    return out


def _parent(doc, path):
    node = doc
    for key in path[:-1]:
        node = node[key]
    return node


@st.composite
def mutated(draw, base):
    doc = json.loads(json.dumps(base))
    for _ in range(draw(st.integers(1, 2))):
        paths = _paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(doc, path), path[-1]
        kind = draw(st.sampled_from(["delete", "rename", "wrong", "extreme", "id"]))
        if kind == "delete":
            del parent[key]
        elif kind == "rename" and isinstance(parent, dict) and len(str(key)) > 1:
            cut = draw(st.integers(0, len(key) - 1))
            parent[key[:cut] + key[cut + 1:]] = parent.pop(key)
        elif kind == "wrong":
            parent[key] = draw(st.sampled_from(WRONG))
        elif kind == "extreme":
            parent[key] = draw(st.sampled_from(EXTREME))
        else:
            objects = doc.get("objects") if isinstance(doc, dict) else None
            if isinstance(objects, list) and objects and isinstance(objects[0], dict):
                k = draw(st.integers(0, len(objects) - 1))
                if isinstance(objects[k], dict):
                    objects[k][draw(st.sampled_from(["id", "category"]))] = draw(st.sampled_from(BAD_IDS))
    return doc


def _check(cli, argv):
    code, _, err = cli(argv)
    assert "Traceback" not in err
    if code == 0:
        return
    assert code == 2, (argv, err)
    assert err.startswith("error: ") and err.count("\n") == 1, err


FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture],
                derandomize=True)


@FUZZ
@given(doc=st.one_of(mutated(ABSTRACT), mutated(SIM), mutated(SIM_WITH_SUPPORT)),
       method=st.sampled_from(["standard", "heuristic", "random"]))
def test_mutated_scenes_validate_group_and_task_cleanly(tmp_path, cli, doc, method):
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc))
    _check(cli, ["scene", "validate", str(path)])
    _check(cli, ["group", str(path), "--method", method, "--json"])
    _check(cli, ["task", str(path), "--method", method, "--json"])


@settings(FUZZ, max_examples=12)
@given(doc=st.one_of(mutated(SIM), mutated(SIM_WITH_SUPPORT)))
def test_mutated_sim_scenes_render_or_fail_cleanly(tmp_path, cli, doc):
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc))
    png = tmp_path / "m.png"
    png.unlink(missing_ok=True)
    _check(cli, ["view", str(path), "--png", str(png), "--size", "64x48"])


@pytest.mark.parametrize("base", [ABSTRACT, SIM])
def test_the_unmutated_scenes_pass(tmp_path, cli, base):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(base))
    assert cli(["scene", "validate", str(path)])[0] == 0
