"""Relation oracles: support matrix S and semantic pairs for a scene.

``get_relations(scene, oracle)`` is the one interface. Oracles: ``rules`` (default, offline),
``file`` (the scene's own matrix) and ``llm`` (an OpenAI-compatible chat endpoint).
"""

from __future__ import annotations

from typing import Any

from tamp.catalogue import CATALOGUE
from tamp.errors import TampInputError
from tamp.relations.model import Relations
from tamp.scene import Scene

ORACLES: tuple[str, ...] = ("rules", "file", "llm")


def file_relations(scene: Scene) -> Relations:
    """The scene's own support matrix (validated at load) and semantic pairs."""
    if scene.support is None:
        raise TampInputError(f"scene {scene.name!r} has no 'support' matrix; use --oracle rules or add one")
    return Relations(support=scene.support, semantic=scene.semantic or (), oracle="file")


def get_relations(scene: Scene, oracle: str = "rules", *, llm: Any = None) -> Relations:
    """Relations for ``scene`` from the named oracle.

    With ``rules``, a scene that carries its own matrix, or uses categories outside the catalogue,
    falls back to the file's matrix (the scene file is the authority on its own objects).
    ``llm`` takes an ``LLMConfig`` (see ``tamp.relations.llm``).
    """
    if oracle == "file":
        return file_relations(scene)
    if oracle == "rules":
        if scene.support is not None:
            return file_relations(scene)
        unknown = sorted({o.category for o in scene.objects if o.category not in CATALOGUE})
        if unknown:
            raise TampInputError(f"categories {unknown} are not in the catalogue; add a 'support' matrix to the scene")
        from tamp.relations.rules import rule_relations

        return rule_relations(scene)
    if oracle == "llm":
        from tamp.relations.llm import LLMConfig, llm_relations

        return llm_relations(scene, llm if llm is not None else LLMConfig.from_env())
    raise TampInputError(f"unknown relation oracle {oracle!r}; use one of {', '.join(ORACLES)}")


__all__ = ["ORACLES", "Relations", "get_relations", "file_relations"]
