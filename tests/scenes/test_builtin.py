"""The built-in scenes (scenes/builtin) are the sim layouts of the seeds docs/execution.md names."""

from pathlib import Path

import pytest

from scenes.layout_sim import generate_sim_scene
from tamp.scene import load_scene


@pytest.mark.parametrize(("name", "n", "height", "seed"), [("demo_6", 6, 3, 5), ("demo_9", 9, 4, 1)])
def test_builtin_scenes_are_what_docs_execution_md_says(name, n, height, seed):
    path = Path(__file__).resolve().parents[2] / "scenes" / "builtin" / f"{name}.json"
    shipped = load_scene(path)
    # the built-in scenes predate random yaws: they are the yaw-0 layout of their seed
    assert generate_sim_scene(n, height, seed, chain_fraction=0.0, name=shipped.name, yaw="zero") == shipped
