"""``tamp run``'s engine: scene -> relations -> GroupPlan -> TaskPlan -> executed actions -> ExecutionReport.

Builds the world from a sim-layout scene, plans the grouping with the chosen method, expands it to
a TaskPlan (planned durations from the time model), hands the whole plan to the task layer's loop
(:class:`tamp.execution.feedback.FeedbackLoop`: every action through the skills, re-planning when a
skill finds no command; tqdm progress on stderr), runs the final in-slot checks over the delivered
stacks, and optionally exports every trajectory (:mod:`tamp.motion.export`) and writes a GIF.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

from tamp.errors import TampInputError
from tamp.execution.report import CheckRecord, ExecutionReport, Failure
from tamp.scene import Scene


@dataclass(frozen=True)
class RunOptions:
    """How to run: grouping method and seed, planner settings, outputs."""

    method: str = "heuristic"
    seed: int = 0
    planner: str = "RRTConnect"
    time_limit: float = 1.0
    export_dir: str | None = None
    gif_path: str | None = None
    gui: bool = False
    progress: bool = True


def check_sim_scene(scene: Scene, source: str = "scene") -> None:
    """What a run needs of a scene before any planning (``tamp run``, ``tamp batch run``): a simulator
    layout that passes scenes.sim_validation (fields, slots, geometry, footprints). Raises
    TampInputError naming the field and the fix."""
    from scenes.sim_validation import validate_sim_scene

    if not scene.layout or scene.layout.get("kind") != "sim":
        raise TampInputError(f"{source}: scene has no simulator layout; generate one with "
                             "`tamp scene generate ... --layout sim`")
    validate_sim_scene(scene, source)


def check_export_dir(out_dir: str) -> None:
    """``--export DIR`` must be new, empty or an earlier export (it is then replaced whole: files of
    the old run's motions would lie beside the new manifest); anything else is refused before the run."""
    import json

    from tamp.motion.export import EXPORT_FORMAT

    root = Path(out_dir).expanduser()
    if not root.is_dir() or not any(root.iterdir()):
        return
    try:
        ours = json.loads((root / "manifest.json").read_text()).get("format") == EXPORT_FORMAT
    except (OSError, ValueError, AttributeError):
        ours = False
    if not ours:
        raise TampInputError(f"--export {out_dir}: exists and is not an export folder (no {EXPORT_FORMAT} "
                             "manifest.json); choose a new or empty folder")


def plan_scene(scene: Scene, method: str, seed: int):
    """Relations (restricted to what the hand can build), GroupPlan and TaskPlan: the symbolic half of a run."""
    plan, tp, _ = _plan_with_relations(scene, method, seed)
    return plan, tp


def _plan_with_relations(scene: Scene, method: str, seed: int):
    from tamp.execution.hand_reach import restrict_to_hand
    from tamp.grouping import plan_groups
    from tamp.relations import get_relations
    from tamp.task_plan import task_plan

    rel, removed = restrict_to_hand(scene, get_relations(scene))
    if removed:
        pairs = ", ".join(f"{lo} > {up}" for lo, up in removed)
        print(f"relations: {len(removed)} support edge(s) the hand cannot build left out: {pairs}", file=sys.stderr)
    plan = _ordered(scene, plan_groups(scene, rel, method, seed=seed))
    return plan, task_plan(scene, plan), rel


def _ordered(scene: Scene, plan):
    """Stacks for back-row slots first (tamp.execution.replanning.back_rows_first) on sim scenes."""
    from tamp.execution.replanning import back_rows_first

    if scene.layout.get("kind") != "sim":
        return plan
    return back_rows_first(plan, scene.layout["slots"])


def execute_scene(scene: Scene, options: RunOptions, source: str = "scene", relations=None) -> ExecutionReport:
    """Run the whole pipeline on ``scene`` and return the report (a failure is in the report, not raised).

    ``relations``: use these support relations as they are instead of the oracle's restricted to
    what the hand can build (the skills then find out which edges cannot be built)."""
    from tqdm import tqdm

    from scenes.world import World
    from tamp.execution.actions import ActionExecutor
    from tamp.execution.checks import final_records
    from tamp.execution.feedback import FeedbackLoop
    from tamp.execution.gif import GifRecorder
    from tamp.execution.motion_steps import StepRunner
    from tamp.motion.planning import seed_planners
    from tamp.skills import MotionPlanner

    check_sim_scene(scene, source)
    if options.export_dir:
        check_export_dir(options.export_dir)
    t0 = time.perf_counter()
    if relations is None:
        plan, tp, rel = _plan_with_relations(scene, options.method, options.seed)
    else:
        from tamp.grouping import plan_groups
        from tamp.task_plan import task_plan

        rel = relations
        plan = _ordered(scene, plan_groups(scene, rel, options.method, seed=options.seed))
        tp = task_plan(scene, plan)
    t_plan = time.perf_counter() - t0
    seed_planners(options.seed + 1)  # OMPL needs a positive seed
    gif = GifRecorder() if options.gif_path else None
    final: list[CheckRecord] = []
    with World(scene, gui=options.gui, source=source) as world:
        steps = StepRunner(world, gif=gif)
        mp = MotionPlanner(world, planner=options.planner, time_limit=options.time_limit)
        executor = ActionExecutor(world, mp, steps)
        bar = tqdm(total=len(tp.actions), desc="actions", file=sys.stderr, disable=not options.progress)

        def progress(action) -> None:
            bar.set_postfix_str(f"{action.kind} {action.objects[0] if action.objects else ''}")
            bar.update(1)

        loop = FeedbackLoop(scene, rel, options.method, options.seed, executor, progress)
        state = loop.run(list(tp.actions))
        bar.close()
        failures = list(state.failures)
        if not state.stopped:
            final = final_records(world, state.delivered, state.slot_xy)
            for c in final:
                if not c.ok:
                    failures.append(Failure(len(state.records), "final", c.object_id, f"{c.kind} check",
                                            "; ".join(c.reasons) or "check failed"))
        if options.export_dir:
            _export(steps.exports, options.export_dir, scene, options)
        if gif is not None:
            gif.capture(world, steps.clock)
            gif.save(options.gif_path)
    wall = {"plan_s": t_plan, "total_s": time.perf_counter() - t0, "decision_s": plan.decision_time_s}
    groups = tuple(state.delivered) if state.replans or state.given_up else plan.groups
    return ExecutionReport(scene.name, options.method, options.seed, groups, tuple(state.records), tuple(final),
                           tuple(failures), wall, tuple(state.replans), tuple(state.given_up))


def _export(events, out_dir: str, scene: Scene, options: RunOptions) -> Path:
    """Every executed arm and base trajectory plus the gripper events, in order (tamp.motion.export),
    written beside ``out_dir`` and then put in its place: an earlier export there is replaced whole."""
    import os
    import shutil
    import tempfile

    from tamp.motion.export import export_motion

    target = Path(out_dir).expanduser().resolve()
    check_export_dir(out_dir)  # again: the folder may have been filled during the run
    meta = {"scene": scene.name, "method": options.method, "seed": options.seed}
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    except OSError:  # the parent is not writable: replace the folder's contents in place
        return _export_in_place(events, target, meta)
    try:
        export_motion(events, tmp / "new", metadata=meta)
        if target.exists():
            try:
                os.replace(target, tmp / "old")
            except OSError:  # a mount point, say: it cannot be moved, so its contents are replaced (written
                # again there: its files cannot be moved across file systems either)
                return _export_in_place(events, target, meta)
        os.replace(tmp / "new", target)
    finally:
        if not target.exists() and (tmp / "old").exists():  # interrupted between the two renames
            os.replace(tmp / "old", target)
        shutil.rmtree(tmp, ignore_errors=True)
    return target / "manifest.json"


def _export_in_place(events, target: Path, meta: dict) -> Path:
    """The export written into ``target`` itself after its earlier export's files are removed."""
    import shutil

    from tamp.motion.export import export_motion

    for p in target.iterdir() if target.exists() else ():
        shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
    return export_motion(events, target, metadata=meta)
