"""The CLI's bad-input contract on every command: exit 2, one `error:` line, no traceback, nothing written.

Issue 13's cases as one table: output paths that cannot be written (checked while the command line
is parsed, before any work), seeds, `tamp train` / benchmark / view flags, method options.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from scenes.layout_sim import generate_sim_scene
from tamp.scene import save_scene


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A scene, a sim scene, an existing plain file and a directory, shared by the table's cases."""
    root = tmp_path_factory.mktemp("cli_errors")
    from tamp.generator import generate_scene

    paths = {
        "scene": str(save_scene(generate_scene(9, 4, 1), root / "scene.json")),
        "sim": str(save_scene(generate_sim_scene(4, 2, 3), root / "sim.json")),
        "file": str(root / "plain.txt"),
        "dir": str(root / "a_dir"),
        "new": str(root / "new"),
        "binary": str(root / "binary.json"),
    }
    (root / "plain.txt").write_text("not a folder\n")
    (root / "a_dir").mkdir()
    (root / "binary.json").write_bytes(b"\xff\xfe garbage")
    sim = json.loads(Path(paths["sim"]).read_text())
    for name, slots in (("no_slots", None), ("empty_slots", {}), ("text_slots", "x")):
        d = json.loads(json.dumps(sim))
        if slots is None:
            del d["layout"]["slots"]
        else:
            d["layout"]["slots"] = slots
        (root / f"{name}.json").write_text(json.dumps(d))
        paths[name] = str(root / f"{name}.json")
    return paths


GEN = ["scene", "generate", "--objects", "9", "--max-height", "4"]
TRAIN = ["train", "--out", "{new}/train", "--stage1-steps", "1", "--stage2-steps", "1"]

CASES = [
    # 2. output paths: a directory, a parent that is a file, /proc, an empty name; before any work
    (GEN + ["-o", "{dir}"], "is a directory"),
    (GEN + ["-o", "{file}/s.json"], "is not a directory"),
    (GEN + ["-o", "/proc/tamp_scene.json"], "cannot write in /proc"),
    (GEN + ["-o", ""], "the path is empty"),
    (["scene", "dataset", "--objects", "9", "--max-height", "4", "--count", "2", "-o", "{dir}"], "is a directory"),
    (["task", "{scene}", "-o", "{dir}"], "argument -o/--output: "),
    (["task", "{scene}", "-o", "/proc/x/y.json"], "cannot write in /proc"),
    (["run", "{sim}", "--report", "{dir}"], "argument --report: "),
    (["run", "{sim}", "--export", "{file}"], "exists and is not a directory"),
    (["run", "{sim}", "--gif", "/proc/run.gif"], "argument --gif: /proc/run.gif: cannot write in /proc"),
    (["view", "{sim}", "--png", "{dir}"], "argument --png: "),
    (["view", "{sim}", "--png", "{file}/v.png"], "is not a directory"),
    (["bench", "--scenes", "1", "--csv", "{dir}"], "argument --csv: "),
    (["bench", "--scenes", "1", "--json", "/proc/b.json"], "argument --json: "),
    (["bench-motion", "--queries", "1", "-o", "{dir}"], "argument -o/--output: "),
    (["bench-motion", "--queries", "1", "--export", "{file}"], "argument --export: "),
    (TRAIN[:1] + ["--out", "{file}"], "argument --out: "),
    (TRAIN + ["--export", "{dir}"], "argument --export: "),
    (["relations", "{scene}", "--oracle", "llm", "--llm-cache", "{file}"], "argument --llm-cache: "),
    (["group", "{scene}", "--llm-cache", "/proc/cache"], "argument --llm-cache: "),
    # 3. --seed -1 everywhere
    *[(["group", "{scene}", "--method", m, "--seed", "-1"], "argument --seed: -1 must be >= 0")
      for m in ("standard", "random", "heuristic", "aco", "exact", "hrl", "amrl", "capam")],
    (["task", "{scene}", "--seed", "-1"], "argument --seed: -1 must be >= 0"),
    (GEN + ["--seed", "-1"], "argument --seed: -1 must be >= 0"),
    (GEN + ["--seed", str(2**32)], "must be >= 0 and <= 4294967295"),
    (TRAIN + ["--seed", "-1"], "argument --seed: -1 must be >= 0"),
    (["run", "{sim}", "--seed", "-1"], "argument --seed: -1 must be >= 0"),
    (["bench-motion", "--seed", "0"], "argument --seed: 0 must be >= 1"),
    # 6. tamp train flags
    *[(TRAIN + [flag, value], f"argument {flag}: ") for flag, value in [
        ("--lr", "-1"), ("--lr", "nan"), ("--lr", "inf"), ("--lr-high", "0"), ("--dim", "0"), ("--dim", "-8"),
        ("--dim", "7"), ("--dim", "12.5"), ("--batch-scenes", "0"), ("--pool-size", "0"), ("--eval-every", "0"),
        ("--high-every", "0"), ("--threads", "0"), ("--threads", "-1"), ("--moments", "0"),
        ("--stage2-steps", "-1"), ("--stage1-steps", "-5"), ("--eval-scenes", "0"), ("--max-minutes", "-1"),
        ("--max-minutes", "nan"), ("--attention-layers", "-1"), ("--hint-rounds", "-1"), ("--samples", "1"),
        ("--imitation-steps", "-1"), ("--imitation-width", "0"),
    ]],
    (TRAIN + ["--imitation-steps", "2"], "--imitation-steps: the demonstrations have no early close; add --no-close-action"),
    (TRAIN + ["--dim", "30"], "30 must be a multiple of 4"),
    (TRAIN + ["--pool-size", "4"], "--pool-size 4 is below --batch-scenes 16"),
    (TRAIN + ["--eval-settings", "15-4"], "--eval-settings '15-4': expected settings like 15x4,30x6"),
    (TRAIN + ["--eval-settings", ""], "--eval-settings '': expected settings like 15x4,30x6"),
    (TRAIN + ["--eval-settings", "15x4,9x9"], "--eval-settings '9x9': need 1 <= H <= 8"),
    (TRAIN + ["--eval-settings", "3x4"], "--eval-settings '3x4': need 1 <= H <= 8 and H <= N"),
    # 7. scene files: not UTF-8 text; a sim layout whose slots are missing or not a slot per object
    *[(argv, "binary.json: not UTF-8 text") for argv in (
        ["run", "{binary}"], ["group", "{binary}"], ["task", "{binary}"], ["relations", "{binary}"],
        ["scene", "validate", "{binary}"], ["batch", "run", "{binary}", "--methods", "heuristic", "--out", "{new}/b"])],
    *[(["run", "{" + name + "}"], needle) for name, needle in (
        ("no_slots", "layout is missing 'slots'"), ("empty_slots", "layout.slots has no slot for"),
        ("text_slots", "layout.slots must map object ids"))],
    (["batch", "run", "{empty_slots}", "--methods", "heuristic", "--out", "{new}/b"], "layout.slots has no slot for"),
    # 8. benchmark flags
    *[(["bench-motion", "--time-limit", v], "argument --time-limit: ") for v in ("0", "-1", "nan")],
    *[(["bench", "--scenes", "1", "--workers", v], "argument --workers: ") for v in ("0", "-2")],
    (["run", "{sim}", "--time-limit", "0"], "argument --time-limit: 0 must be > 0"),
    (["bench", "--scenes", "1", "--exact-time-limit", "nan"], "argument --exact-time-limit: "),
    # 12. the smaller ones
    *[(["view", "{sim}", "--png", "{new}/v.png", "--settle", v], "argument --settle: ") for v in ("nan", "inf", "1e9", "-1")],
    *[(["group", "{scene}", "--method", m, "--option", "bogus=1"], "unknown option")
      for m in ("standard", "random", "heuristic", "aco", "exact", "hrl")],
    (["group", "{scene}", "--method", "hrl", "--option", "checkpoint=5"], "option checkpoint must be a file path"),
    (["group", "{scene}", "--llm-retries", "1000"], "argument --llm-retries: 1000 must be >= 0 and <= 10"),
    (GEN + ["--objects", "0"], "argument --objects: 0 must be >= 1"),
    (["scene", "dataset", "--objects", "9", "--max-height", "4", "--count", "0", "-o", "{new}/d.jsonl"],
     "argument --count: 0 must be >= 1"),
]


