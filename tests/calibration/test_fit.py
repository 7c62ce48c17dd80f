"""Calibration recovers known constants from synthetic runs, and the model file round-trips."""

import numpy as np
import pytest

from scenes.layout_sim import generate_sim_scene
from tamp.calibration.features import RICH_TERMS, action_features
from tamp.calibration.fit import Run, calibrate, fit_paper, fit_rich, folds
from tamp.calibration.model import CalibratedModel, PaperConstants, load_model, save_model
from tamp.errors import TampInputError
from tamp.execution.report import ActionRecord, ExecutionReport, Failure
from tamp.grouping import plan_groups
from tamp.relations import get_relations
from tamp.task_plan import task_plan

TRUE_RICH = {"stack": (4.2, 6.5, 1.3), "grasp_stack": (3.1, 0.7, 0.8), "transport": (5.0, 0.9, 0.35),
             "place": (2.6, 0.4), "return": (3.3, 1.1)}
TRUE_PAPER = PaperConstants(C1=2.5, inv_v1=2.5, drive_s=9.0)


def TRUE_SCENE(scene):
    """The scene with TRUE_PAPER's constants (so task_plan prices actions with them)."""
    from dataclasses import replace

    return replace(scene, params=replace(scene.params, C1=2.5, v1=0.4, v2=scene.params.L1 / 9.0))


def _plans():
    for seed in range(1, 7):
        scene = generate_sim_scene(6, 3, seed)
        rel = get_relations(scene)
        for method in ("standard", "heuristic"):
            plan = plan_groups(scene, rel, method, seed=seed)
            yield scene, plan, task_plan(scene, plan)


def _run(scene, plan, tp, durations, fail_at=None):
    """A synthetic run; ``fail_at``: that action fails after 999 s and the rest do not execute."""
    actions = tuple(ActionRecord(k, a.kind, a.group, a.objects, a.target, a.planned_s,
                                 999.0 if k == fail_at else (0.0 if fail_at is not None and k > fail_at else d),
                                 fail_at is None or k < fail_at, executed=fail_at is None or k <= fail_at)
                    for k, (a, d) in enumerate(zip(tp.actions, durations, strict=True)))
    failures = () if fail_at is None else (Failure(fail_at, actions[fail_at].kind, "", "pick", "synthetic"),)
    return Run(scene, ExecutionReport(scene.name, plan.method, 0, plan.groups, actions, failures=failures))


