"""The robot's limits config (robots/panda_mobile_limits.json): arm, gripper and base limits.

:func:`load_robot_config` is the one reader of that file: planning and timing (``arm_limits()``,
``base_limits()``), the world's robot model, the skills' choices, the run check and the URDF
builder all get their numbers from it, so Franka's datasheet values are written down once (in the
file, with their source). The arm block uses the flat keys of ``robots.limits.JointLimits.to_dict``
(names, position_min, ..., jerk, source), and both the arm and the ``base`` block are read into
that one ``JointLimits`` type; ``gripper`` is an extra block with its own ``source`` line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robots.limits import JointLimits, read_limits_file
from tamp.errors import TampInputError

ROBOTS_DIR = Path(__file__).resolve().parent
DEFAULT_LIMITS_PATH = ROBOTS_DIR / "panda_mobile_limits.json"
DEFAULT_URDF_PATH = ROBOTS_DIR / "panda_mobile.urdf"
DEFAULT_SELF_COLLISION_PATH = ROBOTS_DIR / "panda_mobile_self_collision.json"


def _frozen(values: Any, n: int, where: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float).copy()
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise TampInputError(f"{where}: need {n} finite numbers, got {values!r}")
    arr.setflags(write=False)
    return arr


def _limits_block(data: dict[str, Any], where: str) -> JointLimits:
    """One limits block (arm: the top level, or ``base``); every block must say where its numbers come from."""
    if "source" not in data:
        raise TampInputError(f"{where}: missing field 'source'; see robots/panda_mobile_limits.json")
    return JointLimits.from_dict(data, where)


@dataclass(frozen=True, eq=False)
class GripperLimits:
    """Franka Hand: opening width range and finger speed."""

    joint_names: tuple[str, str]
    max_width: float
    max_speed: float
    default_speed: float
    grasp_force: float
    source: str


@dataclass(frozen=True, eq=False)
class RobotConfig:
    """Everything a planner or trajectory needs to respect, read from one JSON file."""

    arm: JointLimits
    base: JointLimits
    gripper: GripperLimits
    home: np.ndarray
    torque: np.ndarray
    path: Path

    @property
    def base_wrap(self) -> tuple[bool, ...]:
        """Which base joints wrap around (the yaw): the base block's ``wrap`` flags."""
        return self.base.wrap


def load_robot_config(path: str | Path | None = None) -> RobotConfig:
    """Read and check the limits config (default: robots/panda_mobile_limits.json)."""
    p = Path(path) if path is not None else DEFAULT_LIMITS_PATH
    data = read_limits_file(p, "robot config")
    where = str(p)
    arm = _limits_block(data, where)
    if arm.dof != 7:
        raise TampInputError(f"{where}: the arm needs 7 joints, got {arm.dof}")
    base_raw = data.get("base")
    grip_raw = data.get("gripper")
    if not isinstance(base_raw, dict) or not isinstance(grip_raw, dict):
        raise TampInputError(f"{where}: needs 'base' and 'gripper' blocks")
    base = _limits_block(base_raw, f"{where}.base")
    try:
        gripper = GripperLimits(
            tuple(grip_raw["joint_names"]), float(grip_raw["max_width"]), float(grip_raw["max_speed"]),
            float(grip_raw["default_speed"]), float(grip_raw["grasp_force"]), str(grip_raw["source"]),
        )
    except KeyError as exc:
        raise TampInputError(f"{where}.gripper: missing field {exc.args[0]!r}") from None
    for key in ("home", "torque"):
        if key not in data:
            raise TampInputError(f"{where}: missing field {key!r}; see robots/panda_mobile_limits.json")
    home = _frozen(data["home"], 7, f"{where}.home")
    if not arm.contains(home):
        raise TampInputError(f"{where}.home: {home.tolist()} is outside the arm's position limits")
    torque = _frozen(data["torque"], 7, f"{where}.torque")  # datasheet joint torques [Nm], in the file only
    return RobotConfig(arm, base, gripper, home, torque, p)


def arm_limits(path: str | Path | None = None) -> JointLimits:
    """The arm's limits from the robot config (default: robots/panda_mobile_limits.json)."""
    return load_robot_config(path).arm


def base_limits(path: str | Path | None = None) -> JointLimits:
    """The mobile base's (x, y, yaw) limits: the ``base`` block of the robot config."""
    return load_robot_config(path).base
