"""Headless pictures of a :class:`scenes.world.World` with PyBullet's TinyRenderer (no GPU, no window)."""

from __future__ import annotations

import io
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from robots.bullet import pb
from scenes.world import World
from tamp.atomic_write import write_bytes_atomic


def overview_camera(world: World) -> dict[str, float | list[float]]:
    """A camera behind the robot that sees the table, the robot and the cabinet L1 metres away."""
    t, c = world.layout.table, world.layout.cabinet
    width = max(t.size[0], c.size[0])
    depth = c.center[1] + c.size[1] / 2 - (t.center[1] - t.size[1] / 2 - 1.0)
    target = [t.center[0], t.center[1] + 0.4 * (c.center[1] - t.center[1]), t.height]
    return {"target": target, "distance": 0.95 * depth + 0.5 * width + 1.0, "yaw": -30.0, "pitch": -40.0}


def table_camera(world: World) -> dict[str, float | list[float]]:
    """A close view of the table, its objects and the robot."""
    t = world.layout.table
    return {"target": [t.center[0], t.center[1] - 0.2, t.height], "distance": 0.75 * t.size[0] + 1.2,
            "yaw": -15.0, "pitch": -48.0}


def render(world: World, width: int = 960, height: int = 600, camera: dict | None = None) -> np.ndarray:
    """An RGB image (height x width x 3, uint8) of the world from ``camera`` (default: overview)."""
    cam = camera or overview_camera(world)
    view = pb.computeViewMatrixFromYawPitchRoll(
        cameraTargetPosition=cam["target"], distance=cam["distance"], yaw=cam["yaw"], pitch=cam["pitch"],
        roll=0.0, upAxisIndex=2, physicsClientId=world.client,
    )
    proj = pb.computeProjectionMatrixFOV(fov=45.0, aspect=width / height, nearVal=0.05, farVal=100.0,
                                         physicsClientId=world.client)
    _, _, rgba, _, _ = pb.getCameraImage(
        width, height, viewMatrix=view, projectionMatrix=proj, renderer=pb.ER_TINY_RENDERER,
        lightDirection=[0.4, -0.6, 1.0], shadow=0, physicsClientId=world.client,
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()


def overview_image(world: World, width: int = 1280, height: int = 480) -> np.ndarray:
    """Two views side by side: the whole world (table to cabinet) and a close-up of the table."""
    half = width // 2
    return np.concatenate(
        [render(world, half, height, overview_camera(world)), render(world, width - half, height, table_camera(world))],
        axis=1,
    )


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGB image as PNG atomically."""
    buffer = io.BytesIO()
    iio.imwrite(buffer, image, extension=".png")
    return write_bytes_atomic(path, buffer.getvalue())
