"""Failure feedback end to end: an edge the hand cannot build is forbidden and the rest regrouped
and delivered; an object no base pose can reach is given up, everything else delivered, exit 1."""

import json
from pathlib import Path

import pytest

from scenes.world_physics import settle
from tamp.commands.run_cmd import main
from tamp.execution.runner import RunOptions, execute_scene
from tamp.relations import get_relations
from tamp.scene import save_scene

from .conftest import sim_scene

pytestmark = pytest.mark.slow


def test_a_forbidden_edge_is_regrouped_and_executed_to_success():
    """The rule base lets a salad plate rest in the pot; the hand cannot put it there (its palm
    would hit the rim). Given the raw rules, the heuristic stacks pot > salad plate: the pick
    skill finds no grasp with a feasible place, the edge is forbidden, the rest regrouped."""
    scene = sim_scene(["pot", "salad_plate"])
    report = execute_scene(scene, RunOptions(progress=False), relations=get_relations(scene))
    assert report.success, [f.message() for f in report.failures]
    forbid = [r for r in report.replans if r.remedy == "forbid_edge"]
    assert forbid and "pot_0 > salad_plate_0 forbidden" in forbid[0].detail
    assert all(("pot_0", "salad_plate_0") != tuple(g[k:k + 2]) for g in report.groups for k in range(len(g) - 1))
    assert sorted(o for g in report.groups for o in g) == sorted(scene.ids)
    in_slot = {c.object_id for c in report.final_checks if c.kind == "in_slot" and c.ok}
    assert in_slot == set(scene.ids)
    assert any(a.replanned for a in report.actions)
    assert report.to_dict()["totals"]["replans"] == len(report.replans)


def test_an_unreachable_object_is_given_up_and_everything_else_delivered(tmp_path, capsys):
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "skills"))
    from conftest import far_object_scene  # tests/skills/conftest.py

    scene = far_object_scene()
    path = save_scene(scene, tmp_path / "far.json")
    report_path = tmp_path / "report.json"
    assert main([str(path), "--method", "heuristic", "--report", str(report_path), "--quiet"]) == 1
    report = json.loads(report_path.read_text())
    assert not report["success"]
    assert report["given_up"] == ["bowl_0"]
    (failure,) = report["failures"]
    assert failure["object"] == "bowl_0" and failure["stage"] == "given up"
    assert "no base pose and grasp" in failure["reason"]
    delivered = sorted(o for g in report["groups"] for o in g)
    assert delivered == ["cup_0", "saucer_0"]
    ok = {c["object"] for c in report["final_checks"] if c["kind"] == "in_slot" and c["ok"]}
    assert ok == {"cup_0", "saucer_0"}
    assert any(r["remedy"] == "give_up" for r in report["replans"])
    assert "failure: action" in capsys.readouterr().err


def test_an_object_that_slides_off_its_support_after_release_is_recovered_and_the_run_succeeds(monkeypatch):
    """Fault injection: right after the first stack's release the object is pushed off its support
    onto free table (as a slide off would leave it). The rest check fails, the task layer leaves it
    where it fell (upright on the table), forbids the edge and regroups: everything is delivered."""
    import numpy as np

    from tamp.execution import actions
    from tamp.execution.checks import rest_record

    real_stack = actions.ActionExecutor.stack
    pushed: list[str] = []

    def stack_then_slide(self, action, reached=None):
        checks = real_stack(self, action, reached)
        if pushed:
            return checks
        oid = action.objects[0]
        w = self.world
        t = w.layout.table
        others = np.array([w.object_pose(o)[:2, 3] for o in w.objects if o != oid])
        spots = [(t.center[0] + fx * (t.size[0] / 2 - 0.15), t.center[1] + fy * (t.size[1] / 2 - 0.15))
                 for fx in np.linspace(-1, 1, 9) for fy in (-1.0, 0.0, 1.0)]
        free = max(spots, key=lambda p: np.linalg.norm(others - np.asarray(p), axis=1).min())
        pose = w.object_pose(oid).copy()
        pose[:3, 3] = (free[0], free[1], w.support_surface("table"))
        w.objects[oid].set_pose(w.client, pose)
        settle(w, 0.2)
        pushed.append(oid)
        return [rest_record(w, oid, action.target)]

    monkeypatch.setattr(actions.ActionExecutor, "stack", stack_then_slide)
    scene = sim_scene(["tray", "saucer", "cup"])
    report = execute_scene(scene, RunOptions(method="heuristic", progress=False))
    (oid,) = pushed
    first = next(a for a in report.actions if a.kind == "stack")
    assert first.replanned and not first.success and not all(c.ok for c in first.checks)
    recovery = [r for r in report.replans if r.trigger == "stack" and oid in r.objects]
    assert recovery and "stands on the table where it fell" in recovery[0].detail
    assert report.success, [f.message() for f in report.failures]
    assert sorted(o for g in report.groups for o in g) == sorted(scene.ids)
    assert np.all([c.ok for c in report.final_checks])


