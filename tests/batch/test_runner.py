"""Batch runs: equal results for any worker count and backend, failures and timeouts recorded."""

import pytest

from tamp.batch.ray_backend import ray_available
from tamp.batch.runner import cap_workers, results_by_id, run_batch
from tamp.batch.tasks import BatchTask, RunSettings, make_tasks, task_seed
from tamp.errors import TampInputError

METHODS = ("standard", "heuristic")


@pytest.fixture(scope="module")
def one_worker(tiny_scenes, tmp_path_factory):
    out = tmp_path_factory.mktemp("w1")
    tasks = make_tasks(tiny_scenes[:1], METHODS, RunSettings())
    outcome = run_batch(tasks, out, workers=1, progress=False)
    return tasks, results_by_id(out), outcome


def test_one_worker_runs_every_task(one_worker):
    tasks, results, outcome = one_worker
    assert sorted(results) == sorted(t.id for t in tasks)
    assert outcome.ran == 2 and outcome.skipped == 0 and outcome.workers == 1
    for r in results.values():
        assert r.report is not None and r.report["method"] == r.method and r.report["seed"] == r.seed
        assert r.status == ("ok" if r.report["success"] else "failed")


def test_two_workers_give_identical_results(one_worker, tiny_scenes, tmp_path):
    tasks, base, _ = one_worker
    outcome = run_batch(tasks, tmp_path, workers=2, progress=False)
    assert outcome.workers == min(2, cap_workers(None, 2))
    other = results_by_id(tmp_path)
    assert sorted(other) == sorted(base)
    for tid, r in base.items():
        assert other[tid].deterministic_dict() == r.deterministic_dict()


@pytest.mark.skipif(not ray_available(), reason="ray is not installed (pip install -e '.[ray]')")
def test_ray_local_cluster_gives_identical_results_and_cancels_a_timed_out_task(one_worker, tiny_scenes, tmp_path):
    tasks, base, _ = one_worker
    slow = BatchTask("slow", tiny_scenes[1][0], tiny_scenes[1][1], "standard", 1, tasks[0].settings, timeout_s=0.5)
    outcome = run_batch([*tasks, slow], tmp_path, backend="ray", workers=2, progress=False)
    assert outcome.ran == 3 and outcome.failed == sum(r.status != "ok" for r in base.values()) + 1
    other = results_by_id(tmp_path)
    for tid, r in base.items():
        assert other[tid].deterministic_dict() == r.deterministic_dict()
    assert other[slow.id].status == "timeout" and "cancelled" in other[slow.id].reason


def test_a_raising_and_a_timed_out_task_are_recorded_and_the_rest_finish(tiny_scenes, tmp_path):
    from tamp.generator import generate_scene
    from tamp.scene import scene_to_dict

    settings = RunSettings(timeout_s=600.0)
    good = make_tasks(tiny_scenes[:1], ["standard"], settings)[0]
    abstract = scene_to_dict(generate_scene(3, 2, 1))  # no sim layout: execute_scene raises
    raising = BatchTask("abstract", "abstract.json", abstract, "standard", task_seed("abstract", "standard"), settings)
    slow = BatchTask("slow", tiny_scenes[1][0], tiny_scenes[1][1], "standard", 1, settings, timeout_s=0.5)
    outcome = run_batch([raising, slow, good], tmp_path, workers=2, progress=False)
    results = results_by_id(tmp_path)
    assert outcome.ran == 3 and outcome.failed == 2
    assert results[raising.id].status == "error" and "simulator layout" in results[raising.id].reason
    assert results[slow.id].status == "timeout" and "0.5 s" in results[slow.id].reason
    assert results[good.id].report is not None and results[good.id].status in ("ok", "failed")


