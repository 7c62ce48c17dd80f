"""tamp bench: the paper's table layout, Standard rows exact, reduction and CSV."""

import csv

from tamp.bench import markdown_table, run_bench, summarise
from tamp.cli import main


def test_bench_summary_standard_rows_and_reduction():
    results = run_bench([30], [6], 3, ["standard", "heuristic"], workers=1, progress=False)
    rows = summarise(results, ["standard", "heuristic"])
    std, heur = rows
    assert std.plan_time_s == 443.0 and std.n_groups == 30 and std.reduction_pct == 0.0
    assert heur.plan_time_s < std.plan_time_s and heur.reduction_pct > 30
    table = markdown_table(rows)
    assert table.splitlines()[0].startswith("| Objects | Max_height | Method | N_g | T_1 (s) | T_2 (s)")
    assert "| 30 | 6 | standard | 30.0 | 443.0 |" in table


def test_bench_cli_writes_csv_in_parallel(tmp_path, capsys):
    out = tmp_path / "bench.csv"
    code = main(["bench", "--objects", "9", "--max-height", "4", "--scenes", "4", "--methods", "standard",
                 "random", "--workers", "2", "--csv", str(out), "--no-progress"])
    assert code == 0
    rows = list(csv.DictReader(out.open()))
    assert [r["method"] for r in rows] == ["standard", "random"]
    assert float(rows[0]["plan_time_s"]) == 9 + 17 * 7
    assert "| 9 | 4 | standard |" in capsys.readouterr().out


def test_exact_time_summary_and_json_round_trip(tmp_path):
    import json

    from tamp.bench import exact_time_summary, load_results

    results = run_bench([9], [4], 3, ["standard", "exact"], workers=1, progress=False)
    path = tmp_path / "r.json"
    path.write_text(json.dumps([r.__dict__ for r in results]))
    assert load_results(str(path)) == results
    table = exact_time_summary(results)
    assert "| 9 | 4 | 3 |" in table and table.rstrip().endswith("| 100.0 |")


def test_bench_chain_fraction_changes_the_scenes():
    calibrated = run_bench([30], [6], 3, ["exact"], workers=1, progress=False)
    uniform = run_bench([30], [6], 3, ["exact"], workers=1, progress=False, chain_fraction=0.0)
    again = run_bench([30], [6], 3, ["exact"], workers=1, progress=False)
    assert [r.plan_time_s for r in calibrated] == [r.plan_time_s for r in again]
    assert [r.plan_time_s for r in calibrated] != [r.plan_time_s for r in uniform]


def test_bench_defaults_to_every_method_side_by_side(tmp_path, capsys):
    out = tmp_path / "all.csv"
    assert main(["bench", "--objects", "9", "--max-height", "4", "--scenes", "2", "--workers", "1",
                 "--csv", str(out), "--no-progress"]) == 0
    rows = list(csv.DictReader(out.open()))
    assert [r["method"] for r in rows] == ["standard", "random", "heuristic", "aco", "relax", "amrl", "capam", "hrl", "exact"]
    capsys.readouterr()


def _plans(results):
    return [(r.n, r.height, r.index, r.method, r.n_groups, r.plan_time_s) for r in results]


def test_bench_runs_through_the_batch_backends_with_identical_results():
    """Two workers send chunks of scenes through tamp.batch.local (a process per chunk): the same
    plans as one worker in-process, in the same order; a method that raises in a worker is an error
    naming it, not a hang."""
    import pytest

    from tamp.bench import bench_chunks

    jobs = [(9, 4, i) for i in range(10)]
    chunks = bench_chunks(jobs, 2)
    assert [j for c in chunks for j in c.jobs] == jobs and len(chunks) == 5 and len({c.id for c in chunks}) == 5
    methods = ["standard", "heuristic", "relax", "exact"]
    one = run_bench([9, 12], [4], 3, methods, workers=1, progress=False)
    two = run_bench([9, 12], [4], 3, methods, workers=2, progress=False)
    assert _plans(one) == _plans(two) and len(one) == 24
    with pytest.raises(RuntimeError, match="a chunk of scenes failed: .*time_limit_s"):
        run_bench([9], [4], 2, ["exact"], workers=2, progress=False, options={"exact": {"time_limit_s": -1}})


def test_bench_on_a_local_ray_cluster_gives_the_same_plans():
    import pytest

    from tamp.batch.ray_backend import ray_available

    if not ray_available():
        pytest.skip("ray is not installed (pip install -e '.[ray]')")
    methods = ["standard", "relax"]
    local = run_bench([9], [4], 4, methods, workers=1, progress=False)
    ray = run_bench([9], [4], 4, methods, workers=2, progress=False, backend="ray")
    assert _plans(local) == _plans(ray)


def test_bench_backend_errors_are_input_errors(capsys):
    assert main(["bench", "--objects", "9", "--max-height", "4", "--scenes", "1", "--address", "1.2.3.4:6379",
                 "--no-progress"]) == 2
    assert "--address: only with --backend ray" in capsys.readouterr().err
