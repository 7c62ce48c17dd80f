"""The Franka Hand's collision geometry as points in the hand frame, for geometric reach rules.

The vertices of the collision meshes the URDF names (pybullet_data's ``franka_panda/meshes/
collision/hand.obj`` and ``finger.obj``), placed as ``panda_finger_joint1`` / ``2`` place them:
both fingers at ``FINGER_Z`` along the hand's z axis, the left one ``width / 2`` along +y, the
right one the same along -y and turned half a turn about z. PyBullet collides with the convex hull
of each mesh, so a convex region that contains these points contains the hand.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data

from robots.kinematics import FINGER_Z

MESHES = Path(pybullet_data.getDataPath()) / "franka_panda" / "meshes" / "collision"


def _mesh_vertices(name: str) -> np.ndarray:
    """The ``v`` lines of one collision mesh [m]."""
    rows = [line.split()[1:4] for line in (MESHES / name).read_text().splitlines() if line.startswith("v ")]
    return np.array(rows, dtype=float)


@dataclass(frozen=True)
class HandHull:
    """The palm's and one finger's mesh vertices (read once by :meth:`load`)."""

    palm: np.ndarray
    finger: np.ndarray

    @staticmethod
    def load() -> HandHull:
        return HandHull(_mesh_vertices("hand.obj"), _mesh_vertices("finger.obj"))

    def points(self, width: float) -> np.ndarray:
        """(N, 3) vertices of the palm and both fingers in the hand frame, the fingers ``width`` apart."""
        half = 0.5 * float(width)
        left = self.finger + np.array([0.0, half, FINGER_Z])
        right = self.finger * np.array([-1.0, -1.0, 1.0]) + np.array([0.0, -half, FINGER_Z])
        return np.vstack([self.palm, left, right])
