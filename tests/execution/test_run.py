"""End-to-end executor: a 4-object scene (a 3-high stack on a tray and a towel) runs in PyBullet,
every object ends in its slot, the report's planned total is the TaskPlan's, executed durations
match the exported trajectories, and the report round-trips through JSON."""

import json

import numpy as np
import pytest

from tamp.execution.report import ExecutionReport, load_report, step_starts
from tamp.execution.runner import RunOptions, execute_scene, plan_scene
from tamp.motion.trajectory_file import check_trajectory_file

from .conftest import STACK_SCENE, sim_scene


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    scene = sim_scene(STACK_SCENE)
    report = execute_scene(scene, RunOptions(export_dir=str(out / "export"), progress=False))
    return scene, report, out / "export"


def test_full_run_succeeds_with_every_object_in_its_slot(run):
    scene, report, _ = run
    assert report.success, [f.message() for f in report.failures]
    assert any(len(g) == 3 for g in report.groups)
    assert all(a.executed and a.success for a in report.actions)
    in_slot = {c.object_id for c in report.final_checks if c.kind == "in_slot" and c.ok}
    assert in_slot == set(scene.ids)
    intact = [c for a in report.actions for c in a.checks if c.kind == "stack_intact"]
    assert intact and all(c.ok for c in intact)  # after the lift and after transport
    rests = [c for a in report.actions for c in a.checks if c.kind == "rest"]
    assert len(rests) >= 2 + 3 + 1 and all(c.ok for c in rests)  # two stack places, the stack, the towel
    # arm motions with riders on board are timed within the stack's friction limit, the others not
    # (the hand backing away after a release runs in physics too, with nothing held)
    rider_arm = [s for a in report.actions if a.kind in ("grasp_stack", "place") and len(a.objects) > 1
                 for s in a.steps if s.mode == "physics" and s.kind in ("retreat", "transfer", "approach")
                 and not s.label.startswith("retreat from")]
    released = [s for a in report.actions for s in a.steps if s.label.startswith("retreat from")]
    assert released and all(s.mode == "physics" and "riders' demand" not in s.fallback for s in released)
    assert rider_arm and all("riders' demand" in s.fallback for s in rider_arm)
    assert not any("riders' demand" in s.fallback for a in report.actions if a.kind == "stack" for s in a.steps)


def test_no_arm_motion_goes_home_and_straight_back_out(run):
    """A place on the table leaves the arm where it retreated; it is tucked only before a drive
    (or after a place in the cabinet, before the drive back), and a stack whose object and support
    one standing pose reaches is built without driving between its pick and its place."""
    _, report, _ = run
    steps = [s for a in report.actions for s in a.steps]
    motions = [s for s in steps if s.kind in ("base", "transit", "transfer", "approach", "retreat", "place")]
    homes = [k for k, s in enumerate(motions) if s.label.startswith(("home after", "tuck"))]
    assert homes
    for k in homes:
        nxt = motions[k + 1] if k + 1 < len(motions) else None  # (a drive may set off with the tuck)
        assert nxt is None or nxt.kind == "base", (motions[k].label, nxt.label)
    stacks = [a for a in report.actions if a.kind == "stack"]
    assert not any(s.label.startswith("home after") for a in stacks for s in a.steps)
    for a in stacks:  # each stack is built from one standing pose: no drive between grasp and place
        grasp = next(k for k, s in enumerate(a.steps) if s.kind == "gripper" and s.label.startswith("grasp "))
        assert not any(s.kind == "base" for s in a.steps[grasp:]), [s.label for s in a.steps]


def test_planned_total_equals_the_task_plan(run):
    scene, report, _ = run
    _, tp = plan_scene(scene, "heuristic", 0)
    assert report.planned_total_s == pytest.approx(tp.planned_total_s, abs=1e-9)
    assert [a.kind for a in report.actions] == [a.kind for a in tp.actions]
    assert [a.planned_s for a in report.actions] == [a.planned_s for a in tp.actions]


