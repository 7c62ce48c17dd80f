"""Sim-layout scenes: `validate`, `view` and `run` refuse the same bad layouts with one error line and exit 2."""

import json

import pytest

from scenes.layout_sim import generate_sim_scene
from tamp.scene import save_scene, scene_to_dict


def _doc():
    return scene_to_dict(generate_sim_scene(4, 2, 3))


def _spoon(doc):
    doc["objects"][0]["category"] = "spoon"  # outside the catalogue, with its own support matrix
    m = len(doc["objects"])
    doc["support"] = [[0] * m for _ in range(m)]


def _spoon_and_fork(doc):
    _spoon(doc)
    doc["objects"][1]["category"] = "fork"


def _slot_off_the_cabinet(doc):
    cab = doc["layout"]["cabinet"]
    first = doc["objects"][0]["id"]
    doc["layout"]["slots"][first] = [cab["center"][0] + cab["size"][0], cab["center"][1]]


def _start_in(furniture):
    def change(doc):
        x, y = doc["layout"][furniture]["center"]
        doc["layout"]["robot_start"] = [x + 0.1, y, 0.0]
    return change


def _start_touching_the_table(doc):
    t = doc["layout"]["table"]
    doc["layout"]["robot_start"] = [t["center"][0], t["center"][1] - t["size"][1] / 2 - 0.30 + 0.01, 1.5708]


def _set(path, value):
    def change(doc):
        node = doc["layout"]
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return change


BAD_LAYOUTS = [
    (_spoon, "category 'spoon' has no simulator geometry (first: objects[0]"),
    (_spoon_and_fork, "categories 'fork', 'spoon' have no simulator geometry (first: objects[0]"),
    (_set(("table", "height"), float("nan")), "layout.table.height: expected a finite number, got nan"),
    (_set(("table", "height"), -0.7), "layout.table.height: must be > 0"),
    (_set(("table", "size"), [-2.0, 0.8]), "layout.table.size[0]: must be > 0"),
    (_set(("table", "size"), [2.0, float("inf")]), "layout.table.size[1]: expected a finite number"),
    (_set(("cabinet", "center"), [0.0, 1e300]), "layout.cabinet.center[1]: 1e+300 is beyond the bound"),
    (_set(("table",), "wide"), "layout.table and layout.cabinet must be objects"),
    (_set(("robot_start",), [0.0, "x", 1.0]), "layout.robot_start[1]: expected a number"),
    (_set(("cabinet", "back_height"), -1), "layout.cabinet.back_height: must be >= 0"),
    (_start_in("table"), "puts the robot's deck (0.60 x 0.50 m) into the table"),
    (_start_in("cabinet"), "into the cabinet"),
    (_start_touching_the_table, "into the table"),  # 1 cm into it, turned to face it
    (_slot_off_the_cabinet, "is not on the cabinet top"),
]


@pytest.mark.parametrize(("change", "needle"), BAD_LAYOUTS)
def test_validate_and_view_refuse_what_the_simulator_cannot_build(tmp_path, cli, change, needle):
    doc = _doc()
    change(doc)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    png = tmp_path / "v.png"
    for argv in (["scene", "validate", str(path)], ["view", str(path), "--png", str(png)]):
        code, _, err = cli(argv)
        assert code == 2, (argv, err)
        assert needle in err and err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    assert not png.exists()


@pytest.mark.parametrize(("change", "needle"), [*BAD_LAYOUTS[:2], BAD_LAYOUTS[-4], BAD_LAYOUTS[-1]])
def test_run_refuses_them_as_bad_input_not_as_an_execution_failure(tmp_path, cli, change, needle):
    doc = _doc()
    change(doc)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    code, _, err = cli(["run", str(path), "--quiet", "--report", str(tmp_path / "r.json")])
    assert code == 2 and needle in err and err.count("\n") == 1
    assert not (tmp_path / "r.json").exists()


def test_symbolic_commands_still_take_a_scene_without_geometry(tmp_path, cli):
    doc = _doc()
    _spoon(doc)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    assert cli(["group", str(path), "--method", "heuristic", "--json"])[0] == 0


def test_validate_of_a_good_sim_scene_says_so(tmp_path, cli):
    path = save_scene(generate_sim_scene(9, 4, 2), tmp_path / "s.json")
    code, out, _ = cli(["scene", "validate", str(path)])
    assert code == 0 and "simulator layout ok" in out


def test_generate_yaw_option(tmp_path, cli):
    a, b, z = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "z.json"
    base = ["scene", "generate", "--objects", "9", "--max-height", "4", "--seed", "5", "--layout", "sim", "-o"]
    for path in (a, b):
        assert cli([*base, str(path)])[0] == 0
    assert a.read_bytes() == b.read_bytes()  # same seed, same random yaws
    assert all("yaw" in o for o in json.loads(a.read_text())["objects"])
    assert cli([*base, str(z), "--yaw", "zero"])[0] == 0
    assert all("yaw" not in o for o in json.loads(z.read_text())["objects"])
    code, _, err = cli(["scene", "generate", "--objects", "9", "--max-height", "4", "--yaw", "zero"])
    assert code == 2 and "--yaw zero: only --layout sim scenes have yaws" in err
