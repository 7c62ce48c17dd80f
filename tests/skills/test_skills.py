"""Skills plan a whole command before anything moves; an infeasible one leaves the world exactly as it was."""

import copy
import sys
from dataclasses import replace

import numpy as np
import pybullet as pb
import pytest

from scenes.world import World
from scenes.world_physics import settle
from tamp.execution.motion_steps import StepRunner
from tamp.grasps import place_on_object
from tamp.motion.world_adapter import collisions
from tamp.skills import Command, Infeasible, MotionPlanner, drive, pick, place
from tamp.skills.command import Attach, Close, Motion

from .conftest import far_object_scene, settle_cup_on_tray


def _state(world, held_tol=False, ids=None):
    """Everything a skill could disturb: joints, objects, the grasp and its constraint, collision mode.

    ``held_tol``: the held objects' poses rounded to 1e-12 (moving them with the hand and back
    re-normalises their quaternions in the last bit)."""
    snap = world.snapshot()
    rounded = list(world.grasp.held) if held_tol and world.grasp is not None else list(ids or ())
    if rounded:
        objects = dict(snap.objects)
        for h in rounded:
            objects[h] = tuple(tuple(round(v, 12) for v in part) for part in objects[h])
        snap = replace(snap, objects=objects)
    cons = [pb.getConstraintInfo(pb.getConstraintUniqueId(i, physicsClientId=world.client), physicsClientId=world.client)
            for i in range(pb.getNumConstraints(physicsClientId=world.client))]
    grasp = None if world.grasp is None else (world.grasp.object_id, world.grasp.constraint,
                                              world.grasp.tcp_to_object.tobytes(),
                                              {r: t.tobytes() for r, t in world.grasp.riders.items()})
    contacts = [(c.a, c.b) for c in collisions(world)]
    world.collision_mode("query")  # collisions() switched it: compare like with like
    return snap, cons, grasp, world._mode, set(world._stale), contacts


@pytest.fixture(scope="module")
def far_world():
    with World(far_object_scene()) as world:
        settle(world, 0.2)
        yield world


@pytest.fixture
def hold(far_world):
    """``hold(oid, mp)``: pick ``oid`` in ``far_world`` for real (executed) and return the pick's
    command; after the test the world is put back as it was (released first if still held)."""
    world = far_world
    snap0 = world.snapshot()

    def pick_up(oid: str, mp) -> Command:
        cmd = pick(world, mp, oid)
        assert isinstance(cmd, Command), cmd
        StepRunner(world).execute(cmd)
        return cmd

    yield pick_up
    if world.grasp is not None:
        world.detach()
    world.restore(snap0)


def test_infeasible_pick_leaves_the_world_as_it_was(far_world):
    world = far_world
    mp = MotionPlanner(world)
    world.collision_mode("query")
    before = _state(world)
    out = pick(world, mp, "bowl_0")
    assert isinstance(out, Infeasible) and not out
    assert out.objects == ("bowl_0",) and "bowl_0" in out.reason
    assert sum(n for _, n in out.counts) > 0  # the rejected candidates are counted
    assert _state(world) == before


def test_infeasible_place_while_holding_leaves_grasp_and_world_as_they_were(far_world, hold):
    world = far_world
    mp = MotionPlanner(world)
    cmd = hold("cup_0", mp)
    kinds = [type(s) for s in cmd.steps]
    assert Close in kinds and Attach in kinds and isinstance(cmd.steps[-1], Motion)
    assert world.grasp is not None and world.grasp.object_id == "cup_0"
    world.collision_mode("query")
    before = _state(world, held_tol=True)
    target = place_on_object(world.object_pose("bowl_0"), world.rest_height("bowl", "cup"))
    out = place(world, mp, target, "bowl_0", "table", open_width=cmd.grasp.width, yaws=[0.0, np.pi / 2])
    assert isinstance(out, Infeasible), out
    assert _state(world, held_tol=True) == before  # the same constraint, offsets, joints, object poses


