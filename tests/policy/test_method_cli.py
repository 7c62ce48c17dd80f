"""The learned methods plug into the grouping registry and the CLI with the shipped checkpoint."""

from __future__ import annotations

import json

import pytest

from tamp.cli import main
from tamp.generator import generate_scene
from tamp.grouping import plan_groups
from tamp.policy.learned_method import default_checkpoint
from tamp.relations import get_relations
from tamp.scene import save_scene


def test_group_cli_hrl_json_uses_the_shipped_checkpoint(tmp_path, capsys):
    assert default_checkpoint("hrl").is_file()
    scene_file = tmp_path / "scene.json"
    save_scene(generate_scene(30, 6, 3), scene_file)
    assert main(["group", str(scene_file), "--method", "hrl", "--json"]) == 0
    hrl = json.loads(capsys.readouterr().out)
    assert main(["group", str(scene_file), "--method", "heuristic", "--json"]) == 0
    heuristic = json.loads(capsys.readouterr().out)
    assert set(hrl) == set(heuristic)
    assert hrl["method"] == "hrl" and hrl["info"]["checkpoint"] == "hrl_default.pt"
    assert sorted(x for g in hrl["groups"] for x in g) == sorted(x for g in heuristic["groups"] for x in g)


def test_bad_option_and_missing_checkpoint_are_one_line_errors(tmp_path, capsys):
    scene_file = tmp_path / "scene.json"
    save_scene(generate_scene(9, 4, 0), scene_file)
    assert main(["group", str(scene_file), "--method", "hrl", "--option", "mode=fast"]) == 2
    assert "mode='fast'" in capsys.readouterr().err
    assert main(["group", str(scene_file), "--method", "hrl", "--option", f"checkpoint={tmp_path / 'x.pt'}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "x.pt" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("mode", ["greedy", "sample"])
def test_plan_groups_hrl_is_deterministic_per_seed(mode):
    scene = generate_scene(25, 5, 8)
    rel = get_relations(scene)
    opts = {"mode": mode, "samples": 4}
    a = plan_groups(scene, rel, "hrl", seed=1, options=opts)
    b = plan_groups(scene, rel, "hrl", seed=1, options=opts)
    assert a.groups == b.groups and a.plan_time_s == b.plan_time_s
