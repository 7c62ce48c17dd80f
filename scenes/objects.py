"""Spawn tableware bodies in a PyBullet client and find where one object rests on another.

:func:`spawn_object` builds the compound of :mod:`scenes.objects_geometry` with the catalogue (or
scene) mass, the category's friction and an inertia from the parts. PyBullet reports a base's pose
at its centre of mass; :class:`ObjectBody` converts to and from the object frame (bottom centre).
:func:`rest_height` finds, by bisection on the exact compound collision shapes, the lowest height
at which ``upper`` centred over ``lower`` does not touch it: that is the place height (plus
clearance) for every support pair, nested or flat.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from robots.bullet import pb
from robots.kinematics import matrix_to_quat, pose_to_matrix, rot_z, transform
from scenes.objects_geometry import BodySpec, body_spec

SOFT_CONTACT = {"contactStiffness": 3.0e4, "contactDamping": 300.0}  # towel, sponge
SPINNING_FRICTION = 0.002
ROLLING_FRICTION = 0.0005


@dataclass(frozen=True)
class ObjectBody:
    """A spawned object: PyBullet id, its spec and the centre-of-mass offset in the object frame."""

    id: str
    body: int
    spec: BodySpec
    com: tuple[float, float, float]

    def pose(self, client: int) -> np.ndarray:
        """World pose (4x4) of the object frame."""
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=client)
        return pose_to_matrix(pos, orn) @ transform(None, -np.array(self.com))

    def set_pose(self, client: int, pose: np.ndarray) -> None:
        """Teleport the object frame to ``pose`` (4x4) and zero its velocity."""
        base = np.asarray(pose, dtype=float) @ transform(None, self.com)
        pb.resetBasePositionAndOrientation(self.body, base[:3, 3].tolist(), matrix_to_quat(base[:3, :3]), physicsClientId=client)
        pb.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=client)


MAX_SHAPES = 16  # PyBullet's limit on children per compound collision shape (per link)


def _shape_arrays(parts) -> dict:
    kinds, half, radii, lengths, positions, orns = [], [], [], [], [], []
    for p in parts:
        kinds.append(pb.GEOM_BOX if p.kind == "box" else pb.GEOM_CYLINDER)
        half.append(list(p.size) if p.kind == "box" else [0, 0, 0])
        radii.append(p.size[0] if p.kind == "cylinder" else 0.0)
        lengths.append(p.size[1] if p.kind == "cylinder" else 0.0)
        positions.append(list(p.position))
        orns.append(matrix_to_quat(np.array(p.rotation)))
    return {"shapeTypes": kinds, "halfExtents": half, "radii": radii, "lengths": lengths,
            "positions": positions, "orientations": orns}


def _chunk_shapes(client: int, spec: BodySpec, parts, visual: bool) -> tuple[int, int, float, np.ndarray, np.ndarray]:
    """(collision, visual, mass, com, inertia diagonal) of one link holding ``parts``."""
    sub = replace(spec, parts=tuple(parts))
    vol_all = sum(p.volume() for p in spec.parts)
    mass = spec.mass * sum(p.volume() for p in parts) / vol_all
    sub = replace(sub, mass=mass)
    com = sub.com()
    arr = _shape_arrays(parts)
    col = pb.createCollisionShapeArray(
        arr["shapeTypes"], radii=arr["radii"], halfExtents=arr["halfExtents"], lengths=arr["lengths"],
        collisionFramePositions=arr["positions"], collisionFrameOrientations=arr["orientations"],
        physicsClientId=client,
    )
    vis = -1
    if visual:
        vis = pb.createVisualShapeArray(
            arr["shapeTypes"], radii=arr["radii"], halfExtents=arr["halfExtents"], lengths=arr["lengths"],
            visualFramePositions=arr["positions"], visualFrameOrientations=arr["orientations"],
            rgbaColors=[list(spec.color)] * len(parts), physicsClientId=client,
        )
    return col, vis, mass, com, np.diag(sub.inertia())


def spawn_object(client: int, object_id: str, spec: BodySpec, pose: np.ndarray, *, visual: bool = True) -> ObjectBody:
    """Create the body for ``spec`` with its object frame at ``pose`` (4x4, world).

    Compounds with more than 16 parts are split over extra links joined by fixed joints (one rigid
    body for the simulation; contact points may name link indices >= 0).
    """
    chunks = [spec.parts[i : i + MAX_SHAPES] for i in range(0, len(spec.parts), MAX_SHAPES)]
    shapes = [_chunk_shapes(client, spec, chunk, visual) for chunk in chunks]
    col, vis, mass, com, inertia = shapes[0]
    links = shapes[1:]
    base = np.asarray(pose, dtype=float)
    body = pb.createMultiBody(
        mass, col, vis, basePosition=base[:3, 3].tolist(), baseOrientation=matrix_to_quat(base[:3, :3]),
        baseInertialFramePosition=com.tolist(),
        linkMasses=[ln[2] for ln in links], linkCollisionShapeIndices=[ln[0] for ln in links],
        linkVisualShapeIndices=[ln[1] for ln in links], linkPositions=[[0, 0, 0]] * len(links),
        linkOrientations=[[0, 0, 0, 1]] * len(links), linkInertialFramePositions=[ln[3].tolist() for ln in links],
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * len(links), linkParentIndices=[0] * len(links),
        linkJointTypes=[pb.JOINT_FIXED] * len(links), linkJointAxis=[[0, 0, 1]] * len(links),
        physicsClientId=client,
    )
    for link, (_, _, _, _, diag) in zip(range(-1, len(links)), shapes, strict=True):
        pb.changeDynamics(
            body, link, lateralFriction=spec.friction, spinningFriction=SPINNING_FRICTION,
            rollingFriction=ROLLING_FRICTION, restitution=0.0, localInertiaDiagonal=diag.tolist(),
            physicsClientId=client, **(SOFT_CONTACT if spec.soft else {}),
        )
    return ObjectBody(object_id, body, spec, tuple(float(v) for v in com))


def object_pose(x: float, y: float, z: float, yaw: float = 0.0) -> np.ndarray:
    """4x4 pose of an upright object frame at (x, y, z) turned by ``yaw``."""
    return transform(rot_z(yaw), (x, y, z))


class RestHeights:
    """Cached :func:`rest_height` values, computed in one private DIRECT client (close() frees it)."""

    def __init__(self) -> None:
        self._client: int | None = None
        self._cache: dict[tuple[str, str], float] = {}

    def __call__(self, lower: str, upper: str) -> float:
        key = (lower, upper)
        if key not in self._cache:
            if self._client is None:
                self._client = pb.connect(pb.DIRECT)
            self._cache[key] = _rest_height_in(self._client, lower, upper)
        return self._cache[key]

    def close(self) -> None:
        if self._client is not None:
            pb.disconnect(self._client)
            self._client = None


def rest_height(lower: str, upper: str) -> float:
    """Lowest height of ``upper``'s frame above ``lower``'s frame (both upright, centred) without contact.

    Runs in a private DIRECT client, so the caller's world is untouched.
    """
    client = pb.connect(pb.DIRECT)
    try:
        return _rest_height_in(client, lower, upper)
    finally:
        pb.disconnect(client)


def _rest_height_in(client: int, lower: str, upper: str, step: float = 0.001, tol: float = 1e-5) -> float:
    low = spawn_object(client, "lower", body_spec(lower), object_pose(0, 0, 0), visual=False)
    hi = low.spec.extents()[1][2] + 0.01
    up = spawn_object(client, "upper", body_spec(upper), object_pose(0, 0, hi), visual=False)
    try:

        def touching(z: float) -> bool:
            up.set_pose(client, object_pose(0, 0, z))
            return bool(pb.getClosestPoints(low.body, up.body, 0.0, physicsClientId=client))

        if touching(hi):
            raise ValueError(f"{upper} still touches {lower} {hi:.3f} m above it")
        # descend in steps thinner than any wall or lip (so a hollow body cannot be skipped over) ...
        lo = hi
        while not touching(lo):
            hi, lo = lo, lo - step
            if lo < -0.5:
                raise ValueError(f"{upper} falls through {lower}: no contact when lowered onto it")
        # ... then bisect between the last free and the first touching height
        while hi - lo > tol:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if touching(mid) else (lo, mid)
        return hi
    finally:
        pb.removeBody(up.body, physicsClientId=client)
        pb.removeBody(low.body, physicsClientId=client)
