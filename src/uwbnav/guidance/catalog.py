"""The message catalog: every phrase uwbnav speaks, in every configured language.

The data lives in ``messages.toml`` next to this module (format documented at its top and in
docs/guidance.md). Loading validates it completely, so a broken or incomplete translation is a
start-up error naming the file and key, never a silent English fallback or a KeyError mid-trip.
"""

from __future__ import annotations

import itertools
import math
import string
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from uwbnav.errors import ConfigError

PACKAGED = "messages.toml"


class CatalogError(ConfigError):
    """The message catalog is missing, malformed or incomplete (names the file and key)."""


@dataclass(frozen=True, slots=True)
class Language:
    """One catalog language: its code, display name, espeak-ng voice and number style."""

    code: str
    name: str
    voice: str
    decimal_separator: str


def _fields_of(template: str, where: str) -> frozenset[str]:
    try:
        parsed = list(string.Formatter().parse(template))
    except ValueError as e:
        raise CatalogError(f"{where}: bad braces in {template!r}: {e}") from None
    names = set()
    for _, name, spec, conv in parsed:
        if name is None:
            continue
        if not name.isidentifier() or spec or conv:
            raise CatalogError(f"{where}: field {{{name}}} must be a plain name like {{distance}}")
        names.add(name)
    return frozenset(names)