def test_a_feasible_command_is_planned_without_moving_anything(far_world):
    world = far_world
    mp = MotionPlanner(world)
    world.collision_mode("query")
    before = _state(world, ids=["saucer_0"])
    cmd = pick(world, mp, "saucer_0")  # attaches the saucer and lifts it while planning
    assert isinstance(cmd, Command)
    assert _state(world, ids=["saucer_0"]) == before
    assert cmd.duration_s > 0 and cmd.grasp is not None
    goal = np.array([0.5, world.layout.robot_start[1], np.pi / 2])
    d = drive(world, mp, goal, "test drive")
    assert isinstance(d, Command) and _state(world, ids=["saucer_0"]) == before
    np.testing.assert_allclose(d.steps[-1].motion.trajectory.q[-1], goal, atol=1e-9)


def test_a_carry_blocked_with_the_arm_out_takes_the_faster_of_a_sampled_way_round_and_a_tucked_straight_drive(
        far_world, hold, monkeypatch):
    """A carry along the table whose straight line is blocked with the arm out (a stand-in for the
    objects the lifted arm would sweep over): the command takes whichever of the sampled way round
    (arm out) and the tuck plus straight drive costs less (the tuck counted twice, for the transfer
    back out); with one of them blocked too, the other."""
    from tamp.grasps import place_on_surface
    from tamp.motion.planning import NoPathError
    from tamp.skills.place import ARM_OUT_ATTEMPTS
    from tamp.skills.planner import SAMPLE_ATTEMPTS
    from tamp.skills.planner import MotionPlanner as Planner

    world = far_world
    mp = MotionPlanner(world)
    cmd = hold("cup_0", mp)
    real = Planner.drive
    home = world.config.home
    t = world.layout.table
    target = place_on_surface(t.center[0] + 1.1, t.center[1] - t.size[1] / 2 + 0.2, t.height)

    rounds = []  # (arm out?, sampled?, sampling rounds) of each carry drive planned

    def carry_with(blocked):
        """The place's first motions and the carry drives planned, each (arm out?, sampled?, seconds)."""
        planned = []
        rounds.clear()

        def drive(self, goal, is_valid, label, *args, sample=True, **kwargs):
            out = np.abs(self.world.robot.arm_q() - home).max() > 1e-6
            if (out and not sample) or (out, sample) in blocked:
                raise NoPathError("blocked (test)", 1, 0)
            m = real(self, goal, is_valid, label, *args, sample=sample, **kwargs)
            if label.startswith("carry"):
                planned.append((out, sample, m.motion.trajectory.duration))
                rounds.append((out, sample, kwargs.get("sample_attempts")))
            return m

        monkeypatch.setattr(Planner, "drive", drive)
        got = place(world, mp, target, "table", "table", open_width=cmd.grasp.width, yaws=[0.0, np.pi / 2])
        assert isinstance(got, Command), got
        return list(got.motions()), planned  # as planned (a tuck and a transfer may run during the drive)

    steps, planned = carry_with(blocked={(True, True)})  # no way with the arm out
    assert [st.label for st in steps[:2]] == ["tuck cup_0 before carrying it", "carry cup_0 to table (arm tucked)"]
    steps, planned = carry_with(blocked={(False, False)})  # no straight drive tucked either
    assert steps[0].label == "carry cup_0 to table" and steps[0].group == "base"
    assert (True, True, SAMPLE_ATTEMPTS) in rounds  # the sampled way round is the only way: the whole budget
    tucks = []
    real_arm_to = Planner.arm_to

    def arm_to(self, goal, is_valid, kind, label, *args, **kwargs):
        m = real_arm_to(self, goal, is_valid, kind, label, *args, **kwargs)
        if label.startswith("tuck cup_0 before carrying"):
            tucks.append(m.motion.trajectory.duration)
        return m

    monkeypatch.setattr(Planner, "arm_to", arm_to)
    steps, planned = carry_with(blocked=set())  # both planned: the cheaper taken
    assert (True, True, ARM_OUT_ATTEMPTS) in rounds  # it only has to beat the tucked drive: one round
    arm_out = [d for out, sample, d in planned if out][0]
    tucked = 2 * tucks[0] + [d for out, sample, d in planned if not out][0]
    chosen_tucked = steps[0].group == "arm"
    assert chosen_tucked == (tucked < arm_out)


