"""Object footprints on the table as convex 2-D shapes, and the overlap tests between them.

A category's footprint is the union of convex primitives in the object frame: a circle for round
tableware (plates, bowls, the pot, the cup, the lid), a rectangle for boxes (tray, box, towel,
sponge), and the mug's body circle plus its handle's rectangle. :func:`footprints_overlap` tests
the footprints themselves at their yaws (circle-circle, circle-rectangle, separating axes for two
rectangles), not the axis-aligned boxes around the turned footprints, so two objects are refused
only when they really overlap; touching is allowed.

:func:`boxes_clear` is the generator's placement test: the footprint boxes, each grown by half the
gap and turned by its object's yaw, must be separated (separating axes). At yaw 0 it is exactly
the axis-aligned test the generator used before yaws, so yaw-0 layouts are unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tamp.catalogue import CATALOGUE


@dataclass(frozen=True)
class Circle:
    """A disc of radius ``r`` centred at (cx, cy)."""

    cx: float
    cy: float
    r: float


@dataclass(frozen=True)
class Rect:
    """A rectangle centred at (cx, cy) with half sizes (hx, hy) along its own axes, turned by ``yaw``."""

    cx: float
    cy: float
    hx: float
    hy: float
    yaw: float = 0.0

    def corners(self) -> list[tuple[float, float]]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return [(self.cx + c * u - s * v, self.cy + s * u + c * v)
                for u, v in ((-self.hx, -self.hy), (self.hx, -self.hy), (self.hx, self.hy), (-self.hx, self.hy))]


Shape = Circle | Rect
HANDLE_HALF_WIDTH = 0.006  # m: the mug handle's half thickness (scenes.objects_geometry)


def footprint_parts(category: str) -> tuple[Shape, ...]:
    """The footprint of a catalogue category in its object frame (yaw 0, origin at the body's axis)."""
    cat = CATALOGUE[category]
    sx, sy, _ = cat.size
    if cat.shape == "box":
        return (Rect(0.0, 0.0, sx / 2, sy / 2),)
    if cat.shape == "cup" and sx != sy:  # the mug: body of diameter sy, handle out to x = sx - sy / 2
        body = sy / 2
        reach = sx - body
        return (Circle(0.0, 0.0, body), Rect(reach / 2, 0.0, reach / 2, HANDLE_HALF_WIDTH))
    return (Circle(0.0, 0.0, max(sx, sy) / 2),)


def placed(parts: tuple[Shape, ...], x: float, y: float, yaw: float) -> tuple[Shape, ...]:
    """``parts`` moved from the object frame to an object at (x, y) turned by ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    out: list[Shape] = []
    for p in parts:
        px, py = x + c * p.cx - s * p.cy, y + s * p.cx + c * p.cy
        out.append(Circle(px, py, p.r) if isinstance(p, Circle) else Rect(px, py, p.hx, p.hy, p.yaw + yaw))
    return tuple(out)


def extent(parts: tuple[Shape, ...]) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of the shapes."""
    xs: list[float] = []
    ys: list[float] = []
    for p in parts:
        if isinstance(p, Circle):
            xs += [p.cx - p.r, p.cx + p.r]
            ys += [p.cy - p.r, p.cy + p.r]
        else:
            for cx, cy in p.corners():
                xs.append(cx)
                ys.append(cy)
    return min(xs), min(ys), max(xs), max(ys)


def turned_box_extent(box: tuple[float, float, float, float], yaw: float) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) around the origin of the box (x0, y0, x1, y1) turned by ``yaw`` (exact at 0)."""
    x0, y0, x1, y1 = box
    c, s = math.cos(yaw), math.sin(yaw)
    xs = [c * u - s * v for u, v in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    ys = [s * u + c * v for u, v in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    return min(xs), min(ys), max(xs), max(ys)


def _rects_overlap(a: Rect, b: Rect, tol: float) -> bool:
    """Separating-axis test: overlap unless some edge normal separates the corners (touching separates)."""
    ca, cb = a.corners(), b.corners()
    for yaw in (a.yaw, b.yaw):
        for ux, uy in ((math.cos(yaw), math.sin(yaw)), (-math.sin(yaw), math.cos(yaw))):
            pa = [x * ux + y * uy for x, y in ca]
            pb = [x * ux + y * uy for x, y in cb]
            if max(pa) <= min(pb) + tol or max(pb) <= min(pa) + tol:
                return False
    return True


def _circle_rect_overlap(c: Circle, r: Rect, tol: float) -> bool:
    cos, sin = math.cos(r.yaw), math.sin(r.yaw)
    dx, dy = c.cx - r.cx, c.cy - r.cy
    u, v = cos * dx + sin * dy, -sin * dx + cos * dy  # the circle's centre in the rectangle's frame
    nu, nv = min(max(u, -r.hx), r.hx), min(max(v, -r.hy), r.hy)
    return math.hypot(u - nu, v - nv) < c.r - tol


def shapes_overlap(a: Shape, b: Shape, tol: float = 1e-9) -> bool:
    """Whether two convex shapes overlap by more than ``tol`` (touching is not overlapping)."""
    if isinstance(a, Circle) and isinstance(b, Circle):
        return math.hypot(a.cx - b.cx, a.cy - b.cy) < a.r + b.r - tol
    if isinstance(a, Circle):
        return _circle_rect_overlap(a, b, tol)
    if isinstance(b, Circle):
        return _circle_rect_overlap(b, a, tol)
    return _rects_overlap(a, b, tol)


def footprints_overlap(a: tuple[Shape, ...], b: tuple[Shape, ...], tol: float = 1e-9) -> bool:
    """Whether two placed footprints (unions of convex shapes) overlap."""
    return any(shapes_overlap(p, q, tol) for p in a for q in b)


def gap_box(box: tuple[float, float, float, float], x: float, y: float, yaw: float, gap: float) -> Rect:
    """The footprint box (x0, y0, x1, y1) of an object at (x, y, yaw), grown by ``gap / 2`` on every side."""
    x0, y0, x1, y1 = box
    return placed((Rect((x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0 + gap) / 2, (y1 - y0 + gap) / 2),), x, y, yaw)[0]


def boxes_clear(a: Rect, b: Rect) -> bool:
    """The generator's test: two grown footprint boxes (:func:`gap_box`) do not overlap."""
    if a.yaw == 0.0 and b.yaw == 0.0:  # axis-aligned: the plain interval test
        return (a.cx + a.hx <= b.cx - b.hx or b.cx + b.hx <= a.cx - a.hx
                or a.cy + a.hy <= b.cy - b.hy or b.cy + b.hy <= a.cy - a.hy)
    return not _rects_overlap(a, b, 0.0)
