"""``tamp bench``: the paper's Tables I-III for any set of grouping methods, side by side.

Each (n, H) setting draws the first ``--scenes`` scenes of the reproducible test split
(tamp.generator.dataset), runs every method on every scene in worker processes (chunks of scenes on
`tamp batch`'s local or Ray backend, tamp.batch.jobs), and reports the
paper's columns (N_g, T_1, T_2) plus reduction vs Standard and gap to the exact optimum where the
exact solver proved optimality on that scene.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from tamp.atomic_write import write_json_atomic, write_text_atomic
from tamp.checks import WORKERS, float_flag, int_flag, output_file
from tamp.commands.generator_options import add_chain_fraction_argument, chain_fraction_of
from tamp.errors import TampInputError

DEFAULT_METHODS = ("standard", "random", "heuristic", "aco", "relax", "amrl", "capam", "hrl", "exact")


@dataclass(frozen=True)
class SceneResult:
    """One method on one scene."""

    n: int
    height: int
    index: int
    method: str
    n_groups: int
    plan_time_s: float
    decision_time_s: float
    optimal: bool | None


def _run_scene(job: tuple[int, int, int, tuple[str, ...], dict[str, dict[str, Any]], int, float]) -> list[SceneResult]:
    n, height, index, methods, options, threads, chain_fraction = job
    from tamp.generator import dataset_seed, generate_scene
    from tamp.grouping import GroupingProblem, solve_problem
    from tamp.relations import get_relations

    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass
    scene = generate_scene(n, height, dataset_seed("test", n, height, index), chain_fraction=chain_fraction)
    problem = GroupingProblem(scene, get_relations(scene, "rules"))
    out = []
    for method in methods:
        plan = solve_problem(problem, method, seed=index, options=options.get(method))
        optimal = plan.info.get("optimal") if method == "exact" else None
        out.append(SceneResult(n, height, index, method, plan.n_groups, plan.plan_time_s, plan.decision_time_s, optimal))
    return out


def _run_chunk(payload: dict[str, Any]) -> dict[str, Any]:
    """Worker entry point: every scene job of one chunk, or the error that stopped it."""
    try:
        return {"results": [r.__dict__ for job in payload["jobs"] for r in _run_scene(tuple(job))]}
    except Exception as exc:  # reported by the parent with the chunk's scenes
        return {"error": f"{type(exc).__name__}: {exc}"}


def _chunk_failed(chunk: BenchChunk, status: str, reason: str, wall_s: float) -> dict[str, Any]:
    return {"error": f"{status}: {reason}"}


@dataclass(frozen=True)
class BenchChunk:
    """A few consecutive scenes of a bench, one job of the batch backends (a process per chunk)."""

    jobs: tuple[tuple, ...]
    deadline_s: float | None = None

    @property
    def id(self) -> str:
        n, h, i = self.jobs[0][:3]
        return f"n{n}_h{h}_{i}+{len(self.jobs)}"

    def payload(self) -> dict[str, Any]:
        return {"jobs": [list(j) for j in self.jobs]}


def bench_chunks(jobs: Sequence[tuple], workers: int) -> list[BenchChunk]:
    """``jobs`` in about 4 chunks per worker (each chunk's process start is paid once)."""
    size = max(1, math.ceil(len(jobs) / (4 * workers)))
    return [BenchChunk(tuple(jobs[k:k + size])) for k in range(0, len(jobs), size)]


def run_bench(
    objects: Sequence[int],
    heights: Sequence[int],
    scenes: int,
    methods: Sequence[str],
    *,
    workers: int | None = 1,
    options: dict[str, dict[str, Any]] | None = None,
    progress: bool = True,
    chain_fraction: float | None = None,
    backend: str = "local",
    address: str | None = None,
) -> list[SceneResult]:
    """Run every method on every scene of every setting; results in a fixed order.

    One worker on the local backend runs in this process; otherwise chunks of scenes go through
    the batch runner's backends (tamp.batch.local or tamp.batch.ray_backend), as ``tamp batch``'s
    tasks do. The results do not depend on the backend, the workers or the chunking."""
    from tamp.generator import DEFAULT_CHAIN_FRACTION

    fraction = DEFAULT_CHAIN_FRACTION if chain_fraction is None else chain_fraction
    jobs = [(n, h, i, tuple(methods), options or {}, 1, fraction) for n in objects for h in heights for i in range(scenes)]
    results: list[SceneResult] = []
    from tqdm import tqdm

    from tamp.batch.jobs import JobKind
    from tamp.batch.runner import cap_workers, check_backend

    check_backend(backend, address)
    workers = cap_workers(workers, len(jobs))  # never more processes than scenes or cores
    bar = tqdm(total=len(jobs), desc="scenes", unit="scene", file=sys.stderr, disable=not progress)
    if workers <= 1 and backend == "local":
        for job in jobs:
            results.extend(_run_scene(job))
            bar.update(1)
    else:
        chunks = bench_chunks(jobs, workers)
        kind = JobKind(_run_chunk, dict, _chunk_failed)
        if backend == "ray":
            from tamp.batch.ray_backend import run_ray

            stream = run_ray(chunks, workers, address, kind)
        else:
            from tamp.batch.local import run_local

            stream = run_local(chunks, workers, kind)
        try:
            for record in stream:
                if "error" in record:
                    raise RuntimeError(f"tamp bench: a chunk of scenes failed: {record['error']}")
                chunk = [SceneResult(**row) for row in record["results"]]
                results.extend(chunk)
                bar.update(len({(r.n, r.height, r.index) for r in chunk}))
        finally:
            stream.close()
    bar.close()
    order = {m: k for k, m in enumerate(methods)}
    results.sort(key=lambda r: (r.n, r.height, r.index, order[r.method]))
    return results


@dataclass(frozen=True)
class TableRow:
    n: int
    height: int
    method: str
    scenes: int
    n_groups: float
    plan_time_s: float
    decision_time_s: float
    reduction_pct: float | None
    gap_pct: float | None
    proven_optimal: int | None


def summarise(results: Iterable[SceneResult], methods: Sequence[str]) -> list[TableRow]:
    """Mean N_g, T_1, T_2 per (n, H, method); reduction vs Standard; gap to proven optima."""
    by_key: dict[tuple[int, int], dict[str, dict[int, SceneResult]]] = defaultdict(lambda: defaultdict(dict))
    for r in results:
        by_key[(r.n, r.height)][r.method][r.index] = r
    rows = []
    for (n, h), per_method in sorted(by_key.items()):
        standard = per_method.get("standard")
        exact = per_method.get("exact", {})
        optimum = {i: r.plan_time_s for i, r in exact.items() if r.optimal}
        for method in methods:
            rs = per_method.get(method, {})
            if not rs:
                continue
            k = len(rs)
            mean_t = sum(r.plan_time_s for r in rs.values()) / k
            reduction = None
            if standard:
                std_t = sum(standard[i].plan_time_s for i in rs) / k
                reduction = 100.0 * (1.0 - mean_t / std_t)
            gaps = [100.0 * (rs[i].plan_time_s - t) / t for i, t in optimum.items() if i in rs]
            rows.append(
                TableRow(
                    n=n,
                    height=h,
                    method=method,
                    scenes=k,
                    n_groups=sum(r.n_groups for r in rs.values()) / k,
                    plan_time_s=mean_t,
                    decision_time_s=sum(r.decision_time_s for r in rs.values()) / k,
                    reduction_pct=reduction,
                    gap_pct=sum(gaps) / len(gaps) if gaps else None,
                    proven_optimal=sum(1 for r in rs.values() if r.optimal) if method == "exact" else None,
                )
            )
    return rows


def _fmt(value: float | None, digits: int) -> str:
    return "—" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def markdown_table(rows: Sequence[TableRow]) -> str:
    """The paper's layout (Objects, Max_height, Method, N_g, T_1, T_2) plus our two columns."""
    lines = [
        "| Objects | Max_height | Method | N_g | T_1 (s) | T_2 (s) | reduction vs Standard (%) | gap to optimum (%) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    last = None
    for r in rows:
        key = (r.n, r.height)
        objects = str(r.n) if last is None or last[0] != r.n else ""
        height = str(r.height) if last != key else ""
        last = key
        lines.append(
            f"| {objects} | {height} | {r.method} | {_fmt(r.n_groups, 1)} | {_fmt(r.plan_time_s, 1)} | "
            f"{_fmt(r.decision_time_s, 4)} | {_fmt(r.reduction_pct, 1)} | "
            f"{_fmt(r.gap_pct, 2)} |"
        )
    return "\n".join(lines)


def rows_csv(rows: Sequence[TableRow]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["objects", "max_height", "method", "scenes", "n_groups", "plan_time_s", "decision_time_s",
                     "reduction_vs_standard_pct", "gap_to_optimum_pct", "proven_optimal"])
    for r in rows:
        writer.writerow([r.n, r.height, r.method, r.scenes, f"{r.n_groups:.4f}", f"{r.plan_time_s:.4f}",
                         f"{r.decision_time_s:.6f}", "" if r.reduction_pct is None else f"{r.reduction_pct:.4f}",
                         "" if r.gap_pct is None else f"{r.gap_pct:.4f}", "" if r.proven_optimal is None else r.proven_optimal])
    return buf.getvalue()


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--objects", type=int_flag(1, 10_000), nargs="+", default=[30, 40, 50])
    p.add_argument("--max-height", type=int, nargs="+", default=[6, 7, 8])
    p.add_argument("--scenes", type=int, default=1000, help="test scenes per setting (the paper uses 1000)")
    p.add_argument("--methods", nargs="+", default=list(DEFAULT_METHODS))
    p.add_argument("--workers", type=WORKERS, default=None,
                   help="worker processes (default: one per core; never more than the scenes or the cores)")
    from tamp.batch.runner import BACKENDS

    p.add_argument("--backend", choices=BACKENDS, default="local",
                   help="where the workers run: local processes or a Ray cluster (tamp batch's backends)")
    p.add_argument("--address", help="with --backend ray: the cluster to connect to (default: start a local one)")
    add_chain_fraction_argument(p, "each scene's objects beyond the chain")
    p.add_argument("--exact-time-limit", type=float_flag(0.0, 3600.0, lo_open=True), default=10.0,
                   help="CP-SAT deterministic time per scene for the exact solver (about seconds on an idle core)")
    p.add_argument("--csv", type=output_file, default="bench_results.csv", help="summary CSV (written atomically)")
    p.add_argument("--json", type=output_file, dest="json_out", help="also write per-scene results as JSON")
    p.add_argument("--no-progress", action="store_true")


def run_from_args(args: argparse.Namespace) -> int:
    from tamp.catalogue import max_catalogue_height
    from tamp.grouping import METHOD_MODULES, available_methods

    limit = max_catalogue_height()
    for h in args.max_height:
        if not 1 <= h <= limit:
            raise TampInputError(f"--max-height {h}: the catalogue's chains reach 1..{limit}")
    for n in args.objects:
        if n < max(args.max_height):
            raise TampInputError(f"--objects {n}: need at least --max-height ({max(args.max_height)}) objects")
    if args.scenes < 1:
        raise TampInputError(f"--scenes {args.scenes}: must be >= 1")
    fraction = chain_fraction_of(args)
    usable = available_methods()
    for m in args.methods:
        if m not in METHOD_MODULES or m not in usable:
            raise TampInputError(f"--methods: unknown or unavailable method {m!r}; use some of {', '.join(usable)}")
    from tamp.batch.runner import check_backend

    check_backend(args.backend, args.address)
    options = {"exact": {"time_limit_s": args.exact_time_limit}}
    results = run_bench(args.objects, args.max_height, args.scenes, args.methods, workers=args.workers,
                        options=options, progress=not args.no_progress, chain_fraction=fraction,
                        backend=args.backend, address=args.address)
    rows = summarise(results, args.methods)
    print(markdown_table(rows))
    if "exact" in args.methods:
        print(f"\nExact solver solve time (time limit {args.exact_time_limit:.0f} s):\n")
        print(exact_time_summary(results))
    write_text_atomic(args.csv, rows_csv(rows))
    if args.json_out:
        write_json_atomic(args.json_out, [r.__dict__ for r in results])
    return 0


def exact_time_summary(results: Iterable[SceneResult]) -> str:
    """Markdown: the exact solver's solve-time distribution and proven-optimal share per setting."""
    import numpy as np

    per: dict[tuple[int, int], list[SceneResult]] = defaultdict(list)
    for r in results:
        if r.method == "exact":
            per[(r.n, r.height)].append(r)
    lines = ["| Objects | Max_height | scenes | median (s) | p95 (s) | max (s) | proven optimal (%) |", "|---|---|---|---|---|---|---|"]
    for (n, h), rs in sorted(per.items()):
        t = np.array([r.decision_time_s for r in rs])
        share = 100.0 * sum(1 for r in rs if r.optimal) / len(rs)
        lines.append(f"| {n} | {h} | {len(rs)} | {np.median(t):.3f} | {np.percentile(t, 95):.3f} | {t.max():.3f} | {share:.1f} |")
    return "\n".join(lines)


def load_results(path: str) -> list[SceneResult]:
    """Per-scene results written by ``tamp bench --json``."""
    with open(path, encoding="utf-8") as handle:
        return [SceneResult(**row) for row in json.load(handle)]
