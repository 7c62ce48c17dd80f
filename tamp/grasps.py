"""Grasp and place poses per catalogue category, in the object frame (pure math, no PyBullet).

A grasp is the pose of the TCP (``panda_grasptarget``: z = approach direction out of the hand,
y = the fingers' closing axis) in the object frame, the opening width before closing, the width at
which the fingers touch, and whether the grasp leaves the object's top free so a whole stack can
be carried on it. Kinds:

- ``rim``: top-down, the fingers straddle the wall of a plate, bowl, pot, cup or mug at 8 angles
  (the inner finger goes into the well, so on a stack's bottom object the collision check decides);
- ``chord``: the whole-stack grasp for plates, bowls and the pot: a pinch across a short chord of
  the rim's outer edge, closing tangentially, the approach leaning 45, 30 or 10 deg outwards, so the
  hand stays outside the riders and outside a larger plate the object goes into; cups and mugs
  get vertical ones (not stack grasps) that keep the hand inside a pot's wall;
- ``corner``: top-down pinch across a corner of a tray, box, towel or sponge, closing diagonally,
  both fingers outside the footprint: the whole-stack grasp for rectangular objects;
- ``side``: horizontal approach around a cup's tapered body below a lid (the cup is 80 mm at the
  rim, as wide as the hand opens);
- ``handle``: top-down on the mug's handle bar (the mug's body is wider than the hand opens);
- ``top``: across a lid's knob or a sponge's short side.

Place poses put an object's frame on a support's top (from the rest heights of
:func:`scenes.objects.rest_height`), centred, ``PLACE_CLEARANCE`` above contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robots.kinematics import rot_z, transform
from scenes.objects_geometry import LIP_INNER_RADIUS, body_spec
from tamp.catalogue import CATALOGUE

PLACE_CLEARANCE = 0.001  # m above contact when placing (settles best, shared/facts.md)
FINGER_CLEARANCE = 0.015  # m between each finger and the object while opening/approaching
KNOB_CLEARANCE = 0.008  # m: the same for a lid's knob
MAX_WIDTH = 0.08  # Franka Hand
FINGERTIP_BELOW_TCP = 0.0072  # fingertips are this far past the TCP along the approach
APPROACH_DISTANCE = 0.08  # m: pre-grasp offset back along the approach
FINGER_PAD_GAP = 0.0022  # m: the fingers' collision pads stand this much closer together than the
# gripper's width reading (the URDF's finger.obj, 1.1 mm each), so they touch an object of width w at a reading of w + 2.2 mm
RELEASE_MIN_OPENING = 0.006  # m: a release opens at least this far past the holding width (touching or not)
RELEASE_OPENING = 0.012  # m past the holding width a release opens to at most: 6 mm clear on each side
# (the hand backs straight out along its approach; the approach's own opening took 0.32 s to reopen)
RIM_ANGLES = 8
CHORD = 0.056  # m: a chord pinch's contact width across the rim's outer edge
CHORD_TIP = 0.008  # m: where the fingertips touch, past the TCP along the approach
CHORD_DEPTH = 0.003  # m: the fingertips' contact below the rim's top
CHORD_TILTS_DEG = (45.0, 30.0, 10.0)  # outward leans of the chord pinches, tried in this order


@dataclass(frozen=True, eq=False)
class Grasp:
    """A TCP pose in the object frame with its opening and contact widths."""

    category: str
    kind: str
    name: str
    tcp_in_object: np.ndarray
    width: float
    contact_width: float
    stack: bool

    @property
    def hold_width(self) -> float:
        """The gripper's width reading when its fingers hold the object (what planning sets)."""
        return min(MAX_WIDTH, self.contact_width + FINGER_PAD_GAP)

    @property
    def approach(self) -> np.ndarray:
        """Unit approach direction (TCP z) in the object frame."""
        return self.tcp_in_object[:3, 2].copy()

    def pregrasp_in_object(self, distance: float = APPROACH_DISTANCE) -> np.ndarray:
        """The TCP pose ``distance`` back along the approach."""
        return self.tcp_in_object @ transform(None, (0.0, 0.0, -distance))

    def tcp_world(self, object_pose: np.ndarray) -> np.ndarray:
        return np.asarray(object_pose, dtype=float) @ self.tcp_in_object


def _frame(z_axis, y_axis, position) -> np.ndarray:
    z = np.asarray(z_axis, dtype=float)
    z /= np.linalg.norm(z)
    y = np.asarray(y_axis, dtype=float)
    y = y - z * np.dot(y, z)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = x, y, z, position
    return t


def _opening(contact: float) -> float:
    return min(MAX_WIDTH, contact + 2 * FINGER_CLEARANCE)


