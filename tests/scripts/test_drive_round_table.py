"""scripts/drive_round_table.py: the same pairs driven with and without the ring routes."""

from pathlib import Path

DEMO = Path(__file__).resolve().parents[2] / "scenes" / "builtin" / "demo_6.json"


def test_cross_side_drives_take_the_ring_and_same_side_drives_are_unchanged(load_script):
    script = load_script("drive_round_table")
    rows = script.measure(str(DEMO), pairs=16, seed=3)
    cross = [r for r in rows if r["cross_side"]]
    same = [r for r in rows if not r["cross_side"]]
    assert cross and same
    assert all(r["routes"].get("planner") == "route" for r in cross if "duration_s" in r["routes"])
    assert all(r["routes"]["duration_s"] == r["sampled"]["duration_s"] for r in same)
    out = script.summary(rows)
    assert out["same_side"]["ratio_of_means"] == 1.0
    assert set(out["cross_side"]) >= {"drives", "sampled", "routes", "ratio_of_means"}


def test_drives_to_and_from_the_cabinet_take_an_exit_route_where_the_straight_line_is_blocked(load_script):
    script = load_script("drive_round_table")
    rows = script.measure(str(DEMO), pairs=0, seed=3, cabinet_pairs=8)
    assert rows and all(r["cabinet"] and not r["cross_side"] for r in rows)
    blocked = [r for r in rows if r["sampled"].get("planner") not in (None, "straight_line")]
    assert blocked  # some start on the table's far side
    assert all(r["routes"].get("planner") == "route" for r in blocked)
    out = script.summary(rows)
    assert out["cabinet"]["drives"] == len([r for r in rows if "duration_s" in r["routes"] and "duration_s" in r["sampled"]])
