"""Read an exported trajectory (CSV or JSON) back and check it against the robot's limits.

Malformed files raise TampInputError naming the line/point and field; limit violations come back
as a :class:`~tamp.motion.limit_check.Violation` naming joint, sample, value and limit.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robots.config import arm_limits, base_limits
from robots.limits import JointLimits
from tamp.errors import TampInputError
from tamp.motion.export import csv_header
from tamp.motion.limit_check import Violation, first_violation
from tamp.motion.trajectory import DT

_TIME_TOL = 1e-9  # s: timestamps must sit on the 1 ms grid


@dataclass(frozen=True, eq=False)
class LoadedTrajectory:
    """A trajectory read back from an export file."""

    path: Path
    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    header: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def _check_grid(t: np.ndarray, where: str, unit: str) -> None:
    if len(t) < 2:
        raise TampInputError(f"{where}: needs at least 2 samples (start and end), got {len(t)}")
    expected = np.arange(len(t)) * DT
    off = np.flatnonzero(np.abs(t - expected) > _TIME_TOL)
    if off.size:
        k = int(off[0])
        raise TampInputError(
            f"{where}: {unit} {k} has t={t[k]:.9g} s, expected {expected[k]:.3f} s "
            f"(one sample per {DT * 1000:g} ms from 0)"
        )


def _read_text(path: Path) -> str:
    """The file's text; a binary or unreadable file is an input error naming it."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise TampInputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise TampInputError(
            f"{path}: not a text file (byte {exc.start} is not UTF-8); expected an exported .csv or .json trajectory"
        ) from None


def read_csv_trajectory(path: Path) -> LoadedTrajectory:
    """Read the 1 kHz CSV (``t,q1..,dq1..,ddq1..``); joints are named q1..qn."""
    lines = _read_text(path).splitlines()
    if not lines:
        raise TampInputError(f"{path}: empty file; expected the header line {csv_header(7)!r}")
    cols = lines[0].strip().split(",")
    dof = (len(cols) - 1) // 3
    if dof < 1 or lines[0].strip() != csv_header(dof):
        raise TampInputError(f"{path}: line 1 must be the header {csv_header(7)!r}, got {lines[0][:80]!r}")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        parts = line.split(",")
        if len(parts) != len(cols):
            raise TampInputError(f"{path}: line {n} has {len(parts)} fields, the header has {len(cols)}")
        try:
            values = [float(x) for x in parts]
        except ValueError:
            bad = next(x for x in parts if not _is_float(x))
            raise TampInputError(f"{path}: line {n}: {bad!r} is not a number") from None
        if not all(math.isfinite(v) for v in values):
            col = cols[next(i for i, v in enumerate(values) if not math.isfinite(v))]
            raise TampInputError(f"{path}: line {n}: column {col} is not finite")
        rows.append(values)
    data = np.array(rows, dtype=float).reshape(len(rows), len(cols))
    _check_grid(data[:, 0], str(path), "row")
    q, dq, ddq = data[:, 1 : 1 + dof], data[:, 1 + dof : 1 + 2 * dof], data[:, 1 + 2 * dof :]
    names = tuple(f"q{i}" for i in range(1, dof + 1))
    return LoadedTrajectory(path, names, data[:, 0], q, dq, ddq)