def test_executed_durations_are_positive_and_match_the_exports(run):
    _, report, export = run
    manifest = json.loads((export / "manifest.json").read_text())
    events = manifest["events"]
    for a in report.actions:
        assert a.executed_s > 0
        assert a.executed_s == pytest.approx(step_starts(a.steps)[1], abs=1e-9)  # overlaps counted once
        for s in a.steps:
            if s.export_index is None:
                assert s.kind == "settle"
                continue
            ev = events[s.export_index]
            if s.kind == "gripper":  # a grasp, a release or the opening before a grasp: its manifest entry
                assert ev["type"] == "gripper" and ev["label"] == s.label
                continue
            assert ev["duration"] == pytest.approx(s.duration_s, abs=1e-12)
            assert ev["timing"] == s.timing
            assert ev.get("offset_s") == s.offset_s  # an arm motion during a drive is exported as one
            if s.offset_s is not None:  # alongside a motion of the other group, listed before it
                assert events[ev["concurrent_with"]]["type"] != ev["type"] and ev["concurrent_with"] < s.export_index
    alongside = [s for a in report.actions for s in a.steps if s.offset_s is not None]
    assert alongside  # arm motions ran during drives, and the actions took less than their steps' sum
    assert report.executed_total_s < sum(s.duration_s for a in report.actions for s in a.steps) - 1.0
    arm = [e for e in events if e["type"] == "arm_trajectory"]
    assert arm and all(e["timing"] in ("blended", "stop_at_waypoints") for e in arm)
    for e in arm:  # every exported arm trajectory reads back with its duration and passes the validator
        traj, violation = check_trajectory_file(export / e["csv"])
        assert violation is None, (e["csv"], violation)
        assert traj.duration == pytest.approx(e["duration"], abs=1e-9)
    motions = sum(s.duration_s for a in report.actions for s in a.steps if s.export_index is not None
                  and s.kind != "gripper")
    exported = sum(e["duration"] for e in events if "duration" in e)
    assert motions == pytest.approx(exported, abs=1e-6)
    assert report.ratio == pytest.approx(report.executed_total_s / report.planned_total_s)


def test_the_exported_run_passes_the_whole_program_check(run):
    """tamp check-trajectory --run: joins, order, gripper events and limits of the executor's own export."""
    from tamp.motion.run_check import check_run

    _, _, export = run
    summary = check_run(export)
    assert summary.ok, summary.line()
    assert summary.arm_motions > 0 and summary.base_motions > 0 and summary.gripper_events > 0


@pytest.fixture(scope="module")
def slippery_run(tmp_path_factory):
    """The same scene with its stack at friction 0.3 (a carry limit of 0.66 m/s^2, below the base's
    own 1 m/s^2, so every carrying drive is slowed), executed with an export."""
    from dataclasses import replace

    import scenes.objects_geometry as geometry

    out = tmp_path_factory.mktemp("slippery")
    with pytest.MonkeyPatch.context() as mp:  # the bodies' friction, in physics and in their specs
        slippery = {cat: replace(geometry.CATALOGUE[cat], friction=0.3) for cat in STACK_SCENE[:3]}
        mp.setattr(geometry, "CATALOGUE", {**geometry.CATALOGUE, **slippery})
        scene = sim_scene(STACK_SCENE)
        report = execute_scene(scene, RunOptions(export_dir=str(out / "export"), progress=False))
    return scene, report, out / "export"


def test_motions_carrying_riders_record_the_slowed_limits_they_were_timed_within(slippery_run):
    """The carry of the 3-high stack is timed within its friction limit: its export header records
    those slowed base limits (not the robot's), and tamp export re-times from them."""
    from robots.config import base_limits
    from tamp.motion.retime import retime, timed_within
    from tamp.motion.trajectory_file import read_trajectory_file

    _, report, export = slippery_run
    assert report.success, report.failures
    events = json.loads((export / "manifest.json").read_text())["events"]
    carry = next(s for a in report.actions if a.kind == "transport" and len(a.objects) == 3
                 for s in a.steps if s.kind == "base")
    traj = read_trajectory_file(export / events[carry.export_index]["json"])
    robot = base_limits()
    recorded = timed_within(traj, robot)
    assert recorded is not robot and np.any(recorded.acceleration < robot.acceleration)
    again, used = retime(traj, events[carry.export_index]["timing"], robot, 1.0, 1.0)
    assert again.duration >= traj.duration - 0.01 and np.all(used.acceleration <= recorded.acceleration + 1e-12)