def _rim_grasps(category: str, radius_outer: float, radius_inner: float, height: float, depth: float,
                stack: bool = True, slope: float = 0.0) -> list[Grasp]:
    """Top-down grasps straddling a wall whose top spans radius_inner..radius_outer and whose inner
    face runs in by ``slope`` (m per m of depth: a conical wall). The outer finger closes on the
    top's outer edge, the inner one on the inner face at the fingertips' depth, so the fingers hold
    the wall ``slope x depth`` wider than its top, centred that much further in (the object slid by
    half of it in the hand when the TCP was put at the top's centre: 3.9 mm for a plate)."""
    contact = radius_outer - radius_inner + slope * depth
    r = radius_outer - 0.5 * contact
    z = height - depth + FINGERTIP_BELOW_TCP
    out = []
    for k in range(RIM_ANGLES):
        phi = 2 * math.pi * k / RIM_ANGLES
        radial = (math.cos(phi), math.sin(phi), 0.0)
        tcp = _frame((0, 0, -1), radial, (r * radial[0], r * radial[1], z))
        out.append(Grasp(category, "rim", f"rim_{k}", tcp, _opening(contact), contact, stack))
    return out


def wall_slope(top_radius: float, bottom_radius: float, height: float) -> float:
    """How far a conical wall runs in per metre of depth (m/m): top radius less bottom radius over height."""
    return (top_radius - bottom_radius) / height


def _cup_rim_grasps(category: str, f: dict, depth: float = 0.012, handle: bool = False) -> list[Grasp]:
    """Top-down grasps on a cup's rim: over one of the four lid tabs (every quarter turn) the fingers
    hold tab and wall, from the tabs' inner radius out; between the tabs the wall alone (its
    thickness and its taper over the fingertips' depth); a mug has none over its handle (the outer
    finger closed on the handle's top bar, 38 mm wide, and between the tabs a wall-and-tab model
    was off by 5 mm)."""
    slope = wall_slope(f["radius"], f["bottom_radius"], f["height"])
    tabs = _rim_grasps(category, f["radius"], LIP_INNER_RADIUS, f["height"], depth, stack=False)
    wall = _rim_grasps(category, f["radius"], f["radius"] - f["wall"], f["height"], depth, stack=False, slope=slope)
    return [tabs[k] if (4 * k) % RIM_ANGLES == 0 else wall[k] for k in range(RIM_ANGLES) if not (handle and k == 0)]


def _chord_grasps(category: str, radius: float, height: float, tilts_deg=CHORD_TILTS_DEG,
                  stack: bool = True) -> list[Grasp]:
    """Pinches across a chord of a round rim's outer edge: the closing axis tangential (horizontal),
    the approach leaning outwards by each tilt.

    The hand's long axis runs along the rim instead of over the object, so cups, bowls and lids
    standing on it stay clear, and the fingers stay outside the rim (a plate can go into the next
    larger plate, a cup into a pot; a plate or bowl into a pot cannot: the hand's 20 cm would have
    to go below the pot's rim). The fingertips (about 8 mm past the TCP) open on a circle outside
    the rim and close on its outer edge just below the top, ``CHORD`` apart. The contact normals
    are far from the closing axis, so only the fixed constraint after contact holds the object.
    """
    out = []
    r_tip = math.sqrt(radius**2 - (CHORD / 2) ** 2)
    for tilt_deg in tilts_deg:
        tilt = math.radians(tilt_deg)
        r_c = r_tip + CHORD_TIP * math.sin(tilt)
        z = height - CHORD_DEPTH + CHORD_TIP * math.cos(tilt)
        for k in range(RIM_ANGLES):
            phi = 2 * math.pi * k / RIM_ANGLES
            radial = np.array([math.cos(phi), math.sin(phi), 0.0])
            tangent = np.array([-math.sin(phi), math.cos(phi), 0.0])
            approach = -(math.sin(tilt) * radial + math.cos(tilt) * np.array([0.0, 0.0, 1.0]))
            tcp = _frame(approach, tangent, r_c * radial + np.array([0.0, 0.0, z]))
            out.append(Grasp(category, "chord", f"chord{tilt_deg:.0f}_{k}", tcp, MAX_WIDTH, CHORD, stack))
    return out


def _corner_grasps(category: str, half_x: float, half_y: float, z: float, chord: float = 0.05) -> list[Grasp]:
    """Top-down pinches across the four corners, closing perpendicular to each corner's bisector."""
    out = []
    s = chord / 2
    for k, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
        bis = np.array([sx, sy, 0.0]) / math.sqrt(2)
        p = np.array([sx * half_x, sy * half_y, z]) - s * bis
        closing = np.array([-sy, sx, 0.0]) / math.sqrt(2)
        tcp = _frame((0, 0, -1), closing, p)
        out.append(Grasp(category, "corner", f"corner_{k}", tcp, MAX_WIDTH, chord, True))
    return out


def _side_grasps(category: str, radius_at: float, z: float) -> list[Grasp]:
    """Horizontal grasps around a round body at height z, approaching radially inwards."""
    out = []
    for k in range(RIM_ANGLES):
        phi = 2 * math.pi * k / RIM_ANGLES
        inward = np.array([-math.cos(phi), -math.sin(phi), 0.0])
        tangent = np.array([-math.sin(phi), math.cos(phi), 0.0])
        tcp = _frame(inward, tangent, (0.0, 0.0, z))
        out.append(Grasp(category, "side", f"side_{k}", tcp, MAX_WIDTH, 2 * radius_at, True))
    return out


