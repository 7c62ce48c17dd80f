"""`tamp bench-motion` (tamp/bench_motion.py): small runs export trajectories that pass
`tamp check-trajectory` (file by file and as one run); bad arguments are refused."""

import json


def test_bench_motion_runs_small_and_exports_valid_trajectories(cli, tmp_path):
    out = tmp_path / "bench.json"
    code, _, _ = cli(["bench-motion", "--queries", "2", "--seed", "3", "--objects", "6",
                      "--pairs-per-scene", "1", "--export", str(tmp_path / "exp"), "-o", str(out)])
    assert code == 0
    summary = json.loads(out.read_text())
    pp = summary["pick_place"]
    assert pp["reachable"] + pp["outcomes"].get("unreachable", 0) == 2
    assert summary["limit_violations"] == 0
    assert summary["collision_methods"]["agree"] == summary["collision_methods"]["states"] > 0
    manifests = sorted((tmp_path / "exp").glob("query_*/manifest.json"))
    assert len(manifests) == pp["succeeded"]
    for manifest in manifests:
        events = json.loads(manifest.read_text())["events"]
        types = [e["type"] for e in events]
        assert types[:3] == ["base_trajectory", "gripper", "arm_trajectory"]  # drive, open, transit
        actions = [e["action"] for e in events if e["type"] == "gripper"]
        assert actions == ["move", "grasp", "move"]  # open, grasp, release
        files = [manifest.parent / e["csv"] for e in events if e["type"] == "arm_trajectory"]
        code, _, err = cli(["check-trajectory", *map(str, files)])
        assert code == 0, err
        code, _, err = cli(["check-trajectory", "--run", str(manifest.parent)])  # one program too
        assert code == 0, err


def test_bench_motion_rejects_bad_arguments(cli):
    code, _, err = cli(["bench-motion", "--queries", "0"])
    assert code == 2 and "--queries" in err
    code, _, err = cli(["bench-motion", "--queries", "1", "--planner", "AStar"])
    assert code == 2 and "RRTConnect" in err
