"""`tamp export RUN_DIR`: re-timed at --speed-scale 0.25 every motion is 4x longer and the run
passes the checker; at full acceleration the velocity-limited parts alone stretch 4x; bad input
is one error line before any work, and nothing partial is left behind."""

import json
import math
import shutil

import numpy as np
import pytest

import tamp.cli
from robots.config import base_limits
from tamp.motion.retime import SLOW_MOTION_MARGINS
from tamp.motion.run_check import check_run
from tamp.motion.trajectory_file import read_trajectory_file


def cli(capsys, *argv):
    code = tamp.cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def motions(run):
    return [e for e in json.loads((run / "manifest.json").read_text())["events"] if "samples" in e]


@pytest.fixture(scope="module")
def quarter(exported_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("quarter") / "slow"
    assert tamp.cli.main(["export", str(exported_run), "--speed-scale", "0.25", "--format", "json",
                          "-o", str(out)]) == 0
    return out


def test_quarter_speed_is_four_times_longer_and_passes_the_checker(exported_run, quarter, capsys):
    code, out, err = cli(capsys, "check-trajectory", "--run", str(quarter))
    assert code == 0 and not err
    before, after = motions(exported_run), motions(quarter)
    assert [e["kind"] for e in before] == [e["kind"] for e in after]
    for b, a in zip(before, after, strict=True):
        segments = max(1, len(read_trajectory_file(quarter / a["json"]).header["waypoints"]) - 1)
        if "re-timed with stops" in a["fallback_reason"]:  # a blend that could not be kept: never faster
            assert a["duration"] >= 4 * b["duration"] - 0.004 * segments, a["json"]
            continue
        # the same motion in slow motion: 4x, up to 4x the 1 ms rounding of each original segment (a
        # curve replayed as it is may take one of the slow-motion margins: retime.SLOW_MOTION_MARGINS)
        low = 4 * b["duration"] - 0.004 * segments - 1e-9
        assert low <= a["duration"] <= 4 * b["duration"] / min(SLOW_MOTION_MARGINS) + 0.004 * segments, a["json"]
        assert a["speed_scale"] == 0.25 and a["accel_scale"] == 0.0625
    for f in quarter.glob("0*.json"):  # the scaled limits hold at every sample, not just the robot's
        traj = read_trajectory_file(f)
        lim = base_limits() if traj.q.shape[1] == 3 else None
        speed = np.abs(traj.dq) / (lim.velocity if lim else np.array(traj.header["limits"]["velocity"]) * 4)
        assert speed.max() <= 0.25 + 1e-9


def test_an_export_of_an_export_records_the_compounded_scale(quarter, tmp_path, capsys):
    eighth = tmp_path / "eighth"
    assert tamp.cli.main(["export", str(quarter), "--speed-scale", "0.5", "--format", "json", "-o", str(eighth)]) == 0
    capsys.readouterr()
    manifest = json.loads((eighth / "manifest.json").read_text())
    assert manifest["speed_scale"] == 0.125 and manifest["metadata"]["speed_scale"] == 0.125
    assert all(e["speed_scale"] == 0.125 for e in motions(eighth))
    slow = sum(e["duration"] for e in motions(eighth)) / sum(e["duration"] for e in motions(quarter))
    assert 1.9 < slow < 2.2  # half the quarter speed again
    assert cli(capsys, "check-trajectory", "--run", str(eighth))[0] == 0


def cruise_runs(traj, vmax, min_samples=200):
    """(first, last) sample of each stretch of at least 0.2 s spent at the velocity limit."""
    at_limit = np.max(np.abs(traj.dq) / vmax, axis=1) > 0.999
    edges = np.flatnonzero(np.diff(np.concatenate([[0], at_limit.astype(int), [0]])))
    return [(int(i), int(j) - 1) for i, j in zip(edges[::2], edges[1::2], strict=True) if j - i >= min_samples]


def test_at_full_acceleration_the_velocity_limited_parts_stretch_four_times(exported_run, tmp_path, capsys):
    out = tmp_path / "slow_fast_acc"
    code, printed, err = cli(capsys, "export", str(exported_run), "--speed-scale", "0.25", "--accel-scale", "1",
                             "--format", "json", "-o", str(out), "--json")
    assert code == 0 and not err
    summary = json.loads(printed)
    assert 2.0 < summary["motion_s_after"] / summary["motion_s_before"] < 4.0  # accelerations are not slowed
    vmax = base_limits().velocity
    checked = 0
    for b, a in zip(motions(exported_run), motions(out), strict=True):
        if b["kind"] != "base" or "re-timed with stops" in a["fallback_reason"]:
            continue  # (a blend re-timed with stops takes another path: its stretches are not comparable)
        old, new = read_trajectory_file(exported_run / b["json"]), read_trajectory_file(out / a["json"])
        assert a["duration"] / b["duration"] < 4.0
        for i, j in cruise_runs(old, vmax):  # the same stretch of path, found again in the slow drive
            k0 = int(np.argmin(np.linalg.norm(new.q - old.q[i], axis=1)))
            k1 = int(np.argmin(np.linalg.norm(new.q - old.q[j], axis=1)))
            assert (k1 - k0) / (j - i) == pytest.approx(4.0, rel=0.01)
            checked += 1
    assert checked >= 1


def test_export_is_deterministic_and_a_plain_export_keeps_every_sample(exported_run, tmp_path):
    for name in ("a", "b"):
        assert tamp.cli.main(["export", str(exported_run), "-o", str(tmp_path / name)]) == 0
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names and all(not n.endswith(".json") or n == "manifest.json" for n in names)
    assert all((tmp_path / "a" / n).read_bytes() == (tmp_path / "b" / n).read_bytes() for n in names)
    for e in motions(tmp_path / "a"):
        assert (tmp_path / "a" / e["csv"]).read_bytes() == (exported_run / e["csv"]).read_bytes()
    assert check_run(tmp_path / "a").ok


@pytest.mark.parametrize("flags, message", [
    (["--speed-scale", "0"], "--speed-scale: 0 must be > 0 and <= 1"),
    (["--speed-scale", "1.5"], "1.5 must be > 0 and <= 1"),
    (["--speed-scale", "nan"], "'nan' is not a finite number"),
    (["--accel-scale", "-1"], "--accel-scale: -1 must be > 0"),
    (["--format", "yaml"], "invalid choice"),
])
def test_bad_flags_are_one_error_line(exported_run, tmp_path, capsys, flags, message):
    with pytest.raises(SystemExit) as exc:
        tamp.cli.main(["export", str(exported_run), "-o", str(tmp_path / "o"), *flags])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "o").exists()


