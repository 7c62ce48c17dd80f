"""scripts/calibrate_generator.py: the optimum's stack counts per chain fraction against the paper's."""

import json


def test_calibration_reports_every_setting_and_picks_the_closest_fraction(tmp_path, capsys, load_script):
    script = load_script("calibrate_generator")
    out = tmp_path / "cal.json"
    assert script.main(["--scenes", "1", "--fractions", "0", "1", "--workers", "1", "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    rows = {r["chain_fraction"]: r for r in data["rows"]}
    assert set(rows) == {0.0, 1.0}
    assert all(len(r["settings"]) == 9 for r in rows.values())
    assert data["best"] == min(rows, key=lambda f: rows[f]["mse_n_groups"])
    # drawing everything from the H chain leaves fewer stacks for the optimum than the uniform mix
    mean_ng = {f: sum(v["n_groups"] for v in r["settings"].values()) / 9 for f, r in rows.items()}
    assert mean_ng[1.0] < mean_ng[0.0]
    assert "| paper (Ours) | 8.4 |" in capsys.readouterr().out


def test_calibration_rejects_fractions_outside_0_1(tmp_path, capsys, load_script):
    script = load_script("calibrate_generator")
    assert script.main(["--fractions", "1.5", "-o", str(tmp_path / "x.json")]) == 2
    assert "--fractions" in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()
