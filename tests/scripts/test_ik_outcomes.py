"""scripts/ik_outcomes.py counts every binding's solve_ik calls by outcome and puts the functions back."""

import numpy as np
import pytest

from robots.config import load_robot_config
from robots.ik import IKFailure
from robots.kinematics import rot_x, transform


def test_ik_outcomes_counts_each_outcome_and_restores_solve_ik(load_script):
    load_script("profile_run")  # the script imports its entry-point lookup from there
    script = load_script("ik_outcomes")
    import robots.ik as ik
    import tamp.motion.world_kinematics as wk

    before = (ik.solve_ik, wk.solve_ik)
    arm = load_robot_config().arm
    reachable = transform(rot_x(np.pi), (0.55, 0.0, 0.8))
    behind = transform(rot_x(0.0), (0.20, 0.0, 0.60))  # the hand pointing back into the mount
    with script.ik_outcomes() as out:
        assert wk.solve_ik is not before[1]  # every module's binding, not only robots.ik's
        ik.solve_ik(reachable, (0, 0, 0), arm)
        with pytest.raises(IKFailure):
            wk.solve_ik(reachable, (0, 0, 0), arm, is_valid=lambda q: False, attempts=2)
        with pytest.raises(IKFailure) as exc:
            ik.solve_ik(behind, (0, 0, 0), arm, attempts=2)
    assert out["solved"][0] == 1 and out["solved"][2] >= 1 and out["collision"][0] == 1
    assert out[exc.value.reason][0] == 1 and sum(row[0] for row in out.values()) == 3
    assert (ik.solve_ik, wk.solve_ik) == before
