"""The ``llm`` relation oracle: ask an OpenAI-compatible chat-completions endpoint for S and pairs.

The prompt lists the scene's objects with their attributes and asks for one JSON object
(schema in docs/relations.md)::

    {"support":  [{"a": "cup_0", "relation": "above", "b": "saucer_0"}, ...],
     "semantic": [{"a": "lid_0", "relation": "above", "b": "cup_0"}, ...]}

``a above b``: a rests directly on b (b carries a, S[b][a] = 1); ``a below b``: a carries b.
Answers are cached on disk by a hash of (url, model, prompt); the raw answer is then validated
and repaired by ``tamp.relations.conflicts``, every repair becoming a note. Standard library
only (urllib): no client package needed.
"""

from __future__ import annotations

import argparse
import hashlib
import http.client
import json
import os
import re
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tamp.atomic_write import write_json_atomic
from tamp.catalogue import CATALOGUE
from tamp.errors import TampInputError
from tamp.relations.conflicts import LABELS, repair_relations
from tamp.relations.model import Relations
from tamp.scene import Scene

CACHE_FORMAT = "tamp-llm-cache/1"
MAX_BACKOFF_S = 30.0  # the doubling pause between attempts stops growing here
MAX_RETRIES = 10
MAX_TIMEOUT_S = 3600.0
RETRY_STATUSES = frozenset({408, 425, 429, 500, 502, 503, 504})


def default_cache_dir() -> Path:
    """~/.cache/tamp/llm: where answers are kept between runs."""
    return Path.home() / ".cache" / "tamp" / "llm"


@dataclass(frozen=True)
class LLMConfig:
    """Where and how to ask: endpoint base URL, model, key variable, cache, timeout, retries.

    ``url`` is the API base (e.g. ``http://127.0.0.1:8080/v1``); ``/chat/completions`` is
    appended unless it is already there. ``cache_dir=None`` turns the cache off.
    ``backoff_s`` is the first pause between attempts; it doubles after each failure.
    """

    url: str
    model: str
    api_key_env: str = "TAMP_LLM_API_KEY"
    cache_dir: Path | None = field(default_factory=default_cache_dir)
    timeout_s: float = 60.0
    retries: int = 2
    temperature: float = 0.0
    backoff_s: float = 1.0

    def __post_init__(self) -> None:
        if not self.url or not self.url.startswith(("http://", "https://")):
            raise TampInputError(f"LLM url {self.url!r} must start with http:// or https://; pass e.g. --llm-url http://127.0.0.1:8080/v1")
        if not self.model:
            raise TampInputError("LLM model name is empty; pass --llm-model NAME")
        if not 0 < self.timeout_s <= MAX_TIMEOUT_S:
            raise TampInputError(f"LLM timeout must be > 0 and <= {MAX_TIMEOUT_S:g} s, got {self.timeout_s}; pass e.g. --llm-timeout 60")
        if not 0 <= self.retries <= MAX_RETRIES:
            raise TampInputError(f"LLM retries must be 0..{MAX_RETRIES}, got {self.retries}; pass e.g. --llm-retries 2")

    @property
    def endpoint(self) -> str:
        """The chat-completions URL requests go to."""
        base = self.url.rstrip("/")
        return base if base.endswith("/chat/completions") else base + "/chat/completions"

    @staticmethod
    def from_env(environ: Mapping[str, str] | None = None) -> LLMConfig:
        """Configuration from TAMP_LLM_URL, TAMP_LLM_MODEL, TAMP_LLM_KEY_ENV, TAMP_LLM_CACHE,
        TAMP_LLM_TIMEOUT and TAMP_LLM_RETRIES (the first two required)."""
        env = os.environ if environ is None else environ
        return _build(
            url=env.get("TAMP_LLM_URL"),
            model=env.get("TAMP_LLM_MODEL"),
            key_env=env.get("TAMP_LLM_KEY_ENV"),
            cache=env.get("TAMP_LLM_CACHE"),
            timeout=_env_number(env, "TAMP_LLM_TIMEOUT", float),
            retries=_env_number(env, "TAMP_LLM_RETRIES", int),
            missing_hint={"url": "set TAMP_LLM_URL (or pass --llm-url)", "model": "set TAMP_LLM_MODEL (or pass --llm-model)"},
        )

    @staticmethod
    def from_args(args: argparse.Namespace, environ: Mapping[str, str] | None = None) -> LLMConfig:
        """Configuration from the CLI's --llm-* options; TAMP_LLM_URL / TAMP_LLM_MODEL fill gaps."""
        env = os.environ if environ is None else environ
        return _build(
            url=getattr(args, "llm_url", None) or env.get("TAMP_LLM_URL"),
            model=getattr(args, "llm_model", None) or env.get("TAMP_LLM_MODEL"),
            key_env=getattr(args, "llm_key_env", None),
            cache=getattr(args, "llm_cache", None),
            timeout=getattr(args, "llm_timeout", None),
            retries=getattr(args, "llm_retries", None),
            missing_hint={
                "url": "pass --llm-url, e.g. --llm-url http://127.0.0.1:8080/v1 (or set TAMP_LLM_URL)",
                "model": "pass --llm-model NAME (or set TAMP_LLM_MODEL)",
            },
        )


