"""The simulated world: one PyBullet client holding the floor, table, cabinet, mobile Panda and tableware.

:class:`World` owns its client (no global client id), builds the world from a ``tamp-scene/1``
scene with a "sim" layout, rebuilds it deterministically (:meth:`World.reset`), and offers what the
motion layer needs: kinematic robot configuration (:meth:`World.set_robot`), the collision-filter
modes and self-collision pairs the one collision checker uses (:mod:`tamp.motion.world_adapter`),
grasp attachment with a fixed constraint (:meth:`World.attach`), physics stepping at 500 Hz with 100
solver iterations (resting objects put to sleep sooner than Bullet would: :mod:`scenes.world_sleep`),
object poses, and save/restore (:meth:`World.snapshot`, :meth:`World.restore`).
Physics checks (settle, rest-on-support, carrying) live in :mod:`scenes.world_physics`.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from robots.bullet import pb
from robots.config import RobotConfig
from robots.kinematics import matrix_to_pose, pose_to_matrix, transform
from robots.model import MobilePanda
from robots.self_collision import apply_pair_filters, load_pair_lists
from scenes.layout_sim import footprint_box
from scenes.objects import ObjectBody, RestHeights, object_pose, spawn_object
from scenes.objects_geometry import body_spec
from scenes.sim_validation import validate_sim_scene
from scenes.world_sleep import RestingSleeper, asleep
from scenes.world_static import (
    build_cabinet,
    build_floor,
    build_slot_markers,
    build_table,
)
from tamp.scene import Scene

# s: physics step (500 Hz). Trajectories stay on libfranka's 1 ms grid and physics follows every
# second sample (scenes.world_physics.follow): the same slip and rest results as at 1 kHz
# (scripts/carry_slip.py, tests/scripts/test_carry_slip.py) for 40 % less CPU per run.
DT = 0.002
SOLVER_ITERATIONS = 100
SOLVER_RESIDUAL = 1e-7  # the solver stops iterating once its residual is below this (PyBullet's default)
SPAWN_CLEARANCE = 0.0005  # m above the table when spawning (no initial penetration)
REST_CONTACT = 0.002  # m: an object this close above another rests on it (stack_above)
CONSTRAINT_FORCE = 2000.0  # N: the grasp constraint's maximum force
# collision filter groups: in "query" mode resting objects and furniture collide only with the
# robot and what it holds (so a query skips the table's resting contacts); "physics" mode: all
GROUP_STATIC, GROUP_OBJECT, GROUP_ROBOT, GROUP_HELD = 1, 2, 4, 8
MASK_ALL = -1
BASE_STANDOFF = 0.05  # m between the deck's front and the table edge


@dataclass
class Attachment:
    """The grasped object (held by a fixed constraint) and the riders carried on it by friction."""

    object_id: str
    constraint: int
    tcp_to_object: np.ndarray
    riders: dict[str, np.ndarray] = field(default_factory=dict)  # id -> TCP-to-object pose

    @property
    def held(self) -> tuple[str, ...]:
        return (self.object_id, *self.riders)


@dataclass(frozen=True)
class WorldSnapshot:
    """Everything that changes while planning or simulating: joints, object states, grasp, time."""

    joints: tuple[tuple[float, float], ...]
    objects: dict[str, tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], tuple[float, ...]]]
    grasp: tuple[str, tuple[float, ...], dict[str, tuple[float, ...]]] | None
    time: float
    sleeper: tuple = (0, ())  # scenes.world_sleep.RestingSleeper.state()


class World:
    """The PyBullet world for one simulator scene (see the module docstring)."""

    def __init__(
        self,
        scene: Scene,
        *,
        gui: bool = False,
        time_step: float = DT,
        solver_iterations: int = SOLVER_ITERATIONS,
        solver_residual: float = SOLVER_RESIDUAL,
        config: RobotConfig | None = None,
        source: str = "scene",
    ):
        self.scene = scene
        self.layout = validate_sim_scene(scene, source)
        self.time_step = float(time_step)
        self.physics_steps = 0  # steps simulated so far (a cost counter: snapshots do not restore it)
        self.solver_iterations = int(solver_iterations)
        self.solver_residual = float(solver_residual)
        self.gui = gui
        self._config = config
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        if gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=self.client)
        self.rest_heights = RestHeights()
        self._build()

    # --- building ---------------------------------------------------------------------------
    def _build(self) -> None:
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.time_step, numSolverIterations=self.solver_iterations,
            solverResidualThreshold=self.solver_residual, deterministicOverlappingPairs=1, physicsClientId=c,
        )
        self.floor = build_floor(c)
        self.table = build_table(c, self.layout.table)
        self.cabinet = build_cabinet(c, self.layout.cabinet, self.layout.back_height)
        cats = {o.id: o.category for o in self.scene.objects}
        self.slot_markers = build_slot_markers(c, self.layout.cabinet, self.layout.slots, lambda i: footprint_box(cats[i]))
        self.robot = MobilePanda(c, self._config)
        self.config = self.robot.config
        self.self_collision_pairs = apply_pair_filters(self.robot, load_pair_lists())
        self.gripper_link_names = {
            f"robot:{self.robot.link_name[j]}" for j in (self.robot.hand_link, *self.robot.finger_links)
        }
        self.robot.set_base(self.layout.robot_start)
        self.robot.hold()
        self.objects: dict[str, ObjectBody] = {}
        z = self.layout.table.height + SPAWN_CLEARANCE
        for o in self.scene.objects:
            spec = body_spec(o.category, mass=o.weight)
            pose = object_pose(o.position[0], o.position[1], z, o.yaw)
            self.objects[o.id] = spawn_object(c, o.id, spec, pose, visual=True)
        for ob in self.objects.values():
            pb.changeDynamics(ob.body, -1, activationState=pb.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=c)
        self.static_names = {self.floor: "floor", self.table: "table", self.cabinet: "cabinet"}
        self.body_names = {**self.static_names, **{ob.body: oid for oid, ob in self.objects.items()}}
        self.bodies = {name: body for body, name in self.body_names.items()}  # name -> body id
        self.grasp: Attachment | None = None
        self.time = 0.0
        self._sleeper = RestingSleeper.for_time_step(self.time_step)
        self._stale: set[str] = set()  # motor groups whose targets lag a kinematic reset
        self._mode = "physics"
        for link in self.robot.collision_links:
            pb.setCollisionFilterGroupMask(self.robot.body, link, GROUP_ROBOT, MASK_ALL, physicsClientId=c)
        self._apply_masks()

    def _body_links(self, body: int) -> range:
        return range(-1, pb.getNumJoints(body, physicsClientId=self.client))

    def _apply_masks(self) -> None:
        query = self._mode == "query"
        narrow = GROUP_ROBOT | GROUP_HELD
        held = set(self.held)
        for body in self.static_names:
            pb.setCollisionFilterGroupMask(body, -1, GROUP_STATIC, narrow if query else MASK_ALL, physicsClientId=self.client)
        for oid, ob in self.objects.items():
            group = GROUP_HELD if oid in held else GROUP_OBJECT
            mask = narrow if (query and oid not in held) else MASK_ALL
            for link in self._body_links(ob.body):
                pb.setCollisionFilterGroupMask(ob.body, link, group, mask, physicsClientId=self.client)

    def collision_mode(self, mode: str) -> None:
        """'query' (robot and held objects vs the rest only) or 'physics' (everything collides)."""
        if mode not in ("query", "physics"):
            raise ValueError(f"collision mode {mode!r}: use 'query' or 'physics'")
        if mode != self._mode:
            self._mode = mode
            self._apply_masks()

    def reset(self) -> None:
        """Rebuild the world from the scene (same command sequence, so the same state bit for bit)."""
        self._build()

    def close(self) -> None:
        self.rest_heights.close()
        if pb.isConnected(self.client):
            pb.disconnect(self.client)

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- robot configuration (kinematic) ----------------------------------------------------
    def set_robot(self, *, base=None, arm=None, gripper: float | None = None) -> None:
        """Put the robot (and anything it holds) in a configuration instantly, without physics."""
        if base is not None:
            self.robot.set_base(base)
        if arm is not None:
            self.robot.set_arm(arm)
        if gripper is not None:
            self.robot.set_gripper(gripper)
        if self.grasp is not None and (base is not None or arm is not None):
            tcp = self.robot.tcp_transform()
            self.objects[self.grasp.object_id].set_pose(self.client, tcp @ self.grasp.tcp_to_object)
            for rid, rel in self.grasp.riders.items():
                self.objects[rid].set_pose(self.client, tcp @ rel)
        for group, value in (("base", base), ("arm", arm), ("gripper", gripper)):
            if value is not None:
                self._stale.add(group)

    def robot_state(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(base x, y, yaw; arm q; gripper width)."""
        return self.robot.base_pose(), self.robot.arm_q(), self.robot.gripper_width()

    # --- objects ----------------------------------------------------------------------------
    def object_pose(self, object_id: str) -> np.ndarray:
        """World pose (4x4) of an object's frame (bottom centre, body axis up)."""
        return self.objects[self._known(object_id)].pose(self.client)

    def object_poses(self) -> dict[str, np.ndarray]:
        return {oid: ob.pose(self.client) for oid, ob in self.objects.items()}

    def set_object_pose(self, object_id: str, pose: np.ndarray) -> None:
        """Teleport an object (zero velocity); use for setting up tests and planning states."""
        self.objects[self._known(object_id)].set_pose(self.client, pose)
        self.wake([object_id])

    def category(self, object_id: str) -> str:
        return self.objects[self._known(object_id)].spec.category

    def _known(self, object_id: str) -> str:
        if object_id not in self.objects:
            raise KeyError(f"no object {object_id!r} in this world; objects: {', '.join(sorted(self.objects))}")
        return object_id

    def support_surface(self, support: str) -> float:
        """Top height of 'table' or 'cabinet'."""
        if support == "table":
            return self.layout.table.height
        if support == "cabinet":
            return self.layout.cabinet.height
        raise KeyError(f"{support!r} is not a surface; use 'table' or 'cabinet'")

    def stack_above(self, object_id: str) -> list[str]:
        """Objects resting (directly or through others) on ``object_id``, found from contacts."""
        self.collision_mode("physics")
        above: list[str] = []
        frontier = [object_id]
        while frontier:
            low = frontier.pop()
            low_z = self.object_pose(low)[2, 3]
            for other in self.objects:
                if other in above or other == object_id or not self.touching(low, other, REST_CONTACT):
                    continue
                if self.object_pose(other)[2, 3] > low_z + 1e-4:
                    above.append(other)
                    frontier.append(other)
        return above

    def touching(self, a: str, b: str, distance: float = 1e-3) -> bool:
        """Whether two bodies (object ids, 'table', 'cabinet', 'floor') are closer than ``distance`` (m).

        A direct closest-point query: Bullet computes no new contacts between two sleeping bodies."""
        self.collision_mode("physics")
        return bool(pb.getClosestPoints(self.bodies[a], self.bodies[b], distance, physicsClientId=self.client))

    # --- grasping ---------------------------------------------------------------------------
    def attach(self, object_id: str, riders: Iterable[str] | None = None) -> Attachment:
        """Hold ``object_id`` with a fixed constraint to the hand; ``riders`` (default: the stack
        above it) move with it in kinematic updates but are held only by friction in physics."""
        self._known(object_id)
        if self.grasp is not None:
            raise RuntimeError(f"already holding {self.grasp.object_id!r}; detach() first")
        rider_ids = self.stack_above(object_id) if riders is None else [self._known(r) for r in riders]
        tcp = self.robot.tcp_transform()
        inv_tcp = np.linalg.inv(tcp)
        obj = self.objects[object_id]
        hand_state = pb.getLinkState(self.robot.body, self.robot.hand_link, computeForwardKinematics=True,
                                     physicsClientId=self.client)
        hand_com = pose_to_matrix(hand_state[0], hand_state[1])
        pos, orn = pb.getBasePositionAndOrientation(obj.body, physicsClientId=self.client)
        rel_pos, rel_orn = matrix_to_pose(np.linalg.inv(hand_com) @ pose_to_matrix(pos, orn))
        cid = pb.createConstraint(
            self.robot.body, self.robot.hand_link, obj.body, -1, pb.JOINT_FIXED, [0, 0, 0],
            parentFramePosition=rel_pos, childFramePosition=[0, 0, 0],
            parentFrameOrientation=rel_orn, childFrameOrientation=[0, 0, 0, 1], physicsClientId=self.client,
        )
        pb.changeConstraint(cid, maxForce=CONSTRAINT_FORCE, physicsClientId=self.client)
        self._gripper_contacts(obj.body, enabled=False)
        self.wake([object_id, *rider_ids])
        self.grasp = Attachment(
            object_id, cid, inv_tcp @ obj.pose(self.client),
            {r: inv_tcp @ self.objects[r].pose(self.client) for r in rider_ids},
        )
        self._apply_masks()
        return self.grasp

    @property
    def held(self) -> tuple[str, ...]:
        """The held object and its riders; () when nothing is held."""
        return self.grasp.held if self.grasp is not None else ()

    def awake_objects(self) -> list[str]:
        """The objects Bullet simulates now (not asleep)."""
        return [oid for oid, ob in self.objects.items() if not asleep(self.client, ob.body)]

    def wake(self, object_ids: Iterable[str]) -> None:
        """Wake resting objects that are moved or let go (a sleeping body ignores gravity and contacts)."""
        for oid in object_ids:
            self._sleeper.forget(oid)
            pb.changeDynamics(self.objects[oid].body, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP,
                              physicsClientId=self.client)

    def held_loads(self) -> tuple[tuple[float, np.ndarray], ...]:
        """(mass kg, centre of mass in the TCP frame) of the held object and each rider, for the
        arm's inverse dynamics (:meth:`robots.model.MobilePanda.joint_torques`); () when nothing is held."""
        if self.grasp is None:
            return ()
        g = self.grasp
        rels = {g.object_id: g.tcp_to_object, **g.riders}
        return tuple((float(self.objects[o].spec.mass), (rel @ np.r_[self.objects[o].com, 1.0])[:3])
                     for o, rel in rels.items())

    def _gripper_contacts(self, body: int, enabled: bool) -> None:
        """While the constraint holds an object, its contacts with the hand and fingers are off:
        they would only fight the constraint (and cost solver time)."""
        for link in (self.robot.hand_link, *self.robot.finger_links):
            for olink in self._body_links(body):
                pb.setCollisionFilterPair(self.robot.body, body, link, olink, int(enabled), physicsClientId=self.client)

    def detach(self) -> str:
        """Release the grasped object (remove the constraint); returns its id."""
        if self.grasp is None:
            raise RuntimeError("detach(): nothing is held")
        pb.removeConstraint(self.grasp.constraint, physicsClientId=self.client)
        self.wake(self.grasp.held)
        self._gripper_contacts(self.objects[self.grasp.object_id].body, enabled=True)
        oid, self.grasp = self.grasp.object_id, None
        self._apply_masks()
        return oid

    # --- physics ----------------------------------------------------------------------------
    def step(self, steps: int = 1) -> None:
        """Advance physics by ``steps`` fixed steps (the robot holds its commanded targets)."""
        self.collision_mode("physics")
        if self._stale:
            self._hold_stale()
        for _ in range(int(steps)):
            pb.stepSimulation(physicsClientId=self.client)
            self._sleeper.stepped(self)
        self.physics_steps += int(steps)
        self.time += steps * self.time_step

    def command(self, *, base=None, base_velocity=None, arm=None, arm_velocity=None, gripper: float | None = None) -> None:
        """Set motor targets for the next physics steps (position control); other groups keep theirs."""
        if base is not None:
            self.robot.command_base(base, base_velocity)
            self._stale.discard("base")
        if arm is not None:
            self.robot.command_arm(arm, arm_velocity)
            self._stale.discard("arm")
        if gripper is not None:
            self.robot.command_gripper(gripper)
            self._stale.discard("gripper")

    def _hold_stale(self) -> None:
        """Motors of kinematically reset joint groups hold the new configuration."""
        if "base" in self._stale:
            self.robot.command_base(self.robot.base_pose())
        if "arm" in self._stale:
            self.robot.command_arm(self.robot.arm_q())
        if "gripper" in self._stale:
            self.robot.command_gripper(self.robot.gripper_width())
        self._stale.clear()

    # --- save / restore ---------------------------------------------------------------------
    def snapshot(self) -> WorldSnapshot:
        """The current state (for planning: take one, try things, restore it)."""
        c = self.client
        n = pb.getNumJoints(self.robot.body, physicsClientId=c)
        joints = tuple((float(s[0]), float(s[1])) for s in pb.getJointStates(self.robot.body, range(n), physicsClientId=c))
        objects = {}
        for oid, ob in self.objects.items():
            pos, orn = pb.getBasePositionAndOrientation(ob.body, physicsClientId=c)
            lin, ang = pb.getBaseVelocity(ob.body, physicsClientId=c)
            objects[oid] = (tuple(pos), tuple(orn), tuple(lin), tuple(ang))
        grasp = None
        if self.grasp is not None:
            g = self.grasp
            grasp = (g.object_id, tuple(g.tcp_to_object.ravel()), {r: tuple(t.ravel()) for r, t in g.riders.items()})
        return WorldSnapshot(joints, objects, grasp, self.time, self._sleeper.state())

    def restore(self, snap: WorldSnapshot) -> None:
        """Return to a snapshot: joints, object poses and velocities, the grasp and the clock."""
        if self.grasp is not None:
            self.detach()
        self._reset_bodies(snap)
        if snap.grasp is not None:
            oid, rel, riders = snap.grasp
            self.attach(oid, riders=list(riders))
            self.grasp.tcp_to_object = np.array(rel).reshape(4, 4)
            self.grasp.riders = {r: np.array(t).reshape(4, 4) for r, t in riders.items()}
        self.time = snap.time
        self._stale.update(("base", "arm", "gripper"))

    @contextmanager
    def saved(self) -> Iterator[World]:
        """Try things (set the robot, attach, detach) and come back exactly: joints, object poses and
        velocities, the grasp (the same constraint when it was not touched), the collision mode and
        which motor targets are stale. Motor targets themselves are untouched by kinematic resets."""
        snap = self.snapshot()
        grasp, mode, stale = self.grasp, self._mode, set(self._stale)
        try:
            yield self
        finally:
            if self.grasp is not grasp:
                if self.grasp is not None:
                    self.detach()
                self.restore(snap)
                if grasp is not None:  # the re-made constraint keeps the snapshot's offsets
                    grasp.constraint = self.grasp.constraint
                    self.grasp = grasp
            else:
                self._reset_bodies(snap)
            self.time = snap.time
            self.collision_mode(mode)
            self._apply_masks()
            self._stale = stale

    def _reset_bodies(self, snap: WorldSnapshot) -> None:
        """Reset joints, objects and the resting looks to ``snap``; what did not change is not
        touched (a reset re-normalises a quaternion in its last bit)."""
        c = self.client
        n = pb.getNumJoints(self.robot.body, physicsClientId=c)
        now = pb.getJointStates(self.robot.body, range(n), physicsClientId=c)
        for j, (q, dq) in enumerate(snap.joints):
            if (float(now[j][0]), float(now[j][1])) != (q, dq):
                pb.resetJointState(self.robot.body, j, q, dq, physicsClientId=c)
        for oid, (pos, orn, lin, ang) in snap.objects.items():
            body = self.objects[oid].body
            p, o = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            v, w = pb.getBaseVelocity(body, physicsClientId=c)
            if (tuple(p), tuple(o), tuple(v), tuple(w)) != (pos, orn, lin, ang):
                pb.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=c)
                pb.resetBaseVelocity(body, lin, ang, physicsClientId=c)
                self.wake([oid])
        self._sleeper.restore(snap.sleeper)

    # --- placement helpers ------------------------------------------------------------------
    def rest_height(self, lower: str, upper: str) -> float:
        """Height of ``upper``'s frame above ``lower``'s frame when resting centred on it (categories)."""
        return self.rest_heights(lower, upper)

    def slot_pose(self, object_id: str) -> np.ndarray:
        """Pose of an object standing in its own cabinet slot (frame on the cabinet top)."""
        x, y = self.layout.slots[self._known(object_id)]
        return transform(None, (x, y, self.layout.cabinet.height))

    def base_poses_near(self, xy, surface: str = "table", offsets=(0.0, -0.15, 0.15)) -> list[np.ndarray]:
        """Base poses (x, y, yaw) facing ``surface`` with the arm's shoulder abreast of ``xy``; nearest
        first. The table is reached from all four sides (its long sides and its ends), the cabinet
        from its open (-y) side only."""
        from robots.kinematics import DECK_SIZE, shoulder_distance

        furn = self.layout.table if surface == "table" else self.layout.cabinet
        back = DECK_SIZE[0] / 2 + BASE_STANDOFF
        poses = []
        for side in ((-1, 1) if surface == "table" else (-1,)):  # long sides
            edge = furn.center[1] + side * furn.size[1] / 2
            yaw = -side * np.pi / 2  # face the furniture
            for dx in offsets:
                poses.append(np.array([float(xy[0]) + dx, edge + side * back, yaw]))
        if surface == "table":  # the ends
            for side in (-1, 1):
                edge = furn.center[0] + side * furn.size[0] / 2
                yaw = 0.0 if side < 0 else np.pi
                for dy in offsets:
                    poses.append(np.array([edge + side * back, float(xy[1]) + dy, yaw]))
        return sorted(poses, key=lambda p: shoulder_distance(p, xy))