def test_rich_form_recovers_per_action_constants():
    runs = []
    for scene, plan, tp in _plans():
        durations = [float(action_features(scene, plan.groups, a.kind, a.group, a.objects, a.target)
                           @ np.array(TRUE_RICH[a.kind])) for a in tp.actions]
        runs.append(_run(scene, plan, tp, durations))
        runs.append(_run(scene, plan, tp, durations, fail_at=len(tp.actions) // 2))  # its good actions count
    assert sum(r.complete for r in runs) == 12
    fitted = fit_rich(runs)
    for kind, coef in TRUE_RICH.items():
        assert fitted[kind] == pytest.approx(coef, abs=1e-6), kind
    model, rows = calibrate(runs, k=4)
    assert model.fit["heldout"]["all"]["rich_fit"]["mape_pct"] < 1e-6
    assert model.fit["heldout"]["all"]["paper_default"]["mape_pct"] > 10  # the scene constants are far off
    assert len(rows) == 12  # complete held-out runs only


def test_paper_form_recovers_c1_v1_and_time_per_drive():
    runs = []
    for scene, plan, tp in _plans():
        total = TRUE_PAPER.predict(scene, plan.groups)
        durations = [a.planned_s for a in task_plan(TRUE_SCENE(scene), plan).actions]  # the paper form, per action
        assert sum(durations) == pytest.approx(total)
        runs.append(_run(scene, plan, tp, durations))
        runs.append(_run(scene, plan, tp, durations, fail_at=1))  # its first stack is not used
    fitted = fit_paper(runs)
    assert (fitted.C1, fitted.inv_v1, fitted.drive_s) == pytest.approx((2.5, 2.5, 9.0), abs=1e-6)
    assert fitted.v1 == pytest.approx(0.4) and fitted.v2(7.0) == pytest.approx(7.0 / 9.0)


def test_model_file_round_trips_and_replaces_scene_constants(tmp_path):
    model = CalibratedModel(TRUE_PAPER, {k: tuple(v) for k, v in TRUE_RICH.items()}, {"runs": 3})
    path = save_model(model, tmp_path / "m.json")
    back = load_model(path)
    assert back.paper == model.paper and back.rich == model.rich
    scene = generate_sim_scene(6, 3, 1)
    applied = back.apply_to_scene(scene)
    assert (applied.params.C1, applied.params.v1, applied.params.L1) == pytest.approx((2.5, 0.4, scene.params.L1))
    assert applied.params.L1 / applied.params.v2 == pytest.approx(9.0)
    (tmp_path / "bad.json").write_text('{"format": "other"}')
    with pytest.raises(TampInputError, match="tamp-time-model/1"):
        load_model(tmp_path / "bad.json")


@pytest.mark.parametrize("edit, needle", [
    (lambda d: d["paper"].update(C1=float("nan")), "paper.C1: expected a finite number"),
    (lambda d: d["paper"].update(drive_s=float("inf")), "paper.drive_s: expected a finite number"),
    (lambda d: d["paper"].update(inv_v1=-0.5), "paper.inv_v1: must be >= 0"),
    (lambda d: d["rich"]["stack"]["coef"].__setitem__(0, -1.0), "rich.stack.coef[0]: must be >= 0"),
    (lambda d: d["rich"]["place"]["coef"].__setitem__(0, "1"), "rich.place.coef[0]: expected a number"),
    (lambda d: d.update(rich=[]), "not a tamp-time-model/1 file"),
])
def test_a_hand_edited_model_with_a_number_no_fit_gives_is_refused(tmp_path, edit, needle):
    import json

    d = CalibratedModel(TRUE_PAPER, {k: tuple(v) for k, v in TRUE_RICH.items()}).to_dict()
    edit(d)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(d))  # NaN / Infinity as Python's json writes them (and reads them back)
    with pytest.raises(TampInputError, match=needle.replace("[", r"\[").replace("]", r"\]")) as info:
        load_model(path)
    assert str(path) in str(info.value) and "tamp calibrate" in str(info.value)


def test_task_plan_with_time_model_uses_the_rich_form():
    model = CalibratedModel(TRUE_PAPER, {k: tuple(v) for k, v in TRUE_RICH.items()})
    scene, plan, tp = next(_plans())
    out = model.replan_task(scene, tp, plan.groups)
    assert out.time_form == "calibrated"
    assert [a.planned_s for a in out.actions] == pytest.approx(model.predict_actions(scene, plan.groups, tp.actions))
    assert set(RICH_TERMS) >= {a.kind for a in out.actions}


def test_folds_cover_every_run_once():
    parts = folds(11, 4)
    assert sorted(np.concatenate(parts).tolist()) == list(range(11)) and len(parts) == 4
    assert len(folds(3, 5)) == 3


def test_runs_with_remedies_are_fitted_without_them_and_predict_no_time_for_them():
    """A run the task layer re-planned (a put_back remedy and different delivered groups) neither
    crashes the fit nor enters it: its actions' group indices no longer match a plan; a remedy is
    predicted 0 s (no plan foresees it)."""
    from dataclasses import replace

    from tamp.execution.report import Replan

    runs = []
    for scene, plan, tp in _plans():
        durations = [float(action_features(scene, plan.groups, a.kind, a.group, a.objects, a.target)
                           @ np.array(TRUE_RICH[a.kind])) for a in tp.actions]
        runs.append(_run(scene, plan, tp, durations))
    scene = runs[0].scene
    good = runs[0].report
    remedy = ActionRecord(len(good.actions), "put_back", -1, (scene.ids[0],), "table", 0.0, 50.0, True)
    odd = replace(good, actions=(*good.actions, remedy), replans=(Replan(0, "transport", (scene.ids[0],), "no slot",
                                                                          "regrasp", "put back", 50.0),))
    fitted = fit_rich([*runs, Run(scene, odd)])
    for kind, coef in TRUE_RICH.items():
        assert fitted[kind] == pytest.approx(coef, abs=1e-6), kind
    model, rows = calibrate([*runs, Run(scene, odd)], k=4)
    assert len(rows) == len(runs)  # the re-planned run is not scored
    assert model.predict_action(scene, good.groups, remedy) == 0.0


def test_features_price_reach_to_the_stack_and_the_return_to_the_next_first_pick():
    scene = generate_sim_scene(6, 3, 2)
    pos, idx = scene.positions(), scene.index_of()
    ids = [o.id for o in scene.objects]
    groups = [ids[:3], ids[3:5], ids[5:]]
    dist = lambda a, b: float(np.linalg.norm(np.asarray(a) - np.asarray(b)))  # noqa: E731
    # the second op of a stack moves its object to where the stack stands (the bottom), not to
    # where the object below it stood before it was moved
    second = action_features(scene, groups, "stack", 0, (groups[0][2],), groups[0][1])
    assert second[1] == pytest.approx(dist(pos[idx[groups[0][2]]], pos[idx[groups[0][0]]]))
    assert second[2] == 0.0
    first = action_features(scene, groups, "stack", 0, (groups[0][1],), groups[0][0])
    assert first[2] == pytest.approx(dist(pos[idx[groups[0][1]]], scene.layout["robot_start"][:2]))
    # a later stack's first pick is reached by the drive back: no walk of its own
    assert action_features(scene, groups, "stack", 1, (groups[1][1],), groups[1][0])[2] == 0.0
    assert action_features(scene, groups, "grasp_stack", 2, (groups[2][0],), groups[2][0])[2] == 0.0
    slot = scene.layout["slots"][groups[0][0]]
    back = action_features(scene, groups, "return", 0, (), "table")
    assert back[1] == pytest.approx(dist(pos[idx[groups[1][1]]], slot))   # to the next stack's first pick
    last = action_features(scene, groups, "return", 1, (), "table")
    assert last[1] == pytest.approx(dist(pos[idx[groups[2][0]]], scene.layout["slots"][groups[1][0]]))
