"""Physics checks of a run as report records: rest on the intended support, stack intact, in slot,
and the bystanders (objects an action does not handle, which it must leave where they stood).

Wraps the world's checks (:func:`scenes.world_physics.check_rest`) and measures a carried stack's
riders against the grasped object (the same slip measure as :func:`scenes.world_physics.drive_base`).
"""

from __future__ import annotations

import numpy as np

from tamp.execution.report import CheckRecord

SLIP_TOL = 0.005  # m: the least slip that breaks a carried stack (what physics jitter stays under)
SLOT_TOL = 0.02  # m: a stack's bottom this close to its slot centre is "in its slot": under half the
# 50 mm gap the layout keeps between slot footprints (scenes.layout_sim.GAP), so an object nudged
# that far by a later place still stands clear of its neighbours' slots. Right after its own place the
# rest check holds it to CENTRE_TOL (10 mm: the placement's precision); at the end of the run the
# in-slot bound applies (a tray placed beside a mug in its slot pushed it 16.7 mm: scene n15 H4 seed 9509)
BYSTANDER_TOL = 0.005  # m: an object the action does not handle moving more than this is recorded
KNOCKED_TOL, KNOCKED_TILT = 0.02, 0.26  # m, rad (15 deg): a bystander moved or tilted beyond this was knocked
# A rider is intact while its contact area still lies on the object below it: it may slide up to
# scenes.world_physics.support_tolerance(lower, upper) (at least SLIP_TOL) relative to the grasped
# object (a box slid 12.8 mm on a 45 cm tray during a carry, still on the tray); a rider is in its
# slot when within SLOT_TOL plus those tolerances down the stack of the slot centre.


def rest_record(world, object_id: str, support: str, placed: np.ndarray | None = None,
                expected_xy=None, centre_tol: float | None = None) -> CheckRecord:
    """Does ``object_id`` rest on ``support``? (contact, height, centre, tilt, displacement)."""
    from scenes.world_physics import check_rest

    r = check_rest(world, object_id, support, placed=placed, expected_xy=expected_xy, centre_tol=centre_tol)
    return CheckRecord("rest", object_id, support, r.ok, r.displacement, r.reasons)


def rider_poses(world) -> dict[str, np.ndarray]:
    """Each rider's pose relative to the grasped object, now."""
    g = world.grasp
    if g is None:
        return {}
    inv = np.linalg.inv(world.object_pose(g.object_id))
    return {r: inv @ world.object_pose(r) for r in g.riders}


def stack_intact_records(world, before: dict[str, np.ndarray], stage: str) -> list[CheckRecord]:
    """One record per rider: how far it slid on the object it stands on since ``before`` (poses
    relative to the grasped object, :func:`rider_poses`), against the tolerance that keeps it on
    that object. Measured on its own support, not on the grasped bottom: a cup may slide 11 mm on
    a pot's wide floor (its bound is 80 mm) and carry its lid along, which then stays on the cup
    (generated scene n9 H5 seed 9804, heuristic: the lid's 15.6 mm over the pot failed the lid's
    10 mm bound although it had not left the cup)."""
    from scenes.world_physics import support_tolerance

    now = rider_poses(world)
    chain = [world.grasp.object_id, *world.grasp.riders]
    identity = np.eye(4)
    out = []
    for r, rel in before.items():
        below = chain[chain.index(r) - 1]
        tol = max(SLIP_TOL, support_tolerance(world.category(below), world.category(r)))
        on_now = np.linalg.inv(now.get(below, identity)) @ now[r]  # the grasped object is the identity
        on_before = np.linalg.inv(before.get(below, identity)) @ rel
        slip = float(np.linalg.norm(on_now[:3, 3] - on_before[:3, 3]))
        reasons = () if slip <= tol else (f"slid {slip * 1000:.1f} mm on {below} during {stage} "
                                          f"(more than the {tol * 1000:.0f} mm that keep it on {below})",)
        out.append(CheckRecord("stack_intact", r, below, slip <= tol, slip, reasons))
    return out


def bystander_records(world, before: dict[str, np.ndarray], handled: set[str] | tuple[str, ...],
                      stage: str) -> list[CheckRecord]:
    """One record per object not in ``handled`` (nor held) that moved more than :data:`BYSTANDER_TOL`
    since ``before`` (poses by object id): nudged (ok) or knocked (moved beyond :data:`KNOCKED_TOL`
    or tilted beyond :data:`KNOCKED_TILT`: not ok). A carried stack grazing a mug knocked it off the
    table, and the run only found out when the mug could not be picked."""
    held = set(world.held)
    out = []
    for oid, pose in sorted(before.items()):
        if oid in handled or oid in held:
            continue
        now = world.object_pose(oid)
        moved = float(np.linalg.norm(now[:3, 3] - pose[:3, 3]))
        if moved <= BYSTANDER_TOL:
            continue
        tilt = float(np.arccos(np.clip(now[:3, 2] @ pose[:3, 2], -1.0, 1.0)))
        knocked = moved > KNOCKED_TOL or tilt > KNOCKED_TILT
        what = "knocked" if knocked else "nudged"
        reason = f"{what}: moved {moved * 1000:.1f} mm, tilted {np.degrees(tilt):.1f} deg during {stage}"
        out.append(CheckRecord("bystander", oid, stage, not knocked, moved, (reason,)))
    return out


def final_records(world, groups, slot_xy=None) -> list[CheckRecord]:
    """After the run: every object of every stack in its slot and resting on the one below it.

    ``slot_xy``: bottom -> the slot centre its stack went to (default: the bottom's own slot)."""
    from scenes.world_physics import support_tolerance

    out = []
    for group in groups:
        xy = (slot_xy or {}).get(group[0], world.layout.slots[group[0]])
        slot = np.asarray(xy, dtype=float)
        tol = SLOT_TOL
        for k, oid in enumerate(group):
            if k:
                tol += support_tolerance(world.category(group[k - 1]), world.category(oid))
            xy = world.object_pose(oid)[:2, 3]
            off = float(np.linalg.norm(xy - slot))
            reasons = () if off <= tol else (f"{off * 1000:.0f} mm from the centre of slot_{group[0]}",)
            out.append(CheckRecord("in_slot", oid, f"slot_{group[0]}", off <= tol, off, reasons))
            if k == 0:
                out.append(rest_record(world, oid, "cabinet", expected_xy=tuple(slot), centre_tol=SLOT_TOL))
            else:
                out.append(rest_record(world, oid, group[k - 1]))
    return out