def test_the_yaws_tried_from_one_standing_pose_share_its_carry_drive(far_world, hold, monkeypatch):
    """A place whose first yaw fails after the carry (its transfer refused here) tries the next yaw
    from the same standing pose with the carry drive already planned: one drive per pose."""
    from tamp.grasps import place_on_surface
    from tamp.motion.planning import NoPathError
    from tamp.skills.planner import MotionPlanner as Planner

    world = far_world
    mp = MotionPlanner(world)
    cmd = hold("cup_0", mp)
    t = world.layout.table
    target = place_on_surface(t.center[0] + 1.1, t.center[1] - t.size[1] / 2 + 0.2, t.height)
    import importlib

    place_module = importlib.import_module("tamp.skills.place")  # the package exports the function ``place``

    real_carry, real_arm_to = place_module._carry_drive, Planner.arm_to
    carries, transfers = [], []

    def carry_drive(world, mp, oid, support, base, mode):
        carries.append(tuple(np.round(base, 6)))
        return real_carry(world, mp, oid, support, base, mode)

    def arm_to(self, goal, is_valid, kind, label, *args, **kwargs):
        if label.startswith("above the place"):
            transfers.append(tuple(np.round(self.world.robot.base_pose(), 6)))
            if len(transfers) == 1:
                raise NoPathError("refused (test)", 1, 0)
        return real_arm_to(self, goal, is_valid, kind, label, *args, **kwargs)

    monkeypatch.setattr(place_module, "_carry_drive", carry_drive)
    monkeypatch.setattr(Planner, "arm_to", arm_to)
    got = place(world, mp, target, "table", "table", open_width=cmd.grasp.width, yaws=[0.0, np.pi / 2])
    assert isinstance(got, Command), got
    assert len(transfers) == 2 and transfers[0] == transfers[1]  # the second yaw from the same pose
    assert carries == [transfers[0]]  # its carry drive was planned once, for both yaws


def test_a_place_that_would_graze_a_neighbour_is_refused(far_world, hold):
    """A touching-only check let a tray slide down a mug's side in its slot and drag it along; the
    place skill keeps NEIGHBOUR_CLEARANCE from other objects on a surface."""
    from tamp.grasps import place_on_surface
    from tamp.skills.place import NEIGHBOUR_CLEARANCE

    world = far_world
    mp = MotionPlanner(world)
    cmd = hold("saucer_0", mp)
    world.collision_mode("query")
    cup = world.object_pose("cup_0")[:2, 3]
    radii = 0.032 + 0.075  # the cup at its foot (it tapers) and the saucer at its rim
    h = world.layout.table.height
    for gap, ok in ((0.003, False), (0.06, True)):
        assert (gap > NEIGHBOUR_CLEARANCE) is ok
        outs = []
        for d in ((1, 0), (-1, 0), (0, 1)):  # beside the cup on three sides
            target = place_on_surface(cup[0] + d[0] * (radii + gap), cup[1] + d[1] * (radii + gap), h)
            outs.append(place(world, mp, target, "table", "table", open_width=cmd.grasp.width, yaws=[0.0],
                              free_yaw=True))
        if ok:
            assert any(outs), [o.message() for o in outs]
        else:
            assert not any(outs)
            assert any("a neighbour within" in r for o in outs for r, _ in o.counts), [o.message() for o in outs]


def test_shared_bases_put_a_pose_that_reaches_pick_and_place_first(far_world):
    """For a pick followed by a nearby place the first standing pose reaches both points; for
    points farther apart than the arm reaches, no pose is counted as reaching both."""
    import numpy as np

    from robots.kinematics import shoulder_distance
    from tamp.skills.candidates import (
        REACH,
        drive_estimate,
        same_base,
        shared_bases,
        side_of,
        stepped_back,
    )

    w = far_world
    t = w.layout.table
    current = w.robot.base_pose()
    edge = t.center[1] - t.size[1] / 2 + 0.2  # 20 cm in from a long side
    a = np.array([t.center[0] - 0.15, edge])
    b = np.array([t.center[0] + 0.15, edge])
    first = shared_bases(w, a, b, current)[0]
    assert shoulder_distance(first, a) <= REACH and shoulder_distance(first, b) <= REACH
    assert side_of(w, first) == side_of(w, current)  # the robot's side of the table: no drive round it
    far = np.array([t.center[0] + 1.8, edge])
    bases = shared_bases(w, a, far, current)
    assert not any(shoulder_distance(p, a) <= REACH and shoulder_distance(p, far) <= REACH for p in bases)
    back = stepped_back(w.base_poses_near(a, "table"), a)  # last, after the sorted ones
    assert back and all(same_base(p, q) for p, q in zip(bases[len(bases) - len(back):], back, strict=True))
    cost = [drive_estimate(w, current, p) for p in bases[:len(bases) - len(back)]]  # none serves both:
    assert cost == sorted(cost)  # the nearest drive first


