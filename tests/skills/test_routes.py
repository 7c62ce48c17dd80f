"""Ring routes round the table: on the ring, the shorter way, and used by base planning when the straight line is blocked."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tamp.motion.planning import first_invalid_on_path, plan_base_path
from tamp.skills.routes import exit_routes, ring, ring_route

CENTER, HALF = (0.5, -0.2), (1.5, 0.4)


def on_ring(p, offset, cut=0.3, tol=1e-9) -> bool:
    poly = ring(CENTER, HALF, offset, cut)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        d = b - a
        s = np.clip((p - a) @ d / (d @ d), 0, 1)
        if np.linalg.norm(p - (a + s * d)) < tol:
            return True
    return False


def off_the_table(q, robot: float = 0.3) -> bool:
    """A base ``robot`` m in radius (a square) is clear of the table."""
    x, y = q[0] - CENTER[0], q[1] - CENTER[1]
    return bool(abs(x) > HALF[0] + robot or abs(y) > HALF[1] + robot)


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
    free = off_the_table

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


def test_exit_routes_leave_the_ring_for_the_goal_shortest_first():
    """From the far side of the table to a point beyond its other side: every candidate runs on
    the ring and then straight to the goal, shortest first, both ways round."""
    hx, hy = HALF
    start = (CENTER[0] + 0.4, CENTER[1] - hy - 0.7)
    goal = (CENTER[0] + 0.3, CENTER[1] + hy + 5.0)
    routes = exit_routes(start, goal, CENTER, HALF, 0.7)
    assert routes and all(on_ring(p, 0.7) for xy in routes for p in xy)
    lengths = [np.linalg.norm(np.diff(np.vstack([start, xy, goal]), axis=0), axis=1).sum() for xy in routes]
    assert lengths == sorted(lengths)
    ends = {int(np.sign(xy[-1][0] - CENTER[0])) for xy in routes if abs(xy[-1][0] - CENTER[0]) > hx}
    assert ends == {-1, 1}  # round either end of the table


def test_base_planning_leaves_the_table_on_an_exit_route():
    """A drive from the table's far side to a goal beyond its other side takes the shortest free
    exit route (not the sampling planner), and the reverse drive the same way back."""
    hx, hy = HALF
    free = off_the_table

    start = np.array([CENTER[0] + 0.9, CENTER[1] - hy - 0.35, np.pi / 2])
    goal = np.array([CENTER[0] + 0.3, CENTER[1] + hy + 5.0, np.pi / 2])
    bounds = ((-5.0, 6.0), (-3.0, 7.0))

    def routes(s, g):
        at_table = s[1] < CENTER[1] + hy + 1.0
        a, b = (s, g) if at_table else (g, s)
        out = exit_routes(a[:2], b[:2], CENTER, HALF, 0.7)
        return out if at_table else [xy[::-1] for xy in out]

    there = plan_base_path(start, goal, free, bounds, yaw_bounds=(-2 * np.pi, 2 * np.pi), routes=routes)
    assert there.stats.planner == "route"
    assert first_invalid_on_path(there.waypoints, free, 0.005) is None
    assert there.waypoints[:, 0].max() > CENTER[0] + hx  # round the +x end, the nearer one
    back = plan_base_path(goal, start, free, bounds, yaw_bounds=(-2 * np.pi, 2 * np.pi), routes=routes)
    assert back.stats.planner == "route"
    assert first_invalid_on_path(back.waypoints, free, 0.005) is None
    np.testing.assert_allclose(back.waypoints[1:-1][::-1, :2], there.waypoints[1:-1, :2])


def test_table_routes_offer_exits_between_the_table_and_a_pose_away_from_it():
    """table_routes: exit routes (reversed for the drive back) between a standing pose at the table
    and one far from it, ring routes between two sides, nothing along one side or far from it."""
    from types import SimpleNamespace

    from tamp.skills.routes import table_routes

    table = SimpleNamespace(center=CENTER, size=(2 * HALF[0], 2 * HALF[1]))
    routes = table_routes(SimpleNamespace(layout=SimpleNamespace(table=table)))
    hx, hy = HALF
    near = np.array([CENTER[0] + 0.4, CENTER[1] - hy - 0.6, np.pi / 2])
    away = np.array([CENTER[0], CENTER[1] + hy + 5.0, np.pi / 2])
    out = routes(near, away)
    assert out and all(any(on_ring(p, off) for off in (0.7, 0.85, 1.0)) for xy in out for p in xy)
    assert [xy[::-1].tolist() for xy in out] == [xy.tolist() for xy in routes(away, near)]
    other_side = np.array([CENTER[0] - 0.4, CENTER[1] + hy + 0.6, -np.pi / 2])
    assert len(routes(near, other_side)) == 6  # the ring routes: 3 offsets x 2 ways onto the ring
    assert routes(near, near + np.array([0.3, 0.0, 0.0])) == []
    assert routes(away, away + np.array([1.0, 0.0, 0.0])) == []


def test_a_drive_away_from_the_table_backs_out_first_where_it_must():
    """From the cabinet's side of the table, with sideways motion forbidden near the table (an arm
    reaching over it would sweep its objects), the drive backs straight out to the ring first."""
    hx, hy = HALF
    start = np.array([CENTER[0] + 0.2, CENTER[1] + hy + 0.35, -np.pi / 2])
    goal = np.array([CENTER[0] + 2.5, CENTER[1] + hy + 5.0, -np.pi / 2])

    def free(q):
        near = q[1] - (CENTER[1] + hy) < 0.6
        return bool(not near or abs(q[0] - start[0]) < 0.05)

    def routes(s, g):
        return exit_routes(s[:2], g[:2], CENTER, HALF, 0.7)

    assert len(routes(start, goal)[0]) == 1  # the shortest: straight out to the ring, then to the goal
    res = plan_base_path(start, goal, free, ((-5.0, 6.0), (-3.0, 7.0)), yaw_bounds=(-2 * np.pi, 2 * np.pi),
                         routes=routes, attempts=0)
    assert res.stats.planner == "route" and len(res.waypoints) == 3
    np.testing.assert_allclose(res.waypoints[1, :2], [start[0], CENTER[1] + hy + 0.7])
