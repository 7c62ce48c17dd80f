"""``tamp batch summary``: the results of a batch as one table per (objects, H) cell and method.

Columns: runs, success rate, mean executed time of the successful runs, reduction vs Standard (on
the scenes where both succeeded), mean planned time of the paper model with the scene's constants
and of a calibrated model (when given), executed / planned, and mean wall time per run; beside
the paper's real-robot Table IV where it has the cell (PAPER_TABLE_IV).
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from tamp.batch.tasks import TaskResult

PAPER_TABLE_IV: dict[tuple[int, int], dict[str, float]] = {
    (9, 4): {"standard": 145.2, "ours": 59.3}, (9, 5): {"standard": 145.2, "ours": 54.9},
    (12, 4): {"standard": 194.8, "ours": 81.2}, (12, 5): {"standard": 194.8, "ours": 73.4},
    (15, 4): {"standard": 261.8, "ours": 101.3}, (15, 5): {"standard": 261.8, "ours": 95.8},
}
"""The paper's real-robot execution times T_1 [s] (Table IV): Standard and Ours (hrl) per cell."""


@dataclass(frozen=True)
class SummaryRow:
    n: int
    height: int | None
    method: str
    runs: int
    ok: int
    failed: int
    executed_s: float | None
    reduction_pct: float | None
    planned_paper_s: float | None
    planned_calibrated_s: float | None
    ratio_paper: float | None
    ratio_calibrated: float | None
    wall_s: float
    paper_real_s: float | None

    @property
    def success_pct(self) -> float:
        return 100.0 * self.ok / self.runs if self.runs else 0.0


def scene_height(result: TaskResult) -> int | None:
    """H of a generated scene, from its name (``..._h5_...``); None when the name does not say."""
    m = re.search(r"(?:^|_)h(\d+)(?:_|$)", str(result.scene.get("name", "")))
    return int(m.group(1)) if m else None


def _mean(values: Sequence[float]) -> float | None:
    return float(np.mean(values)) if values else None


def summarise(results: Sequence[TaskResult], model=None) -> list[SummaryRow]:
    """One row per (n, H, method); ``model``: a CalibratedModel for the calibrated planned column."""
    from tamp.calibration.model import PaperConstants
    from tamp.execution.report import ExecutionReport
    from tamp.scene import scene_from_dict

    cells: dict[tuple[int, int | None, str], list[TaskResult]] = {}
    for r in results:
        cells.setdefault((len(r.scene["objects"]), scene_height(r), r.method), []).append(r)
    executed = {(r.key, r.method): ExecutionReport.from_dict(r.report).executed_total_s
                for r in results if r.status == "ok"}
    from tamp.grouping import METHOD_MODULES

    methods = list(dict.fromkeys([*METHOD_MODULES, *(r.method for r in results)]))
    rows = []
    for (n, h, method), group in sorted(cells.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0, methods.index(kv[0][2]))):
        ok = [r for r in group if r.status == "ok"]
        exe, paper, calib = [], [], []
        for r in ok:
            scene, report = scene_from_dict(r.scene), ExecutionReport.from_dict(r.report)
            p = scene.params
            exe.append(report.executed_total_s)
            paper.append(PaperConstants(p.C1, 1.0 / p.v1, p.L1 / p.v2).predict(scene, report.groups))
            if model is not None:
                calib.append(sum(model.predict_actions(scene, report.groups, report.actions)))
        pairs = [(executed[(r.key, method)], executed[(r.key, "standard")]) for r in ok if (r.key, "standard") in executed]
        share = paired_reduction(pairs) if method != "standard" else None
        reduction = 100.0 * share if share is not None else None
        real = PAPER_TABLE_IV.get((n, h or 0), {})
        paper_real = real.get("standard") if method == "standard" else real.get("ours") if method == "hrl" else None
        rows.append(SummaryRow(n, h, method, len(group), len(ok), len(group) - len(ok), _mean(exe), reduction,
                               _mean(paper), _mean(calib), _ratio(exe, paper), _ratio(exe, calib),
                               float(np.mean([r.wall_s for r in group])), paper_real))
    return rows


def paired_reduction(pairs: Sequence[tuple[float, float]]) -> float | None:
    """1 - sum(method's time) / sum(Standard's) over (method, standard) pairs of the same scenes (a
    fraction); None without pairs."""
    base = sum(b for _, b in pairs)
    return 1.0 - sum(a for a, _ in pairs) / base if pairs and base > 0 else None


def _ratio(num: Sequence[float], den: Sequence[float]) -> float | None:
    return float(sum(num) / sum(den)) if den and sum(den) > 0 else None


def _f(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def markdown_table(rows: Sequence[SummaryRow]) -> str:
    """The summary as a Markdown table."""
    head = ("| n | H | method | runs | success | executed [s] | vs Standard | planned paper [s] | planned calibrated [s] "
            "| exec / paper | exec / calibrated | wall / run [s] | paper real robot [s] |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(f"| {r.n} | {r.height if r.height is not None else '-'} | {r.method} | {r.runs} | "
                     f"{r.ok}/{r.runs} ({r.success_pct:.0f} %) | {_f(r.executed_s)} | "
                     f"{'-' if r.reduction_pct is None else f'{r.reduction_pct:.1f} %'} | {_f(r.planned_paper_s)} | "
                     f"{_f(r.planned_calibrated_s)} | {_f(r.ratio_paper, 2)} | {_f(r.ratio_calibrated, 2)} | "
                     f"{_f(r.wall_s)} | {_f(r.paper_real_s)} |")
    return "\n".join(lines)


def rows_csv(rows: Sequence[SummaryRow]) -> str:
    """The summary as CSV (one header row, the dataclass fields plus success_pct)."""
    buf = io.StringIO()
    fields = [*SummaryRow.__dataclass_fields__, "success_pct"]
    w = csv.DictWriter(buf, fieldnames=fields)
    w.writeheader()
    for r in rows:
        w.writerow({**{k: ("" if v is None else v) for k, v in asdict(r).items()}, "success_pct": r.success_pct})
    return buf.getvalue()


def rows_json(rows: Sequence[SummaryRow]) -> list[dict]:
    return [{**asdict(r), "success_pct": r.success_pct} for r in rows]


def failures(results: Sequence[TaskResult]) -> list[str]:
    """One line per task that did not succeed: id, status and reason."""
    return [f"{r.id}: {r.status}: {r.reason}" for r in results if r.status != "ok"]
