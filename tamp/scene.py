"""The ``tamp-scene/1`` file format: the Scene dataclass, validation and JSON (de)serialisation.

A scene lists objects on a table (id, category, 2-D position, weight), the time-model parameters
and, optionally, its own support matrix and semantic pairs. Validation errors name the field and
the object so the user can fix the file.
"""

from __future__ import annotations

import difflib
import json
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from tamp.atomic_write import write_json_atomic
from tamp.catalogue import CATALOGUE
from tamp.checks import finite_number
from tamp.dag import find_cycle
from tamp.errors import TampInputError

SCENE_FORMAT = "tamp-scene/1"
DEFAULT_W_MAX = 3.0  # kg: the Franka Panda's rated payload
ID_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.:-]{0,63}")
"""Object ids and categories: 1-64 letters, digits, '_', '.', ':' or '-' (first not '.', ':' or '-'),
so every message that names one stays on one line and is safe to print."""
TOP_KEYS = ("format", "name", "params", "objects", "support", "semantic", "layout")
OBJECT_KEYS = ("id", "category", "position", "weight", "yaw")
PARAM_KEYS = ("L1", "v1", "v2", "C1", "W_max")


@dataclass(frozen=True)
class SceneParams:
    """Time-model parameters (paper Sec. III-A defaults) and the group weight cap."""

    L1: float = 7.0
    v1: float = 1.0
    v2: float = 1.0
    C1: float = 1.0
    W_max: float = DEFAULT_W_MAX


@dataclass(frozen=True)
class SceneObject:
    id: str
    category: str
    position: tuple[float, float]
    weight: float
    yaw: float = 0.0


@dataclass(frozen=True)
class Scene:
    """A validated scene. ``support`` and ``semantic`` are None unless the file gives them."""

    name: str
    params: SceneParams
    objects: tuple[SceneObject, ...]
    support: tuple[tuple[int, ...], ...] | None = None
    semantic: tuple[tuple[str, str], ...] | None = None
    layout: dict[str, Any] = field(default_factory=dict)

    @property
    def m(self) -> int:
        return len(self.objects)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(o.id for o in self.objects)

    def index_of(self) -> dict[str, int]:
        return {o.id: k for k, o in enumerate(self.objects)}

    def positions(self) -> np.ndarray:
        return np.array([o.position for o in self.objects], dtype=float).reshape(self.m, 2)

    def weights(self) -> np.ndarray:
        return np.array([o.weight for o in self.objects], dtype=float)

    def with_name(self, name: str) -> Scene:
        return replace(self, name=name)


def _err(where: str, what: str, fix: str) -> TampInputError:
    return TampInputError(f"{where}: {what}; {fix}")


def _reject_unknown(raw: dict[str, Any], known: tuple[str, ...], where: str) -> None:
    """A misspelled key is an error naming it and the closest known key (it would silently fall back)."""
    for key in raw:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            shown = key if _printable(key) else ascii(key)
            raise _err(f"{where}.{shown}" if where else shown, "unknown key" if where else "unknown top-level key",
                       f"{hint}known keys: {', '.join(known)}")


def _printable(text: str) -> bool:
    return text.isprintable() and len(text) <= 200


def _name(value: Any, where: str, what: str) -> str:
    """An id or category: a string in the documented character set (:data:`ID_PATTERN`)."""
    if not isinstance(value, str) or not value:
        got = "missing" if value is None else f"not a non-empty string ({ascii(value)[:80]})"
        raise _err(where, got, f"give every object a {what}")
    if not ID_PATTERN.fullmatch(value):
        raise _err(where, f"{ascii(value)[:80]} has characters outside the id set or is over 64 long",
                   "use 1-64 letters, digits, '_', '.', ':' or '-' (docs/scenes.md)")
    return value


def _parse_params(raw: Any) -> SceneParams:
    if raw is None:
        return SceneParams()
    if not isinstance(raw, dict):
        raise _err("params", "expected an object", 'write e.g. {"L1": 7.0, "W_max": 3.0}')
    _reject_unknown(raw, PARAM_KEYS, "params")
    values = {k: finite_number(v, f"params.{k}", positive=(k != "C1"), nonnegative=(k == "C1")) for k, v in raw.items()}
    return SceneParams(**values)


