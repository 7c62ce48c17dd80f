"""Level arm paths: a held stack's tilt, its projection onto level configurations, and paths kept level."""

import numpy as np
import pytest

from robots.config import load_robot_config
from tamp.motion.level import (
    BRANCH_GAP,
    PROJECT_TO,
    SEGMENT_TO,
    LevelHold,
    TiltError,
    branch_gap,
    level_path,
    level_walk,
    levelled,
    tilt_sine,
    tilt_sines,
)
from tamp.motion.planning import PlannedPath, PlanStats, segment_states

CONFIG = load_robot_config()
BOUNDS = (CONFIG.arm.position_min, CONFIG.arm.position_max)
HOME = np.asarray(CONFIG.home, dtype=float)  # the hand pointing straight down
HOLD = LevelHold(np.array([[0.0, 0.0, -1.0]]), 0.09)  # a top-grasped object: its z axis is the TCP's -z
RES = 0.02


def _path(*qs) -> PlannedPath:
    return PlannedPath(np.array(qs, dtype=float), PlanStats("test", True))


def _max_tilt(path: PlannedPath, resolution: float = 0.004) -> float:
    wp = path.waypoints
    return max(tilt_sine(q, HOLD) for a, b in zip(wp[:-1], wp[1:], strict=True) for q in segment_states(a, b, resolution))


def _level_goal() -> np.ndarray:
    """A level configuration whose straight line from home tilts the object beyond the limit."""
    goal = levelled(HOME + np.array([1.2, 0.3, 0.8, 0.4, -1.0, 0.2, -1.5]), HOLD, BOUNDS)
    assert goal is not None
    return goal


def test_the_tilt_is_zero_with_the_hand_down_and_grows_with_a_wrist_bend():
    assert tilt_sine(HOME, HOLD) == pytest.approx(0.0, abs=1e-12)
    bent = HOME.copy()
    bent[5] += 0.3  # joint 6 pitches the hand by its own angle here
    assert tilt_sine(bent, HOLD) == pytest.approx(np.sin(0.3), abs=1e-6)
    upside_down = LevelHold(np.array([[0.0, 0.0, 1.0]]), 0.09)
    assert tilt_sine(HOME, upside_down) == 1.0


def test_a_hold_needs_unit_axes_and_a_tilt_sine_below_one():
    with pytest.raises(ValueError):
        LevelHold(np.array([[0.0, 0.0, -2.0]]), 0.09)
    with pytest.raises(ValueError):
        LevelHold(np.array([[0.0, 0.0, -1.0]]), 1.0)
    with pytest.raises(ValueError):
        LevelHold(np.zeros((0, 3)), 0.09)


@pytest.mark.parametrize("seed", range(12))
def test_levelled_brings_a_tilted_configuration_within_its_target_inside_the_limits(seed):
    rng = np.random.default_rng(seed)
    q = np.clip(HOME + rng.uniform(-0.6, 0.6, 7), *BOUNDS)
    p = levelled(q, HOLD, BOUNDS)
    assert p is not None
    assert tilt_sine(p, HOLD) <= PROJECT_TO * HOLD.max_sin + 1e-12
    assert np.all(p >= BOUNDS[0]) and np.all(p <= BOUNDS[1])
    assert np.linalg.norm(p - q) < 2.0 * np.arcsin(min(1.0, tilt_sine(q, HOLD))) + 0.05  # a small correction


def test_levelled_holds_a_joint_at_its_limit_and_corrects_with_the_others():
    """A state of a box transfer (generated scene n12 H4 seed 10662) tilted 37 deg: the least-norm
    steps run a joint into its limit, and clipping them there left the tilt uncorrected."""
    q = np.array([-1.2, -0.2, 1.26, -2.54, -1.56, 3.43, -0.86])
    assert tilt_sine(q, HOLD) > 0.6
    p = levelled(q, HOLD, BOUNDS)
    assert p is not None and tilt_sine(p, HOLD) <= PROJECT_TO * HOLD.max_sin + 1e-12
    assert np.all(p >= BOUNDS[0]) and np.all(p <= BOUNDS[1])


def test_a_level_path_comes_back_as_it_was():
    path = _path(HOME, HOME + np.array([0.5, 0, 0, 0, 0, 0, 0.5]))  # joints 1 and 7 turn about the vertical
    assert level_path(path, HOLD, lambda q: True, BOUNDS, RES) is path


