"""`tamp check-trajectory --run DIR`: an exported run is one continuous program; gaps, reordered
motions, missing gripper events, mismatched files and bad gripper commands are named."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import tamp.cli
from tamp.motion.run_check import JOIN_TOLERANCE, check_run
from tamp.motion.trajectory_file import check_trajectory_file


def cli(capsys, *argv):
    code = tamp.cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def relist(src: Path, dst: Path, events: list[dict]) -> Path:
    """Write ``events`` as a new run in ``dst``: renumbered 0.., files copied under their new index."""
    dst.mkdir()
    manifest = json.loads((src / "manifest.json").read_text())
    out = []
    for k, e in enumerate(events):
        e = dict(e, index=k)
        for key in ("csv", "json"):
            if key in e:
                name = f"{k:03d}_{e[key].split('_', 1)[1]}"
                shutil.copy(src / e[key], dst / name)
                e[key] = name
        out.append(e)
    manifest["events"] = out
    (dst / "manifest.json").write_text(json.dumps(manifest))
    return dst


def events_of(run: Path) -> list[dict]:
    return json.loads((run / "manifest.json").read_text())["events"]


def shift_motion(run: Path, entry: dict, joint: int, delta: float) -> None:
    """Move a whole motion (both files) by ``delta`` on one joint: each file still passes alone."""
    csv = run / entry["csv"]
    lines = csv.read_text().splitlines()
    rows = []
    for line in lines[1:]:
        f = line.split(",")
        f[1 + joint] = repr(float(f[1 + joint]) + delta)
        rows.append(",".join(f))
    csv.write_text("\n".join([lines[0], *rows]) + "\n")
    js = run / entry["json"]
    data = json.loads(js.read_text())
    for pt in data["points"]:
        pt["positions"][joint] += delta
    js.write_text(json.dumps(data))


def test_every_file_of_an_exported_run_passes_the_checker(exported_run, capsys):
    files = sorted(exported_run.glob("*.csv")) + sorted(exported_run.glob("*.json"))
    files = [f for f in files if f.name != "manifest.json"]
    assert len(files) >= 20
    for f in files:  # base drives timed at the jerk limit, at ~6 m, included (issue 13 item 1)
        _, violation = check_trajectory_file(f)
        assert violation is None, (f.name, violation.message(0.001))
    code, out, err = cli(capsys, "check-trajectory", *map(str, files))
    assert code == 0 and not err and out.count(": ok,") == len(files)


def test_the_exported_run_passes_as_one_program(exported_run, capsys):
    summary = check_run(exported_run)
    assert summary.ok, summary.problem
    events = events_of(exported_run)
    assert summary.arm_motions == sum(e["type"] == "arm_trajectory" for e in events) > 0
    assert summary.base_motions == sum(e["type"] == "base_trajectory" for e in events) > 0
    assert summary.gripper_events == sum(e["type"] == "gripper" for e in events) > 0
    code, out, err = cli(capsys, "check-trajectory", "--run", str(exported_run))
    assert code == 0 and not err and out.startswith(f"{exported_run}: ok,")
    code, out, _ = cli(capsys, "check-trajectory", "--json", "--run", str(exported_run))
    assert code == 0 and json.loads(out)["ok"] is True


def _problem(capsys, run: Path) -> str:
    code, out, err = cli(capsys, "check-trajectory", "--run", str(run))
    assert code == 2 and not out and err.count("\n") == 1 and err.startswith("error: ")
    return err


def test_a_gap_between_motions_is_named(exported_run, tmp_path, capsys):
    run = relist(exported_run, tmp_path / "gap", events_of(exported_run))
    arm = [e for e in events_of(run) if e["type"] == "arm_trajectory"]
    shift_motion(run, arm[3], 0, 50 * JOIN_TOLERANCE)  # still within limits alone, 1 mrad from its neighbours
    assert check_trajectory_file(run / arm[3]["csv"])[1] is None
    err = _problem(capsys, run)
    assert f"event {arm[3]['index']} " in err and "panda_joint1" in err and "joins must be within" in err


def test_a_reordered_motion_is_named(exported_run, tmp_path, capsys):
    events = events_of(exported_run)
    k = next(i for i, e in enumerate(events) if e["type"] == "arm_trajectory" and i > 0
             and events[i + 1]["type"] == "arm_trajectory")
    swapped = events[:k] + [events[k + 1], events[k]] + events[k + 2:]
    run = relist(exported_run, tmp_path / "swap", swapped)  # renumbered and renamed: only the joins tell
    err = _problem(capsys, run)
    assert f"event {k} " in err and "joins must be within" in err
    # swapped entries that keep their indices, or files that keep their old names, are named too
    (tmp_path / "raw").mkdir()
    for f in exported_run.iterdir():
        shutil.copy(f, tmp_path / "raw" / f.name)
    manifest = json.loads((exported_run / "manifest.json").read_text())
    manifest["events"] = swapped
    (tmp_path / "raw" / "manifest.json").write_text(json.dumps(manifest))
    assert f"event at position {k} has index {k + 1}" in _problem(capsys, tmp_path / "raw")
    manifest["events"] = [dict(e, index=i) for i, e in enumerate(swapped)]
    (tmp_path / "raw" / "manifest.json").write_text(json.dumps(manifest))
    assert f"belongs to event {k + 1}" in _problem(capsys, tmp_path / "raw")


@pytest.mark.parametrize("which", ["grasp", "move"])
def test_a_missing_gripper_event_is_named(exported_run, tmp_path, capsys, which):
    events = events_of(exported_run)
    drop = next(i for i, e in enumerate(events) if e["type"] == "gripper" and e["action"] == which
                and not e["label"].startswith("open for"))  # a grasp, or the release after it
    run = relist(exported_run, tmp_path / which, events[:drop] + events[drop + 1:])
    err = _problem(capsys, run)
    assert f"event {drop} (retreat" in err and "no gripper event between" in err


def test_holding_rules_name_a_missing_release_and_a_missing_grasp(exported_run, tmp_path, capsys):
    events = events_of(exported_run)
    grasp = next(i for i, e in enumerate(events) if e.get("action") == "grasp")
    release = next(i for i in range(grasp, len(events)) if events[i].get("action") == "move")
    regrasp = [dict(e, action="grasp", force=40.0) if i == release else e for i, e in enumerate(events)]
    err = _problem(capsys, relist(exported_run, tmp_path / "two", regrasp))
    assert f"event {release} (gripper grasp" in err and f"still holds the object grasped at event {grasp}" in err
    opened = [{k: v for k, v in dict(e, action="move").items() if k not in ("force", "epsilon")}
              if i == grasp else e for i, e in enumerate(events)]
    err = _problem(capsys, relist(exported_run, tmp_path / "open", opened))
    first_transfer = next(i for i in range(grasp, len(events)) if events[i].get("kind") == "transfer")
    assert f"event {first_transfer} (transfer" in err and "with nothing grasped: a grasp event is missing" in err


def test_a_grasp_wider_than_the_hand_is_open_is_named(exported_run, tmp_path, capsys):
    """The opening before a grasp is an event of its own: without it the hand would close outwards
    from the last release's width onto an object wider than that."""
    events = events_of(exported_run)
    opens = [i for i, e in enumerate(events) if e["type"] == "gripper" and e["label"].startswith("open for")]
    late = next(i for i in opens if any(e.get("label", "").startswith("release") for e in events[:i]))
    grasp = next(i for i in range(late, len(events)) if events[i].get("action") == "grasp")
    narrow = next(e["width"] for e in reversed(events[:late]) if e.get("action") == "move")  # the release
    assert events[grasp]["width"] > narrow + 0.005  # this export's grasp needs the opening
    kept = [dict(e, width=narrow) if i == late else e for i, e in enumerate(events)]  # the hand stays as released
    err = _problem(capsys, relist(exported_run, tmp_path / "no_open", kept))
    assert f"event {grasp} (gripper grasp" in err and f"open {narrow:g} m since event {late}" in err
    assert "a move that opens it is missing" in err
    assert check_run(exported_run).problem is None