def test_a_pick_whose_next_command_is_never_feasible_says_why(far_world):
    """The reason names the last follow-on failure (an Infeasible is falsy: it was dropped)."""
    world = far_world
    mp = MotionPlanner(world)
    out = pick(world, mp, "cup_0", then=lambda: Infeasible("place", "nowhere to put it (test)", ("cup_0",)),
               then_tries=1)
    assert not out and "and then a feasible next command (last: nowhere to put it (test)" in out.reason


def test_a_pick_stops_searching_once_every_grasp_family_has_spent_its_follow_on_tries(far_world, monkeypatch):
    """A grasp whose follow-on command failed (or whose family used up ``then_tries``) is not
    solved again from other standing poses: once every family is spent the search ends, with the
    same answer, after one look-ahead per family and no IK for the spent grasps."""
    from tamp.grasps import grasps_for
    from tamp.skills.planner import MotionPlanner as Planner

    world = far_world
    mp = MotionPlanner(world)
    families = {g.name.rsplit("_", 1)[0] for g in grasps_for(world.category("cup_0"))}
    looks: list[str] = []
    solves = {"n": 0}
    real_ik = Planner.ik

    def counted(self, *args, **kwargs):
        solves["n"] += 1
        return real_ik(self, *args, **kwargs)

    def never():
        looks.append("then")
        return Infeasible("place", "nowhere to put it (test)", ("cup_0",))

    monkeypatch.setattr(Planner, "ik", counted)
    out = pick(world, mp, "cup_0", then=never, then_tries=1)
    assert not out
    assert 1 <= len(looks) <= len(families)  # one look-ahead per family at most, from whichever base
    assert ("then: infeasible with every grasp", 1) in out.counts  # it stopped before the last bases
    assert solves["n"] <= 3 * len(grasps_for(world.category("cup_0")))  # not every base x grasp (~500 before)


def test_a_pick_from_where_the_arm_was_left_goes_by_way_of_home_when_the_direct_transit_fails(far_world, monkeypatch):
    """After a place on the table the arm stays out; when the next pick needs no drive but no
    transit from there is found, the pick tucks first and transits from home."""
    import numpy as np

    from tamp.motion.planning import NoPathError
    from tamp.skills.planner import MotionPlanner as Planner

    world = far_world
    mp = MotionPlanner(world)
    real = Planner.arm_to
    home = world.config.home

    def only_from_home(self, goal, is_valid, kind, label, *args, **kwargs):
        if kind == "transit" and label.startswith("pre-grasp") and np.abs(self.world.robot.arm_q() - home).max() > 1e-6:
            raise NoPathError("no transit from here (test)", 1, 0)
        return real(self, goal, is_valid, kind, label, *args, **kwargs)

    monkeypatch.setattr(Planner, "arm_to", only_from_home)
    with world.saved():
        out_there = np.array(home, dtype=float)
        out_there[0] += 0.3  # the arm turned away from home, as after a retreat
        world.set_robot(arm=out_there)
        cmd = pick(world, mp, "cup_0", bases=[world.robot.base_pose()])
    assert cmd, cmd.message()
    labels = [s.label for s in cmd.steps if hasattr(s, "motion")]
    assert labels[0].startswith("tuck before the pre-grasp of cup_0") and labels[1].startswith("pre-grasp cup_0")


