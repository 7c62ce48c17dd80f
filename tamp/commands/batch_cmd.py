"""``tamp batch run SCENES... --methods M... --out DIR`` and ``tamp batch summary DIR...``.

``run``: every (scene, method) pair is one task executed by ``tamp.execution.runner.execute_scene``
in a process of its own, on a local process pool (``--backend local``) or a Ray cluster
(``--backend ray [--address HOST:PORT]``); each result is written atomically to DIR/tasks/ as it
finishes; ``--resume`` skips finished tasks. Exit 0 when the batch ran (failed tasks are results,
listed on stderr), 2 on bad input. ``summary``: the table per (objects, H, method), CSV and JSON.
See docs/batch.md.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from tamp.checks import SEED, WORKERS, output_dir, output_file
from tamp.errors import TampInputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("batch", help="run many (scene, method) pairs on a process pool or Ray; summarise them")
    bsub = p.add_subparsers(dest="batch_command", required=True, parser_class=type(p))
    r = bsub.add_parser("run", help="execute every (scene, method) pair, one result file per task")
    add_run_arguments(r)
    r.set_defaults(func=_run)
    s = bsub.add_parser("summary", help="print the results table of batch folders; write CSV / JSON")
    s.add_argument("results", nargs="+", help="batch folders (tamp batch run --out) or result files")
    s.add_argument("--time-model", help="a tamp calibrate model: adds the calibrated planned-time column")
    s.add_argument("--csv", type=output_file, help="write the table as CSV here (atomically)")
    s.add_argument("--json", dest="json_out", type=output_file, help="write the table as JSON here (atomically)")
    s.set_defaults(func=_summary)


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    from tamp.batch.runner import BACKENDS

    p.add_argument("scenes", nargs="+", help="sim-layout scene files, or folders of them (*.json)")
    p.add_argument("--methods", nargs="+", required=True, help="grouping methods, each run on every scene")
    p.add_argument("--out", required=True, type=output_dir, help="results folder (DIR/tasks/<scene>__<method>.json, DIR/batch.json)")
    p.add_argument("--workers", type=WORKERS, help="parallel tasks (default: all cores; capped by the tasks and the cores)")
    p.add_argument("--backend", choices=BACKENDS, default="local", help="local process pool or Ray (pip install -e '.[ray]')")
    p.add_argument("--address", help="Ray cluster to connect to (ray start --head prints it); default: start a local one")
    p.add_argument("--resume", action="store_true", help="continue the batch in --out, skipping finished tasks")
    p.add_argument("--retry-failed", action="store_true", help="with --resume: run failed / timed-out tasks again")
    p.add_argument("--timeout", type=float, help="seconds per task; a task past it is killed and recorded 'timeout'")
    p.add_argument("--seed", type=SEED, default=0, help="base seed; each task's seed derives from it, the scene and the method")
    p.add_argument("--planner", default="RRTConnect", help="OMPL planner for arm and base motions")
    p.add_argument("--time-limit", type=float, default=1.0, help="planning budget per attempt in seconds (10,000 validity checks per second)")
    p.add_argument("--time-model", help="a tamp calibrate model: grouping optimises it and planned times use it")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def scene_files(inputs: list[str]) -> list[Path]:
    """The scene files named, folders expanded to their sorted *.json; missing paths are input errors."""
    out: list[Path] = []
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            found = sorted(p.glob("*.json"))
            if not found:
                raise TampInputError(f"{item}: folder holds no *.json scene files")
            out.extend(found)
        elif p.is_file():
            out.append(p)
        else:
            raise TampInputError(f"{item}: no such scene file or folder")
    return out


def _load_scenes(inputs: list[str]) -> list[tuple[str, dict]]:
    from tamp.execution.runner import check_sim_scene
    from tamp.scene import load_scene, scene_to_dict

    seen: dict[str, Path] = {}
    out = []
    for path in scene_files(inputs):
        if path.stem in seen:
            raise TampInputError(f"{path}: same file name as {seen[path.stem]}; task ids use the file stem, rename one")
        seen[path.stem] = path
        scene = load_scene(path)
        check_sim_scene(scene, str(path))
        out.append((str(path), scene_to_dict(scene)))
    return out


def _check_run_args(args: argparse.Namespace) -> None:
    from tamp.batch.runner import check_backend
    from tamp.grouping import available_methods
    from tamp.motion.planning import PLANNERS

    usable = available_methods()
    for m in args.methods:
        if m not in usable:
            raise TampInputError(f"--methods: unknown or unavailable method {m!r}; use some of {', '.join(usable)}")
    if len(set(args.methods)) != len(args.methods):
        raise TampInputError(f"--methods {' '.join(args.methods)}: a method is named twice")
    if args.timeout is not None and not args.timeout > 0:
        raise TampInputError(f"--timeout {args.timeout}: must be > 0 seconds")
    if args.planner not in PLANNERS:
        raise TampInputError(f"--planner {args.planner!r}: use one of {', '.join(PLANNERS)}")
    if not args.time_limit > 0:
        raise TampInputError(f"--time-limit {args.time_limit}: must be > 0 seconds")
    if args.retry_failed and not args.resume:
        raise TampInputError("--retry-failed: only with --resume")
    check_backend(args.backend, args.address)


def _run(args: argparse.Namespace) -> int:
    from tamp.batch.runner import check_manifest, run_batch
    from tamp.batch.tasks import RunSettings, load_results, make_tasks

    _check_run_args(args)
    model = None
    if args.time_model:
        from tamp.calibration.model import load_model

        model = load_model(args.time_model).to_dict()
    scenes = _load_scenes(args.scenes)
    settings = RunSettings(args.planner, args.time_limit, args.timeout, args.seed, model)
    check_manifest(args.out, settings, args.resume)  # before any work starts
    tasks = make_tasks(scenes, args.methods, settings)
    previous = signal.signal(signal.SIGTERM, _exit_on_sigterm)  # `kill PID` stops the workers too
    try:
        outcome = run_batch(tasks, args.out, backend=args.backend, workers=args.workers, address=args.address,
                            resume=args.resume, retry_failed=args.retry_failed, progress=not args.quiet)
    finally:
        signal.signal(signal.SIGTERM, previous)
    ids = {t.id for t in tasks}
    results = [r for r in load_results(args.out) if r.id in ids]
    bad = [r for r in results if r.status != "ok"]
    for r in bad:
        print(f"{r.id}: {r.status}: {r.reason}", file=sys.stderr)
    print(f"{len(tasks)} task(s): {outcome.skipped} already finished, {outcome.ran} run on {outcome.workers} "
          f"{args.backend} worker(s) in {outcome.wall_s:.1f} s ({outcome.throughput_per_min:.2f} tasks/min), "
          f"{outcome.failed} of them not ok; {len(results) - len(bad)}/{len(tasks)} ok in {args.out}")
    return 0


def _exit_on_sigterm(signum: int, frame) -> None:
    raise SystemExit(128 + signum)


def _summary(args: argparse.Namespace) -> int:
    from tamp.atomic_write import write_json_atomic, write_text_atomic
    from tamp.batch.summary import failures, markdown_table, rows_csv, rows_json, summarise
    from tamp.batch.tasks import collect_results

    for item in args.results:
        if not Path(item).exists():
            raise TampInputError(f"{item}: no such batch folder or result file")
    model = None
    if args.time_model:
        from tamp.calibration.model import load_model

        model = load_model(args.time_model)
    results = collect_results(args.results)
    if not results:
        raise TampInputError(f"{' '.join(args.results)}: no finished tasks; run `tamp batch run ... --out DIR` first")
    rows = summarise(results, model)
    print(markdown_table(rows))
    for line in failures(results):
        print(f"not ok: {line}", file=sys.stderr)
    if args.csv:
        write_text_atomic(args.csv, rows_csv(rows))
    if args.json_out:
        write_json_atomic(args.json_out, rows_json(rows))
    return 0