def test_a_held_stack_no_slot_takes_is_put_back_unstacked_and_everything_delivered(monkeypatch):
    """Fault injection: every transport of a stack with riders finds no slot (as when no free slot
    takes a held box + sponge near a full cabinet). The task layer puts the held stack back where
    its bottom stood, takes the top rider off, forbids that edge and regroups: all is delivered."""
    import numpy as np

    refused: list[tuple[str, ...]] = []

    def stacks(executor, action) -> bool:
        if len(action.objects) > 1:
            refused.append(tuple(action.objects))
            return True
        return False

    _no_slot_when(monkeypatch, stacks)
    scene = sim_scene(["saucer", "cup"])
    report = execute_scene(scene, RunOptions(method="heuristic", progress=False))
    assert refused and refused[0] == ("saucer_0", "cup_0")
    (replan,) = [r for r in report.replans if r.remedy == "put_back_unstack"]
    assert replan.trigger == "transport" and "saucer_0 > cup_0 forbidden" in replan.detail
    remedies = [a.kind for a in report.actions if a.index > min(a.index for a in report.actions if a.replanned)]
    assert remedies[:2] == ["put_back", "unstack"]
    assert report.success, [f.message() for f in report.failures]
    assert sorted(report.groups) == [("cup_0",), ("saucer_0",)]
    assert np.all([c.ok for c in report.final_checks])


def test_a_stack_whose_rider_blocks_the_bottoms_grasp_is_unstacked_once_for_every_rider_alike(monkeypatch):
    """Fault injection: the cup cannot be grasped with anything on it (as when a lid's rim covers
    the only grasps that reach it). The lid is taken off, and no other lid is stacked on that cup
    again (it would block the grasp the same way): one unstack, everything delivered."""
    import numpy as np

    from tamp.execution import actions
    from tamp.skills import Infeasible

    real = actions.ActionExecutor.grasp_stack
    refused: list[tuple[str, ...]] = []

    def grasp_stack(self, action, xy, started=None):
        if action.objects[0] == "cup_0" and len(action.objects) > 1:
            refused.append(tuple(action.objects))
            raise actions.SkillFailure("grasp_stack", Infeasible("pick", "no base pose and grasp of cup_0 gives "
                                                                 "a feasible pick (injected)", action.objects))
        return real(self, action, xy, started)

    monkeypatch.setattr(actions.ActionExecutor, "grasp_stack", grasp_stack)
    scene = sim_scene(["cup", "lid", "lid", "towel"])  # without the rule: both lids in turn (two unstacks)
    report = execute_scene(scene, RunOptions(method="exact", progress=False))
    assert set(refused) == {refused[0]}, refused  # one stack refused (at every slot tried), never a second
    (replan,) = [r for r in report.replans if r.remedy == "unstack"]
    first, other = refused[0][1], ({"lid_0", "lid_1"} - {refused[0][1]}).pop()
    assert f"cup_0 > {first} forbidden (and cup_0 > {other}: the same shape)" in replan.detail
    assert report.success, [f.message() for f in report.failures]
    assert all(not (g[0] == "cup_0" and len(g) > 1) for g in report.groups)
    assert np.all([c.ok for c in report.final_checks])


def test_a_lone_object_no_slot_takes_is_put_back_and_picked_again_with_another_grasp(monkeypatch):
    """Fault injection: the first transport of the cup finds no slot (as when the grasp closed in
    physics holds it a little otherwise than planned). It is put back and picked again with a
    different grasp, then delivered; nothing is given up."""
    import numpy as np

    refused: list[str] = []

    def first_grasp_of_the_cup(executor, action) -> bool:
        if action.objects == ("cup_0",) and (not refused or refused[0] == executor.held_grasp):  # every slot
            refused.append(executor.held_grasp)
            return True
        return False

    _no_slot_when(monkeypatch, first_grasp_of_the_cup)
    scene = sim_scene(["saucer", "cup"])
    report = execute_scene(scene, RunOptions(method="standard", progress=False))
    first = refused[0]
    (replan,) = [r for r in report.replans if r.remedy == "regrasp"]
    assert replan.trigger == "transport" and f"without grasp {first}" in replan.detail
    grasps = [s.label for a in report.actions if a.kind == "grasp_stack" and a.objects == ("cup_0",)
              for s in a.steps if s.label.startswith("pre-grasp")]
    assert len(grasps) == 2 and f"({first})" in grasps[0] and f"({first})" not in grasps[1]
    assert report.success and not report.given_up, [f.message() for f in report.failures]
    assert np.all([c.ok for c in report.final_checks])


