"""``tamp batch run`` / ``summary`` from the command line: a killed batch resumes; bad input exits 2."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import write_scene

TAMP = [sys.executable, "-m", "tamp.cli"]


def _env():
    root = Path(__file__).resolve().parents[2]
    return {**os.environ, "PYTHONPATH": f"{root}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}


def test_a_killed_batch_resumes_without_redoing_finished_tasks(tmp_path):
    scenes = [write_scene(tmp_path, ("sponge",), k, f"one_{k}") for k in (1, 2, 3)]
    out = tmp_path / "out"
    cmd = [*TAMP, "batch", "run", *map(str, scenes), "--methods", "standard", "--out", str(out), "--workers", "1",
           "--quiet"]
    proc = subprocess.Popen(cmd, env=_env(), start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    tasks = out / "tasks"
    deadline = time.monotonic() + 300
    while not (tasks.is_dir() and list(tasks.glob("*.json"))) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # the batch and its worker processes
    proc.communicate()
    finished = {p.name: p.stat().st_mtime_ns for p in tasks.glob("*.json")}
    assert 1 <= len(finished) < 3
    done = subprocess.run([*cmd, "--resume"], env=_env(), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert f"{len(finished)} already finished, {3 - len(finished)} run" in done.stdout
    assert len(list(tasks.glob("*.json"))) == 3
    for name, mtime in finished.items():
        assert (tasks / name).stat().st_mtime_ns == mtime  # not redone
    summary = subprocess.run([*TAMP, "batch", "summary", str(out), "--csv", str(tmp_path / "t.csv"), "--json",
                              str(tmp_path / "t.json")], env=_env(), capture_output=True, text=True)
    assert summary.returncode == 0, summary.stderr
    rows = json.loads((tmp_path / "t.json").read_text())
    assert [(r["n"], r["method"], r["runs"]) for r in rows] == [(1, "standard", 3)]
    assert "| 1 | - | standard | 3 |" in summary.stdout
    assert (tmp_path / "t.csv").read_text().startswith("n,height,method,runs,ok")


def test_bad_input_is_one_error_line_before_any_work(tmp_path, cli):
    scene = write_scene(tmp_path, ("sponge",), 1, "one")
    cases = [
        (["batch", "run", str(tmp_path / "missing.json"), "--methods", "standard", "--out", str(tmp_path / "o")],
         "no such scene file"),
        (["batch", "run", str(scene), "--methods", "nope", "--out", str(tmp_path / "o")], "unknown or unavailable"),
        (["batch", "run", str(scene), "--methods", "standard", "--out", str(tmp_path / "o"), "--workers", "0"],
         "argument --workers"),
        (["batch", "run", str(scene), "--methods", "standard", "--out", str(tmp_path / "o"), "--timeout", "-1"],
         "--timeout"),
        (["batch", "run", str(scene), "--methods", "standard", "--out", str(tmp_path / "o"), "--address", "x:1"],
         "only with --backend ray"),
        (["batch", "run", str(scene), "--methods", "standard", "--out", str(tmp_path / "o"), "--time-model",
          str(tmp_path / "none.json")], "no such file"),
        (["batch", "summary", str(tmp_path / "nothing")], "no such batch folder"),
        (["batch", "summary", str(tmp_path / "torn")], f"{tmp_path / 'torn' / 'tasks' / 'a__standard.json'}: unreadable"),
        (["calibrate", str(tmp_path / "torn"), "-o", str(tmp_path / "m.json")], "a__standard.json: unreadable"),
    ]
    (tmp_path / "torn" / "tasks").mkdir(parents=True)
    (tmp_path / "torn" / "tasks" / "a__standard.json").write_text('{"id": "a__standard", "status": "ok", "rep')
    cases.append((["batch", "summary", str(tmp_path / "listed")], "b__standard.json: unreadable"))
    (tmp_path / "listed" / "tasks").mkdir(parents=True)
    (tmp_path / "listed" / "tasks" / "b__standard.json").write_text("[]")  # JSON, but not a record
    for argv, text in cases:
        code, _, err = cli(argv)
        assert code == 2 and err.startswith("error:") and text in err and len(err.strip().splitlines()) == 1, (argv, err)
    assert not (tmp_path / "o").exists()


def test_abstract_scene_and_used_folder_are_refused(tmp_path, cli):
    from tamp.generator import generate_scene
    from tamp.scene import save_scene

    abstract = save_scene(generate_scene(3, 2, 1), tmp_path / "abstract.json")
    code, _, err = cli(["batch", "run", str(abstract), "--methods", "standard", "--out", str(tmp_path / "o")])
    assert code == 2 and "simulator layout" in err
    used = tmp_path / "used"
    (used / "tasks").mkdir(parents=True)
    (used / "tasks" / "a__standard.json").write_text("{}")
    scene = write_scene(tmp_path, ("sponge",), 1, "one")
    code, _, err = cli(["batch", "run", str(scene), "--methods", "standard", "--out", str(used)])
    assert code == 2 and "--resume" in err


@pytest.mark.skipif(__import__("tamp.batch.ray_backend", fromlist=["x"]).ray_available(), reason="ray is installed")
def test_ray_backend_without_ray_is_an_input_error(tmp_path, cli):
    scene = write_scene(tmp_path, ("sponge",), 1, "one")
    code, _, err = cli(["batch", "run", str(scene), "--methods", "standard", "--out", str(tmp_path / "o"),
                        "--backend", "ray"])
    assert code == 2 and "pip install" in err
