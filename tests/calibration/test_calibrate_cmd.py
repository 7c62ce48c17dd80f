"""``tamp calibrate`` on batch result files, and ``--time-model`` on group / task."""

import json

import numpy as np
import pytest

from scenes.layout_sim import generate_sim_scene
from tamp.batch.tasks import TaskResult, save_result
from tamp.calibration.features import action_features
from tamp.cli import main
from tamp.grouping import plan_groups
from tamp.relations import get_relations
from tamp.scene import save_scene, scene_to_dict
from tamp.task_plan import task_plan

RICH = {"stack": (4.0, 6.0, 1.5), "grasp_stack": (3.0, 0.5, 0.9), "transport": (5.0, 1.0, 0.3), "place": (2.5, 0.4),
        "return": (3.0, 1.0)}


def _synthetic_batch(folder):
    """Result records whose executed durations follow RICH exactly (a stand-in for executed runs)."""
    from tamp.execution.report import ActionRecord, ExecutionReport

    for seed in range(1, 6):
        scene = generate_sim_scene(6, 3, seed)
        rel = get_relations(scene)
        for method in ("standard", "heuristic"):
            plan = plan_groups(scene, rel, method, seed=seed)
            tp = task_plan(scene, plan)
            acts = tuple(ActionRecord(k, a.kind, a.group, a.objects, a.target, a.planned_s,
                                      float(action_features(scene, plan.groups, a.kind, a.group, a.objects, a.target)
                                            @ np.array(RICH[a.kind])), True) for k, a in enumerate(tp.actions))
            report = ExecutionReport(scene.name, method, seed, plan.groups, acts)
            save_result(folder, TaskResult(f"{scene.name}__{method}", scene.name, f"{scene.name}.json", method, seed,
                                           "ok", "", report.to_dict(), scene_to_dict(scene), 1.0))


def test_calibrate_writes_model_and_png_and_group_uses_it(tmp_path, capsys):
    _synthetic_batch(tmp_path / "b")
    model, png = tmp_path / "m.json", tmp_path / "f.png"
    assert main(["calibrate", str(tmp_path / "b"), "-o", str(model), "--png", str(png), "--kfold", "5"]) == 0
    out = capsys.readouterr().out
    assert "held-out error (5-fold over 10 runs, 10 complete" in out
    fit = json.loads(model.read_text())
    assert fit["rich"]["transport"]["coef"] == pytest.approx(list(RICH["transport"]), abs=1e-6)
    assert fit["fit"]["heldout"]["heuristic"]["rich_fit"]["mape_pct"] < 1e-6
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    scene = save_scene(generate_sim_scene(6, 3, 9), tmp_path / "s.json")
    assert main(["group", str(scene), "--method", "exact", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert main(["group", str(scene), "--method", "exact", "--json", "--time-model", str(model)]) == 0
    calibrated = json.loads(capsys.readouterr().out)
    assert calibrated["plan_time_s"] != pytest.approx(plain["plan_time_s"])
    assert main(["task", str(scene), "--method", "exact", "--json", "--time-model", str(model)]) == 0
    assert json.loads(capsys.readouterr().out)["time_form"] == "calibrated"


def test_calibrate_bad_input(tmp_path, capsys):
    assert main(["calibrate", str(tmp_path / "none"), "-o", str(tmp_path / "m.json")]) == 2
    assert "no such batch folder" in capsys.readouterr().err
    (tmp_path / "empty" / "tasks").mkdir(parents=True)
    assert main(["calibrate", str(tmp_path / "empty"), "-o", str(tmp_path / "m.json")]) == 2
    assert "at least 2" in capsys.readouterr().err
    assert not (tmp_path / "m.json").exists()


def test_calibrate_scores_runs_held_out_by_seed(tmp_path, capsys):
    """``--test``: runs the fit does not see are scored by the model fitted on the rest; runs that
    follow the fitted durations exactly score 0 %, and a test set of other durations does not."""
    import shutil

    _synthetic_batch(tmp_path / "b")
    tasks = sorted((tmp_path / "b" / "tasks").glob("*.json"))
    (tmp_path / "fit" / "tasks").mkdir(parents=True)
    (tmp_path / "test" / "tasks").mkdir(parents=True)
    held_out = tasks[0].name.split("__")[0]  # one scene, both its methods
    for f in tasks:
        shutil.copy(f, tmp_path / ("test" if f.name.startswith(held_out + "__") else "fit") / "tasks" / f.name)
    model = tmp_path / "m.json"
    assert main(["calibrate", str(tmp_path / "fit"), "-o", str(model), "--test", str(tmp_path / "test")]) == 0
    out = capsys.readouterr().out
    assert f"held out by seed (--test: 2 runs, 2 complete without a re-plan scored, by the model fitted on all {len(tasks) - 2})" in out
    table = out.split("held out by seed")[1]
    assert "all" in table and "(  0.0)" in table.split("all")[1]
    for f in (tmp_path / "test" / "tasks").glob("*.json"):  # slower than the fit says: an error shows
        d = json.loads(f.read_text())
        for a in d["report"]["actions"]:
            a["executed_s"] *= 1.1
        f.write_text(json.dumps(d))
    assert main(["calibrate", str(tmp_path / "fit"), "-o", str(model), "--test", str(tmp_path / "test")]) == 0
    assert "(  9.1)" in capsys.readouterr().out.split("held out by seed")[1].split("all")[1]
    assert main(["calibrate", str(tmp_path / "fit"), "-o", str(model), "--test", str(tmp_path / "none")]) == 2
    assert "no such batch folder" in capsys.readouterr().err
    assert main(["calibrate", str(tmp_path / "fit"), "-o", str(model), "--test", str(tmp_path / "fit")]) == 2
    err = capsys.readouterr().err  # the fitted runs themselves are no held-out test
    assert "scene(s) the fit sees too" in err and err.count("\n") == 1