def grasps_for(category: str) -> list[Grasp]:
    """Every candidate grasp of a catalogue category (the motion layer filters by IK and collision)."""
    cat = CATALOGUE[category]
    spec = body_spec(category)
    f = spec.features
    if cat.shape in ("disc", "bowl", "pot"):
        wall_h = f["wall"] * math.hypot(f["radius"] - f["floor_radius"], f["height"]) / f["height"]
        depth = min(0.012, 0.4 * f["height"])
        slope = wall_slope(f["radius"], f["floor_radius"], f["height"])
        return [*_rim_grasps(category, f["radius"], f["radius"] - wall_h, f["height"], depth, slope=slope),
                *_chord_grasps(category, f["radius"], f["height"])]
    if category == "tray":
        return _corner_grasps(category, f["half_x"], f["half_y"], 0.5 * f["height"] + FINGERTIP_BELOW_TCP)
    if cat.shape == "box":
        hx, hy, h = f["half_x"], f["half_y"], f["height"]
        grasps = _corner_grasps(category, hx, hy, 0.5 * h + FINGERTIP_BELOW_TCP, chord=min(0.05, 2 * hy))
        if 2 * hy < MAX_WIDTH - 0.004:
            for k, yaw in enumerate((0.0, math.pi)):
                tcp = transform(rot_z(yaw)) @ _frame((0, 0, -1), (0, 1, 0), (0.0, 0.0, 0.5 * h + FINGERTIP_BELOW_TCP))
                grasps.append(Grasp(category, "top", f"top_{k}", tcp, _opening(2 * hy), 2 * hy, True))
        return grasps
    if cat.shape == "cup":
        # the fingers cover the rim a lid sits on: not a grasp for carrying a lidded cup
        rim = _cup_rim_grasps(category, f, handle=category == "mug")
        # vertical chord pinches: the hand stays within a pot's wall, so a cup can go into a pot
        rim += _chord_grasps(category, f["radius"], f["height"], (0.0,), stack=False)
        if category == "mug":
            z = f["handle_z"]
            tcp = _frame((0, 0, -1), (0, 1, 0), (f["handle_x"], 0.0, z))
            handle = Grasp(category, "handle", "handle", tcp, _opening(2 * f["handle_half_y"]), 2 * f["handle_half_y"], True)
            return [*rim, handle]
        z = 0.5 * f["height"]
        r_at = f["bottom_radius"] + (f["radius"] - f["bottom_radius"]) * z / f["height"]
        return [*rim, *_side_grasps(category, r_at, z)]
    if cat.shape == "lid":
        # fingertips 3 mm above the disc: at 1 mm their collision shapes already touched it, so
        # close_gripper "touched" at the open width without pinching the knob
        z = f["knob_bottom"] + FINGERTIP_BELOW_TCP + 0.003
        out = []
        for k in range(4):
            phi = math.pi * k / 4
            tcp = _frame((0, 0, -1), (math.cos(phi), math.sin(phi), 0.0), (0.0, 0.0, z))
            # a narrower opening than elsewhere: the fingers fit inside a small bowl the lid goes into
            opening = 2 * f["knob_radius"] + 2 * KNOB_CLEARANCE
            out.append(Grasp(category, "top", f"knob_{k}", tcp, opening, 2 * f["knob_radius"], True))
        return out
    raise ValueError(f"no grasps for category {category!r}")  # pragma: no cover


def place_on_object(lower_pose: np.ndarray, rest_height: float, yaw: float = 0.0, clearance: float = PLACE_CLEARANCE) -> np.ndarray:
    """Pose of an object placed centred on an object at ``lower_pose``, turned ``yaw`` relative to it."""
    return np.asarray(lower_pose, dtype=float) @ transform(rot_z(yaw), (0.0, 0.0, rest_height + clearance))


def place_on_surface(x: float, y: float, surface_z: float, yaw: float = 0.0, clearance: float = PLACE_CLEARANCE) -> np.ndarray:
    """Pose of an object placed upright at (x, y) on a horizontal surface at height ``surface_z``."""
    return transform(rot_z(yaw), (x, y, surface_z + clearance))


def stack_poses(base_pose: np.ndarray, categories: list[str], rest_height, clearance: float = 0.0) -> list[np.ndarray]:
    """Resting poses of a chain of categories (bottom first) stacked centred on ``base_pose``.

    ``rest_height(lower, upper)`` gives each pair's frame offset (e.g. World.rest_height).
    """
    poses = [np.asarray(base_pose, dtype=float)]
    for lower, upper in zip(categories, categories[1:], strict=False):
        poses.append(place_on_object(poses[-1], rest_height(lower, upper), clearance=clearance))
    return poses