def test_a_tilting_straight_line_is_levelled_densely_between_its_own_ends():
    goal = _level_goal()
    line = _path(HOME, goal)
    assert _max_tilt(line) > HOLD.max_sin  # the straight line would spill the riders
    checked = []
    out = level_path(line, HOLD, lambda q: checked.append(q) or True, BOUNDS, RES)
    assert np.array_equal(out.waypoints[0], HOME) and np.array_equal(out.waypoints[-1], goal)
    assert _max_tilt(out) <= SEGMENT_TO * HOLD.max_sin + 1e-3  # between its waypoints too, at 4 mrad
    assert 2 < len(out.waypoints) < 20 and len(checked) > 50  # reduced, and collision-checked


def test_a_levelled_path_that_collides_is_refused():
    goal = _level_goal()
    blocked = lambda q: not (0.5 < q[0] < 0.7)  # noqa: E731  joint 1 passes this band on any path between them
    with pytest.raises(TiltError, match="collides"):
        level_path(_path(HOME, goal), HOLD, blocked, BOUNDS, RES)


def test_a_level_walk_within_a_branch_ends_on_its_goal():
    """One walk drifts off the line as each step is projected (0.11 rad here); walking again from
    where it ended reaches the goal, whose own straight line is then level."""
    goal = _level_goal()
    assert np.array_equal(level_walk(HOME, goal, HOLD, BOUNDS), goal)
    rng = np.random.default_rng(1)
    for _ in range(6):
        other = levelled(np.clip(HOME + rng.uniform(-1.5, 1.5, 7), *BOUNDS), HOLD, BOUNDS)
        if other is not None:
            assert branch_gap(HOME, other, HOLD, BOUNDS) == 0.0


def test_the_branch_gap_is_zero_for_a_level_line_small_within_a_branch_and_large_across_a_wrist_flip():
    turned = HOME + np.array([0.5, 0, 0, 0, 0, 0, 0.5])
    assert branch_gap(HOME, turned, HOLD, BOUNDS, RES) == 0.0
    assert branch_gap(HOME, _level_goal(), HOLD, BOUNDS, RES) < BRANCH_GAP
    # a box transfer's ends, level in two wrist branches (generated scene n12 H4 seed 10662)
    start = levelled(np.array([-1.23, -0.24, 1.31, -2.69, -2.69, 3.70, -2.24]), HOLD, BOUNDS)
    goal = levelled(np.array([-0.19, -0.58, 0.71, -3.07, 0.65, 2.51, 1.45]), HOLD, BOUNDS)
    assert branch_gap(start, goal, HOLD, BOUNDS, RES) > BRANCH_GAP


def test_every_axis_of_the_hold_is_levelled_not_only_the_held_objects():
    """A rider sitting 2 deg off the held object: both end within the target (1.5 deg here)."""
    off = np.array([np.sin(np.radians(2.0)), 0.0, -np.cos(np.radians(2.0))])
    hold = LevelHold(np.array([[0.0, 0.0, -1.0], off]), 0.09)
    bent = HOME.copy()
    bent[5] += 0.2
    p = levelled(bent, hold, BOUNDS)
    assert p is not None and tilt_sine(p, hold) <= PROJECT_TO * hold.max_sin + 1e-12


def test_a_configuration_outside_the_limits_comes_back_inside_them():
    outside = HOME.copy()
    outside[0] = BOUNDS[1][0] + 0.3  # level, but beyond joint 1's limit
    p = levelled(outside, HOLD, BOUNDS)
    assert p is not None and np.all(p <= BOUNDS[1]) and np.all(p >= BOUNDS[0])


def test_a_path_within_the_allowed_tilt_that_cannot_be_projected_comes_back_as_it_was():
    """Its start tilts 0.9 of the allowed (beyond what a projected segment may reach), as a grasp
    in physics can leave it: the timing accepts the path, so levelling must not refuse it."""
    start = HOME.copy()
    start[5] += np.arcsin(0.9 * HOLD.max_sin)
    turned = start + np.array([0.4, 0, 0, 0, 0, 0, 0.4])  # joints 1 and 7: the tilt stays as it is
    path = _path(start, turned)
    assert SEGMENT_TO * HOLD.max_sin < _max_tilt(path) <= HOLD.max_sin
    assert level_path(path, HOLD, lambda q: True, BOUNDS, RES) is path


