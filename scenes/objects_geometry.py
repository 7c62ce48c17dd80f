"""Tableware geometry per catalogue category as compounds of boxes and cylinders (pure, no PyBullet).

PyBullet treats a moving concave mesh as its convex hull, so every object is a compound of convex
primitives. The object frame has its origin at the bottom centre of the body (z = 0 on the table)
and the body's axis as z. Sizes match the catalogue's (x, y, z) extent exactly:

- disc / bowl / pot (plates, saucer, bowls, pot): a floor disc of the catalogue's well diameter
  (``top_size``) and a conical wall of tilted boxes flaring out to the footprint at full height,
  so smaller plates and bowls nest on the floor of larger ones, as real ones do;
- box (tray, box, towel, sponge): the tray is a floor with four low walls whose inner short side
  is ``top_size``; the others are solid boxes (towel and sponge get soft contacts);
- cup / mug: a tapered (cup) or straight (mug) wall on a floor, with four small tabs inside the rim
  that a lid's disc rests on (a lid narrower than the rim would otherwise fall in); the mug's
  handle sits high on the body, so the mug nests in a bowl without its handle touching the wall;
- lid: a plug that centres it in the rim opening, a disc and a knob.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from tamp.catalogue import CATALOGUE, Category

PartKind = Literal["box", "cylinder"]
SEGMENTS = 24  # wall segments per ring; a multiple of 4 keeps the x/y extents exact
WALL_LIFT = 0.001  # m: walls clear the support, only floors rest on it
LIP_INNER_RADIUS = 0.030  # cup/mug lid tabs' inner radius [m]
LID_PLUG = (0.026, 0.004)  # radius, height [m]
LID_DISC_HEIGHT = 0.005
LID_KNOB_RADIUS = 0.012


@dataclass(frozen=True)
class Part:
    """One convex primitive: box half extents (x, y, z) or cylinder (radius, length), posed in the object frame."""

    kind: PartKind
    size: tuple[float, ...]
    position: tuple[float, float, float]
    rotation: tuple[tuple[float, float, float], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))

    def volume(self) -> float:
        if self.kind == "box":
            return 8.0 * self.size[0] * self.size[1] * self.size[2]
        return math.pi * self.size[0] ** 2 * self.size[1]

    def local_inertia(self, mass: float) -> np.ndarray:
        """Inertia tensor about the part's centre in the object frame."""
        if self.kind == "box":
            a, b, c = (2 * s for s in self.size)
            d = np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass / 12.0
        else:
            r, h = self.size
            ixx = mass * (3 * r * r + h * h) / 12.0
            d = np.diag([ixx, ixx, mass * r * r / 2.0])
        rot = np.array(self.rotation)
        return rot @ d @ rot.T