@pytest.mark.parametrize(("argv", "needle"), CASES, ids=[" ".join(a)[:70] for a, _ in CASES])
def test_bad_input_is_one_error_line_and_exit_2(files, cli, argv, needle):
    argv = [a.format(**files) for a in argv]
    code, out, err = cli(argv)
    assert code == 2, (argv, err)
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert needle.format(**files) in err, err
    from pathlib import Path

    assert not Path(files["new"]).exists()  # nothing was written, not even a folder


def test_view_without_a_display_says_to_render_a_png(files, cli, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, _, err = cli(["view", files["sim"]])
    assert code == 2 and "no display" in err and "--png out.png" in err and err.count("\n") == 1


def test_an_os_error_after_the_checks_is_one_line(files, cli, monkeypatch):
    import errno

    from tamp.commands import scene_cmd

    def full(args):
        raise OSError(errno.ENOSPC, "No space left on device", "/data/out.json")

    monkeypatch.setattr(scene_cmd, "_validate", full)
    code, _, err = cli(["scene", "validate", files["scene"]])
    assert code == 2 and err == "error: /data/out.json: No space left on device; check the path and free space, then run again\n"


def test_interrupt_starts_a_fresh_line_after_a_progress_bar(files, cli, monkeypatch):
    from tqdm import tqdm

    from tamp.commands import scene_cmd

    def interrupted(args):
        bar = tqdm(total=3, file=__import__("sys").stderr)
        bar.update(1)
        raise KeyboardInterrupt

    monkeypatch.setattr(scene_cmd, "_validate", interrupted)
    code, _, err = cli(["scene", "validate", files["scene"]])
    assert code == 130
    lines = err.split("\n")
    assert lines[-2:] == ["error: interrupted", ""]  # its own line, after the closed bar, and the last one
    assert "1/3" in lines[-3] and sum("error:" in line for line in lines) == 1


def test_group_json_has_only_finite_numbers(files, cli):
    code, out, _ = cli(["group", files["scene"], "--method", "heuristic", "--json"])
    assert code == 0
    json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))


def test_a_non_finite_result_is_refused_not_written(tmp_path):
    from tamp.commands.io import emit_json
    from tamp.errors import TampInputError

    with pytest.raises(TampInputError, match="non-finite number"):
        emit_json({"plan_time_s": float("inf")}, str(tmp_path / "r.json"))
    assert not (tmp_path / "r.json").exists()


def test_bench_workers_are_capped_by_the_scenes(monkeypatch):
    """--workers 1000 for one scene runs it in this process: no pool of 1000 (or any) workers is started."""
    import tamp.batch.local as local
    import tamp.bench as bench

    monkeypatch.setattr(local, "run_local", lambda *_a, **_k: pytest.fail("worker processes were started for one scene"))
    results = bench.run_bench([9], [4], 1, ["standard"], workers=1000, progress=False)
    assert [r.method for r in results] == ["standard"]