def test_report_round_trips_through_json(run, tmp_path):
    from tamp.execution.report import save_report

    _, report, _ = run
    again = ExecutionReport.from_dict(json.loads(json.dumps(report.to_dict())))
    assert again.to_dict() == report.to_dict()
    path = save_report(report, tmp_path / "r.json")
    assert load_report(path).deterministic_dict() == report.deterministic_dict()
    assert np.isfinite(report.to_dict()["totals"]["ratio"])


def test_the_drive_back_starts_the_next_pick(run):
    """A return followed by a pick drives straight to that pick's standing pose, the arm on its
    way to the pre-grasp during the drive; the pick's own action then starts at its approach."""
    _, report, _ = run
    acts = report.actions
    pairs = [(a, b) for a, b in zip(acts, acts[1:], strict=False)
             if a.kind == "return" and b.kind in ("stack", "grasp_stack")]
    assert pairs
    for ret, nxt in pairs:
        oid = nxt.objects[0]
        kinds = {s.kind for s in ret.steps}
        transit = [s for s in ret.steps if s.label.startswith(f"pre-grasp {oid}")]
        assert "base" in kinds and len(transit) == 1 and transit[0].offset_s is not None, [s.label for s in ret.steps]
        first = next(s for s in nxt.steps if s.export_index is not None)
        assert (first.kind, first.label) == ("approach", f"approach {oid}")


def test_an_export_into_an_earlier_export_replaces_it_whole_and_other_folders_are_refused(run, tmp_path, cli):
    import shutil

    from scenes.layout_sim import scene_from_categories
    from tamp.motion.run_check import check_run
    from tamp.scene import save_scene

    _, _, export = run
    out = tmp_path / "export"
    shutil.copytree(export, out)  # the 4-object run's export, then a 1-object run into the same folder
    (out / "notes.txt").write_text("left by hand")
    scene = save_scene(scene_from_categories(["towel"], 0, "one_towel"), tmp_path / "one.json")
    assert cli(["run", str(scene), "--export", str(out), "--quiet"])[0] == 0
    listed = {e.get("csv") for e in json.loads((out / "manifest.json").read_text())["events"]} - {None}
    assert {p.name for p in out.glob("*.csv")} == listed  # no file of the earlier run is left
    assert not (out / "notes.txt").exists() and check_run(out).problem is None
    assert not list(tmp_path.glob(".export.partial-*"))
    other = tmp_path / "mine"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    (other / "manifest.json").write_text('{"format": "someone-elses/1"}')  # a manifest, but not an export's
    code, _, err = cli(["run", str(scene), "--export", str(other), "--quiet"])
    assert code == 2 and "is not an export folder" in err and err.count("\n") == 1
    assert sorted(p.name for p in other.iterdir()) == ["keep.txt", "manifest.json"]


def test_an_export_folder_that_cannot_be_moved_is_replaced_in_place(run, tmp_path, cli, monkeypatch):
    """A mount point (or a folder whose parent is read-only) cannot be renamed: its contents are replaced."""
    import os
    import shutil

    from scenes.layout_sim import scene_from_categories
    from tamp.motion.run_check import check_run
    from tamp.scene import save_scene

    _, _, export = run
    out = tmp_path / "mounted"
    shutil.copytree(export, out)
    real = os.replace

    def no_move(src, dst):
        if os.path.abspath(src) == str(out.resolve()):
            raise OSError(16, "Device or resource busy")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", no_move)
    scene = save_scene(scene_from_categories(["towel"], 0, "one_towel"), tmp_path / "one.json")
    assert cli(["run", str(scene), "--export", str(out), "--quiet"])[0] == 0
    listed = {e.get("csv") for e in json.loads((out / "manifest.json").read_text())["events"]} - {None}
    assert {p.name for p in out.glob("*.csv")} == listed and check_run(out).problem is None
