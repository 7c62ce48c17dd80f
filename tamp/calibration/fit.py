"""Least-squares fit of both time-model forms to executed runs, with k-fold held-out errors.

Data: executed runs, each a scene plus its ExecutionReport. The paper form is fitted per stack
(the executed time of a fully executed stack vs n_k, D_k and its drives), the richer form per
action kind on the durations of every action that executed and succeeded; both use complete and
failed runs alike (what executed before a failure took real time); both by non-negative least squares (a duration
term cannot be negative). Held-out error: the runs are split into k folds (fixed shuffle), the
complete runs of each fold are predicted by a model fitted on the other folds, and the absolute
errors of the run totals are averaged per method.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import nnls

from tamp.calibration.features import RICH_TERMS, action_features, paper_features
from tamp.calibration.model import CalibratedModel, PaperConstants
from tamp.execution.report import ExecutionReport
from tamp.scene import Scene


@dataclass(frozen=True)
class Run:
    """One executed run: the scene it ran on and its report."""

    scene: Scene
    report: ExecutionReport

    @property
    def method(self) -> str:
        return self.report.method

    @property
    def executed_s(self) -> float:
        return self.report.executed_total_s

    @property
    def complete(self) -> bool:
        return self.report.success

    @property
    def scorable(self) -> bool:
        """Complete and executed as planned (a re-planned run did not execute its plan): a run a
        model's prediction is scored on."""
        return self.complete and not self.report.replans


def fit_paper(runs: Sequence[Run]) -> PaperConstants:
    """C1, 1/v1 and the time per drive (L1 / v2) minimising the squared error of stack durations.

    One row per stack whose actions all executed and succeeded (complete or failed runs): its
    executed time (stack ops, grasp, transport, place, return) against the paper form's terms of
    that stack (n_k, D_k, its drives: 2, or 1 for the last stack); the rows of a run add up to the
    run-total form, so the same constants predict whole runs.
    """
    X, y = [], []
    for r in runs:
        if r.report.replans:  # its groups are the delivered ones; the actions' group indices are not
            continue
        for k, group in enumerate(r.report.groups):
            acts = [a for a in r.report.actions if a.group == k]
            if not acts or not all(a.executed and a.success for a in acts):
                continue
            n, reach, _ = paper_features(r.scene, [group])
            X.append([n, reach, sum(a.kind in ("transport", "return") for a in acts)])
            y.append(sum(a.executed_s for a in acts))
    if not X:
        raise ValueError("no stack executed completely; nothing to fit the paper form to")
    coef, _ = nnls(np.array(X, dtype=float), np.array(y))
    if not coef[2] > 0:
        raise ValueError("the fit gives drives no time; the runs need at least one executed drive")
    return PaperConstants(float(coef[0]), float(coef[1]), float(coef[2]))


def fit_rich(runs: Sequence[Run]) -> dict[str, tuple[float, ...]]:
    """Per action kind, the RICH_TERMS coefficients minimising the squared error of the durations of
    the actions that executed and succeeded."""
    rows: dict[str, list[np.ndarray]] = {k: [] for k in RICH_TERMS}
    ys: dict[str, list[float]] = {k: [] for k in RICH_TERMS}
    for r in runs:
        if r.report.replans:  # its groups are the delivered ones; the actions' group indices are not
            continue
        for a in r.report.actions:
            if not (a.executed and a.success) or a.kind not in RICH_TERMS:
                continue
            rows[a.kind].append(action_features(r.scene, r.report.groups, a.kind, a.group, a.objects, a.target))
            ys[a.kind].append(a.executed_s)
    out = {}
    for kind, terms in RICH_TERMS.items():
        if rows[kind]:
            coef, _ = nnls(np.array(rows[kind]), np.array(ys[kind]))
        else:
            coef = np.zeros(len(terms))
        out[kind] = tuple(float(c) for c in coef)
    return out


def fit_model(runs: Sequence[Run]) -> CalibratedModel:
    """Both forms fitted on all ``runs`` (no error estimate; see :func:`calibrate`)."""
    return CalibratedModel(fit_paper(runs), fit_rich(runs))


def predictions(model: CalibratedModel, run: Run) -> dict[str, float]:
    """Run-total predictions of the paper form with the scene's own constants, the fitted paper form
    and the fitted richer form."""
    p = run.scene.params
    default = PaperConstants(p.C1, 1.0 / p.v1, p.L1 / p.v2)
    return {"paper_default": default.predict(run.scene, run.report.groups),
            "paper_fit": model.paper.predict(run.scene, run.report.groups),
            "rich_fit": float(sum(model.predict_actions(run.scene, run.report.groups, run.report.actions)))}


def folds(n: int, k: int, seed: int = 0) -> list[np.ndarray]:
    """Indices 0..n-1 shuffled with ``seed`` and split into min(k, n) folds."""
    order = np.random.default_rng(seed).permutation(n)
    return [f for f in np.array_split(order, min(k, n)) if len(f)]


def heldout_errors(runs: Sequence[Run], k: int = 5, seed: int = 0) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Per method (and "all"): held-out mean absolute error [s] and mean absolute percentage error
    of each form over the complete runs that executed their plan as planned (no re-plan); plus one
    row per run with its held-out predictions."""
    rows: list[dict[str, Any]] = []
    for fold in folds(len(runs), k, seed):
        held = set(fold.tolist())
        train = [r for i, r in enumerate(runs) if i not in held]
        if train:
            rows += prediction_rows(fit_model(train), [runs[i] for i in sorted(held)])
    return summarise_errors(rows), rows


def prediction_rows(model: CalibratedModel, runs: Sequence[Run]) -> list[dict[str, Any]]:
    """One row per scorable run of ``runs`` (:attr:`Run.scorable`) with ``model``'s predictions:
    scores a model on runs it was not fitted to."""
    return [{"scene": r.scene.name, "method": r.method, "executed_s": r.executed_s, **predictions(model, r)}
            for r in runs if r.scorable]


def summarise_errors(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """MAE [s] and MAPE [%] per method and over all rows, for every prediction column."""
    out: dict[str, Any] = {}
    methods = sorted({r["method"] for r in rows})
    for name in [*methods, "all"]:
        sel = [r for r in rows if name == "all" or r["method"] == name]
        if not sel:
            continue
        entry: dict[str, Any] = {"runs": len(sel)}
        for col in ("paper_default", "paper_fit", "rich_fit"):
            err = np.array([abs(r[col] - r["executed_s"]) for r in sel])
            rel = np.array([abs(r[col] - r["executed_s"]) / r["executed_s"] for r in sel])
            entry[col] = {"mae_s": float(err.mean()), "mape_pct": float(100 * rel.mean())}
        out[name] = entry
    return out


def calibrate(runs: Sequence[Run], k: int = 5, seed: int = 0) -> tuple[CalibratedModel, list[dict[str, Any]]]:
    """Fit on all runs and attach the k-fold held-out errors; also return the held-out rows."""
    complete = sum(r.complete for r in runs)
    if complete < 2:
        raise ValueError(f"need at least 2 complete runs to fit and hold out, got {complete}")
    errors, rows = heldout_errors(runs, k, seed)
    model = fit_model(runs)
    info = {"runs": len(runs), "complete_runs": complete, "methods": sorted({r.method for r in runs}),
            "kfold": min(k, len(runs)), "heldout": errors}
    return CalibratedModel(model.paper, model.rich, info), rows
