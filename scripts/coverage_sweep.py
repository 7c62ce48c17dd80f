"""Grasp and place coverage sweep of the skills (planning only): every catalogue category alone on a
grid of table positions (edges and corners included) x 8 yaws, picked and then put in its cabinet
slot; and every allowed stack edge (lower at 2 yaws). Prints per-category rates and the failures,
writes JSON. Usage: `python scripts/coverage_sweep.py [--nx 5 --ny 3 --yaws 8] [--categories ...]
[--no-edges] [--out coverage.json]`.
"""

from __future__ import annotations

import argparse
import sys

from tqdm import tqdm


def main(argv: list[str] | None = None) -> int:
    from tamp.atomic_write import write_json_atomic
    from tamp.catalogue import CATALOGUE
    from tamp.motion.planning import seed_planners
    from tamp.skills.coverage import allowed_edges, summary, sweep_alone, sweep_edge

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nx", type=int, default=5)
    ap.add_argument("--ny", type=int, default=3)
    ap.add_argument("--yaws", type=int, default=8)
    ap.add_argument("--categories", nargs="*", default=None)
    ap.add_argument("--no-edges", action="store_true")
    ap.add_argument("--no-alone", action="store_true")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    cats = args.categories or sorted(CATALOGUE)
    bad = [c for c in cats if c not in CATALOGUE]
    if bad or min(args.nx, args.ny, args.yaws) < 1:
        print(f"error: unknown categories {bad} or a grid size below 1; use catalogue names and --nx/--ny/--yaws >= 1",
              file=sys.stderr)
        return 2
    seed_planners(1)
    edges = [] if args.no_edges else [e for e in allowed_edges() if e[0] in cats or e[1] in cats]
    total = (0 if args.no_alone else len(cats) * args.nx * args.ny * args.yaws) + 2 * len(edges)
    bar = tqdm(total=total, desc="cases", file=sys.stderr)
    cases = []
    if not args.no_alone:
        for c in cats:
            cases += sweep_alone(c, args.nx, args.ny, args.yaws, progress=lambda: bar.update(1))
    for lo, up in edges:
        cases += sweep_edge(lo, up, 2, progress=lambda: bar.update(1))
    bar.close()
    s = summary(cases)
    for key, d in sorted(s["per"].items()):
        print(f"{key:<40} {d['ok']:>4}/{d['cases']:<4}")
    print(f"coverage: {s['ok']}/{s['cases']} = {100 * (s['rate'] or 0):.1f} %")
    for f in s["failures"]:
        print(f"  FAIL {f['kind']} {f['category']} on {f['support']} at ({f['x']:.3f}, {f['y']:.3f}) "
              f"yaw {f['yaw']:.2f}: {f['reason'][:200]}")
    if args.out:
        write_json_atomic(args.out, s)
    return 0


if __name__ == "__main__":
    sys.exit(main())
