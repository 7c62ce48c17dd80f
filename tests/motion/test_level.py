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
