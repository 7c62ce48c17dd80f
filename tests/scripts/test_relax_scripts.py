"""The issue-12 benchmark scripts run end to end on tiny inputs and report what they claim."""

import json

from tamp.bench import run_bench


def test_exact_vs_relax_reports_cold_and_warm_solves(tmp_path, capsys, load_script):
    out = tmp_path / "x.json"
    assert load_script("exact_vs_relax").main(["--objects", "20", "--max-height", "6", "--scenes", "2", "--time-limit", "5", "-o", str(out)]) == 0
    data = json.loads(out.read_text())["settings"]["20_6"]
    for row in data["rows"]:
        assert row["bound_s"] <= min(row["relax_s"], row["cold_s"], row["warm_s"]) + 1e-6
        assert row["warm_s"] <= row["relax_s"] + 1e-6  # warm-started from relax's plan
        assert row["cold_optimal"] and row["cold_time_to_relax_s"] is not None
    assert "| 20 | 6 | 2 |" in capsys.readouterr().out
    assert load_script("exact_vs_relax").main(["--scenes", "0"]) == 2


def test_relax_timing_and_learned_vs_relax(tmp_path, capsys, load_script):
    out = tmp_path / "t.json"
    assert load_script("relax_timing").main(["--objects", "12", "--max-height", "4", "--scenes", "2", "-o", str(out)]) == 0
    rows = json.loads(out.read_text())["settings"]["12x4"]["rows"]
    assert len(rows) == 2 and all(0 <= r["gap_best_bound"] <= r["gap"] + 1e-12 for r in rows)
    out = tmp_path / "l.json"
    assert load_script("learned_vs_relax").main(["--settings", "12x4", "--scenes", "1", "-o", str(out)]) == 0
    summary = json.loads(out.read_text())["12x4"]["summary"]
    assert summary["relax"] == {**summary["relax"], "vs_relax": 0.0, "better": 0, "worse": 0}
    assert "hrl greedy" in summary and "| 12x4 | relax | +0.00 % |" in capsys.readouterr().out
    assert load_script("learned_vs_relax").main(["--settings", "12by4"]) == 2


def test_paper_side_by_side_puts_the_paper_rows_beside_ours(tmp_path, capsys, load_script):
    results = run_bench([30], [6], 1, ["standard", "capam", "relax"], workers=1, progress=False)
    path = tmp_path / "b.json"
    path.write_text(json.dumps([r.__dict__ for r in results]))
    assert load_script("paper_side_by_side").main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "| 30 | 6 | capam | 8.4 |" in out and "| 195.7 |" in out and "| 30 | 6 | relax | — |" in out
    assert load_script("paper_side_by_side").main([str(path), "--methods", "capam"]) == 0
    assert "relax" not in capsys.readouterr().out