@dataclass(frozen=True)
class BodySpec:
    """Everything needed to spawn and handle one object: parts, mass properties, features."""

    category: str
    parts: tuple[Part, ...]
    mass: float
    friction: float
    color: tuple[float, float, float, float]
    soft: bool
    features: dict[str, float] = field(default_factory=dict)

    def com(self) -> np.ndarray:
        vols = np.array([p.volume() for p in self.parts])
        pos = np.array([p.position for p in self.parts])
        return (vols[:, None] * pos).sum(axis=0) / vols.sum()

    def inertia(self) -> np.ndarray:
        """3x3 inertia tensor about the centre of mass, mass shared by part volume."""
        vols = np.array([p.volume() for p in self.parts])
        masses = self.mass * vols / vols.sum()
        c = self.com()
        total = np.zeros((3, 3))
        for part, m in zip(self.parts, masses, strict=True):
            r = np.array(part.position) - c
            total += part.local_inertia(float(m)) + m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
        return total

    def extents(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned (min, max) corners of the compound in the object frame."""
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for p in self.parts:
            pts = _part_corners(p)
            lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
        return lo, hi


def _part_corners(p: Part) -> np.ndarray:
    rot, c = np.array(p.rotation), np.array(p.position)
    if p.kind == "box":
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        return c + (signs * np.array(p.size)) @ rot.T
    r, h = p.size
    ang = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    ring = np.stack([r * np.cos(ang), r * np.sin(ang), np.zeros_like(ang)], axis=1)
    pts = np.concatenate([ring + [0, 0, -h / 2], ring + [0, 0, h / 2]])
    return c + pts @ rot.T


def _box(half, pos) -> Part:
    return Part("box", tuple(float(v) for v in half), tuple(float(v) for v in pos))


def _cyl(radius, length, z_bottom) -> Part:
    return Part("cylinder", (float(radius), float(length)), (0.0, 0.0, float(z_bottom + length / 2)))


def conical_outer_height(r_bottom: float, radius: float, height: float, thickness: float) -> float:
    """The rise of a conical wall's outer face (from WALL_LIFT) that puts its inner top corner at ``height``."""
    rise = height - WALL_LIFT
    h_outer = rise
    for _ in range(50):  # a fixed point: the wall's thickness tilts with the face it is normal to
        h_outer = rise - thickness * (radius - r_bottom) / math.hypot(radius - r_bottom, h_outer)
    return h_outer


def well_inner_radius(features: dict[str, float], z: np.ndarray) -> np.ndarray:
    """Radius of a recessed body's inner wall face at heights ``z`` above its base (features of
    :func:`body_spec`): the outer face's radius moved in by the wall's horizontal thickness. The
    wall's flat segments touch this circle, so a point inside it is inside the wall."""
    well, radius, wall = features["floor_radius"], features["radius"], features["wall"]
    h_outer = conical_outer_height(well, radius, features["height"], wall)
    dr = radius - well
    rise = np.maximum(np.asarray(z, dtype=float) - WALL_LIFT, 0.0)
    return well + dr * rise / h_outer - wall * math.hypot(dr, h_outer) / h_outer


def conical_wall(r_bottom: float, radius: float, height: float, thickness: float, segments: int = SEGMENTS) -> tuple[Part, ...]:
    """A ring of tilted boxes: outer face from (r_bottom, WALL_LIFT) to (radius, .), top edge at ``height``.

    The wall starts WALL_LIFT above z = 0, so only the floor touches the support: one contact
    manifold per resting object instead of one per wall segment.
    """
    h_outer = conical_outer_height(r_bottom, radius, height, thickness)
    dr, dz = radius - r_bottom, h_outer
    length = math.hypot(dr, dz)
    half_tangent = radius * math.tan(math.pi / segments)
    parts = []
    for k in range(segments):
        th = 2 * math.pi * k / segments
        c, s = math.cos(th), math.sin(th)
        u = np.array([c * dr / length, s * dr / length, dz / length])
        v = np.array([-s, c, 0.0])
        w = np.array([-c * dz / length, -s * dz / length, dr / length])
        mid_outer = np.array([c * (r_bottom + radius) / 2, s * (r_bottom + radius) / 2, WALL_LIFT + dz / 2])
        centre = mid_outer + w * thickness / 2
        rot = np.stack([u, v, w], axis=1)
        parts.append(
            Part("box", (length / 2, half_tangent, thickness / 2), tuple(float(x) for x in centre),
                 tuple(tuple(float(x) for x in row) for row in rot))
        )
    return tuple(parts)


def _recessed(cat: Category, floor: float, wall: float) -> tuple[tuple[Part, ...], dict[str, float]]:
    radius, well = cat.size[0] / 2, cat.top_size / 2
    parts = (_cyl(well, floor, 0.0), *conical_wall(well, radius, cat.height, wall))
    features = {"radius": radius, "floor_radius": well, "floor": floor, "wall": wall, "height": cat.height}
    return parts, features


def _tray(cat: Category) -> tuple[tuple[Part, ...], dict[str, float]]:
    sx, sy, h = cat.size
    floor, wall = 0.006, (sy - cat.top_size) / 2
    hw, zw = h - WALL_LIFT, WALL_LIFT + (h - WALL_LIFT) / 2
    parts = (
        _box((sx / 2, sy / 2, floor / 2), (0, 0, floor / 2)),
        _box((wall / 2, sy / 2, hw / 2), (sx / 2 - wall / 2, 0, zw)),
        _box((wall / 2, sy / 2, hw / 2), (-sx / 2 + wall / 2, 0, zw)),
        _box((sx / 2 - wall, wall / 2, hw / 2), (0, sy / 2 - wall / 2, zw)),
        _box((sx / 2 - wall, wall / 2, hw / 2), (0, -sy / 2 + wall / 2, zw)),
    )
    return parts, {"floor": floor, "wall": wall, "height": h, "half_x": sx / 2, "half_y": sy / 2}


def _lid_tabs(r_inner: float, r_wall: float, z_top: float, thickness: float = 0.003) -> tuple[Part, ...]:
    """Four tabs inside the rim (radially r_inner..r_wall - 1 mm) that a lid's disc rests on."""
    r_out = r_wall - 0.001
    half_len = math.sqrt(max(r_wall**2 - r_out**2, 0.0)) + 0.004
    depth = r_out - r_inner
    parts = []
    for k in range(4):
        th = math.pi / 2 * k
        c, s = math.cos(th), math.sin(th)
        rot = ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))
        rm = r_inner + depth / 2
        parts.append(Part("box", (depth / 2, half_len, thickness / 2), (c * rm, s * rm, z_top - thickness / 2), rot))
    return tuple(parts)