def _parse_object(raw: Any, k: int, has_support: bool, w_max: float) -> SceneObject:
    where = f"objects[{k}]"
    if not isinstance(raw, dict):
        raise _err(where, "expected an object with id, category, position, weight", "fix the entry")
    oid = _name(raw.get("id"), f"{where}.id", "unique id")
    where = f"objects[{k}] ({oid})"
    _reject_unknown(raw, OBJECT_KEYS, where)
    cat = _name(raw.get("category"), f"{where}.category", "category")
    if cat not in CATALOGUE and not has_support:
        raise _err(
            f"{where}.category",
            f"unknown category {cat!r} and the scene has no support matrix",
            f"use a catalogue category ({', '.join(sorted(CATALOGUE))}) or add a 'support' matrix",
        )
    pos = raw.get("position")
    if pos is None:
        raise _err(f"{where}.position", "missing", "give [x, y] in table units")
    if not isinstance(pos, (list, tuple)) or len(pos) != 2:
        raise _err(f"{where}.position", f"expected [x, y], got {pos!r}", "give two numbers")
    position = (finite_number(pos[0], f"{where}.position[0]"), finite_number(pos[1], f"{where}.position[1]"))
    if "weight" in raw:
        weight = finite_number(raw["weight"], f"{where}.weight", positive=True)
    elif cat in CATALOGUE:
        weight = CATALOGUE[cat].mass
    else:
        raise _err(f"{where}.weight", "missing for a category outside the catalogue", "give its weight in kg")
    if weight > w_max:
        raise _err(
            f"{where}.weight",
            f"{weight} kg is heavier than params.W_max = {w_max} kg, so no stack can carry it",
            "raise W_max or remove the object",
        )
    yaw = finite_number(raw.get("yaw", 0.0), f"{where}.yaw")
    return SceneObject(id=oid, category=cat, position=position, weight=weight, yaw=yaw)


def _parse_support(raw: Any, ids: tuple[str, ...]) -> tuple[tuple[int, ...], ...]:
    m = len(ids)
    if not isinstance(raw, list) or len(raw) != m:
        size = len(raw) if isinstance(raw, list) else type(raw).__name__
        raise _err("support", f"expected {m} rows (one per object), got {size}", "give an m x m 0/1 matrix in object order")
    rows = []
    for i, row in enumerate(raw):
        if not isinstance(row, list) or len(row) != m:
            got = len(row) if isinstance(row, list) else type(row).__name__
            raise _err(f"support[{i}] ({ids[i]})", f"expected {m} entries, got {got}", "the matrix must be square")
        for j, v in enumerate(row):
            if isinstance(v, bool) or v not in (0, 1):
                raise _err(f"support[{i}][{j}] ({ids[i]} -> {ids[j]})", f"expected 0 or 1, got {v!r}", "use 0/1 entries")
        if row[i] == 1:
            raise _err(f"support[{i}][{i}] ({ids[i]})", "an object cannot support itself (S_ii = 1)", "set the diagonal to 0")
        rows.append(tuple(int(v) for v in row))
    cycle = find_cycle(np.array(rows, dtype=np.int64).reshape(m, m))
    if cycle:
        names = " -> ".join(ids[i] for i in [*cycle, cycle[0]])
        raise _err("support", f"support cycle {names}", "supports must be one-directional and acyclic")
    return tuple(rows)