def _env_number(env: Mapping[str, str], name: str, kind: type) -> Any:
    raw = env.get(name)
    if raw is None or raw == "":
        return None
    try:
        return kind(raw)
    except ValueError:
        raise TampInputError(f"environment variable {name}={raw!r} is not a valid {kind.__name__}") from None


def _build(*, url: str | None, model: str | None, key_env: str | None, cache: str | None,
           timeout: float | None, retries: int | None, missing_hint: dict[str, str]) -> LLMConfig:
    if not url:
        raise TampInputError(f"the llm oracle needs an endpoint URL; {missing_hint['url']}")
    if not model:
        raise TampInputError(f"the llm oracle needs a model name; {missing_hint['model']}")
    extra: dict[str, Any] = {}
    if key_env:
        extra["api_key_env"] = key_env
    if cache:
        extra["cache_dir"] = Path(cache).expanduser()
    if timeout is not None:
        extra["timeout_s"] = float(timeout)
    if retries is not None:
        extra["retries"] = int(retries)
    return LLMConfig(url=url, model=model, **extra)


SYSTEM_PROMPT = (
    "You judge physical support and semantic relations between everyday objects for a robot that "
    "stacks tableware to carry several objects per trip. Answer with one JSON object only."
)


def _describe_object(scene: Scene, k: int) -> str:
    o = scene.objects[k]
    x, y = o.position
    cat = CATALOGUE.get(o.category)
    if cat is None:
        return (f"- {o.id}: category {o.category} (not in the catalogue), mass {o.weight:.3f} kg, "
                f"size, rigidity, top surface and load unknown, position [{x:.3f}, {y:.3f}]")
    sx, sy, sz = cat.size
    top = {
        "flat": f"flat top, usable width {cat.top_size:.3f} m",
        "recessed": f"recessed top (inner well {cat.top_size:.3f} m)",
        "rim": f"open rim {cat.top_size:.3f} m (only a matching lid fits)",
        "none": "no usable top surface",
    }[cat.top_surface]
    return (f"- {o.id}: category {cat.name}, size {sx:.3f} x {sy:.3f} x {sz:.3f} m, base {cat.base:.3f} m, "
            f"mass {o.weight:.3f} kg, {'rigid' if cat.rigid else 'flexible'}, {top}, "
            f"load capacity {cat.load_capacity:.1f} kg, position [{x:.3f}, {y:.3f}]")


def build_prompt(scene: Scene) -> list[dict[str, str]]:
    """The chat messages for ``scene``: deterministic, so equal scenes hit the same cache entry."""
    lines = [_describe_object(scene, k) for k in range(scene.m)]
    labels = " and ".join(json.dumps(r) for r in LABELS)
    user = "\n".join([
        f"Objects on the table ({scene.m}):",
        *lines,
        "",
        "1. support: for every ordered pair of these objects where object a can rest directly on top of "
        "object b and stay stable, give {\"a\": a, \"relation\": \"above\", \"b\": b} "
        "(or equivalently {\"a\": b, \"relation\": \"below\", \"b\": a}). A supporter must be rigid, "
        "have a usable top surface, be larger than what it carries, and hold its weight. Support is "
        "one-directional: never list both directions of a pair, and never a cycle.",
        "2. semantic: pairs that belong together when stacked (a lid on its cup or mug, a cup on its "
        "saucer); prefer partners close to each other; same form, the upper object is \"above\".",
        "",
        f"Use only the ids listed above and only the relations {labels}. "
        "Reply with exactly one JSON object and nothing else:",
        '{"support": [{"a": "<id>", "relation": "above", "b": "<id>"}, ...], '
        '"semantic": [{"a": "<id>", "relation": "above", "b": "<id>"}, ...]}',
    ])
    return [{"role": "system", "content": SYSTEM_PROMPT}, {"role": "user", "content": user}]