def _cup(cat: Category, straight: bool) -> tuple[tuple[Part, ...], dict[str, float]]:
    body = cat.size[1] / 2  # the body's radius (the mug's handle adds to x only)
    h = cat.height
    bottom = body if straight else body - 0.008
    floor, wall = 0.006, 0.003 if not straight else 0.004
    # the wall ends 1 mm below the rim tabs, so a lid touches the four tabs only
    parts = [_cyl(bottom - 0.001, floor, 0.0), *conical_wall(bottom, body, h - 0.001, wall)]
    rim_inner = cat.top_size / 2
    parts += _lid_tabs(LIP_INNER_RADIUS, body - wall, h)
    features = {"radius": body, "bottom_radius": bottom, "height": h, "wall": wall, "rim_radius": rim_inner}
    if straight:
        reach = cat.size[0] - body  # handle's outer x
        bar, z0, z1 = 0.010, h - 0.034, h - 0.006
        parts += [
            _box((bar / 2, 0.006, (z1 - z0) / 2), (reach - bar / 2, 0, (z0 + z1) / 2)),
            _box(((reach - bar - body + 0.004) / 2, 0.006, 0.004), ((reach - bar + body - 0.004) / 2, 0, z1 - 0.004)),
            _box(((reach - bar - body + 0.004) / 2, 0.006, 0.004), ((reach - bar + body - 0.004) / 2, 0, z0 + 0.004)),
        ]
        features |= {"handle_x": reach - bar / 2, "handle_z": (z0 + z1) / 2, "handle_half_y": 0.006, "handle_half_z": (z1 - z0) / 2}
    return tuple(parts), features


def _lid(cat: Category) -> tuple[tuple[Part, ...], dict[str, float]]:
    r, h = cat.size[0] / 2, cat.height
    plug_r, plug_h = LID_PLUG
    knob_h = h - plug_h - LID_DISC_HEIGHT
    parts = (_cyl(plug_r, plug_h, 0.0), _cyl(r, LID_DISC_HEIGHT, plug_h), _cyl(LID_KNOB_RADIUS, knob_h, plug_h + LID_DISC_HEIGHT))
    return parts, {"radius": r, "height": h, "seat": plug_h, "knob_radius": LID_KNOB_RADIUS, "knob_bottom": plug_h + LID_DISC_HEIGHT}


COLORS: dict[str, tuple[float, float, float, float]] = {
    "tray": (0.55, 0.35, 0.2, 1), "large_plate": (0.95, 0.95, 0.92, 1), "plate": (0.85, 0.9, 0.95, 1),
    "shallow_bowl": (0.9, 0.75, 0.5, 1), "salad_plate": (0.7, 0.85, 0.7, 1), "pot": (0.45, 0.45, 0.5, 1),
    "box": (0.8, 0.6, 0.3, 1), "bowl": (0.95, 0.55, 0.45, 1), "saucer": (0.9, 0.85, 0.6, 1),
    "small_bowl": (0.5, 0.7, 0.9, 1), "mug": (0.3, 0.5, 0.8, 1), "cup": (0.95, 0.95, 0.7, 1),
    "lid": (0.8, 0.3, 0.3, 1), "towel": (0.3, 0.7, 0.6, 1), "sponge": (0.95, 0.9, 0.2, 1),
}


def body_spec(category: str, mass: float | None = None) -> BodySpec:
    """The compound for a catalogue category (``mass`` overrides the nominal mass)."""
    cat = CATALOGUE[category]
    if cat.shape in ("disc", "bowl", "pot"):
        floor = {"disc": 0.005, "bowl": 0.005, "pot": 0.006}[cat.shape]
        wall = {"disc": 0.004, "bowl": 0.003, "pot": 0.004}[cat.shape]
        parts, features = _recessed(cat, floor, wall)
    elif cat.shape == "box" and cat.top_surface == "flat" and cat.name == "tray":
        parts, features = _tray(cat)
    elif cat.shape == "box":
        parts = (_box(tuple(s / 2 for s in cat.size), (0, 0, cat.height / 2)),)
        features = {"half_x": cat.size[0] / 2, "half_y": cat.size[1] / 2, "height": cat.height}
    elif cat.shape == "cup":
        parts, features = _cup(cat, straight=cat.size[0] != cat.size[1])
    elif cat.shape == "lid":
        parts, features = _lid(cat)
    else:  # pragma: no cover - the catalogue's Shape literal lists every case above
        raise ValueError(f"no geometry for shape {cat.shape!r}")
    return BodySpec(
        category=category, parts=tuple(parts), mass=float(cat.mass if mass is None else mass),
        friction=cat.friction, color=COLORS.get(category, (0.7, 0.7, 0.7, 1)), soft=not cat.rigid,
        features=features,
    )
