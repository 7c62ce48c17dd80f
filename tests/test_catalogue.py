"""The catalogue's support rules: physically sensible pairs, flexible objects carry nothing."""

import pytest

from tamp.catalogue import CATALOGUE, category, category_supports, max_catalogue_height


def test_flexible_objects_support_nothing():
    for name in ("towel", "sponge"):
        assert not CATALOGUE[name].rigid
        assert not any(category_supports(CATALOGUE[name], other) for other in CATALOGUE.values())


def test_expected_pairs():
    c = CATALOGUE
    assert category_supports(c["plate"], c["bowl"])
    assert category_supports(c["bowl"], c["cup"])
    assert category_supports(c["cup"], c["lid"])
    assert not category_supports(c["bowl"], c["plate"])  # bigger on smaller
    assert not category_supports(c["cup"], c["small_bowl"])  # a rim carries only a lid
    assert not category_supports(c["plate"], c["plate"])  # same size never stacks
    assert not category_supports(c["lid"], c["sponge"])


def test_unknown_category_names_the_known_ones():
    with pytest.raises(KeyError, match="known categories: .*bowl"):
        category("teapot")
    assert category("mug") is CATALOGUE["mug"]


def test_catalogue_reaches_the_papers_heights():
    assert max_catalogue_height() >= 8
