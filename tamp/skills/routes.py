"""Drives round the table along a ring of straight lines outside its edges, corners cut.

The sampling planner's paths round the table kept 3-13 waypoints hugging its corners, and their
timing slowed at every one: on the same pairs of standing poses the ring's drives take 0.82-0.84x
as long on average, and the worst 8.8-10.7 s instead of 11.8-17.8 s (three generated tables,
scripts/drive_round_table.py). A ring route is one candidate path per ring offset, tried
(densely checked) after the straight line and before the sampling planner
(:func:`tamp.motion.planning.plan_base_path`'s ``routes``), for drives between two sides of the table.

Drives between the table and a pose away from it (the cabinet) leave the ring where the straight
line to the goal is free (:func:`exit_routes`): a carry from the far side of the table to the
cabinet with the arm out, where the sampling planner's path wound and turned the base half a turn
and back, took 11.8-13.7 s (generated scene n15 H5 seed 10401, `hrl`).
"""

from __future__ import annotations

import numpy as np

from tamp.skills.candidates import side_of

RING_OFFSETS = (0.7, 0.85, 1.0)  # m from the table's edges to the base's centre on the ring
CORNER_CUT = 0.3  # m each corner of the ring is cut back along both of its edges


def ring(center, half_size, offset: float, cut: float = CORNER_CUT) -> np.ndarray:
    """The ring's vertices (counter-clockwise, from the -x, -y corner's cut): a rectangle ``offset``
    outside the table's edges with each corner cut ``cut`` back along both edges."""
    hx, hy = float(half_size[0]) + offset, float(half_size[1]) + offset
    cut = min(cut, hx, hy)
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    out = []
    for k, c in enumerate(corners):
        before, after = corners[k - 1], corners[(k + 1) % 4]
        out += [c + cut * (before - c) / np.linalg.norm(before - c), c + cut * (after - c) / np.linalg.norm(after - c)]
    return np.asarray(out) + np.asarray(center, dtype=float)[:2]


def _project(poly: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, float]:
    """The nearest point of the closed polygon ``poly`` to ``xy`` and its distance along the polygon from vertex 0."""
    best, best_d, best_t, run = None, np.inf, 0.0, 0.0
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        d = b - a
        length = float(np.linalg.norm(d))
        s = float(np.clip((xy - a) @ d / (length * length), 0.0, 1.0)) if length > 0 else 0.0
        p = a + s * d
        dist = float(np.linalg.norm(xy - p))
        if dist < best_d:
            best, best_d, best_t = p, dist, run + s * length
        run += length
    return best, best_t


def _stations(poly: np.ndarray) -> tuple[np.ndarray, float]:
    """Each vertex's distance along the closed polygon ``poly`` from vertex 0, and its perimeter."""
    lengths = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
    return np.concatenate([[0.0], np.cumsum(lengths)[:-1]]), float(lengths.sum())


def ring_route(start_xy, goal_xy, center, half_size, offset: float, cut: float = CORNER_CUT,
               straight_out: bool = True) -> np.ndarray:
    """Interior xy points of a drive from ``start_xy`` to ``goal_xy`` round the ring: out to the
    ring (straight out to its nearest point, or with ``straight_out`` off diagonally to the first
    ring vertex on the way), along it the shorter way, in to the goal (likewise)."""
    poly = ring(center, half_size, offset, cut)
    at, total = _stations(poly)
    (p0, t0), (p1, t1) = _project(poly, np.asarray(start_xy, float)), _project(poly, np.asarray(goal_xy, float))
    forward = (t1 - t0) % total
    if forward <= total / 2:
        between = sorted((k for k in range(len(poly)) if 0 < (at[k] - t0) % total < forward),
                         key=lambda k: (at[k] - t0) % total)
    else:
        backward = total - forward
        between = sorted((k for k in range(len(poly)) if 0 < (t0 - at[k]) % total < backward),
                         key=lambda k: (t0 - at[k]) % total)
    inner = [poly[k] for k in between]
    if not straight_out and inner:
        return np.vstack(inner)
    return np.vstack([p0, *inner, p1])


def exit_routes(start_xy, goal_xy, center, half_size, offset: float, cut: float = CORNER_CUT) -> list[np.ndarray]:
    """Interior xy points of drives from ``start_xy`` at the table to ``goal_xy`` away from it:
    straight out to the ring's nearest point and on to the goal; or onto the ring (straight out, or
    diagonally to the first vertex), along it either way through one vertex or more (up to half the
    ring and one more), then straight to the goal; shortest first."""
    poly = ring(center, half_size, offset, cut)
    at, total = _stations(poly)
    p0, t0 = _project(poly, np.asarray(start_xy, float))
    out = [p0[None, :]]  # backing out of the table first (an arm reaching over it)
    for sign in (1.0, -1.0):  # counter-clockwise, clockwise
        ahead = sorted((k for k in range(len(poly)) if (sign * (at[k] - t0)) % total > 1e-9),
                       key=lambda k, sg=sign: (sg * (at[k] - t0)) % total)
        for n in range(1, len(poly) // 2 + 2):
            through = [poly[k] for k in ahead[:n]]
            out += [np.vstack([p0, *through]), np.vstack(through)]
    return sorted(out, key=lambda xy: _length(start_xy, xy, goal_xy))


NEAR = max(RING_OFFSETS)  # m from the table's edges within which a base counts as standing at the table


def _off_table(world, xy) -> float:
    """How far ``xy`` lies outside the table's top (0 over it)."""
    t = world.layout.table
    d = np.abs(np.asarray(xy, float)[:2] - np.asarray(t.center, float)[:2]) - np.asarray(t.size, float) / 2
    return float(np.linalg.norm(np.maximum(d, 0.0)))


def table_routes(world):
    """``routes(start, goal)`` for base planning on ``world``: between two poses at the table on
    different sides of it, ring routes per :data:`RING_OFFSETS`, first cutting diagonally onto and
    off the ring (fewer corners), then straight out and in; between a pose at the table and one
    away from it (the cabinet), either way, :func:`exit_routes` per offset, shortest first; none
    between two poses on the same side."""
    t = world.layout.table
    half = (t.size[0] / 2, t.size[1] / 2)

    def routes(start: np.ndarray, goal: np.ndarray) -> list[np.ndarray]:
        near_start, near_goal = _off_table(world, start) <= NEAR, _off_table(world, goal) <= NEAR
        if near_start and near_goal:
            if side_of(world, start) == side_of(world, goal):
                return []
            return [ring_route(start[:2], goal[:2], t.center, half, off, straight_out=out)
                    for out in (False, True) for off in RING_OFFSETS]
        if near_start == near_goal:  # both away from the table
            return []
        at_table, away = (start, goal) if near_start else (goal, start)
        exits = sorted((xy for off in RING_OFFSETS for xy in exit_routes(at_table[:2], away[:2], t.center, half, off)),
                       key=lambda xy: _length(at_table[:2], xy, away[:2]))
        return [xy if near_start else xy[::-1] for xy in exits]

    return routes


def _length(a, xy: np.ndarray, b) -> float:
    """The length of the polyline from ``a`` through ``xy`` to ``b``."""
    return float(np.linalg.norm(np.diff(np.vstack([np.asarray(a, float)[:2], xy, np.asarray(b, float)[:2]]), axis=0), axis=1).sum())