def test_a_pick_that_drives_keeps_the_arm_out_when_that_drive_is_free_else_tucks_first(far_world, monkeypatch):
    """After a place on the table the arm stays out; a pick that must drive drives with it out
    when the straight line (or a route round the table) is free with it there, and tucks first
    (then drives, sampling if need be) when it is not."""
    import numpy as np

    from tamp.motion.planning import NoPathError
    from tamp.skills.planner import MotionPlanner as Planner

    world = far_world
    mp = MotionPlanner(world)
    home = world.config.home
    start = world.robot.base_pose()
    elsewhere = start + np.array([0.25, 0.0, 0.0])  # along the table's edge
    out_there = np.array(home, dtype=float)
    out_there[3] += 0.4  # the elbow opened, as after a retreat
    with world.saved():
        world.set_robot(arm=out_there)
        assert mp.checker("base")(elsewhere)  # (the checker leaves the base there)
        world.set_robot(base=start)
        cmd = pick(world, mp, "cup_0", bases=[elsewhere])
    assert cmd, cmd.message()
    motions = cmd.motions()
    assert motions[0].group == "base" and motions[0].label == "drive to cup_0 (arm out)"
    np.testing.assert_allclose(motions[0].motion.trajectory.q[0], start)

    real = Planner.drive

    def no_arm_out_drive(self, goal, is_valid, label, *args, sample=True, **kwargs):
        if not sample:
            raise NoPathError("blocked with the arm out (test)", 1, 0)
        return real(self, goal, is_valid, label, *args, sample=sample, **kwargs)

    monkeypatch.setattr(Planner, "drive", no_arm_out_drive)
    with world.saved():
        world.set_robot(arm=out_there)
        cmd = pick(world, mp, "cup_0", bases=[elsewhere])
    assert cmd, cmd.message()
    labels = [m.label for m in cmd.motions()]
    assert labels[0] == "tuck before driving to cup_0" and labels[1] == "drive to cup_0"


def test_a_pick_that_drives_moves_the_arm_during_the_drive_where_the_sweep_is_free(far_world):
    """The transit to the pre-grasp runs during the drive (ending with it) when the base and arm
    together touch nothing; every 5 ms of the overlap is free on an independent collision query,
    and the command is that much shorter than its motions one after another."""
    import numpy as np

    from tamp.motion.world_adapter import is_collision_free
    from tamp.skills.command import Together

    world = far_world
    mp = MotionPlanner(world)
    elsewhere = world.robot.base_pose() + np.array([0.25, 0.0, 0.0])
    with world.saved():
        cmd = pick(world, mp, "cup_0", bases=[elsewhere])
        assert cmd, cmd.message()
        merged = [s for s in cmd.steps if isinstance(s, Together)]
        assert len(merged) == 1 and merged[0].arm[-1].label.startswith("pre-grasp cup_0")
        t = merged[0]
        drive, transit = t.drive.motion.trajectory, t.arm[-1].motion.trajectory
        assert t.offsets[-1] == pytest.approx(max(0.0, drive.duration - transit.duration), abs=2e-3)
        start = int(round(t.offsets[-1] / drive.dt))
        for k in range(0, transit.samples, 5):
            base = drive.q[min(start + k, drive.samples - 1)]
            assert is_collision_free(world, base=base, arm=transit.q[k], gripper=cmd.grasp.width), \
                f"sample {k} of the overlap collides"
        in_sequence = sum(m.motion.trajectory.duration for m in cmd.motions())
        assert cmd.duration_s == pytest.approx(in_sequence - min(drive.duration, transit.duration), abs=2e-3)


def test_an_object_at_the_table_edge_is_picked_from_a_pose_stepped_back():
    """A lid 76 mm from the table's back edge stands 23 cm from the arm's mount at that edge, too
    close to reach down to; the pick stands back from the edge instead (n15 H5 seed 9712)."""
    from robots.kinematics import shoulder_distance
    from scenes.layout_sim import scene_from_categories
    from tamp.skills.candidates import STEP_BACKS, TOO_CLOSE, same_base

    scene = scene_from_categories(["lid", "cup"], 0, "edge")
    layout = copy.deepcopy(scene.layout)
    layout["table"]["size"][0] = 3.0  # the table's ends out of reach
    depth = layout["table"]["size"][1]
    where = {"lid_0": (0.0, depth / 2 - 0.076), "cup_0": (-0.4, -0.1)}
    yaw = {"lid_0": 1.631, "cup_0": 0.0}  # the knob grasps at this yaw turn the wrist where it cannot fold
    scene = replace(scene, layout=layout,
                    objects=tuple(replace(o, position=where[o.id], yaw=yaw[o.id]) for o in scene.objects))
    with World(scene) as world:
        settle(world, 0.2)
        mp = MotionPlanner(world)
        xy = world.object_pose("lid_0")[:2, 3]
        at_edge = [b for b in world.base_poses_near(xy, "table") if shoulder_distance(b, xy) < TOO_CLOSE]
        assert at_edge and not pick(world, mp, "lid_0", bases=at_edge)  # the edge poses alone cannot
        cmd = pick(world, mp, "lid_0")
        assert isinstance(cmd, Command)
        back = [b - d * np.array([np.cos(b[2]), np.sin(b[2]), 0.0]) for b in at_edge for d in STEP_BACKS]
        assert any(same_base(cmd.base, b) for b in back)  # one of the edge poses, stepped back from the table
        assert shoulder_distance(cmd.base, xy) > max(shoulder_distance(b, xy) for b in at_edge)