def test_gripper_commands_outside_the_hand_are_named(exported_run, tmp_path, capsys):
    events = events_of(exported_run)
    k = next(i for i, e in enumerate(events) if e["type"] == "gripper")
    run = relist(exported_run, tmp_path / "wide", [dict(e, width=0.2) if i == k else e for i, e in enumerate(events)])
    assert f"event {k} (gripper" in (err := _problem(capsys, run)) and "0.2 m is outside" in err


def test_csv_and_json_that_disagree_are_named(exported_run, tmp_path, capsys):
    run = relist(exported_run, tmp_path / "differ", events_of(exported_run))
    entry = next(e for e in events_of(run) if e["type"] == "base_trajectory")
    data = json.loads((run / entry["json"]).read_text())
    data["points"][500]["velocities"][0] += 1e-4  # under the consistency check alone
    (run / entry["json"]).write_text(json.dumps(data))
    err = _problem(capsys, run)
    assert f"event {entry['index']} " in err and "differ in velocities at sample 500" in err


def test_concurrent_motions_only_where_the_file_says_so(exported_run, tmp_path):
    events = events_of(exported_run)
    b = next(i for i, e in enumerate(events) if e["type"] == "base_trajectory" and i > 0
             and events[i - 1]["type"] == "arm_trajectory" and any(x["type"] == "gripper" for x in events[:i]))
    ok = relist(exported_run, tmp_path / "ok", [dict(e, concurrent_with=b - 1) if i == b else e
                                                 for i, e in enumerate(events)])
    assert check_run(ok).ok
    grip = max(i for i in range(b) if events[i]["type"] == "gripper")
    bad = relist(exported_run, tmp_path / "bad", [dict(e, concurrent_with=grip - 1) if i == b else e
                                                   for i, e in enumerate(events)])
    problem = check_run(bad).problem
    assert problem is not None and problem.event == b and "concurrent_with" in problem.message


