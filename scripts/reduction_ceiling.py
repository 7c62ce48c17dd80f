"""How far faster stack building alone could take the executed reduction against Standard.

For every (n, H) cell of batch results and every stacking method: the mean executed time, the part
of it spent in ``stack`` actions, the reduction against ``standard`` on the same scenes, and the
reduction the same runs would reach if every stack action took no time at all (the trips, the
carries and the places unchanged). When that ceiling is below a target, the target needs fewer
stacks (the scenes' support relations) or faster trips, not faster stacking. Usage:

    python scripts/reduction_ceiling.py RESULTS... [--methods exact hrl heuristic] [--json OUT]
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class CeilingRow:
    """One (n, H, method) cell, over the scenes where both it and ``standard`` succeeded."""

    n: int
    H: int | None
    method: str
    runs: int
    trips: float  # mean number of groups, each one carry to the cabinet
    executed_s: float
    stack_ops_s: float
    standard_s: float
    reduction: float  # 1 - executed / standard (summed over the runs)
    ceiling: float  # the reduction with every stack action at 0 s


def ceiling_rows(results: Sequence, methods: Sequence[str]) -> list[CeilingRow]:
    """The cells' rows (``results``: TaskResult records), sorted by n, H and the order of ``methods``."""
    from tamp.batch.summary import paired_reduction, scene_height
    from tamp.execution.report import ExecutionReport

    done: dict[tuple[int, int | None], dict[str, dict[str, tuple[float, float, int]]]] = defaultdict(lambda: defaultdict(dict))
    for r in results:
        if r.status != "ok":  # "ok" is a report whose run succeeded (tamp.batch.worker)
            continue
        report = ExecutionReport.from_dict(r.report)
        stack = sum(a.executed_s for a in report.actions if a.kind == "stack")
        cell = (len(r.scene["objects"]), scene_height(r))
        done[cell][r.method][r.key] = (report.executed_total_s, stack, len(report.groups))
    rows = []
    for (n, H), by in sorted(done.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0)):
        std = by.get("standard", {})
        for method in methods:
            runs = {k: v for k, v in by.get(method, {}).items() if k in std}
            if not runs:
                continue
            c = len(runs)
            with_stacks = [(v[0], std[k][0]) for k, v in runs.items()]
            without = [(v[0] - v[1], std[k][0]) for k, v in runs.items()]
            rows.append(CeilingRow(n, H, method, c, sum(v[2] for v in runs.values()) / c,
                                   sum(v[0] for v in runs.values()) / c, sum(v[1] for v in runs.values()) / c,
                                   sum(b for _, b in with_stacks) / c, paired_reduction(with_stacks),
                                   paired_reduction(without)))
    return rows


def markdown(rows: Sequence[CeilingRow]) -> str:
    """The rows as a Markdown table."""
    out = ["| n | H | method | runs | trips | executed [s] | of which stack ops [s] | Standard [s] "
           "| reduction | with every stack op free |", "|---|---|---|---|---|---|---|---|---|---|"]
    out += [f"| {r.n} | {r.H} | {r.method} | {r.runs} | {r.trips:.1f} | {r.executed_s:.1f} | {r.stack_ops_s:.1f} "
            f"| {r.standard_s:.1f} | {100 * r.reduction:.1f} % | {100 * r.ceiling:.1f} % |" for r in rows]
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", nargs="+", help="batch folders (tamp batch run --out) or result files")
    ap.add_argument("--methods", nargs="+", default=["exact", "hrl", "heuristic"])
    ap.add_argument("--json", help="write the rows here")
    args = ap.parse_args(argv)
    from pathlib import Path

    from tamp.atomic_write import write_json_atomic
    from tamp.batch.tasks import collect_results

    missing = [p for p in args.results if not Path(p).exists()]
    if missing:
        print(f"error: {missing[0]}: no such batch folder or result file; give the --out folder of `tamp batch run`",
              file=sys.stderr)
        return 2
    rows = ceiling_rows(collect_results(args.results), args.methods)
    if not rows:
        print("error: no cell has both standard and a stacking method that succeeded; "
              "give batch folders of `tamp batch run --methods standard ...`", file=sys.stderr)
        return 2
    print(markdown(rows))
    if args.json:
        write_json_atomic(args.json, [asdict(r) for r in rows])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
