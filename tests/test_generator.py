"""The scene generator hits the requested maximum stack height exactly and reproduces from seeds."""

import pytest

from tamp.dag import longest_chain
from tamp.generator import (
    DEFAULT_CHAIN_FRACTION,
    dataset,
    dataset_seed,
    generate_scene,
)
from tamp.relations.rules import support_matrix
from tamp.scene import scene_from_dict, scene_to_dict


@pytest.mark.parametrize("fraction", [0.0, DEFAULT_CHAIN_FRACTION, 1.0])
@pytest.mark.parametrize("height", range(1, 9))
@pytest.mark.parametrize("n", [9, 30, 50])
def test_generator_hits_requested_height_exactly(n, height, fraction):
    for seed in range(5):
        scene = generate_scene(n, height, seed, chain_fraction=fraction)
        assert scene.m == n
        assert longest_chain(support_matrix(scene)) == height


def test_uniform_mix_is_the_generator_before_calibration():
    # chain_fraction = 0 keeps the earlier generator's draws, so its benchmark tables still reproduce
    scene = generate_scene(12, 4, 5, chain_fraction=0.0)
    assert [o.category for o in scene.objects] == [
        "pot", "box", "salad_plate", "shallow_bowl", "tray", "lid", "plate", "shallow_bowl", "pot", "lid", "towel", "box",
    ]


@pytest.mark.parametrize("height", [3, 6, 8])
def test_full_chain_fraction_draws_only_the_chain_categories(height):
    for seed in range(5):
        scene = generate_scene(30, height, seed, chain_fraction=1.0)
        cats = {o.category for o in scene.objects}
        assert len(cats) == height  # the H chain categories and nothing else
        assert longest_chain(support_matrix(scene)) == height


def test_chain_fraction_makes_scenes_more_stackable():
    def support_pairs(fraction):
        return sum(int(support_matrix(generate_scene(30, 6, s, chain_fraction=fraction)).sum()) for s in range(20))

    assert support_pairs(0.0) < support_pairs(DEFAULT_CHAIN_FRACTION) < support_pairs(1.0)


def test_same_seed_same_scene_and_file_round_trip():
    a = generate_scene(30, 6, 11)
    b = generate_scene(30, 6, 11)
    assert a == b
    assert generate_scene(30, 6, 12) != a
    assert scene_from_dict(scene_to_dict(a)) == a


def test_dataset_is_reproducible_and_splits_are_disjoint():
    first = list(dataset("test", 30, 7, 3))
    assert first == list(dataset("test", 30, 7, 3))
    assert list(dataset("test", 30, 7, 2, start=1)) == first[1:]
    train = {dataset_seed("train", 30, 7, i) for i in range(10_000)}
    test = {dataset_seed("test", 30, 7, i) for i in range(1_000)}
    assert not train & test
    assert len(train) == 10_000


def test_generator_rejects_impossible_requests():
    with pytest.raises(ValueError, match="max height"):
        generate_scene(30, 99, 0)
    with pytest.raises(ValueError, match="at least"):
        generate_scene(3, 6, 0)
    with pytest.raises(ValueError, match="chain fraction"):
        generate_scene(30, 6, 0, chain_fraction=1.5)