def cache_key(url: str, model: str, messages: list[dict[str, str]]) -> str:
    """sha256 of (endpoint url, model, prompt messages)."""
    blob = json.dumps({"url": url, "model": model, "messages": messages}, sort_keys=True, ensure_ascii=False)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


_FENCE = re.compile(r"```[A-Za-z0-9_-]*\s*\n?(.*?)```", re.DOTALL)


def extract_answer(text: str) -> dict[str, Any] | None:
    """The first JSON object in ``text`` with a "support" key: bare, in ``` fences or amid prose."""
    candidates = [text.strip(), *(m.group(1).strip() for m in _FENCE.finditer(text))]
    for candidate in candidates:
        try:
            value = json.loads(candidate)
        except json.JSONDecodeError:
            continue
        if isinstance(value, dict) and "support" in value:
            return value
    decoder = json.JSONDecoder()
    for start in (k for k, ch in enumerate(text) if ch == "{"):
        try:
            value, _ = decoder.raw_decode(text, start)
        except json.JSONDecodeError:
            continue
        if isinstance(value, dict) and "support" in value:
            return value
    return None


def _retry_hint(config: LLMConfig) -> str:
    return (f"check that the server is running and that --llm-url is the API base (e.g. http://127.0.0.1:8080/v1), "
            f"or raise --llm-timeout (now {config.timeout_s:g} s) / --llm-retries (now {config.retries})")


def _http_error_message(config: LLMConfig, exc: urllib.error.HTTPError, detail: str) -> str:
    where = f"LLM endpoint {config.endpoint}"
    if exc.code in (401, 403):
        return f"{where} refused the request (HTTP {exc.code}{detail}); put a valid API key in ${config.api_key_env} (or name another variable with --llm-key-env)"
    if exc.code == 404:
        return f"{where} answered HTTP 404{detail}; check --llm-url (the API base, e.g. http://127.0.0.1:8080/v1) and --llm-model {config.model!r}"
    return f"{where} answered HTTP {exc.code}{detail}; {_retry_hint(config)}"


def request_completion(config: LLMConfig, messages: list[dict[str, str]], api_key: str | None) -> str:
    """POST the messages, retrying timeouts, connection errors and 408/429/5xx with backoff."""
    payload = json.dumps({"model": config.model, "messages": messages, "temperature": config.temperature}).encode("utf-8")
    headers = {"Content-Type": "application/json", "Accept": "application/json"}
    if api_key:
        headers["Authorization"] = f"Bearer {api_key}"
    attempts = config.retries + 1
    last = ""
    for attempt in range(attempts):
        if attempt:
            time.sleep(min(config.backoff_s * 2 ** (attempt - 1), MAX_BACKOFF_S))
        retry = f" (attempt {attempt + 1} of {attempts}: {last})" if attempt and last else ""
        print(f"relations: asking {config.model} at {config.endpoint}{retry} ...", file=sys.stderr, flush=True)
        request = urllib.request.Request(config.endpoint, data=payload, headers=headers, method="POST")
        try:
            with urllib.request.urlopen(request, timeout=config.timeout_s) as response:
                body = response.read()
        except urllib.error.HTTPError as exc:
            detail = exc.read(300).decode("utf-8", "replace").strip()
            detail = f": {detail}" if detail else ""
            if exc.code in RETRY_STATUSES and attempt + 1 < attempts:
                continue
            if exc.code in RETRY_STATUSES:
                raise TampInputError(_http_error_message(config, exc, detail) + f" (after {attempts} attempts)") from None
            raise TampInputError(_http_error_message(config, exc, detail)) from None
        except TimeoutError:
            last = f"timed out after {config.timeout_s:g} s"
            continue
        except (OSError, http.client.HTTPException) as exc:
            reason = getattr(exc, "reason", exc)
            last = f"timed out after {config.timeout_s:g} s" if isinstance(reason, TimeoutError) else f"connection failed ({reason})"
            continue
        return _completion_text(config, body)
    raise TampInputError(f"LLM endpoint {config.endpoint}: no answer after {attempts} attempts ({last}); {_retry_hint(config)}")


