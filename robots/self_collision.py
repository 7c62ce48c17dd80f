"""Self-collision link pairs of the mobile Panda: every pair except adjacent and always-touching ones.

Adjacent pairs are parent and child in the URDF tree, with links that have no collision geometry
(panda_link8, the base's x/y carriages) collapsed into their parent, so panda_link7-panda_hand
counts as adjacent. Always-touching pairs are found by sampling configurations inside the
datasheet limits: a pair in contact in every sample is excluded. The robot is loaded with
self-collision on and PyBullet's parent exclusion off (URDF_USE_SELF_COLLISION_INCLUDE_PARENT);
the excluded pairs are then disabled one by one with setCollisionFilterPair, so the checked set is
exactly the list below. ``python -m robots.self_collision`` rewrites the JSON list.
"""

from __future__ import annotations

import json
from itertools import combinations
from pathlib import Path

import numpy as np

from robots.bullet import pb
from robots.config import DEFAULT_SELF_COLLISION_PATH
from robots.model import MobilePanda
from tamp.atomic_write import write_json_atomic

SAMPLES = 2000
SEED = 20240
TOUCH_DISTANCE = 0.0  # a contact with signed distance below this counts as touching [m]


def _geometric_parent(robot: MobilePanda, link: int) -> int:
    """Nearest ancestor of ``link`` that has collision geometry (-1 = the root)."""
    parent = pb.getJointInfo(robot.body, link, physicsClientId=robot.client)[16] if link >= 0 else -1
    while parent >= 0 and parent not in robot.collision_links:
        parent = pb.getJointInfo(robot.body, parent, physicsClientId=robot.client)[16]
    return parent


def adjacent_pairs(robot: MobilePanda) -> set[tuple[str, str]]:
    """Parent-child pairs of links with geometry (geometry-less links collapsed), by name."""
    pairs = set()
    for link in robot.collision_links:
        if link < 0:
            continue
        parent = _geometric_parent(robot, link)
        if parent in robot.collision_links:
            pairs.add(_named(robot, parent, link))
    return pairs


def _named(robot: MobilePanda, a: int, b: int) -> tuple[str, str]:
    na, nb = robot.link_name[a], robot.link_name[b]
    return (na, nb) if na < nb else (nb, na)


def all_pairs(robot: MobilePanda) -> set[tuple[str, str]]:
    return {_named(robot, a, b) for a, b in combinations(robot.collision_links, 2)}


def touching_pairs(robot: MobilePanda) -> set[tuple[str, str]]:
    """Pairs of the robot's links in contact in its current configuration (all filters open)."""
    pb.performCollisionDetection(physicsClientId=robot.client)
    pts = pb.getContactPoints(robot.body, robot.body, physicsClientId=robot.client)
    return {_named(robot, p[3], p[4]) for p in pts if p[3] != p[4] and p[8] < TOUCH_DISTANCE}


def always_touching_pairs(robot: MobilePanda, samples: int = SAMPLES, seed: int = SEED) -> set[tuple[str, str]]:
    """Pairs touching in every one of ``samples`` random arm/gripper configurations."""
    rng = np.random.default_rng(seed)
    arm = robot.config.arm
    always: set[tuple[str, str]] | None = None
    for _ in range(samples):
        robot.set_arm(rng.uniform(arm.position_min, arm.position_max))
        robot.set_gripper(float(rng.uniform(0.0, robot.config.gripper.max_width)))
        touching = touching_pairs(robot)
        always = touching if always is None else always & touching
        if not always:
            break
    return always or set()


def compute_pair_lists(robot: MobilePanda, samples: int = SAMPLES, seed: int = SEED) -> dict:
    """Checked and excluded pairs, with the reason for each exclusion."""
    adjacent = adjacent_pairs(robot)
    touching = always_touching_pairs(robot, samples, seed) - adjacent
    checked = sorted(all_pairs(robot) - adjacent - touching)
    return {
        "robot": "panda_mobile",
        "samples": samples,
        "seed": seed,
        "adjacent": sorted(list(p) for p in adjacent),
        "always_touching": sorted(list(p) for p in touching),
        "checked": [list(p) for p in checked],
    }


def load_pair_lists(path: Path = DEFAULT_SELF_COLLISION_PATH) -> dict:
    return json.loads(Path(path).read_text())


def apply_pair_filters(robot: MobilePanda, lists: dict) -> tuple[tuple[int, int], ...]:
    """Disable every non-checked pair in PyBullet; returns the checked pairs as link indices."""
    checked = {tuple(p) for p in lists["checked"]}
    out = []
    for a, b in combinations(robot.collision_links, 2):
        enabled = _named(robot, a, b) in checked
        pb.setCollisionFilterPair(robot.body, robot.body, a, b, int(enabled), physicsClientId=robot.client)
        if enabled:
            out.append((a, b))
    return tuple(out)


def main() -> None:
    client = pb.connect(pb.DIRECT)
    try:
        lists = compute_pair_lists(MobilePanda(client))
    finally:
        pb.disconnect(client)
    write_json_atomic(DEFAULT_SELF_COLLISION_PATH, lists)
    print(f"wrote {DEFAULT_SELF_COLLISION_PATH}: {len(lists['checked'])} checked pairs")


if __name__ == "__main__":
    main()
