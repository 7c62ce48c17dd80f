"""Ring routes round the table: on the ring, the shorter way, and used by base planning when the straight line is blocked."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tamp.motion.planning import first_invalid_on_path, plan_base_path
from tamp.skills.routes import ring, ring_route

CENTER, HALF = (0.5, -0.2), (1.5, 0.4)


def on_ring(p, offset, cut=0.3, tol=1e-9) -> bool:
    poly = ring(CENTER, HALF, offset, cut)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        d = b - a
        s = np.clip((p - a) @ d / (d @ d), 0, 1)
        if np.linalg.norm(p - (a + s * d)) < tol:
            return True
    return False


def test_ring_is_a_cut_rectangle_outside_the_table():
    poly = ring(CENTER, HALF, 0.7, 0.3) - CENTER
    assert len(poly) == 8
    assert np.allclose(np.abs(poly).max(axis=0), [HALF[0] + 0.7, HALF[1] + 0.7])
    inside = (np.abs(poly[:, 0]) < HALF[0] + 0.7 - 1e-9) & (np.abs(poly[:, 1]) < HALF[1] + 0.7 - 1e-9)
    assert not inside.any()  # every vertex on the rectangle's boundary


@settings(max_examples=60, deadline=None)
@given(a=st.floats(0, 1), b=st.floats(0, 1), off=st.sampled_from([0.7, 0.85, 1.0]))
def test_a_route_lies_on_the_ring_and_takes_the_shorter_way(a, b, off):
    # two standing poses 0.35 m outside the table's edge, anywhere round it
    def standing(u):
        hx, hy = HALF[0] + 0.35, HALF[1] + 0.35
        t = u * 4 * (hx + hy)
        for length, start, d in ((2 * hx, (-hx, -hy), (1, 0)), (2 * hy, (hx, -hy), (0, 1)),
                                 (2 * hx, (hx, hy), (-1, 0)), (2 * hy, (-hx, hy), (0, -1))):
            if t <= length:
                return np.array(start) + t * np.array(d) + CENTER
            t -= length
        return np.array((-hx, -hy)) + CENTER

    s, g = standing(a), standing(b)
    route = ring_route(s, g, CENTER, HALF, off)
    assert all(on_ring(p, off) for p in route)
    length = np.linalg.norm(np.diff(route, axis=0), axis=1).sum()
    perimeter = np.linalg.norm(np.diff(np.vstack([ring(CENTER, HALF, off)] * 2)[:9], axis=0), axis=1).sum()
    assert length <= perimeter / 2 + 1e-9  # along the ring the shorter way
    diagonal = ring_route(s, g, CENTER, HALF, off, straight_out=False)
    assert all(on_ring(p, off) for p in diagonal) and len(diagonal) <= len(route)


def test_base_planning_drives_round_a_table_on_the_route():
    """A drive from one long side of a table to the other: the straight line is blocked, the ring
    route is free and is taken (not the sampling planner's path); a blocked route falls back to it."""
    hx, hy = HALF
    robot = 0.3

    def free(q):
        x, y = q[0] - CENTER[0], q[1] - CENTER[1]
        return bool(abs(x) > hx + robot or abs(y) > hy + robot)

    start = np.array([CENTER[0] + 0.6, CENTER[1] - hy - 0.35, np.pi / 2])
    goal = np.array([CENTER[0] - 0.4, CENTER[1] + hy + 0.35, -np.pi / 2])
    bounds = ((-3.0, 4.0), (-2.5, 2.5))

    def routes(s, g):
        return [ring_route(s[:2], g[:2], CENTER, HALF, 0.7)]

    assert ring_route(start[:2], goal[:2], CENTER, HALF, 0.7)[:, 0].max() > CENTER[0] + hx  # round the +x end
    res = plan_base_path(start, goal, free, bounds, yaw_bounds=(-2 * np.pi, 2 * np.pi), routes=routes)
    assert res.stats.planner == "route"
    assert first_invalid_on_path(res.waypoints, free, 0.005) is None
    np.testing.assert_allclose(res.waypoints[0], start)
    assert np.allclose(res.waypoints[-1][:2], goal[:2]) and np.isclose(np.cos(res.waypoints[-1][2] - goal[2]), 1.0)
    blocked = lambda q: free(q) and not (abs(q[0] - CENTER[0] - hx - 0.7) < 0.3 and abs(q[1] - CENTER[1]) < 0.3)  # noqa: E731
    fallback = plan_base_path(start, goal, blocked, bounds, yaw_bounds=(-2 * np.pi, 2 * np.pi), routes=routes)
    assert fallback.stats.planner != "route"
    assert first_invalid_on_path(fallback.waypoints, blocked, 0.02) is None  # at the planning resolution