def test_a_base_file_listed_as_an_arm_motion_is_named(exported_run, tmp_path):
    events = events_of(exported_run)
    b = next(i for i, e in enumerate(events) if e["type"] == "base_trajectory")
    run = relist(exported_run, tmp_path / "kind", [dict(e, type="arm_trajectory", kind="transit") if i == b else e
                                                    for i, e in enumerate(events)])
    problem = check_run(run).problem
    assert problem is not None and problem.event == b and "3 joints" in problem.message


def _first_motion(manifest: dict) -> dict:
    return next(e for e in manifest["events"] if e["type"] != "gripper")


@pytest.mark.parametrize("mutate, message", [
    (lambda m: m.update(format="other/1"), "format 'other/1'"),
    (lambda m: m.update(events={}), "'events' must be a list"),
    (lambda m: _first_motion(m).update(type="teleport"), "type 'teleport'"),
    (lambda m: _first_motion(m).update(csv="../x.csv"), "inside the run folder"),
    (lambda m: _first_motion(m).update(index="0"), "'index' must be a whole number"),
])
def test_malformed_manifests_are_one_error_line(exported_run, tmp_path, capsys, mutate, message):
    run = relist(exported_run, tmp_path / "bad", events_of(exported_run))
    manifest = json.loads((run / "manifest.json").read_text())
    mutate(manifest)
    (run / "manifest.json").write_text(json.dumps(manifest))
    assert message in _problem(capsys, run)


def test_an_empty_program_is_refused(exported_run, tmp_path, capsys):
    assert "lists no events" in _problem(capsys, relist(exported_run, tmp_path / "empty", []))


def test_not_an_export_folder(tmp_path, capsys):
    assert "no such export folder" in _problem(capsys, tmp_path / "nope")
    assert "manifest.json: missing" in _problem(capsys, tmp_path)
    (tmp_path / "f").write_text("x")
    assert "is a file, not an export folder" in _problem(capsys, tmp_path / "f")


def test_join_tolerance_covers_the_simulators_settle_offset(exported_run):
    """The exported run's largest join gap is what the tolerance is for, with room to spare."""
    from tamp.motion.trajectory_file import read_trajectory_file

    last, worst = {}, 0.0
    for e in events_of(exported_run):
        if "csv" in e:
            q = read_trajectory_file(exported_run / e["csv"]).q
            if e["type"] in last:
                worst = max(worst, float(np.max(np.abs(q[0] - last[e["type"]]))))
            last[e["type"]] = q[-1]
    assert 0.0 < worst < JOIN_TOLERANCE  # 1.1e-5 measured


def test_a_concurrent_motion_may_not_start_before_its_own_group_is_free(exported_run, tmp_path):
    """Two arm motions marked as running alongside one drive from its start: the second would
    start while the first still moves the arm, and the check names it; at an offset after the
    first one ends it passes."""
    events = events_of(exported_run)
    b = next(i for i, e in enumerate(events[:-2]) if e["type"] == "base_trajectory"
             and events[i + 1]["type"] == events[i + 2]["type"] == "arm_trajectory")
    first = events[b + 1]["duration"]
    plain = [{k: v for k, v in e.items() if k not in ("concurrent_with", "offset_s")} for e in events]

    def marked(second_offset: float) -> list[dict]:
        out = list(plain)
        out[b + 1] = dict(plain[b + 1], concurrent_with=b, offset_s=0.0)
        out[b + 2] = dict(plain[b + 2], concurrent_with=b, offset_s=second_offset)
        return out

    bad = check_run(relist(exported_run, tmp_path / "bad", marked(0.0))).problem
    assert bad is not None and bad.event == b + 2 and "before the arm's motion before it ends" in bad.message
    ok = check_run(relist(exported_run, tmp_path / "ok", marked(first)))
    assert ok.ok, ok.problem
    assert ok.program_seconds < ok.motion_seconds  # the overlap shortens the program


def test_an_offset_needs_a_partner_and_may_not_be_negative(exported_run, tmp_path):
    from tamp.errors import TampInputError

    events = events_of(exported_run)
    a = next(i for i, e in enumerate(events) if e["type"] == "arm_trajectory" and i > 0
             and events[i - 1]["type"] == "base_trajectory")
    lone = [{k: v for k, v in e.items() if k not in ("concurrent_with", "offset_s")} for e in events]
    for k, change in enumerate(({"offset_s": 0.5}, {"concurrent_with": a - 1, "offset_s": -0.1})):
        run = relist(exported_run, tmp_path / f"bad{k}", [dict(e, **change) if i == a else e
                                                          for i, e in enumerate(lone)])
        with pytest.raises(TampInputError, match="offset_s"):
            check_run(run)
