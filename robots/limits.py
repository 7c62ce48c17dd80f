"""``JointLimits``: position, velocity, acceleration and jerk per joint, the one limits type of the project.

Planning, timing and the checks (tamp/motion), the IK (robots/ik.py) and the skills' choices all
use it. The robot's own limits (arm and base) are read once, from robots/panda_mobile_limits.json,
by :func:`robots.config.load_robot_config`; the arm block there uses the flat keys of
:meth:`JointLimits.to_dict`, so a limits file for ``tamp check-trajectory --limits`` has the same
format (:func:`load_limits_json`). Pure numpy: no simulator is imported from here.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tamp.errors import TampInputError


def _vec(values: Sequence[float]) -> np.ndarray:
    out = np.asarray(values, dtype=float).copy()
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Per-joint position bounds and symmetric velocity/acceleration/jerk limits (SI units)."""

    names: tuple[str, ...]
    position_min: np.ndarray
    position_max: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    source: str = ""
    wrap: tuple[bool, ...] = field(default=())

    def __post_init__(self) -> None:
        n = len(self.names)
        for name in ("position_min", "position_max", "velocity", "acceleration", "jerk"):
            arr = _vec(getattr(self, name))
            if arr.shape != (n,) or not np.all(np.isfinite(arr)):
                raise TampInputError(f"limits {name}: need {n} finite numbers, got {arr.tolist()}")
            object.__setattr__(self, name, arr)
        if not self.wrap:
            object.__setattr__(self, "wrap", (False,) * n)
        if len(self.wrap) != n:
            raise TampInputError(f"limits wrap: need {n} flags, got {len(self.wrap)}")
        if np.any(self.position_min >= self.position_max):
            raise TampInputError("limits: every position_min must be below its position_max")
        for name in ("velocity", "acceleration", "jerk"):
            if np.any(getattr(self, name) <= 0):
                raise TampInputError(f"limits {name}: every entry must be > 0")

    @property
    def dof(self) -> int:
        return len(self.names)

    def scaled(self, speed_scale: float, accel_scale: float | None = None) -> JointLimits:
        """Limits for a slower run: velocity x S, acceleration x A, jerk x A^1.5.

        ``accel_scale`` defaults to S^2, which makes the scaled limits an exact slow-motion
        replay (same path, time / S); a separate A works like MoveIt's acceleration scaling factor.
        """
        if not 0.0 < speed_scale <= 1.0:
            raise TampInputError(f"speed scale {speed_scale}: must be in (0, 1]")
        s = float(speed_scale)
        a = s * s if accel_scale is None else float(accel_scale)
        if not 0.0 < a <= 1.0:
            raise TampInputError(f"acceleration scale {accel_scale}: must be in (0, 1]")
        note = f"speed scale {s:g}" + ("" if accel_scale is None else f", acceleration scale {a:g}")
        return JointLimits(
            self.names, self.position_min, self.position_max, self.velocity * s,
            self.acceleration * a, self.jerk * a**1.5, f"{self.source} x {note}", self.wrap,
        )

    def contains(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        """Whether configuration ``q`` is inside the position bounds."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.position_min - tol) and np.all(q <= self.position_max + tol))

    def clip(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped into the position bounds."""
        return np.clip(np.asarray(q, dtype=float), self.position_min, self.position_max)

    def to_dict(self) -> dict[str, Any]:
        return {
            "names": list(self.names),
            "position_min": self.position_min.tolist(),
            "position_max": self.position_max.tolist(),
            "velocity": self.velocity.tolist(),
            "acceleration": self.acceleration.tolist(),
            "jerk": self.jerk.tolist(),
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "limits") -> JointLimits:
        """Limits from :meth:`to_dict`'s keys (plus an optional ``wrap`` list); errors name ``where``."""
        try:
            names = tuple(str(n) for n in data["names"])
            values = [data[k] for k in ("position_min", "position_max", "velocity", "acceleration", "jerk")]
        except KeyError as exc:
            raise TampInputError(f"{where}: missing field {exc.args[0]!r}; see robots/panda_mobile_limits.json "
                                 "for the format") from None
        wrap = tuple(bool(w) for w in data.get("wrap", ()))
        try:
            return cls(names, *values, str(data.get("source", "")), wrap)
        except (TypeError, ValueError) as exc:
            raise TampInputError(f"{where}: limits must be lists of numbers ({exc})") from None
        except TampInputError as exc:
            raise TampInputError(f"{where}: {exc}") from None


def read_limits_file(path: str | Path, what: str = "limits file") -> dict[str, Any]:
    """The JSON object in ``path``; a missing, unreadable or malformed file is a clear error naming ``what``."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise TampInputError(f"{p}: no such {what}; check the path") from None
    except json.JSONDecodeError as exc:
        raise TampInputError(f"{p}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    except OSError as exc:
        raise TampInputError(f"{p}: cannot read the {what} ({exc})") from None
    if not isinstance(data, dict):
        raise TampInputError(f"{p}: the {what} must be a JSON object")
    return data


def load_limits_json(path: str | Path) -> JointLimits:
    """Read limits written by :meth:`JointLimits.to_dict` (the robot config's arm block reads too)."""
    return JointLimits.from_dict(read_limits_file(path), where=str(path))
