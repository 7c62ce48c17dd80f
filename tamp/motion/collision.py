"""``is_valid(q)`` callables over a PyBullet client: self-collision, world, and held objects.

:class:`CollisionChecker` is the project's one collision checker: motion planning, the skills'
checks and the simulator world's named queries (:mod:`tamp.motion.world_adapter`: ``world_checker``,
``collisions``, ``is_collision_free``) all answer through it. Two ways to answer the same
question, which must agree:
- ``broadphase``: one ``performCollisionDetection`` pass, then ``getContactPoints`` for the robot
  and each held body (Bullet's AABB broadphase culls far pairs once for the whole world);
- ``pairwise``: ``getClosestPoints`` per checked self link pair and per (robot or held body,
  obstacle body) pair.

A state collides when any checked pair is closer than ``clearance`` (m; 0 = touching is still
free, any penetration is not; a small negative value tolerates numerical contact). With
``held_clearance`` a held body must also keep that gap to the ``gap_bodies`` (e.g. the tableware a
carried stack passes over); a pair in ``gap_start`` (already closer at the start: distance by
(held body, other body)) may not get closer than it started. Held objects
follow their robot link with a fixed offset; contacts between held objects (a carried stack) and
with the gripper links are allowed.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from robots.bullet import pb
from robots.kinematics import compose_poses, matrix_to_pose, pose_to_matrix

BROADPHASE = "broadphase"
PAIRWISE = "pairwise"
GAP_SLACK = 1e-4  # m a pair that starts within the held clearance may close in by (numerical noise)
Hit = tuple[int, int, int, int, float]  # (body a, link a, body b, link b, distance [m]) of a colliding pair
Keep = Callable[[Hit], bool]


@dataclass(frozen=True, eq=False)
class Attachment:
    """A body carried by robot link ``link`` at fixed pose ``offset`` (4x4, link frame -> body)."""

    body: int
    link: int
    offset: np.ndarray
    touching_links: frozenset[int] = frozenset()  # robot links it may touch (the gripper)
    # ``offset`` as (position, quaternion), derived once: placing held bodies composes it per query
    offset_pose: tuple[tuple[float, float, float], tuple[float, float, float, float]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset_pose", matrix_to_pose(np.asarray(self.offset, dtype=float)))


def attachment_offset(client: int, robot: int, link: int, body: int) -> np.ndarray:
    """The current pose of ``body`` in the frame of robot link ``link`` (to grasp it as it lies)."""
    st = pb.getLinkState(robot, link, computeForwardKinematics=True, physicsClientId=client)
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    return np.linalg.inv(pose_to_matrix(st[4], st[5])) @ pose_to_matrix(pos, orn)


def body_aabb(client: int, body: int, links: Sequence[int] | None = None) -> np.ndarray:
    """The box (2 x 3: low, high corner) round every link of ``body`` (``links``: its link indices,
    -1 the base, when known): a compound of more than 16 parts spans two links (scenes.objects), and
    its base link's box alone missed up to 8 mm of a small bowl's rim (a tray lowered beside it
    pushed it 56 mm: generated scene n9 H4 seed 10537)."""
    if links is None:
        links = range(-1, pb.getNumJoints(body, physicsClientId=client))
    boxes = np.array([pb.getAABB(body, link, physicsClientId=client) for link in links])
    return np.array([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])


class CollisionChecker:
    """State validity for ``joints`` of ``robot`` inside PyBullet client ``client``.

    ``self_pairs``: robot link pairs to check against each other (adjacent and always-touching
    pairs already left out); ``obstacles``: bodies the robot and held objects must not touch;
    ``allowed``: (body, body) pairs whose contacts are ignored, e.g. (held object, the support it
    is lifted from). Calling the checker moves the robot (kinematically) to the state.
    """

    def __init__(
        self,
        client: int,
        robot: int,
        joints: Sequence[int],
        obstacles: Iterable[int],
        self_pairs: Iterable[tuple[int, int]] = (),
        attachments: Sequence[Attachment] = (),
        clearance: float = 0.0,
        method: str = BROADPHASE,
        allowed: Iterable[tuple[int, int]] = (),
        before_check: Callable[[str], None] | None = None,
        held_clearance: float = 0.0,
        gap_bodies: Iterable[int] = (),
        gap_start: dict[tuple[int, int], float] | None = None,
    ) -> None:
        if method not in (BROADPHASE, PAIRWISE):
            raise ValueError(f"collision method {method!r}: use {BROADPHASE!r} or {PAIRWISE!r}")
        self.client, self.robot, self.joints = client, robot, tuple(joints)
        self.attachments = tuple(attachments)
        held = {a.body for a in self.attachments}
        self.obstacles = tuple(b for b in obstacles if b != robot and b not in held)
        self.self_pairs = tuple(sorted({(min(a, b), max(a, b)) for a, b in self_pairs}))
        self._self_set = frozenset(self.self_pairs)
        self.clearance = float(clearance)
        self.method = method
        self.allowed = frozenset(frozenset(p) for p in allowed)
        self._held = {att.body: att for att in self.attachments}
        self._obstacle_set = frozenset(self.obstacles)
        self.checks = 0
        self.seconds = 0.0  # wall time spent answering checks
        self._zero_velocities = [[0.0] for _ in self.joints]
        self.before_check = before_check  # e.g. the world switching its collision filter masks
        self.held_clearance = float(held_clearance)
        self.gap_bodies = tuple(sorted(frozenset(gap_bodies) & self._obstacle_set))
        self.gap_start = dict(gap_start or {})
        self._links: dict[int, range] = {}  # body -> its link indices (the base is -1)
        self._gap_poses: tuple | None = None  # the gap bodies' base poses when their boxes were taken
        self._gap_boxes = np.zeros((0, 2, 3))
        if self.held_clearance > 0.0:
            for b in self.gap_bodies:
                if any(pb.getJointInfo(b, j, physicsClientId=client)[2] != pb.JOINT_FIXED
                       for j in range(pb.getNumJoints(b, physicsClientId=client))):
                    raise ValueError(f"gap body {b} has a moving joint: its box would not follow its base pose")

    def with_method(self, method: str) -> CollisionChecker:
        """The same checker answering with the other method (for the agreement benchmark)."""
        return CollisionChecker(self.client, self.robot, self.joints, self.obstacles, self.self_pairs,
                                self.attachments, self.clearance, method,
                                [tuple(p) for p in self.allowed], self.before_check,
                                self.held_clearance, self.gap_bodies, self.gap_start)

    def current_state(self) -> np.ndarray:
        """The checked joints' positions now (to put the robot back after planning)."""
        return np.array([s[0] for s in pb.getJointStates(self.robot, self.joints, physicsClientId=self.client)])

    def set_state(self, q: np.ndarray) -> None:
        """Move the robot joints (and what it holds) to ``q`` without physics."""
        # one multi-joint reset: per-joint resetJointState recomputes the link transforms 7 times (5x slower)
        pb.resetJointStatesMultiDof(self.robot, self.joints, targetValues=[[float(v)] for v in q],
                                    targetVelocities=self._zero_velocities, physicsClientId=self.client)
        for att in self.attachments:
            st = pb.getLinkState(self.robot, att.link, computeForwardKinematics=True, physicsClientId=self.client)
            pos, orn = compose_poses(st[4], st[5], *att.offset_pose)
            pb.resetBasePositionAndOrientation(att.body, pos, orn, physicsClientId=self.client)

    def _contact_collides(self, a: int, link_a: int, b: int, link_b: int, distance: float) -> bool:
        if distance >= self.clearance:
            return False
        robot, held = self.robot, self._held
        if a == robot and b == robot:
            return (min(link_a, link_b), max(link_a, link_b)) in self._self_set
        if a in held and b in held:
            return False  # objects of one carried stack rest on each other
        if a in held and b == robot:
            return link_b not in held[a].touching_links
        if b in held and a == robot:
            return link_a not in held[b].touching_links
        mover, other = (a, b) if (a == robot or a in held) else (b, a)
        return other in self._obstacle_set and frozenset((mover, other)) not in self.allowed

    def _broadphase_hits(self, first: bool, keep: Keep | None) -> list[Hit]:
        """One broadphase + narrowphase pass for the whole world, then the robot's and held bodies' contacts."""
        pb.performCollisionDetection(physicsClientId=self.client)
        hits: list[Hit] = []
        for body in (self.robot, *(att.body for att in self.attachments)):
            for c in pb.getContactPoints(bodyA=body, physicsClientId=self.client):
                if body != self.robot and self.robot in (c[1], c[2]):
                    continue  # already seen from the robot's side
                hit = (c[1], c[3], c[2], c[4], c[8])
                if self._contact_collides(*hit) and (keep is None or keep(hit)):
                    hits.append(hit)
                    if first:
                        return hits
        return hits

    def _pairwise_hits(self, first: bool, keep: Keep | None) -> list[Hit]:
        """Closest-point queries per self link pair and per (robot or held body, obstacle) pair."""
        cid, d = self.client, self.clearance
        hits: list[Hit] = []
        queries = [((self.robot, self.robot, d, la, lb), True) for la, lb in self.self_pairs]
        movers = (self.robot, *(att.body for att in self.attachments))
        queries += [((body, other, d), False) for body in movers for other in self.obstacles]
        queries += [((att.body, self.robot, d), False) for att in self.attachments]
        for args, self_pair in queries:
            for p in pb.getClosestPoints(*args, physicsClientId=cid):
                hit = (p[1], p[3], p[2], p[4], p[8])
                if (p[8] < d if self_pair else self._contact_collides(*hit)) and (keep is None or keep(hit)):
                    hits.append(hit)
                    if first:
                        return hits
        return hits

    def contacts(self, first: bool = False, keep: Keep | None = None) -> list[Hit]:
        """The colliding pairs in the robot's current state, by this checker's method, as (body a,
        link a, body b, link b, distance); ``keep`` drops hits, ``first`` stops at the first kept."""
        if self.before_check is not None:
            self.before_check(self.method)
        return self._hits(first, keep)

    def _hits(self, first: bool, keep: Keep | None) -> list[Hit]:
        hits = (self._broadphase_hits if self.method == BROADPHASE else self._pairwise_hits)(first, keep)
        if (hits and first) or self.held_clearance <= 0.0 or not self.gap_bodies:
            return hits
        return hits + self._gap_hits(first, keep)

    def held_gaps(self) -> dict[tuple[int, int], float]:
        """The (held body, gap body) pairs closer than ``held_clearance`` now, with their distance."""
        out: dict[tuple[int, int], float] = {}
        for hit in self._gap_hits(False, None, limits=False):
            pair = (hit[0], hit[2])
            out[pair] = min(out.get(pair, np.inf), hit[4])
        return out

    def _gap_hits(self, first: bool, keep: Keep | None, limits: bool = True) -> list[Hit]:
        """Held bodies closer than ``held_clearance`` to a gap body (or, for a pair in ``gap_start``,
        closer than at the start); an AABB test leaves out the far pairs (closest points cost ~4 us)."""
        cid, c = self.client, self.held_clearance
        boxes = self._gap_body_boxes()
        hits: list[Hit] = []
        for att in self.attachments:
            lo, hi = self._aabb(att.body)
            near = np.flatnonzero(np.all(boxes[:, 0] - c <= hi, axis=1) & np.all(boxes[:, 1] + c >= lo, axis=1))
            for k in near:
                other = self.gap_bodies[k]
                if frozenset((att.body, other)) in self.allowed:
                    continue
                limit = self.gap_start.get((att.body, other), c) - GAP_SLACK if limits else c
                for p in pb.getClosestPoints(att.body, other, c, physicsClientId=cid):
                    hit = (p[1], p[3], p[2], p[4], p[8])
                    if p[8] < limit and (keep is None or keep(hit)):
                        hits.append(hit)
                        if first:
                            return hits
        return hits

    def _gap_body_boxes(self) -> np.ndarray:
        """The gap bodies' boxes (n x 2 x 3), taken again only when one of them moved: a gap body is
        rigid (its links hang on fixed joints, scenes.objects), so its base pose fixes its box, and
        asking for the poses costs a tenth of building the boxes on every check."""
        cid = self.client
        poses = tuple(pb.getBasePositionAndOrientation(b, physicsClientId=cid) for b in self.gap_bodies)
        if poses != self._gap_poses:
            self._gap_boxes = np.array([self._aabb(b) for b in self.gap_bodies]).reshape(-1, 2, 3)
            self._gap_poses = poses
        return self._gap_boxes

    def _aabb(self, body: int) -> np.ndarray:
        """:func:`body_aabb` with the body's link indices looked up once."""
        links = self._links.get(body)
        if links is None:
            links = self._links[body] = range(-1, pb.getNumJoints(body, physicsClientId=self.client))
        return body_aabb(self.client, body, links)

    def in_collision(self, q: np.ndarray) -> bool:
        t0 = time.perf_counter()
        self.checks += 1
        if self.before_check is not None:
            self.before_check(self.method)
        self.set_state(q)
        hit = bool(self._hits(True, None))
        self.seconds += time.perf_counter() - t0
        return hit

    def __call__(self, q: np.ndarray) -> bool:
        """``is_valid(q)``: True when the state is free."""
        return not self.in_collision(q)
