"""``tamp calibrate RESULTS... -o model.json [--kfold K] [--png FIG] [--test MORE...]``: fit the time model to executed runs.

RESULTS: batch folders (``tamp batch run --out``) or batch result files; every executed run is
data (the paper form uses the complete ones, the richer form every action that succeeded). Prints the fitted constants and the k-fold held-out error per method of the paper
model (scene constants), the fitted paper form and the fitted richer form; writes the model
(``--time-model`` of group / task / run / batch run) and optionally the planned-vs-executed PNG.
``--test``: batch results the fit does not see (e.g. other scene seeds), scored by the model fitted
on all of RESULTS: the error held out by seed, beside the k-fold's.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tamp.checks import output_file
from tamp.errors import TampInputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="fit the time model (paper form and a richer form) to executed batch runs")
    p.add_argument("results", nargs="+", help="batch folders or result files (tamp batch run --out DIR)")
    p.add_argument("-o", "--output", required=True, type=output_file, help="model JSON to write (atomically)")
    p.add_argument("--kfold", type=int, default=5, help="folds for the held-out error (default 5)")
    p.add_argument("--png", type=output_file, help="planned vs executed per held-out run, paper vs calibrated model, y = x")
    p.add_argument("--heldout-json", type=output_file, help="write the held-out prediction per run here")
    p.add_argument("--test", nargs="+", default=[], metavar="RESULTS",
                   help="batch folders or result files kept out of the fit (other seeds): scored by the fitted model")
    p.set_defaults(func=_run)


def load_runs(paths: list[str]):
    """The runs in batch results that executed (have a report), as calibration.fit.Run."""
    from tamp.batch.tasks import collect_results
    from tamp.calibration.fit import Run
    from tamp.execution.report import ExecutionReport
    from tamp.scene import scene_from_dict

    for item in paths:
        if not Path(item).exists():
            raise TampInputError(f"{item}: no such batch folder or result file; run `tamp batch run ... --out DIR`")
    results = collect_results(paths)
    return [Run(scene_from_dict(r.scene, source=r.scene_path), ExecutionReport.from_dict(r.report))
            for r in results if r.report is not None]


def _print_errors(errors: dict) -> None:
    print(f"  {'method':<10} {'runs':>4}  {'paper (scene)':>16}  {'paper (fitted)':>16}  {'rich (fitted)':>16}")
    for name, e in errors.items():
        cols = "  ".join(f"{e[c]['mae_s']:8.2f} ({e[c]['mape_pct']:5.1f})" for c in ("paper_default", "paper_fit", "rich_fit"))
        print(f"  {name:<10} {e['runs']:>4}  {cols}")


def _run(args: argparse.Namespace) -> int:
    from tamp.calibration.fit import calibrate, prediction_rows, summarise_errors
    from tamp.calibration.model import save_model

    if args.kfold < 2:
        raise TampInputError(f"--kfold {args.kfold}: must be >= 2")
    runs = load_runs(args.results)
    tests = load_runs(args.test) if args.test else []
    if args.test and not any(r.scorable for r in tests):
        raise TampInputError(f"--test {' '.join(args.test)}: no complete run without a re-plan to score")
    shared = sorted({r.scene.name for r in tests} & {r.scene.name for r in runs})
    if shared:
        raise TampInputError(f"--test {' '.join(args.test)}: {len(shared)} scene(s) the fit sees too (first: "
                             f"{shared[0]}); held-out results must be of other scenes")
    complete = sum(r.complete for r in runs)
    if complete < 2:
        raise TampInputError(f"{' '.join(args.results)}: {complete} successful run(s); calibration needs at least 2")
    try:
        model, rows = calibrate(runs, args.kfold)
    except ValueError as exc:
        raise TampInputError(f"{' '.join(args.results)}: cannot fit ({exc})") from None
    save_model(model, args.output)
    p = model.paper
    print(f"paper form: C1 = {p.C1:.3f} s/object, v1 = {p.v1:.4g} m/s, L1 / v2 = {p.drive_s:.3f} s/drive "
          f"(v2 = {p.v2(7.0):.3f} m/s at L1 = 7 m)")
    for kind, coef in model.rich.items():
        from tamp.calibration.features import RICH_TERMS

        print(f"rich {kind:<11} " + ", ".join(f"{t} = {c:.3f}" for t, c in zip(RICH_TERMS[kind], coef, strict=True)))
    print(f"held-out error ({model.fit['kfold']}-fold over {len(runs)} runs, {complete} complete; "
          "complete held-out runs scored): MAE s (MAPE %)")
    _print_errors(model.fit["heldout"])
    if tests:
        scored = prediction_rows(model, tests)
        print(f"held out by seed (--test: {len(tests)} runs, {len(scored)} complete without a re-plan scored, "
              f"by the model fitted on all {len(runs)}): MAE s (MAPE %)")
        _print_errors(summarise_errors(scored))
    if args.png:
        from tamp.calibration.plot import planned_vs_executed_png

        planned_vs_executed_png(rows, args.png, f"planned vs executed, {complete} complete runs ({model.fit['kfold']}-fold held out)")
    if args.heldout_json:
        from tamp.atomic_write import write_json_atomic

        write_json_atomic(args.heldout_json, rows)
    print(f"model written to {args.output}")
    return 0