def _parse_semantic(raw: Any, ids: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    if not isinstance(raw, list):
        raise _err("semantic", "expected a list of [below_id, above_id] pairs", "fix the field")
    known = set(ids)
    pairs = []
    for k, pair in enumerate(raw):
        if not isinstance(pair, (list, tuple)) or len(pair) != 2 or not all(isinstance(x, str) for x in pair):
            raise _err(f"semantic[{k}]", f"expected [id, id], got {pair!r}", "give two object ids")
        for x in pair:
            if x not in known:
                raise _err(f"semantic[{k}]", f"unknown object id {x!r}", "use ids from 'objects'")
        if pair[0] == pair[1]:
            raise _err(f"semantic[{k}]", f"pairs {pair[0]!r} with itself", "pair two different objects")
        pairs.append((pair[0], pair[1]))
    return tuple(pairs)


def scene_from_dict(data: Any, *, source: str = "scene") -> Scene:
    """Validate a parsed JSON document and build a Scene (raises TampInputError)."""
    try:
        return _scene_from_dict(data)
    except TampInputError as exc:
        raise TampInputError(f"{source}: {exc}") from None


def _scene_from_dict(data: Any) -> Scene:
    if not isinstance(data, dict):
        raise _err("document", "expected a JSON object", f'start with {{"format": "{SCENE_FORMAT}", ...}}')
    fmt = data.get("format")
    if fmt != SCENE_FORMAT:
        shown = fmt if isinstance(fmt, str) and _printable(fmt) else ascii(fmt)[:80]
        raise _err("format", f"expected {SCENE_FORMAT!r}, got {shown!r}", f'add "format": "{SCENE_FORMAT}"')
    _reject_unknown(data, TOP_KEYS, "")
    params = _parse_params(data.get("params"))
    raw_objects = data.get("objects")
    if raw_objects is None:
        raise _err("objects", "missing", "list at least one object")
    if not isinstance(raw_objects, list):
        raise _err("objects", f"expected a list of objects, got a {type(raw_objects).__name__}",
                   'write "objects": [{"id": ..., "category": ..., "position": [x, y]}, ...]')
    if not raw_objects:
        raise _err("objects", "empty", "list at least one object")
    has_support = data.get("support") is not None
    objects = tuple(_parse_object(o, k, has_support, params.W_max) for k, o in enumerate(raw_objects))
    seen: dict[str, int] = {}
    for k, o in enumerate(objects):
        if o.id in seen:
            raise _err(f"objects[{k}].id", f"duplicate id {o.id!r} (also objects[{seen[o.id]}])", "make ids unique")
        seen[o.id] = k
    ids = tuple(o.id for o in objects)
    support = _parse_support(data["support"], ids) if has_support else None
    semantic = _parse_semantic(data["semantic"], ids) if data.get("semantic") is not None else None
    layout = data.get("layout") or {}
    if not isinstance(layout, dict):
        raise _err("layout", "expected an object", "remove it or give a JSON object")
    name = data.get("name", "scene")
    if not isinstance(name, str) or not _printable(name):
        raise _err("name", f"expected a printable one-line string, got {ascii(name)[:80]}", "give the scene a text name")
    return Scene(name=name, params=params, objects=objects, support=support, semantic=semantic, layout=dict(layout))


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The JSON document for ``scene`` (inverse of :func:`scene_from_dict`)."""
    p = scene.params
    doc: dict[str, Any] = {
        "format": SCENE_FORMAT,
        "name": scene.name,
        "params": {"L1": p.L1, "v1": p.v1, "v2": p.v2, "C1": p.C1, "W_max": p.W_max},
        "objects": [
            {"id": o.id, "category": o.category, "position": [o.position[0], o.position[1]], "weight": o.weight}
            | ({"yaw": o.yaw} if o.yaw else {})
            for o in scene.objects
        ],
    }
    if scene.support is not None:
        doc["support"] = [list(row) for row in scene.support]
    if scene.semantic is not None:
        doc["semantic"] = [list(pair) for pair in scene.semantic]
    if scene.layout:
        doc["layout"] = scene.layout
    return doc


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; errors name the file, field and object."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TampInputError(f"{p}: no such scene file; check the path") from None
    except OSError as exc:
        raise TampInputError(f"{p}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise TampInputError(f"{p}: not UTF-8 text (byte {exc.start}); a scene file is tamp-scene/1 JSON") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TampInputError(f"{p}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    return scene_from_dict(data, source=str(p))


def save_scene(scene: Scene, path: str | Path) -> Path:
    """Write ``scene`` atomically as ``tamp-scene/1`` JSON."""
    return write_json_atomic(path, scene_to_dict(scene))