def test_a_tilt_sine_is_one_for_an_axis_at_or_below_the_horizontal():
    z = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    assert np.allclose(tilt_sines(z), [0.0, 0.6, 1.0, 1.0])


def test_a_joint_motion_with_a_hold_is_planned_level_or_refused_across_wrist_branches():
    """plan_timed_joint_motion(level=...): a tilting straight line comes back levelled (and timed
    stopping at its waypoints); a goal level only in another wrist branch is refused before any
    sampling."""
    from robots.config import arm_limits
    from tamp.motion.pipeline import plan_timed_joint_motion
    from tamp.motion.trajectory import STOP_AT_WAYPOINTS

    goal = _level_goal()
    m = plan_timed_joint_motion(HOME, goal, lambda q: True, arm_limits(), level=HOLD)
    assert m.path.stats.planner.endswith("+level") and m.trajectory.timing == STOP_AT_WAYPOINTS
    assert max(tilt_sine(q, HOLD) for q in m.trajectory.q[::4]) <= HOLD.max_sin
    start = levelled(np.array([-1.23, -0.24, 1.31, -2.69, -2.69, 3.70, -2.24]), HOLD, BOUNDS)
    other = levelled(np.array([-0.19, -0.58, 0.71, -3.07, 0.65, 2.51, 1.45]), HOLD, BOUNDS)
    with pytest.raises(TiltError, match="another wrist branch"):
        plan_timed_joint_motion(start, other, lambda q: True, arm_limits(), level=HOLD)
    plain = plan_timed_joint_motion(start, other, lambda q: True, arm_limits())  # without the hold: planned
    assert plain.path.stats.straight_line


def test_a_chord_that_stays_level_but_collides_is_split():
    """Joints 1 and 7 turn about the vertical here, so every chord between these states is level;
    the one from the first to the last crosses a blocked region the polyline goes round."""
    from tamp.motion.level import _reduce

    a, b, c = HOME.copy(), HOME.copy(), HOME.copy()
    b[0] += 1.0
    c[0] += 1.0
    c[6] += 1.0
    pts = np.vstack([segment_states(a, b, RES)[:-1], segment_states(b, c, RES)])
    blocked = lambda q: not (abs((q[0] - HOME[0]) - (q[6] - HOME[6])) < 0.2 and 0.3 < q[0] - HOME[0] < 0.7)  # noqa: E731
    assert all(blocked(q) for q in pts)
    keep = _reduce(pts, HOLD, blocked, RES)
    assert len(keep) >= 3 and all(blocked(q) for i, j in zip(keep[:-1], keep[1:], strict=True)
                                  for q in segment_states(pts[i], pts[j], RES))
    assert _reduce(pts, HOLD, lambda q: True, RES) == [0, len(pts) - 1]


def test_across_branches_takes_two_level_segments_through_a_level_midpoint_or_says_why_not():
    from tamp.motion.level import across_branches

    goal = _level_goal()  # its straight line tilts 0.18: through a levelled midpoint both halves are level
    path = across_branches(HOME, goal, HOLD, lambda q: True, BOUNDS, RES)
    assert len(path.waypoints) == 3 and np.array_equal(path.waypoints[0], HOME) and np.array_equal(path.waypoints[-1], goal)
    assert _max_tilt(path) <= SEGMENT_TO * HOLD.max_sin + 1e-3
    mid = path.waypoints[1]
    with pytest.raises(TiltError, match="collides"):
        across_branches(HOME, goal, HOLD, lambda q: float(np.linalg.norm(q - mid)) > 0.05, BOUNDS, RES)
    start = levelled(np.array([-1.23, -0.24, 1.31, -2.69, -2.69, 3.70, -2.24]), HOLD, BOUNDS)
    other = levelled(np.array([-0.19, -0.58, 0.71, -3.07, 0.65, 2.51, 1.45]), HOLD, BOUNDS)
    with pytest.raises(TiltError, match="tilts"):
        across_branches(start, other, HOLD, lambda q: True, BOUNDS, RES)