def test_a_stack_is_not_placed_where_the_pose_above_passes_a_tall_neighbour_within_the_carry_clearance():
    """A tray with a cup on it, to be placed in the cabinet beside a pot (14 cm tall): 10 mm from
    the tray at the pose 10 cm above the place is refused as a neighbour (so the slot shifts are
    tried), 30 mm is not; a tray's transfer in physics had pushed the mug beside its slot 22 mm."""
    from scenes.layout_sim import scene_from_categories
    from tamp.grasps import place_on_surface
    from tamp.skills.candidates import LIFT, lifted
    from tamp.skills.place import CARRY_CLEARANCE, NEIGHBOUR

    scene = scene_from_categories(["tray", "cup", "pot"], 0, "beside")
    with World(scene) as world:
        settle_cup_on_tray(world)
        mp = MotionPlanner(world)
        cmd = pick(world, mp, "tray_0", riders=("cup_0",))
        assert isinstance(cmd, Command)
        last_arm = [s for s in cmd.steps if isinstance(s, Motion) and s.group == "arm"][-1]
        world.set_robot(base=cmd.base, arm=last_arm.motion.trajectory.q[-1], gripper=cmd.grasp.contact_width)
        world.attach("tray_0", riders=["cup_0"])
        cab = world.layout.cabinet
        target = place_on_surface(cab.center[0] - 0.2, cab.center[1], cab.height)
        results = {}
        for gap in (0.010, 0.030):
            with world.saved():
                # the held stack at the pose above the place, then the pot moved to ``gap`` from the tray there
                above = lifted(target, LIFT) @ np.linalg.inv(world.grasp.tcp_to_object)
                pot = place_on_surface(target[0, 3] + 0.45, target[1, 3], cab.height)
                world.set_object_pose("pot_0", pot)
                world.set_robot(base=world.base_poses_near(target[:2, 3], "cabinet")[0])
                q = mp.ik(above, [world.robot.arm_q()], None)
                assert q is not None
                world.set_robot(arm=q)
                d = min(p[8] for p in pb.getClosestPoints(world.objects["tray_0"].body, world.objects["pot_0"].body, 1.0,
                                                          physicsClientId=world.client))
                pot[0, 3] -= d - gap
                world.set_object_pose("pot_0", pot)
                results[gap] = place(world, mp, target, "cabinet", "cabinet", open_width=cmd.grasp.width,
                                     yaws=[0.0], max_bases=1)
        refused = results[0.010]
        assert not refused and any(r.startswith(f"above the place: {NEIGHBOUR} {CARRY_CLEARANCE * 1000:.0f} mm")
                                   for r, _ in refused.counts), refused
        assert isinstance(results[0.030], Command)



def test_a_tuck_while_holding_an_object_is_a_transfer_else_a_transit(far_world, hold):
    """The run check refuses a transit while the gripper holds an object (it would be a missing
    release): the tuck before a tucked carry is a transfer."""
    from tamp.skills.drive import tuck

    world = far_world
    mp = MotionPlanner(world)
    with world.saved():
        world.set_robot(arm=world.config.home + 0.3)
        assert [m.kind for m in tuck(world, mp, "tuck (test)")] == ["transit"]
    hold("cup_0", mp)  # lifted: the arm is out
    with world.saved():
        assert [m.kind for m in tuck(world, mp, "tuck cup_0 (test)")] == ["transfer"]