def _completion_text(config: LLMConfig, body: bytes) -> str:
    try:
        doc = json.loads(body.decode("utf-8"))
        content = doc["choices"][0]["message"]["content"]
    except (UnicodeDecodeError, json.JSONDecodeError, KeyError, IndexError, TypeError):
        preview = body[:200].decode("utf-8", "replace")
        raise TampInputError(
            f"LLM endpoint {config.endpoint} did not return a chat-completions reply "
            f"(expected {{\"choices\": [{{\"message\": {{\"content\": ...}}}}]}}, got {preview!r}); "
            "check that --llm-url points at an OpenAI-compatible API"
        ) from None
    if not isinstance(content, str):
        raise TampInputError(f"LLM endpoint {config.endpoint} returned non-text message content {content!r}; use a chat model")
    return content


def _read_cache(path: Path, config: LLMConfig, messages: list[dict[str, str]]) -> tuple[dict[str, Any] | None, str | None]:
    """(cached parsed answer, note) for ``path``: a missing entry is a plain miss, a bad one a noted miss."""
    if not path.exists():
        return None, None
    try:
        entry = json.loads(path.read_text(encoding="utf-8"))
        if (entry.get("format") == CACHE_FORMAT and entry.get("url") == config.endpoint
                and entry.get("model") == config.model and entry.get("messages") == messages
                and isinstance(entry.get("answer"), str)):
            answer = extract_answer(entry["answer"])
            if answer is not None:
                return answer, None
        problem = "does not match this request"
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, AttributeError) as exc:
        problem = f"is unreadable ({exc})"
    return None, f"llm cache entry {path} {problem}; asked the endpoint again and replaced it"


def ask_llm(config: LLMConfig, messages: list[dict[str, str]], environ: Mapping[str, str] | None = None) -> tuple[dict[str, Any], list[str]]:
    """The parsed JSON answer for ``messages`` (from the cache when there), and any cache notes."""
    env = os.environ if environ is None else environ
    notes: list[str] = []
    path = None
    if config.cache_dir is not None:
        path = Path(config.cache_dir) / f"{cache_key(config.endpoint, config.model, messages)}.json"
        cached, note = _read_cache(path, config, messages)
        if note:
            notes.append(note)
        if cached is not None:
            return cached, notes
    text = request_completion(config, messages, env.get(config.api_key_env) or None)
    answer = extract_answer(text)
    if answer is None:
        preview = text.strip()[:200]
        raise TampInputError(
            f"LLM endpoint {config.endpoint} (model {config.model!r}) answered without a JSON object "
            f"holding a \"support\" list (got {preview!r}); use a model that follows JSON instructions "
            "or --oracle rules"
        )
    if path is not None:
        entry = {"format": CACHE_FORMAT, "url": config.endpoint, "model": config.model, "messages": messages, "answer": text}
        try:
            write_json_atomic(path, entry)
        except OSError as exc:
            if Path(config.cache_dir) != default_cache_dir():  # a cache folder the user named must work
                raise TampInputError(f"--llm-cache {config.cache_dir}: cannot write the answer there ({exc.strerror}); "
                                     "choose a writable folder") from None
            notes.append(f"llm cache {config.cache_dir} is not writable ({exc.strerror}); the answer was not cached "
                         "(pass --llm-cache DIR to keep answers)")
    return answer, notes


def _items(answer: dict[str, Any], name: str, config: LLMConfig) -> tuple[list[Any], list[str]]:
    value = answer.get(name)
    if value is None:
        return [], [f"llm answer has no {name!r} list; treated as empty"]
    if not isinstance(value, list):
        raise TampInputError(
            f"LLM endpoint {config.endpoint} (model {config.model!r}): {name!r} must be a list of "
            f"{{\"a\", \"relation\", \"b\"}} objects, got {type(value).__name__}; use a model that follows "
            "JSON instructions or --oracle rules"
        )
    return value, []


def llm_relations(scene: Scene, config: LLMConfig, environ: Mapping[str, str] | None = None) -> Relations:
    """Relations for ``scene`` from the endpoint in ``config``, validated and repaired (oracle "llm")."""
    messages = build_prompt(scene)
    answer, notes = ask_llm(config, messages, environ)
    support_items, support_notes = _items(answer, "support", config)
    semantic_items, semantic_notes = _items(answer, "semantic", config)
    repaired = repair_relations(support_items, semantic_items, scene.ids, [o.category for o in scene.objects])
    all_notes = [*notes, *support_notes, *semantic_notes, *repaired.notes]
    return Relations.from_arrays(repaired.support, list(repaired.semantic), oracle="llm", notes=all_notes)