def _is_float(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def _time_from_start(tfs: Any, where: str) -> float:
    """Seconds of a ``{"sec", "nanosec"}`` stamp: whole numbers, sec >= 0, 0 <= nanosec < 1e9."""
    if not isinstance(tfs, dict) or not {"sec", "nanosec"} <= set(tfs):
        raise TampInputError(f"{where}: 'time_from_start' must be {{'sec', 'nanosec'}}")
    sec, nsec = tfs["sec"], tfs["nanosec"]
    for key, val in (("sec", sec), ("nanosec", nsec)):
        if not isinstance(val, int) or isinstance(val, bool):
            raise TampInputError(f"{where}: time_from_start.{key} must be a whole number, got {val!r}")
    if sec < 0 or not 0 <= nsec < 1_000_000_000:
        raise TampInputError(
            f"{where}: time_from_start {{sec: {sec}, nanosec: {nsec}}} is out of range "
            "(sec >= 0, 0 <= nanosec < 1000000000)"
        )
    return sec + nsec * 1e-9


def _check_header(header: dict[str, Any], n: int, path: Path) -> None:
    """A header's ``dt``, ``samples`` and ``duration``, where given, must agree with the points."""
    checks = (("dt", DT, 1e-12), ("samples", n, 0), ("duration", (n - 1) * DT, 1e-9))
    for key, expected, tol in checks:
        if key not in header:
            continue
        val = header[key]
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not abs(val - expected) <= tol:
            raise TampInputError(
                f"{path}: header {key} is {val!r}, but the {n} points at {DT * 1000:g} ms give {expected:.12g}"
            )


def read_json_trajectory(path: Path) -> LoadedTrajectory:
    """Read the JointTrajectory-shaped JSON; its header, if any, must agree with the points."""
    try:
        data = json.loads(_read_text(path))
    except json.JSONDecodeError as exc:
        raise TampInputError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(data, dict) or "joint_names" not in data or "points" not in data:
        raise TampInputError(f"{path}: expected a JointTrajectory object with 'joint_names' and 'points'")
    if not isinstance(data["joint_names"], list) or not data["joint_names"] or \
            not all(isinstance(n, str) for n in data["joint_names"]):
        raise TampInputError(f"{path}: 'joint_names' must be a non-empty list of names")
    if not isinstance(data["points"], list):
        raise TampInputError(f"{path}: 'points' must be a list")
    header = data.get("header") or {}
    if not isinstance(header, dict):
        raise TampInputError(f"{path}: 'header' must be an object")
    names = tuple(data["joint_names"])
    dof = len(names)
    arrays: dict[str, list[list[float]]] = {"positions": [], "velocities": [], "accelerations": []}
    times = []
    for k, pt in enumerate(data["points"]):
        for key, out in arrays.items():
            vals = pt.get(key) if isinstance(pt, dict) else None
            if not isinstance(vals, list) or len(vals) != dof:
                raise TampInputError(f"{path}: point {k}: '{key}' must be a list of {dof} numbers")
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in vals):
                raise TampInputError(f"{path}: point {k}: '{key}' holds a value that is not a finite number")
            out.append([float(v) for v in vals])
        times.append(_time_from_start(pt.get("time_from_start"), f"{path}: point {k}"))
    t = np.array(times, dtype=float)
    _check_grid(t, str(path), "point")
    _check_header(header, len(t), path)
    q, dq, ddq = (np.array(arrays[k], dtype=float).reshape(len(t), dof) for k in arrays)
    return LoadedTrajectory(path, names, t, q, dq, ddq, dict(header))


def read_trajectory_file(path: str | Path) -> LoadedTrajectory:
    """Read an exported ``.csv`` or ``.json`` trajectory."""
    p = Path(path)
    if p.is_dir():
        raise TampInputError(f"{p}: is a directory; pass the .csv or .json files in it, or --run {p} for a whole exported run")
    if not p.exists():
        raise TampInputError(f"{p}: no such file")
    if not p.is_file():
        raise TampInputError(f"{p}: not a regular file")
    if p.suffix.lower() == ".csv":
        return read_csv_trajectory(p)
    if p.suffix.lower() == ".json":
        return read_json_trajectory(p)
    raise TampInputError(f"{p}: unknown trajectory file type {p.suffix!r}; use .csv or .json")


def limits_for(traj: LoadedTrajectory) -> JointLimits:
    """The robot limits that apply: the arm's for 7 joints, the base's for 3 (by name or count)."""
    arm = arm_limits()
    if traj.joint_names == arm.names or (traj.q.shape[1] == 7 and traj.joint_names[0] == "q1"):
        return arm
    base = base_limits()
    if traj.joint_names == base.names or (traj.q.shape[1] == 3 and traj.joint_names[0] == "q1"):
        return base
    raise TampInputError(
        f"{traj.path}: joints {list(traj.joint_names)} are neither the arm's {list(arm.names)} "
        f"nor the base's {list(base.names)}; pass --limits FILE"
    )


def check_trajectory_file(path: str | Path, limits: JointLimits | None = None) -> tuple[LoadedTrajectory, Violation | None]:
    """Read a trajectory file and return it with its first limit violation (None if it passes)."""
    traj = read_trajectory_file(path)
    lim = limits or limits_for(traj)
    if traj.q.shape[1] != lim.dof:
        raise TampInputError(f"{traj.path}: {traj.q.shape[1]} joints, but the limits have {lim.dof}")
    return traj, first_violation(traj.q, traj.dq, traj.ddq, lim, DT)