def test_skipping_spent_grasps_returns_the_command_a_search_without_them_returns(far_world):
    """A family whose follow-on fails is dropped from the search before its IK; the pick found is
    then the one a search over the other families alone finds (the same base and grasp)."""
    from tamp.grasps import grasps_for

    world = far_world
    mp = MotionPlanner(world)
    grasps = grasps_for(world.category("cup_0"))
    first = grasps[0].name.rsplit("_", 1)[0]  # the family tried first

    def held_family() -> str:
        rel = world.grasp.tcp_to_object
        g = min(grasps, key=lambda g: float(np.abs(np.linalg.inv(g.tcp_in_object) - rel).max()))  # the one held
        return g.name.rsplit("_", 1)[0]

    def then():
        if held_family() == first:
            return Infeasible("place", "not with this family (test)", ("cup_0",))
        return Command("place", ("cup_0",), ())

    skipped = pick(world, mp, "cup_0", then=then, then_tries=1)
    alone = pick(world, mp, "cup_0", then=then, then_tries=1,
                 grasp_filter=lambda g: g.name.rsplit("_", 1)[0] != first)
    assert skipped and alone
    assert skipped.grasp.name == alone.grasp.name and np.array_equal(skipped.base, alone.base)
    assert not skipped.grasp.name.startswith(first)


def test_a_lift_given_to_a_place_that_drives_first_runs_on_its_own_before_the_drive(far_world, monkeypatch):
    """A stack's lift handed to its place (``lead``) is joined with the transfer only where nothing
    comes between them; where the place drives first (and the transfer does not run during the
    drive) the command starts with the lift, then drives, and every motion starts where the one
    before it ended."""
    from tamp.execution.motion_steps import StepRunner as Runner
    from tamp.grasps import place_on_surface
    from tamp.skills.pick import lift_checker

    world = far_world
    snap = world.snapshot()
    mp = MotionPlanner(world)
    try:
        cmd = pick(world, mp, "saucer_0")
        assert cmd, cmd
        lift = cmd.steps[-1]
        Runner(world).execute(replace(cmd, steps=cmd.steps[:-1]))  # grasped, not lifted
        skill = sys.modules["tamp.skills.place"]  # (the package's ``place`` is the function)
        monkeypatch.setattr(skill, "run_alongside", lambda w, steps, **k: steps)  # no transfer during a drive
        lifting = lift_checker(mp, "saucer_0", "table")
        with world.saved():
            world.set_robot(arm=lift.motion.trajectory.q[-1])
            target = place_on_surface(1.2, -0.85, world.layout.table.height)  # 1.5 m along the edge: a drive
            placed = place(world, mp, target, "table", "table", open_width=cmd.grasp.width, yaws=[0.0, np.pi / 2],
                           lead=(lift, lifting))
        assert placed, placed.message()
        motions = placed.motions()
        assert motions[0] is lift and any(m.group == "base" for m in motions)
        assert not any(m.label.startswith("lift") for m in motions[1:])
        ends = {"arm": lift.motion.trajectory.q[0], "base": world.robot.base_pose()}
        for m in motions:  # one continuous program: no gap where a motion would have to jump
            np.testing.assert_allclose(m.motion.trajectory.q[0], ends[m.group], atol=1e-6)
            ends[m.group] = m.motion.trajectory.q[-1]
    finally:
        if world.grasp is not None:
            world.detach()
        world.restore(snap)


def test_a_pick_opens_the_hand_to_its_grasps_width_first_unless_it_stands_there(far_world):
    """The opening before the approach is a step of its own (timed and exported), left out only
    where the hand already stands at the grasp's width."""
    from tamp.skills.command import Open

    world = far_world
    mp = MotionPlanner(world)
    snap = world.snapshot()
    try:
        world.set_robot(gripper=0.02)  # as a narrow release leaves it
        cmd = pick(world, mp, "saucer_0")
        assert isinstance(cmd, Command) and isinstance(cmd.steps[0], Open), cmd
        assert cmd.steps[0].label.startswith("open for") and cmd.steps[0].width > 0.02
        world.set_robot(gripper=cmd.steps[0].width)
        again = pick(world, mp, "saucer_0")
        assert isinstance(again, Command) and again.grasp.name == cmd.grasp.name
        assert not any(isinstance(s, Open) for s in again.steps[:3])  # nothing to open: straight to the reach
        assert [getattr(s, "label", "") for s in again.steps] == [getattr(s, "label", "") for s in cmd.steps[1:]]
    finally:
        world.restore(snap)
