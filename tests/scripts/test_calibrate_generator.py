"""scripts/calibrate_generator.py: the optimum's stack counts per chain fraction against the paper's."""

import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "calibrate_generator.py"


def load_script():
    spec = importlib.util.spec_from_file_location("calibrate_generator", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_calibration_reports_every_setting_and_picks_the_closest_fraction(tmp_path, capsys):
    script = load_script()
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


def test_calibration_rejects_fractions_outside_0_1(tmp_path, capsys):
    script = load_script()
    assert script.main(["--fractions", "1.5", "-o", str(tmp_path / "x.json")]) == 2
    assert "--fractions" in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()
