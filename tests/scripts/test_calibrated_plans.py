"""scripts/calibrated_plans.py: plans under the paper and the calibrated constants, priced by the model."""

import json

from scenes.layout_sim import generate_sim_scene
from tamp.calibration.model import CalibratedModel, PaperConstants, save_model
from tamp.scene import save_scene

RICH = {"stack": (4.0, 6.0, 1.5), "grasp_stack": (3.0, 0.5, 0.9), "transport": (5.0, 1.0, 0.3), "place": (2.5, 0.4),
        "return": (3.0, 1.0)}


def test_reach_costing_a_lot_changes_the_exact_plan(tmp_path, capsys, load_script):
    script = load_script("calibrated_plans")
    scene = save_scene(generate_sim_scene(6, 3, 4), tmp_path / "s.json")
    for name, inv_v1, expect in (("same", 1.0, False), ("far", 1e4, True)):  # 10^4 s per metre: no stacking pays
        model = save_model(CalibratedModel(PaperConstants(1.0, inv_v1, 7.0), RICH), tmp_path / f"{name}.json")
        out = tmp_path / f"{name}_rows.json"
        assert script.main([str(scene), "--model", str(model), "--methods", "exact", "--json", str(out)]) == 0
        (row,) = json.loads(out.read_text())
        assert row["changed"] is expect, row
        if expect:
            assert row["stacks_calibrated"] == 6 > row["stacks_paper"]
        else:
            assert row["predicted_paper_plan_s"] == row["predicted_calibrated_plan_s"]
    assert "plans change" in capsys.readouterr().out
