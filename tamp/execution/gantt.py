"""A Gantt chart of an executed run: one bar per step on base / arm / gripper / settle lanes.

Reads only the :class:`tamp.execution.report.ExecutionReport`'s action and step records, so a
saved report can be drawn again later. Steps of an action are laid end to end from the action's
start on the executed clock (actions follow each other, as the executor runs them), an arm motion
run during a drive at its offset on the drive (so the base and arm lanes overlap there); two lanes at
the top show the same actions on the executed clock and on the planned time model's clock, so
where execution loses time against the plan is visible at a glance.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

from tamp.atomic_write import write_bytes_atomic
from tamp.errors import TampInputError
from tamp.execution.report import ExecutionReport, step_starts

PLANNED, EXECUTED = "planned (time model)", "executed action"
STEP_LANES: tuple[str, ...] = ("base", "arm", "gripper", "settle")
LANES: tuple[str, ...] = (PLANNED, EXECUTED, *STEP_LANES)
# StepRecord.kind -> lane; a kind not listed here gets a lane of its own (named by the kind)
LANE_OF_KIND: dict[str, str] = {
    "base": "base", "transit": "arm", "transfer": "arm", "approach": "arm", "retreat": "arm", "place": "arm",
    "lift": "arm", "gripper": "gripper", "settle": "settle",
}
ACTION_COLOURS: dict[str, str] = {"stack": "tab:blue", "grasp_stack": "tab:orange", "transport": "tab:green",
                                  "place": "tab:red", "return": "tab:purple"}


@dataclass(frozen=True)
class Bar:
    """One bar of the chart: ``lane``, start and length on its clock (s), what it shows."""

    lane: str
    start_s: float
    duration_s: float
    action: int
    action_kind: str
    label: str
    physics: bool = False

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s


def lane_of(kind: str) -> str:
    """The lane a step of ``kind`` is drawn on."""
    return LANE_OF_KIND.get(kind, kind)


def gantt_bars(report: ExecutionReport) -> list[Bar]:
    """Every bar of the chart: one per executed step, one per executed action, one per planned action."""
    bars: list[Bar] = []
    executed_t = planned_t = 0.0
    for a in report.actions:
        bars.append(Bar(PLANNED, planned_t, a.planned_s, a.index, a.kind, a.kind))
        planned_t += a.planned_s
        if not a.executed:
            continue
        bars.append(Bar(EXECUTED, executed_t, a.executed_s, a.index, a.kind, a.kind))
        starts, _ = step_starts(a.steps)
        for s, start in zip(a.steps, starts, strict=True):
            bars.append(Bar(lane_of(s.kind), executed_t + start, s.duration_s, a.index, a.kind, s.label,
                            s.mode == "physics"))
        executed_t += a.executed_s
    return bars


def lane_totals(bars: list[Bar]) -> dict[str, float]:
    """Seconds of bars per lane (what the chart's lane labels print)."""
    out: dict[str, float] = {}
    for b in bars:
        out[b.lane] = out.get(b.lane, 0.0) + b.duration_s
    return out


def check_gantt_path(path: str) -> None:
    """``--gantt`` must name a .png file (the folder is checked by ``tamp.checks.output_file``)."""
    if Path(path).suffix.lower() != ".png":
        raise TampInputError(f"--gantt {path}: the chart is a PNG; give a path ending in .png")


def render_gantt(report: ExecutionReport, width_in: float = 16.0) -> bytes:
    """The chart as PNG bytes (a matplotlib Figure on its own Agg canvas: no display, no pyplot state)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    bars = gantt_bars(report)
    totals = lane_totals(bars)
    extra = sorted({b.lane for b in bars} - set(LANES))
    lanes = [*LANES, *extra]
    fig = Figure(figsize=(width_in, 1.0 + 0.55 * len(lanes)), dpi=110)
    ax = fig.subplots()
    for row, lane in enumerate(lanes):
        mine = [b for b in bars if b.lane == lane]
        if not mine:
            continue
        ax.broken_barh([(b.start_s, b.duration_s) for b in mine], (row - 0.38, 0.76),
                       facecolors=[ACTION_COLOURS.get(b.action_kind, "tab:gray") for b in mine],
                       edgecolors=["black" if b.physics else "white" for b in mine], linewidth=0.4)
    ax.set_yticks(range(len(lanes)))
    ax.set_yticklabels([f"{lane}  {totals.get(lane, 0.0):.1f} s" for lane in lanes])
    ax.invert_yaxis()
    ax.set_xlabel("time (s): executed clock; the top lane is the time model's clock")
    ax.grid(axis="x", alpha=0.3)
    ratio = report.ratio
    ax.set_title(f"{report.scene}, method {report.method}, seed {report.seed}: planned "
                 f"{report.planned_total_s:.1f} s, executed {report.executed_total_s:.1f} s"
                 + (f" (x{ratio:.2f})" if ratio is not None else "")
                 + ("" if report.success else "  -- run FAILED"))
    handles = [Patch(facecolor=c, label=k) for k, c in ACTION_COLOURS.items()]
    handles.append(Patch(facecolor="white", edgecolor="black", label="step run in physics"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12 * 6 / len(lanes)), fontsize=8,
              ncol=len(handles), frameon=False)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def save_gantt(report: ExecutionReport, path: str | Path) -> Path:
    """Write the run's Gantt chart as a PNG atomically."""
    return write_bytes_atomic(path, render_gantt(report))


def main(argv: list[str] | None = None) -> int:
    """``python -m tamp.execution.gantt REPORT.json OUT.png``: draw a saved report (exit 2 on bad input)."""
    import json
    import sys

    from tamp.execution.report import load_report

    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("error: usage: python -m tamp.execution.gantt REPORT.json OUT.png", file=sys.stderr)
        return 2
    try:
        check_gantt_path(args[1])
        report = load_report(args[0])
    except TampInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError) as exc:
        print(f"error: {args[0]}: not a readable tamp execution report ({exc}); write one with tamp run --report",
              file=sys.stderr)
        return 2
    print(f"wrote {save_gantt(report, args[1])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
