"""Small simulator scenes for the executor tests (one 3-high stack on a tray, one single object)."""

from scenes.layout_sim import scene_from_categories

STACK_SCENE = ("tray", "saucer", "cup", "towel")  # a sponge no longer lies on a saucer (hand_reach.sits_flat)


def sim_scene(categories, seed=0, name="exec_test"):
    """A sim-layout scene with one object per listed category (ids '<category>_<k>')."""
    return scene_from_categories(categories, seed, name)
