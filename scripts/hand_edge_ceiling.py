"""How far the hand's reach limits the planned reduction against Standard (issue 10's >= 55 %).

``tamp run`` plans with the support edges the Franka Hand can build (tamp.execution.hand_reach:
no object so deep in a pot that the palm meets the rim, none where the hand does not fit into a
bowl's well, no box resting on a well's sloping wall). For generated sim scenes this script plans
each scene with one grouping method under three edge sets and reports the planned reduction
against ``standard`` (the scene's paper time model, table form):

- ``all``: every edge the rule base allows (what the paper's abstract benchmarks use);
- ``hand``: the edges ``tamp run`` keeps;
- ``hand+depth``: those plus the edges lost only to the hand's depth or width in a well (the
  object would sit flat), i.e. what a release from above the rim could win back.

Usage:

    python scripts/hand_edge_ceiling.py --objects 15 --max-height 5 --scenes 50 --seed 20000 [--method exact] [--json OUT]
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass

EDGE_SETS = ("all", "hand", "hand+depth")


@dataclass(frozen=True)
class EdgeSetRow:
    """One edge set over the scenes: mean edges, mean stacks, mean planned time and the reduction."""

    edges: str
    scenes: int
    support_edges: float
    stacks: float
    planned_s: float
    standard_s: float
    reduction: float  # 1 - planned / standard, over the summed times


def edge_sets(scene, relations) -> dict[str, object]:
    """The scene's relations under each of :data:`EDGE_SETS`."""
    import numpy as np

    from tamp.catalogue import CATALOGUE
    from tamp.execution.hand_reach import restrict_to_hand, sits_flat
    from tamp.relations.model import Relations

    hand, removed = restrict_to_hand(scene, relations)
    index = {o.id: k for k, o in enumerate(scene.objects)}
    depth = hand.support_array().astype(np.int64)
    for lower, upper in removed:
        i, j = index[lower], index[upper]
        lo, up = scene.objects[i].category, scene.objects[j].category
        if lo in CATALOGUE and up in CATALOGUE and sits_flat(lo, up):
            depth[i, j] = 1
    back = Relations.from_arrays(depth, list(relations.semantic), relations.oracle, list(hand.notes))
    return {"all": relations, "hand": hand, "hand+depth": back}


def ceiling(objects: int, height: int, scenes: int, seed: int, method: str = "exact") -> list[EdgeSetRow]:
    """One row per edge set over ``scenes`` generated sim scenes (seeds ``seed`` ..)."""
    from scenes.layout_sim import generate_sim_scene
    from tamp.grouping import plan_groups
    from tamp.relations import get_relations

    sums = {k: [0, 0, 0.0] for k in EDGE_SETS}  # edges, stacks, planned
    standard = 0.0
    for s in range(seed, seed + scenes):
        scene = generate_sim_scene(objects, height, s)
        rel = get_relations(scene)
        standard += plan_groups(scene, rel, "standard", seed=s).plan_time_s
        for name, r in edge_sets(scene, rel).items():
            plan = plan_groups(scene, r, method, seed=s)
            acc = sums[name]
            acc[0] += int(r.support_array().sum())
            acc[1] += len(plan.groups)
            acc[2] += plan.plan_time_s
    return [EdgeSetRow(name, scenes, e / scenes, g / scenes, t / scenes, standard / scenes, 1.0 - t / standard)
            for name, (e, g, t) in sums.items()]


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--objects", type=int, required=True)
    p.add_argument("--max-height", type=int, required=True)
    p.add_argument("--scenes", type=int, default=50)
    p.add_argument("--seed", type=int, default=20000, help="first scene seed (scenes seed, seed+1, ...)")
    p.add_argument("--method", default="exact", help="grouping method (default exact)")
    p.add_argument("--json", help="also write the rows here")
    args = p.parse_args(argv)
    if args.scenes < 1 or not 1 <= args.max_height <= args.objects:
        print("error: need --scenes >= 1 and 1 <= --max-height <= --objects", file=sys.stderr)
        return 2
    try:
        rows = ceiling(args.objects, args.max_height, args.scenes, args.seed, args.method)
    except ValueError as exc:  # TampInputError (an unknown method) or a height the catalogue lacks
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"n = {args.objects}, H = {args.max_height}, {args.scenes} sim scenes from seed {args.seed}, "
          f"method {args.method}, planned (paper time model)")
    print("| edges | support edges | stacks | planned [s] | standard [s] | reduction |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r.edges} | {r.support_edges:.1f} | {r.stacks:.2f} | {r.planned_s:.1f} | {r.standard_s:.1f} | "
              f"{100 * r.reduction:.1f} % |")
    if args.json:
        from tamp.atomic_write import write_json_atomic

        write_json_atomic(args.json, [asdict(r) for r in rows])
    return 0


if __name__ == "__main__":
    sys.exit(main())