def _no_slot_when(monkeypatch, refuse) -> None:
    """Fault injection: ``ActionExecutor.transport`` finds no slot (with the stack held) whenever
    ``refuse(executor, action)`` says so, else plans as usual."""
    from tamp.execution import actions
    from tamp.skills import Infeasible

    real_transport = actions.ActionExecutor.transport

    def transport(self, action, xy):
        if refuse(self, action):
            raise actions.SkillFailure("transport", Infeasible("place", "no base pose and yaw puts it in its "
                                                               "cabinet slot (injected)", action.objects), holding=True)
        return real_transport(self, action, xy)

    monkeypatch.setattr(actions.ActionExecutor, "transport", transport)


def test_an_object_knocked_away_by_an_action_that_does_not_handle_it_is_named(monkeypatch):
    """Fault injection: during the first grasp of a stack an object on the table that it does not
    handle is knocked onto the floor (as a carried stack grazing it would). The action records a
    failed ``bystander`` check naming it; it cannot be picked from the floor, so it is given up with
    the knock in the reason, and the rest is delivered."""
    import numpy as np

    from tamp.execution import actions

    real_grasp = actions.ActionExecutor.grasp_stack
    knocked: list[str] = []

    def grasp_and_knock(self, action, xy, reached=None):
        checks = real_grasp(self, action, xy, reached)
        if not knocked:
            w = self.world
            oid = max((o for o in w.objects if o not in action.objects), default=None)
            assert oid is not None, "the scene needs an object outside the first stack"
            pose = w.object_pose(oid).copy()
            lo = w.layout.table.center[0] - w.layout.table.size[0] / 2
            pose[:3, 3] = (lo - 3.0, 0.0, 0.05)  # on the floor, beyond where the base may drive
            w.objects[oid].set_pose(w.client, pose)
            knocked.append(oid)
        return checks

    monkeypatch.setattr(actions.ActionExecutor, "grasp_stack", grasp_and_knock)
    scene = sim_scene(["saucer", "cup", "mug"])
    report = execute_scene(scene, RunOptions(method="heuristic", progress=False))
    (oid,) = knocked
    first = next(a for a in report.actions if a.kind == "grasp_stack")
    (bystander,) = [c for c in first.checks if c.kind == "bystander"]
    assert bystander.object_id == oid and not bystander.ok and bystander.value > 2.0
    assert first.success  # the grasp itself was fine
    assert not report.success and report.given_up == (oid,)
    (failure,) = report.failures
    assert failure.object_id == oid and "knocked: moved" in failure.reason
    rest = sorted(o for g in report.groups for o in g)
    assert rest == sorted(o for o in scene.ids if o != oid)
    assert np.all([c.ok for c in report.final_checks])


def test_a_drive_back_that_cannot_start_the_next_pick_drives_to_face_it_instead(monkeypatch):
    """Fault injection: no pick is feasible from the cabinet (as when every standing pose of the
    next object is blocked from there). The return is then a plain drive back to the table, and
    the next action plans its pick itself; the run still delivers everything."""
    from tamp.execution import actions

    tried: list[str] = []

    def nothing_from_here(self, action, xy=None):
        tried.append(action.objects[0])
        return None

    monkeypatch.setattr(actions.ActionExecutor, "go_back_to_pick", nothing_from_here)
    scene = sim_scene(["saucer", "cup", "mug"])
    report = execute_scene(scene, RunOptions(method="standard", progress=False))
    assert report.success, [f.message() for f in report.failures]
    acts = report.actions
    returns = [(a, b) for a, b in zip(acts, acts[1:], strict=False) if a.kind == "return"]
    assert returns and len(tried) == len(returns)
    for ret, nxt in returns:
        assert [s.kind for s in ret.steps].count("base") == 1  # the drive, a tuck before or during it
        assert all(s.label.startswith(("tuck before: return", "return to the table")) for s in ret.steps)
        assert any(s.label.startswith(f"pre-grasp {nxt.objects[0]}") for s in nxt.steps)
