"""Both ruckig timings keep every 1 ms sample inside all limits and start and end at rest."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robots.config import arm_limits
from tamp.motion.limit_check import first_violation
from tamp.motion.timing import time_blended, time_stop_at_waypoints
from tamp.motion.toppra_reference import toppra_segments_duration, toppra_spline_duration
from tamp.motion.trajectory import BLENDED, STOP_AT_WAYPOINTS

LIM = arm_limits()
MID = (LIM.position_min + LIM.position_max) / 2
HALF = (LIM.position_max - LIM.position_min) / 2


def random_path(seed: int, n: int, spread: float = 0.7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return MID + rng.uniform(-spread, spread, (n, 7)) * HALF


def distance_to_polyline(q: np.ndarray, pts: np.ndarray) -> np.ndarray:
    best = np.full(len(q), np.inf)
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        d = b - a
        s = np.clip((q - a) @ d / (d @ d), 0, 1)
        best = np.minimum(best, np.linalg.norm(q - (a + np.outer(s, d)), axis=1))
    return best


def assert_at_rest_ends(traj, pts):
    assert np.allclose(traj.q[0], pts[0], atol=1e-12) and np.allclose(traj.q[-1], pts[-1], atol=1e-12)
    for arr in (traj.dq, traj.ddq):
        assert np.abs(arr[0]).max() < 1e-9 and np.abs(arr[-1]).max() < 1e-9


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 6))
def test_stop_timing_is_within_limits_and_on_the_segments(seed, n):
    pts = random_path(seed, n)
    traj = time_stop_at_waypoints(pts, LIM)
    assert traj.timing == STOP_AT_WAYPOINTS and traj.dt == 0.001
    assert first_violation(traj.q, traj.dq, traj.ddq, LIM, traj.dt) is None
    assert_at_rest_ends(traj, pts)
    assert distance_to_polyline(traj.q, pts).max() < 1e-9
    # it stops at every waypoint: each interior waypoint is a sample with zero velocity
    for p in pts[1:-1]:
        k = int(np.argmin(np.linalg.norm(traj.q - p, axis=1)))
        assert np.linalg.norm(traj.q[k] - p) < 1e-12 and np.abs(traj.dq[k]).max() < 1e-9


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 6))
def test_blended_timing_is_within_limits_and_not_slower(seed, n):
    pts = random_path(seed, n)
    traj = time_blended(pts, LIM)
    assert first_violation(traj.q, traj.dq, traj.ddq, LIM, traj.dt) is None
    assert_at_rest_ends(traj, pts)
    assert traj.requested == BLENDED
    if traj.timing == BLENDED:
        assert traj.duration <= time_stop_at_waypoints(pts, LIM).duration + 1e-9
    else:
        assert traj.note  # a fallback always says why


def test_blend_is_faster_on_a_gentle_corner_and_passes_the_waypoint_moving():
    pts = np.array([MID, MID + [0.8, 0.3, 0, 0.2, 0, 0, 0], MID + [1.6, 0.5, 0, 0.5, 0, 0, 0.3]])
    stop, blend = time_stop_at_waypoints(pts, LIM), time_blended(pts, LIM)
    assert blend.timing == BLENDED and not blend.fell_back
    assert blend.duration < 0.9 * stop.duration
    k = int(np.argmin(np.linalg.norm(blend.q - pts[1], axis=1)))
    assert np.linalg.norm(blend.dq[k]) > 0.5


def test_scaled_limits_give_a_proportionally_slower_trajectory():
    pts = random_path(3, 3)
    fast = time_stop_at_waypoints(pts, LIM)
    slow = time_stop_at_waypoints(pts, LIM.scaled(0.5))
    assert slow.duration == pytest.approx(2 * fast.duration, abs=0.005)


def test_ruckig_is_close_to_toppra_on_the_same_paths():
    for seed in range(5):
        pts = random_path(seed, 3)
        stop = time_stop_at_waypoints(pts, LIM).duration
        ref = toppra_segments_duration(pts, LIM)
        # jerk limits can only add time; for a Panda they add very little
        assert ref * 0.999 <= stop <= ref * 1.05
        assert toppra_spline_duration(pts, LIM) > 0


def test_single_segment_timings_agree():
    pts = random_path(9, 2)
    a, b = time_stop_at_waypoints(pts, LIM), time_blended(pts, LIM)
    assert np.array_equal(a.q, b.q) and b.timing == BLENDED


def test_blend_that_would_clip_an_obstacle_falls_back_to_the_safe_timing():
    pts = np.array([MID, MID + [0.9, 0.0, 0, 0.0, 0, 0, 0], MID + [0.9, 0.9, 0, 0.0, 0, 0, 0]])
    free = time_blended(pts, LIM)
    assert free.timing == BLENDED
    dev = distance_to_polyline(free.q, pts)
    centre = free.q[int(np.argmax(dev))]
    radius = 0.8 * dev.max()  # the blend passes through this ball, the segments do not
    assert dev.max() > 0.02

    def is_valid(q: np.ndarray) -> bool:
        return bool(np.linalg.norm(q - centre) > radius)

    traj = time_blended(pts, LIM, is_valid=is_valid, resolution=0.01)
    assert traj.timing == STOP_AT_WAYPOINTS and traj.fell_back
    assert "collides" in traj.note
    assert all(is_valid(q) for q in traj.q)
    assert first_violation(traj.q, traj.dq, traj.ddq, LIM, traj.dt) is None


def test_blended_base_timing_is_inside_the_base_limits_and_starts_and_ends_at_rest():
    """A base path around a box, timed through its waypoints: every 1 ms sample within the base limits."""
    from robots.config import base_limits
    from tamp.motion.pipeline import plan_timed_base_motion
    from tamp.motion.planning import seed_planners

    seed_planners(5)
    lim = base_limits()
    free = lambda s: bool(not (abs(s[0]) < 1.3 and abs(s[1]) < 0.8))  # noqa: E731
    start, goal = np.array([-2.5, 0.0, 0.0]), np.array([2.5, 0.0, 3.0])
    blend = plan_timed_base_motion(start, goal, free, lim, ((-4, 4), (-3, 3)), blended=True)
    stop = plan_timed_base_motion(start, goal, free, lim, ((-4, 4), (-3, 3)))
    tr = blend.trajectory
    assert len(blend.path.waypoints) > 2 and tr.requested == BLENDED
    assert first_violation(tr.q, tr.dq, tr.ddq, lim, tr.dt) is None
    assert np.all(tr.q >= lim.position_min) and np.all(tr.q <= lim.position_max)
    for k in (0, -1):
        assert np.abs(tr.dq[k]).max() < 1e-9 and np.abs(tr.ddq[k]).max() < 1e-9
    np.testing.assert_allclose(tr.q[0], start)
    assert tr.q[-1][:2] == pytest.approx(goal[:2]) and np.cos(tr.q[-1][2] - goal[2]) == pytest.approx(1.0)
    assert all(free(q) for q in tr.q)
    if tr.timing == BLENDED:
        assert tr.duration < stop.trajectory.duration
    else:
        assert tr.note  # a fallback says why


def test_via_velocities_stay_strictly_inside_the_velocity_limits():
    # t * speed on the binding axis rounded past the limit once and ruckig refused the blend with a
    # RuckigError (a crash on generated scene n12 H5 seed 9241): vias keep a relative 1e-9 margin
    from robots.config import base_limits
    from tamp.motion.timing import VIA_MARGIN, time_blended, via_velocities

    lim = base_limits()
    rng = np.random.default_rng(5)
    for _ in range(200):
        pts = np.cumsum(rng.normal(0.0, 1.5, size=(5, 3)), axis=0)
        pts[:, :2] += rng.choice([-1.0, 1.0], size=(5, 2)) * 1e-3
        vias = via_velocities(pts, lim)
        assert np.all(np.abs(vias) <= lim.velocity * (1 - VIA_MARGIN) + 1e-18)
    square = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0], [0.0, 2.0, 0.0]])  # axis-aligned bisectors
    assert time_blended(square, lim).duration > 0


def test_blended_base_drives_stay_inside_the_limits_at_the_sample_grid():
    """Sampled blends are continuous at ruckig's phase and segment boundaries: ruckig's own boundary
    states are ~1e-8 off the integrated profile, a step that reads as ~10 m/s^3 of finite-difference
    jerk at 1 kHz and sent 12 of 700 drives of a sweep to stop timing (4 of these 300 paths)."""
    from robots.config import base_limits
    from tamp.motion.limit_check import first_violation
    from tamp.motion.timing import time_blended

    lim = base_limits()
    rng = np.random.default_rng(0)
    for _ in range(300):
        pts = np.cumsum(rng.normal(0, 1.0, (int(rng.integers(3, 7)), 3)) * [1.5, 1.5, 1.0], axis=0)
        pts[:, 2] = np.clip(pts[:, 2], -3.0, 3.0)  # inside the yaw bounds
        traj = time_blended(pts, lim)
        assert "breaks a limit" not in traj.note, traj.note
        assert first_violation(traj.q, traj.dq, traj.ddq, lim, traj.dt) is None


def test_blended_many_waypoint_base_drives_keep_the_jerk_limit():
    """Paths of many short segments (as RRT gives around the table): the drift correction at each
    segment's end is smooth, so finite-difference jerk stays inside the limit (a linear ramp broke
    the 5 m/s^3 limit by 0.03-0.2 % in 2 of these 40 paths, and such drives fell back to stop timing)."""
    from robots.config import base_limits
    from tamp.motion.limit_check import first_violation
    from tamp.motion.timing import time_blended

    lim = base_limits()
    rng = np.random.default_rng(1)
    for _ in range(40):
        pts = np.cumsum(rng.uniform(-0.6, 0.6, (int(rng.integers(6, 16)), 3)), axis=0) + [0.0, -1.0, 1.5]
        traj = time_blended(pts, lim)
        assert "breaks a limit" not in traj.note, traj.note
        assert first_violation(traj.q, traj.dq, traj.ddq, lim, traj.dt) is None


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 300), step=st.floats(0.0005, 0.05),
       resolution=st.floats(0.001, 0.1), bad=st.integers(-1, 299))
def test_first_invalid_sample_checks_no_farther_apart_than_the_resolution(seed, n, step, resolution, bad):
    """The samples checked start at the first and end at the last; between two checked samples the
    path stays within ``resolution`` of the earlier one; the answer is the first checked invalid one."""
    from tamp.motion.timing import first_invalid_sample

    q = np.cumsum(np.random.default_rng(seed).normal(0.0, step, (n, 7)), axis=0)
    checked: list[int] = []

    def is_valid(x: np.ndarray) -> bool:
        checked.append(int(np.flatnonzero((q == x).all(axis=1))[0]))
        return checked[-1] < bad or bad < 0

    found = first_invalid_sample(q, is_valid, resolution)
    assert checked[0] == 0 and checked == sorted(set(checked))
    for j, k in zip(checked[:-1], checked[1:], strict=True):
        assert np.linalg.norm(q[j + 2:k + 1] - q[j], axis=1).max(initial=0.0) <= resolution
        assert k == n - 1 or np.linalg.norm(q[k + 1] - q[j]) > resolution
    if found is None:
        assert checked[-1] == n - 1 and (bad < 0 or bad > n - 1)
    else:
        assert found == checked[-1] and found >= bad >= 0 and all(c < bad for c in checked[:-1])


def _checked_by_the_plain_loop(q: np.ndarray, resolution: float) -> list[int]:
    """The samples the one-at-a-time loop (before the windowed search) checks, all valid."""
    out, last = [0], q[0]
    for k in range(1, len(q)):
        if k == len(q) - 1 or np.linalg.norm(q[k + 1] - last) > resolution:
            out.append(k)
            last = q[k]
    return out


@pytest.mark.parametrize("n", [2, 63, 64, 65, 66, 129, 130, 131])
@pytest.mark.parametrize("resolution", [0.5, 62.0, 63.0, 64.0, 65.0, 128.0])
def test_first_invalid_sample_checks_what_the_plain_loop_checks_at_the_window_edges(n, resolution):
    """Unit steps along one joint (exact in floating point): the checks land at the window's edges
    (64 samples) and on exact ties with the resolution, where an off-by-one would show."""
    from tamp.motion.timing import first_invalid_sample

    q = np.zeros((n, 7))
    q[:, 0] = np.arange(n)
    checked: list[int] = []

    def is_valid(x: np.ndarray) -> bool:
        checked.append(int(x[0]))
        return True

    assert first_invalid_sample(q, is_valid, resolution) is None
    assert checked == _checked_by_the_plain_loop(q, resolution)
