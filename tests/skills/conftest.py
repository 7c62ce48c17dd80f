"""Scenes for the skill tests: one with an object no base pose can reach (a 3 m x 2 m table)."""

import copy
from dataclasses import replace

from scenes.layout_sim import scene_from_categories

BIG_TABLE = (3.0, 2.0)  # m: the table's centre is 1 m from both long sides and 1.5 m from the ends


def far_object_scene(name="far"):
    """bowl_0 in the middle of a 3 m x 2 m table (out of the arm's reach from every side); cup_0
    and saucer_0 near the robot's edge."""
    scene = scene_from_categories(["bowl", "cup", "saucer"], 0, name)
    layout = copy.deepcopy(scene.layout)
    layout["table"]["size"] = list(BIG_TABLE)
    layout["robot_start"] = [0.0, -(BIG_TABLE[1] / 2 + 0.35), layout["robot_start"][2]]
    where = {"bowl_0": (0.0, 0.0), "cup_0": (0.35, -0.85), "saucer_0": (-0.3, -0.85)}
    objects = tuple(replace(o, position=where[o.id]) for o in scene.objects)
    return replace(scene, objects=objects, layout=layout)


def settle_cup_on_tray(world, support: str = "tray") -> None:
    """cup_0 put at rest on ``support``_0 (a tray by default; both in ``world``'s scene), after the
    scene itself settled."""
    import numpy as np

    from scenes.world_physics import settle

    settle(world, 0.2)
    on_top = np.eye(4)
    on_top[2, 3] = world.rest_height(support, "cup")
    world.set_object_pose("cup_0", world.object_pose(f"{support}_0") @ on_top)
    settle(world, 0.3)
