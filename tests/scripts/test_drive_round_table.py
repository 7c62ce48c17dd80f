"""scripts/drive_round_table.py: the same pairs driven with and without the ring routes."""

import importlib.util
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"
DEMO = Path(__file__).resolve().parents[2] / "scenes" / "builtin" / "demo_6.json"


def load(name):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(name, module)
    spec.loader.exec_module(sys.modules[name])
    return sys.modules[name]


def test_cross_side_drives_take_the_ring_and_same_side_drives_are_unchanged():
    script = load("drive_round_table")
    rows = script.measure(str(DEMO), pairs=16, seed=3)
    cross = [r for r in rows if r["cross_side"]]
    same = [r for r in rows if not r["cross_side"]]
    assert cross and same
    assert all(r["routes"].get("planner") == "route" for r in cross if "duration_s" in r["routes"])
    assert all(r["routes"]["duration_s"] == r["sampled"]["duration_s"] for r in same)
    out = script.summary(rows)
    assert out["same_side"]["ratio_of_means"] == 1.0
    assert set(out["cross_side"]) >= {"drives", "sampled", "routes", "ratio_of_means"}
