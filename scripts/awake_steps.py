"""What a ``tamp run``'s physics steps cost by how many objects are awake: every 25th
``World.step`` call timed by the wall clock, binned by the number of objects moving after it
(Bullet zeroes a sleeping body's velocity, so a moving one is awake).

    python scripts/awake_steps.py s15.json --method hrl [--seed 0] [--every 25]

Measured: n15 H4 seed 10675 `hrl`. Before the world put resting objects to sleep
(scenes.world_sleep), 7-15 objects were awake at 63 % of the sampled steps, at
0.8-1.3 ms a step, against 0.4-0.7 ms with two to four awake; after it, at 17 %. A sampled step
cost 0.91 ms on average before and 0.68 ms after (BENCHMARKS.md, nineteenth session).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager

from profile_run import load_probe_scene, probe_parser, timed_run


@contextmanager
def awake_steps(every: int = 25) -> Iterator[dict[int, list[float]]]:
    """While active, [physics steps, wall seconds] of every ``every``-th ``World.step`` call per
    number of objects awake after it (``World.awake_objects``). It swaps ``World.step`` on the class,
    for every world of the process, and puts it back on exit."""
    from scenes.world import World

    out: dict[int, list[float]] = {}
    step, calls = World.step, [0]

    def sampled(self, steps: int = 1) -> None:
        calls[0] += 1
        if calls[0] % every:
            return step(self, steps)
        t0 = time.perf_counter()
        step(self, steps)
        row = out.setdefault(len(self.awake_objects()), [0, 0.0])
        row[0], row[1] = row[0] + int(steps), row[1] + time.perf_counter() - t0
        return None

    World.step = sampled
    try:
        yield out
    finally:
        World.step = step


def main(argv: list[str] | None = None) -> int:
    ap = probe_parser(__doc__)
    ap.add_argument("--every", type=int, default=25, help="time every this many World.step calls")
    args = ap.parse_args(argv)
    if args.every < 1:
        print(f"error: --every {args.every}: give a whole number of calls of at least 1", file=sys.stderr)
        return 2
    scene = load_probe_scene(args.scene)
    if scene is None:
        return 2
    with awake_steps(args.every) as rows:
        report, wall = timed_run(scene, args)
    sampled = sum(n for n, _ in rows.values())
    print(f"{args.scene} {args.method}: {'success' if report.success else 'FAILED'}, executed "
          f"{report.executed_total_s:.3f} s, wall {wall:.1f} s; {sampled} sampled steps, "
          f"{1000 * sum(s for _, s in rows.values()) / max(1, sampled):.3f} ms each")
    for count, (steps, seconds) in sorted(rows.items()):
        print(f"  {count:3d} awake  {steps:6d} steps ({100 * steps / sampled:5.1f} %)  {1000 * seconds / steps:6.3f} ms a step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
