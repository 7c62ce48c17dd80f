"""``tamp run`` as a command: a blocked slot is answered with another slot (a re-plan record), bad input
exits 2 with one line, and the same scene and seed give the same report in fresh processes and
within one."""

import json
import subprocess
import sys

import pytest

from scenes.layout_sim import generate_sim_scene, scene_from_categories
from tamp.commands.run_cmd import main
from tamp.scene import save_scene, scene_to_dict


def _two_object_scene(tmp_path, name="two.json", edit=None):
    scene = generate_sim_scene(2, 2, 1)  # one stack: sponge_0 on pot_0
    data = scene_to_dict(scene)
    if edit is not None:
        edit(data)
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def test_blocked_slot_is_answered_with_another_slot(tmp_path, capsys):
    def block(data):  # the sponge's slot against the cabinet's back panel: no place pose is free
        cab = data["layout"]["cabinet"]
        x = data["layout"]["slots"]["sponge_0"][0]
        data["layout"]["slots"]["sponge_0"] = [x, cab["center"][1] + cab["size"][1] / 2 - 0.01]

    scene = scene_from_categories(["pot", "sponge", "cup"], 1, "blocked")
    data = scene_to_dict(scene)
    block(data)
    path = tmp_path / "blocked.json"
    path.write_text(json.dumps(data))
    report_path = tmp_path / "report.json"
    assert main([str(path), "--report", str(report_path), "--quiet"]) == 0
    report = json.loads(report_path.read_text())
    assert report["success"] and not report["failures"]
    (replan,) = report["replans"]
    assert replan["remedy"] == "another_slot" and "slot_cup_0 instead of slot_sponge_0" in replan["detail"]
    assert "cabinet" in replan["reason"]
    slot = [c for c in report["final_checks"] if c["kind"] == "in_slot" and c["object"] == "sponge_0"]
    assert slot and slot[0]["ok"]
    assert "re-plan after action" in capsys.readouterr().out


def test_bad_input_exits_2_with_one_line(tmp_path, capsys):
    from tamp.generator import generate_scene

    abstract = tmp_path / "abstract.json"
    save_scene(generate_scene(3, 2, 0), abstract)
    assert main([str(abstract), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "--layout sim" in err[0]
    assert main([str(tmp_path / "missing.json")]) == 2
    assert main([str(abstract), "--method", "nonsense"]) == 2


def _run_fresh(path, report, *extra):
    return subprocess.run([sys.executable, "-m", "tamp.commands.run_cmd", str(path), "--seed", "3",
                           "--report", str(report), "--quiet", *extra], capture_output=True, text=True, timeout=300)


def test_same_seed_gives_the_same_report_and_a_gif(tmp_path):
    path = _two_object_scene(tmp_path)
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    gif = tmp_path / "run.gif"
    first = _run_fresh(path, a, "--gif", str(gif))
    second = _run_fresh(path, b)
    assert first.returncode == 0, first.stderr[-2000:]
    assert second.returncode == 0, second.stderr[-2000:]
    ra, rb = json.loads(a.read_text()), json.loads(b.read_text())
    ra.pop("wall"), rb.pop("wall")
    assert ra == rb
    import imageio.v3 as iio

    frames = iio.imread(gif, index=None)
    assert frames.shape[0] > 10 and frames.shape[-1] in (3, 4)


@pytest.mark.slow
def test_two_runs_of_one_seed_in_one_process_give_the_same_report():
    # an 8-object scene whose runs sample paths: before seed_planners started OMPL's stream again
    # on every call, the second run here went on with the first's stream (78.734 s, then 78.498 s)
    from tamp.execution.runner import RunOptions, execute_scene

    scene = generate_sim_scene(8, 4, 10823)
    reports = []
    for _ in range(2):
        d = execute_scene(scene, RunOptions(method="relax", seed=3, progress=False)).to_dict()
        d.pop("wall")
        reports.append(d)
    assert reports[0]["actions"] and reports[0] == reports[1]