class Catalog:
    """Validated message texts, keyed by message id and language code."""

    def __init__(
        self, languages: Mapping[str, Language], texts: Mapping[str, Mapping[str, str]], source: str
    ):
        self._languages = dict(languages)
        self._texts = {k: dict(v) for k, v in texts.items()}
        self._fields = {
            k: _fields_of(next(iter(v.values())), f"{source}: [messages.{k}]") for k, v in texts.items()
        }
        self.source = source

    # -- loading -------------------------------------------------------------------------------
    @classmethod
    def load(cls, path: Path | None = None) -> Catalog:
        """Load and validate a catalog file; ``None`` loads the one packaged with uwbnav."""
        if path is None:
            res = resources.files("uwbnav.guidance").joinpath(PACKAGED)
            name = f"uwbnav/guidance/{PACKAGED}"
            try:
                raw = res.read_bytes()
            except OSError as e:
                raise CatalogError(f"{name}: cannot read the packaged catalog: {e}") from None
        else:
            name = str(path)
            try:
                raw = Path(path).read_bytes()
            except OSError as e:
                raise CatalogError(f"{name}: cannot read message catalog: {e.strerror or e}") from None
        return cls.from_toml(raw, name)

    @classmethod
    def from_toml(cls, raw: bytes | str, source: str = "<catalog>") -> Catalog:
        """Parse and validate catalog TOML text; ``source`` names it in error messages."""
        try:
            text = raw.decode("utf-8") if isinstance(raw, bytes) else raw
            data = tomllib.loads(text)
        except UnicodeDecodeError as e:
            raise CatalogError(f"{source}: not UTF-8 text: {e}") from None
        except tomllib.TOMLDecodeError as e:
            raise CatalogError(f"{source}: {e}") from None
        return cls.from_dict(data, source)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<catalog>") -> Catalog:
        """Validate an already parsed catalog (``languages`` and ``messages`` tables)."""
        for top in data:
            if top not in ("languages", "messages"):
                raise CatalogError(
                    f"{source}: unknown top-level table [{top}] (expected languages, messages)"
                )
        langs_raw = data.get("languages")
        if not isinstance(langs_raw, dict) or not langs_raw:
            raise CatalogError(f"{source}: needs a [languages.<code>] table for each language")
        languages: dict[str, Language] = {}
        for code, spec in langs_raw.items():
            where = f"{source}: [languages.{code}]"
            if not isinstance(spec, dict):
                raise CatalogError(f"{where} must be a table")
            sep = spec.get("decimal_separator", ".")
            voice = spec.get("voice", code)
            name = spec.get("name", code)
            for key, v in (("decimal_separator", sep), ("voice", voice), ("name", name)):
                if not isinstance(v, str) or not v:
                    raise CatalogError(f"{where}: key {key!r} must be a non-empty string, got {v!r}")
            languages[code] = Language(code=code, name=name, voice=voice, decimal_separator=sep)
        msgs = data.get("messages")
        if not isinstance(msgs, dict) or not msgs:
            raise CatalogError(f"{source}: needs [messages.<key>] tables")
        texts: dict[str, dict[str, str]] = {}
        for key, per_lang in msgs.items():
            where = f"{source}: [messages.{key}]"
            if not isinstance(per_lang, dict):
                raise CatalogError(f"{where} must be a table of language = text")
            missing = [c for c in languages if c not in per_lang]
            if missing:
                raise CatalogError(f"{where}: missing language {', '.join(missing)}")
            extra = [c for c in per_lang if c not in languages]
            if extra:
                raise CatalogError(f"{where}: language {', '.join(extra)} is not declared in [languages]")
            fields_seen: dict[str, frozenset[str]] = {}
            for code, txt in per_lang.items():
                if not isinstance(txt, str) or not txt.strip():
                    raise CatalogError(f"{where}: {code} must be a non-empty string, got {txt!r}")
                fields_seen[code] = _fields_of(txt, f"{where} {code}")
            if len(set(fields_seen.values())) > 1:
                desc = "; ".join(f"{c}: {sorted(f)}" for c, f in fields_seen.items())
                raise CatalogError(f"{where}: languages use different fields ({desc})")
            texts[key] = {c: per_lang[c] for c in languages}
        return cls(languages, texts, source)

    # -- queries -------------------------------------------------------------------------------
    @property
    def languages(self) -> tuple[str, ...]:
        """Language codes, in file order."""
        return tuple(self._languages)

    def language(self, lang: str) -> Language:
        """The language record (voice, decimal separator) for ``lang``."""
        self._check_lang(lang)
        return self._languages[lang]

    def keys(self) -> tuple[str, ...]:
        """Every message id."""
        return tuple(self._texts)

    def fields(self, key: str) -> frozenset[str]:
        """The field names message ``key`` needs."""
        self._check_key(key)
        return self._fields[key]

    def require(self, keys: Iterable[str], lang: str) -> None:
        """Raise :class:`CatalogError` unless every key exists (checked once at start-up)."""
        self._check_lang(lang)
        missing = [k for k in keys if k not in self._texts]
        if missing:
            raise CatalogError(f"{self.source}: missing message {', '.join(sorted(missing))}")

    def text(self, key: str, lang: str, **fields: Any) -> str:
        """Message ``key`` in ``lang`` with its fields filled; numbers use the language's style."""
        self._check_lang(lang)
        self._check_key(key)
        need = self._fields[key]
        if set(fields) != need:
            raise CatalogError(
                f"{self.source}: [messages.{key}] needs fields {sorted(need)}, got {sorted(fields)}"
            )
        sep = self._languages[lang].decimal_separator
        return self._texts[key][lang].format(**{k: _render(v, sep) for k, v in fields.items()})

    def fixed_phrases(self, lang: str) -> dict[str, str]:
        """Every message without fields, ``{key: text}``: the phrases worth pre-rendering to WAV."""
        self._check_lang(lang)
        return {k: v[lang] for k, v in self._texts.items() if not self._fields[k]}

    def renderings(self, lang: str, **values: Iterable[Any]) -> list[tuple[str, str]]:
        """Every ``(key, text)`` the catalog can produce with the given field values.

        E.g. ``renderings("vi", destination=["Bếp", "Cửa"], distance=[6.0, 3.0], clock=range(1, 13))``
        lists all phrases for pre-rendering; messages needing a field not given are left out.
        """
        self._check_lang(lang)
        vals = {k: list(v) for k, v in values.items()}
        out: list[tuple[str, str]] = []
        for key in self._texts:
            need = sorted(self._fields[key])
            if any(n not in vals for n in need):
                continue
            for combo in itertools.product(*(vals[n] for n in need)):
                out.append((key, self.text(key, lang, **dict(zip(need, combo, strict=True)))))
        return out

    def _check_lang(self, lang: str) -> None:
        if lang not in self._languages:
            raise CatalogError(
                f"{self.source}: no language {lang!r} (available: {', '.join(self._languages)})"
            )

    def _check_key(self, key: str) -> None:
        if key not in self._texts:
            raise CatalogError(f"{self.source}: no message {key!r}")


def format_number(value: float, decimal_separator: str = ".") -> str:
    """A distance the way it is spoken: whole numbers bare, else one decimal ("1.5" / "1,5")."""
    if not math.isfinite(value):
        raise ValueError(f"cannot speak the number {value!r}")
    r = round(value, 1)
    if r == int(r):
        return str(int(r))
    return f"{r:.1f}".replace(".", decimal_separator)


def _render(v: Any, sep: str) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        return format_number(v, sep)
    return str(v)