def test_a_used_folder_needs_resume_and_the_same_settings(tmp_path):
    import json

    from tamp.batch.runner import check_manifest

    (tmp_path / "tasks").mkdir()
    (tmp_path / "tasks" / "x.json").write_text("{}")
    with pytest.raises(TampInputError, match="--resume"):
        check_manifest(tmp_path, RunSettings(), resume=False)

    (tmp_path / "batch.json").write_text(json.dumps({"settings": RunSettings().to_dict()}))
    check_manifest(tmp_path, RunSettings(), resume=True)
    with pytest.raises(TampInputError, match=r"started with --time-limit 1.0 \(now 2.0\); use the same options"):
        check_manifest(tmp_path, RunSettings(time_limit=2.0), resume=True)
    (tmp_path / "batch.json").write_text(json.dumps({"settings": RunSettings(timeout_s=300.0).to_dict()}))
    with pytest.raises(TampInputError, match=r"started with --timeout 300.0 \(now none\)"):
        check_manifest(tmp_path, RunSettings(), resume=True)
    (tmp_path / "batch.json").write_text(json.dumps({"settings": RunSettings(time_model={"paper": 1}).to_dict()}))
    with pytest.raises(TampInputError, match=r"--time-model a fitted model \(now another fitted model\)"):
        check_manifest(tmp_path, RunSettings(time_model={"paper": 2}), resume=True)


def test_a_resume_whose_scene_file_changed_under_a_finished_task_is_refused(one_worker, tmp_path):
    import copy
    import json
    import shutil

    from tamp.batch.tasks import MANIFEST_FORMAT, save_result

    tasks, base, _ = one_worker
    out = tmp_path / "b"
    for r in base.values():  # the finished batch, copied
        save_result(out, r)
    (out / "batch.json").write_text(json.dumps({"format": MANIFEST_FORMAT, "settings": RunSettings().to_dict()}))
    same = run_batch(tasks[:1], out, workers=1, resume=True, progress=False)  # one method of the two
    assert same.ran == 0 and same.skipped == 1  # the same scene: nothing to redo
    listed = json.loads((out / "batch.json").read_text())["tasks"]
    assert sorted(listed) == sorted(t.id for t in tasks)  # the batch still lists the task it did not name
    changed = copy.deepcopy(tasks[0].scene)
    changed["objects"][0]["position"][0] += 0.01
    moved = [BatchTask(t.key, t.scene_path, changed, t.method, t.seed, t.settings) for t in tasks]
    manifest = (out / "batch.json").read_text()
    with pytest.raises(TampInputError, match=r"is not the scene task .* ran \(the file changed since\)"):
        run_batch(moved, out, workers=1, resume=True, progress=False)
    assert (out / "batch.json").read_text() == manifest  # refused before anything was written
    shutil.rmtree(out)


def test_workers_are_capped_by_tasks_and_cores():
    import os

    assert cap_workers(1000, 2) == min(2, os.cpu_count() or 1)
    assert cap_workers(1000, 10**6) == (os.cpu_count() or 1)
    assert cap_workers(3, 0) == 1


def test_task_seed_depends_on_scene_and_method_only():
    assert task_seed("a", "hrl") == task_seed("a", "hrl")
    assert len({task_seed("a", "hrl"), task_seed("b", "hrl"), task_seed("a", "exact"), task_seed("a", "hrl", 1)}) == 4
    assert all(0 <= task_seed(f"s{k}", "m") < 2**31 - 2 for k in range(50))


def test_a_time_model_prices_the_report_and_leaves_an_unchanged_plan_executing_the_same(one_worker, tmp_path):
    from tamp.calibration.model import CalibratedModel, PaperConstants
    from tamp.execution.report import ExecutionReport
    from tamp.scene import scene_from_dict

    tasks, base, _ = one_worker
    rich = {"stack": (4.0, 6.0, 1.5), "grasp_stack": (3.0, 0.5, 0.9), "transport": (5.0, 1.0, 0.3),
            "place": (2.5, 0.4), "return": (3.0, 1.0)}
    model = CalibratedModel(PaperConstants(2.0, 3.0, 9.0), rich)
    settings = RunSettings(time_model=model.to_dict())
    task = make_tasks([(tasks[0].scene_path, tasks[0].scene)], ["standard"], settings)[0]
    run_batch([task], tmp_path, workers=1, progress=False)
    got = ExecutionReport.from_dict(results_by_id(tmp_path)[task.id].report)
    ref = ExecutionReport.from_dict(base[task.id].report)
    scene = model.apply_to_scene(scene_from_dict(task.scene))
    assert [a.planned_s for a in got.actions] == pytest.approx(model.predict_actions(scene, got.groups, got.actions))
    assert got.groups == ref.groups  # standard does not optimise the time model
    assert [a.executed_s for a in got.actions] == [a.executed_s for a in ref.actions]
    assert got.time_model == "calibrated" and ref.time_model == "paper"  # the report says what priced planned_s