def test_a_bag_storage_without_a_bag_is_refused(exported_run, tmp_path, capsys):
    code = tamp.cli.main(["export", str(exported_run), "-o", str(tmp_path / "o"), "--bag-storage", "mcap"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--bag-storage mcap: only with --format ros2-bag" in err
    assert not (tmp_path / "o").exists()


def test_the_library_checks_its_scales_too():
    from tamp.errors import TampInputError
    from tamp.motion.handoff import check_scales

    assert check_scales(0.25, None) == 0.0625 and check_scales(0.5, 1.0) == 1.0
    for bad in ((0.0, None), (1.5, None), (math.nan, None), (0.5, -1.0)):
        with pytest.raises(TampInputError, match="must be in"):
            check_scales(*bad)


def test_bad_paths_and_bad_runs_fail_before_any_work(exported_run, tmp_path, capsys):
    (tmp_path / "exists").mkdir()
    (tmp_path / "file").write_text("x")
    cases = [
        ([str(exported_run), "-o", str(tmp_path / "exists")], "already exists"),
        ([str(tmp_path / "nope"), "-o", str(tmp_path / "o")], "no such export folder"),
    ]
    for argv, message in cases:
        code, out, err = cli(capsys, "export", *argv)
        assert code == 2 and err.count("\n") == 1 and message in err, (argv, err)
    with pytest.raises(SystemExit) as exc:  # a parent that is a file: refused while parsing (tamp.checks)
        tamp.cli.main(["export", str(exported_run), "-o", str(tmp_path / "file" / "o")])
    assert exc.value.code == 2 and "is not a directory" in capsys.readouterr().err
    # a run that fails the program check is refused, naming the problem; nothing is left behind
    broken = tmp_path / "broken"
    shutil.copytree(exported_run, broken)
    manifest = json.loads((broken / "manifest.json").read_text())
    del manifest["events"][next(i for i, e in enumerate(manifest["events"]) if e.get("action") == "grasp")]
    manifest["events"] = [dict(e, index=i) for i, e in enumerate(manifest["events"])]
    (broken / "manifest.json").write_text(json.dumps(manifest))
    before = set(tmp_path.iterdir())
    code, _, err = cli(capsys, "export", str(broken), "--speed-scale", "0.5", "-o", str(tmp_path / "o"))
    assert code == 2 and "must pass `tamp check-trajectory --run`" in err and set(tmp_path.iterdir()) == before


def test_a_csv_only_export_cannot_be_re_timed_again(exported_run, tmp_path, capsys):
    assert tamp.cli.main(["export", str(exported_run), "--format", "csv", "-o", str(tmp_path / "c")]) == 0
    code, _, err = cli(capsys, "export", str(tmp_path / "c"), "--speed-scale", "0.5", "-o", str(tmp_path / "d"))
    assert code == 2 and "needs the motion's JSON file" in err and not (tmp_path / "d").exists()
    assert not any(p.name.startswith(".d.partial") for p in tmp_path.iterdir())
    assert math.isfinite(check_run(tmp_path / "c").motion_seconds)


def test_motions_during_a_drive_keep_their_share_of_it_when_re_timed(exported_run, quarter, tmp_path):
    """A run exported with arm motions during drives (``concurrent_with`` + ``offset_s``) keeps
    each pair that stretched alike at the same share of its partner (at quarter speed about four
    times its offset), lists the others one after the other (only the planned alignment was
    collision-checked), and the re-timed run still checks out; so does one re-timed at a lower
    acceleration alone, where arm and base stretch differently."""
    from tamp.motion.handoff import ALIKE, export_run

    accel_only = export_run(exported_run, tmp_path / "accel", "json", 1.0, 0.25).out
    for slow in (quarter, accel_only):
        before, after = motions(exported_run), motions(slow)
        by_index = {e["index"]: (b_, e) for b_, e in zip(before, after, strict=True)}
        pairs = [(b, a) for b, a in zip(before, after, strict=True) if "concurrent_with" in b]
        assert pairs, "the run has no arm motion during a drive"
        for b, a in pairs:
            partner_b, partner_a = by_index[b["concurrent_with"]]
            stretch = partner_a["duration"] / partner_b["duration"]
            alike = abs(a["duration"] / b["duration"] - stretch) <= ALIKE * stretch
            if "concurrent_with" in a:
                assert alike and a["concurrent_with"] == b["concurrent_with"]
                assert a["offset_s"] == pytest.approx(stretch * b["offset_s"], abs=0.002), a["json"]
            else:
                assert not alike or b["offset_s"] > 0  # (or its group was still busy at the aligned start)
        summary = check_run(slow)
        assert summary.ok, summary.problem
    kept = [a for a in motions(quarter) if "concurrent_with" in a]
    assert kept and check_run(quarter).program_seconds < check_run(quarter).motion_seconds
