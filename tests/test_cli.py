"""The tamp CLI: JSON contract of `tamp group`, exit code 2 and one line on bad input."""

import json

import pytest

from tamp.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_generate_relations_group_json(tmp_path, capsys):
    scene = tmp_path / "scene.json"
    assert run(capsys, "scene", "generate", "--objects", "15", "--max-height", "5", "--seed", "2", "-o", str(scene))[0] == 0
    code, out, _ = run(capsys, "relations", str(scene), "--json")
    assert code == 0
    rel = json.loads(out)
    assert len(rel["support"]) == 15
    code, out, _ = run(capsys, "group", str(scene), "--method", "heuristic", "--json")
    assert code == 0
    plan = json.loads(out)
    assert set(plan) >= {"method", "groups", "n_groups", "plan_time_s", "decision_time_s"}
    assert plan["method"] == "heuristic"
    assert plan["n_groups"] == len(plan["groups"])
    ids = sorted(i for g in plan["groups"] for i in g)
    assert ids == sorted(o["id"] for o in json.loads(scene.read_text())["objects"])
    assert out.count("\n") == 1


def test_chain_fraction_flag_reaches_the_generator(tmp_path, capsys):
    from tamp.generator import generate_scene
    from tamp.scene import load_scene

    path = tmp_path / "chain.json"
    argv = ["scene", "generate", "--objects", "20", "--max-height", "5", "--seed", "4", "--chain-fraction", "1", "-o"]
    assert run(capsys, *argv, str(path))[0] == 0
    assert load_scene(path) == generate_scene(20, 5, 4, chain_fraction=1.0)
    assert load_scene(path) != generate_scene(20, 5, 4)


def test_same_seed_same_scene_file(tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for path in (a, b):
        run(capsys, "scene", "generate", "--objects", "20", "--max-height", "6", "--seed", "9", "-o", str(path))
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["group", "missing.json"], "no such scene file"),
        (["scene", "generate", "--objects", "5", "--max-height", "12"], "--max-height 12"),
        (["scene", "generate", "--objects", "3", "--max-height", "5"], "--objects 3"),
        (["bench", "--scenes", "0"], "--scenes 0"),
        (["bench", "--methods", "nope", "--scenes", "1"], "unknown or unavailable method 'nope'"),
        (["scene", "generate", "--objects", "x", "--max-height", "5"], "'x' is not an integer"),
        (["scene", "generate", "--objects", "9", "--max-height", "4", "--chain-fraction", "1.5"], "--chain-fraction 1.5"),
        (["scene", "dataset", "--objects", "9", "--max-height", "4", "--chain-fraction", "-0.1", "-o", "x.jsonl"],
         "--chain-fraction -0.1"),
        (["bench", "--scenes", "1", "--chain-fraction", "2"], "--chain-fraction 2"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, needle, cli):
    code, out, err = cli(argv)
    assert code == 2
    assert needle in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_bad_scene_file_exit_2(tmp_path, cli):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "tamp-scene/1", "objects": [{"id": "a", "category": "plate"}]}))
    code, _, err = cli(["group", str(bad), "--json"])
    assert code == 2 and "objects[0] (a).position: missing" in err
    code, _, err = cli(["group", str(bad), "--method", "nope"])
    assert code == 2


def test_generate_sim_layout_scene_loads_with_metre_positions(tmp_path, capsys):
    from tamp.scene import load_scene

    path = tmp_path / "sim.json"
    code, _, _ = run(capsys, "scene", "generate", "--objects", "10", "--max-height", "4", "--seed", "1", "--layout", "sim", "-o", str(path))
    assert code == 0
    scene = load_scene(path)
    assert scene.layout["kind"] == "sim"
    length, depth = scene.layout["table"]["size"]
    for o in scene.objects:
        assert abs(o.position[0]) <= length / 2 and abs(o.position[1]) <= depth / 2


def test_every_command_has_a_working_help(cli):
    """argparse formats help lazily: a stray '%' or a bad default in any flag would only show up here."""
    from tamp.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, parser in sub.choices.items():
        nested = [a for a in parser._actions if a.dest == "scene_command"]
        for argv in ([[name, k] for k in nested[0].choices] if nested else [[name]]):
            code, out, _ = cli([*argv, "--help"])
            assert code == 0 and "usage:" in out, argv
