"""Arm motions during a drive (tamp.skills.alongside): the tuck starts with the drive, the motion
after it ends with it, half of it overlaps where the full overlap's sweep collides, and nothing
overlaps where no sweep is free; a Together's timing holds together."""

import numpy as np
import pytest

from tamp.motion.pipeline import TimedMotion
from tamp.motion.trajectory import TimedTrajectory
from tamp.skills.alongside import sweep, together
from tamp.skills.command import Motion, Together


def line(start, end, samples: int) -> np.ndarray:
    return np.linspace(np.asarray(start, float), np.asarray(end, float), samples)


def motion(group: str, q: np.ndarray, label: str) -> Motion:
    zeros = np.zeros_like(q)
    traj = TimedTrajectory(q, zeros, zeros)
    return Motion(group, "base" if group == "base" else "transit", TimedMotion("x", None, traj, 0.0, 0.0), label)


DRIVE = motion("base", line([0, 0, 0], [1, 0, 0], 1001), "drive")  # 1 s, x from 0 to 1 m
ARM_OUT, HOME, PRE = np.full(7, 0.5), np.zeros(7), np.full(7, -0.5)
TUCK = motion("arm", line(ARM_OUT, HOME, 301), "tuck")  # 0.3 s
TRANSIT = motion("arm", line(HOME, PRE, 401), "transit")  # 0.4 s


def moving_arm_blocked_before(x_free: float):
    """Whole-body validity: the arm may move (be off home, its endpoints) only once the base is past ``x_free``."""
    def is_valid(q: np.ndarray) -> bool:
        arm = q[3:]
        still = any(np.allclose(arm, p) for p in (ARM_OUT, HOME, PRE))
        return bool(still or q[0] >= x_free)
    return is_valid


def test_sweep_pairs_each_arm_sample_with_the_drive_and_holds_the_base_at_its_goal():
    drive, arm = line([0, 0, 0], [1, 0, 0], 11), line(HOME, PRE, 5)
    s = sweep(drive, arm, 8)
    assert s.shape == (5, 10)
    np.testing.assert_allclose(s[:, 0], [0.8, 0.9, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(s[:, 3:], arm)


def test_everything_free_tucks_as_the_drive_starts_and_ends_the_transit_with_it():
    t = together(DRIVE, TUCK, TRANSIT, lambda q: True)
    assert t is not None and t.arm == (TUCK, TRANSIT) and t.lead == 1
    assert t.offsets == pytest.approx((0.0, 0.6))
    assert t.duration_s == pytest.approx(1.0)
    assert t.in_sequence() == (TUCK, DRIVE, TRANSIT)


def test_a_blocked_full_overlap_falls_back_to_half_then_to_none():
    half = together(DRIVE, None, TRANSIT, moving_arm_blocked_before(0.7))  # full overlap starts at x = 0.6
    assert half is not None and half.offsets == pytest.approx((0.8,)) and half.lead == 0
    assert half.duration_s == pytest.approx(1.2)  # the transit ends 0.2 s after the drive
    assert together(DRIVE, TUCK, TRANSIT, moving_arm_blocked_before(0.9)) is None


def test_the_transit_waits_for_the_tuck_when_the_drive_is_short():
    short = motion("base", line([0, 0, 0], [0.5, 0, 0], 501), "short drive")  # 0.5 s
    t = together(short, TUCK, TRANSIT, lambda q: True)
    assert t is not None and t.offsets == pytest.approx((0.0, 0.3))  # not 0.1: the arm is busy until 0.3 s
    assert t.duration_s == pytest.approx(0.7)


def test_a_together_refuses_arm_motions_that_overlap_each_other():
    with pytest.raises(ValueError, match="before the one before it ends"):
        Together(DRIVE, (TUCK, TRANSIT), (0.0, 0.2))
    with pytest.raises(ValueError, match="one base drive"):
        Together(TUCK, (TRANSIT,), (0.0,))
