"""Frozen dataclass configs with presets, TOML round trip and overrides.

A system's config is a frozen dataclass deriving from :class:`Config`; nested
dataclasses group related settings. Presets are class methods registered with
:func:`preset` (``paper`` gives the paper's values, ``quick`` a minute or two,
``smoke`` seconds for tests).

Loading is strict: an unknown key or a value of the wrong type raises
:class:`~evorob.errors.ConfigError` naming the dotted key (and the file).

Ranges are declared on the fields, checked the same way for every system
whenever a config is built (a preset, ``from_dict``, ``load``, ``--set``)::

    population: int = field(default=64, metadata={"ge": 2})
    sigma: float = field(default=0.05, metadata={"gt": 0, "finite": True})
    p_mutation: float = field(default=0.1, metadata={"ge": 0, "le": 1})

The rules are ``ge``, ``gt``, ``le``, ``lt`` (bounds; NaN never passes one),
``finite`` (no NaN or infinity) and ``choices`` (a tuple of accepted values);
on a list or tuple each item is checked, ``None`` is not. Rules that tie
fields together go in :meth:`Config.validate`.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, ClassVar, Literal, TypeVar, get_args, get_origin

import tomli_w

from evorob.errors import ConfigError
from evorob.io import atomic_write_text

__all__ = ["RULES", "Config", "check_ranges", "describe_rules", "parse_overrides", "preset"]

C = TypeVar("C", bound="Config")


def preset(func: Callable[..., C]) -> classmethod:
    """Mark a classmethod ``name(cls) -> Config`` as a named preset."""
    func.__evorob_preset__ = True  # type: ignore[attr-defined]
    return classmethod(func)


#: The range rules a field's metadata may declare.
RULES = ("ge", "gt", "le", "lt", "finite", "choices")


def describe_rules(rules: Mapping[str, Any]) -> str:
    """What the rules accept, in words: ``">= 1"``, ``"in [0, 1]"``, ``"> 0 and finite"``."""
    parts = []
    low = ("ge", "[") if "ge" in rules else ("gt", "(") if "gt" in rules else None
    high = ("le", "]") if "le" in rules else ("lt", ")") if "lt" in rules else None
    if low and high:
        parts.append(f"in {low[1]}{rules[low[0]]}, {rules[high[0]]}{high[1]}")
    elif low:
        parts.append(f"{'>=' if low[0] == 'ge' else '>'} {rules[low[0]]}")
    elif high:
        parts.append(f"{'<=' if high[0] == 'le' else '<'} {rules[high[0]]}")
    if rules.get("finite") and not (low and high):
        parts.append("finite")
    if "choices" in rules:
        parts.append("one of " + ", ".join(repr(c) for c in rules["choices"]))
    return " and ".join(parts)


def _passes(value: Any, rules: Mapping[str, Any]) -> bool:
    # Written as "not value >= bound" so that NaN, which compares false, fails.
    if isinstance(value, bool) or not isinstance(value, int | float):
        return "choices" not in rules or value in rules["choices"]
    if rules.get("finite") and not math.isfinite(value):
        return False
    checks = {
        "ge": lambda b: value >= b,
        "gt": lambda b: value > b,
        "le": lambda b: value <= b,
        "lt": lambda b: value < b,
    }
    if any(not check(rules[name]) for name, check in checks.items() if name in rules):
        return False
    return "choices" not in rules or value in rules["choices"]


def _check_value(value: Any, rules: Mapping[str, Any], key: str) -> None:
    if value is None:
        return
    if isinstance(value, tuple | list):
        for i, item in enumerate(value):
            _check_value(item, rules, f"{key}[{i}]")
        return
    if not _passes(value, rules):
        raise ConfigError(f"{key}: {value!r} is out of range (accepted: {describe_rules(rules)})")


def _field_rules(f: dataclasses.Field) -> dict[str, Any]:
    return {k: f.metadata[k] for k in RULES if k in f.metadata}


def _check_fields(cls: type, values: Mapping[str, Any], prefix: str) -> None:
    """Check ``values`` (field name -> value) against the rules of ``cls``'s fields."""
    for f in dataclasses.fields(cls):
        rules = _field_rules(f)
        if rules and f.name in values:
            _check_value(values[f.name], rules, f"{prefix}{f.name}")


def check_ranges(obj: Any, prefix: str = "") -> None:
    """Check every declared field range of a dataclass and of those nested in it.

    Raises:
        ConfigError: ``"<dotted.key>: <value> is out of range (accepted: ...)"``.
    """
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        rules = _field_rules(f)
        if rules:
            _check_value(value, rules, f"{prefix}{f.name}")
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            check_ranges(value, f"{prefix}{f.name}.")


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _coerce(value: Any, tp: Any, key: str) -> Any:
    """Check and convert a TOML value to the annotated type ``tp``."""
    origin = get_origin(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(value, arg, key)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(f"{key}: {value!r} is not a {_type_name(tp)}")
    if origin is Literal:
        if value not in get_args(tp):
            choices = ", ".join(repr(a) for a in get_args(tp))
            raise ConfigError(f"{key}: {value!r} is not one of {choices}")
        return value
    if origin in (tuple, list):
        if isinstance(value, str) or not isinstance(value, Iterable):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        args = get_args(tp)
        items = list(value)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(items) != len(args):
                raise ConfigError(f"{key}: expected {len(args)} items, got {len(items)}")
            out = [_coerce(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(items, args))]
        else:
            item_tp = args[0] if args else Any
            out = [_coerce(v, item_tp, f"{key}[{i}]") for i, v in enumerate(items)]
        return tuple(out) if origin is tuple else out
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{key}: expected a table of {tp.__name__} settings, got {value!r}")
        return _from_mapping(tp, value, prefix=f"{key}.")
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{key}: expected true or false, got {value!r}")
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{key}: expected a number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}")
        return value
    if tp is Path:
        if not isinstance(value, str | Path):
            raise ConfigError(f"{key}: expected a path, got {value!r}")
        return Path(value)
    raise ConfigError(f"{key}: unsupported setting type {_type_name(tp)}")


def _from_mapping(cls: type, data: Mapping[str, Any], prefix: str = "") -> Any:
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in data if k not in fields]
    if unknown:
        known = ", ".join(sorted(fields))
        raise ConfigError(f"unknown key {prefix}{unknown[0]} (known keys: {known})")
    kwargs = {k: _coerce(v, hints[k], f"{prefix}{k}") for k, v in data.items()}
    # Ranges before construction, so a nested class's own checks see sane values.
    _check_fields(cls, kwargs, prefix)
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{prefix.rstrip('.') or cls.__name__}: {exc}") from exc


def _to_toml_value(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            f.name: _to_toml_value(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if getattr(value, f.name) is not None
        }
    if isinstance(value, tuple | list):
        return [_to_toml_value(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def _parse_scalar(text: str) -> Any:
    """Read the value of a ``key=value`` override as TOML, else as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """Turn ``["a.b=3", "c=true"]`` into a nested dict ``{"a": {"b": 3}, "c": True}``.

    Raises:
        ConfigError: an item has no ``=`` or an empty key.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"override {item!r}: expected key=value")
        node = out
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"override {item!r}: {part} is set twice")
        node[parts[-1]] = _parse_scalar(value.strip())
    return out


def _merge(base: dict[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


@dataclasses.dataclass(frozen=True)
class Config:
    """Base class of configs: frozen dataclasses with presets and TOML I/O."""

    _presets_cache: ClassVar[dict[type, dict[str, Callable[[], Any]]]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        # A subclass's own __post_init__ (its older checks) runs after the
        # declared ranges, then validate(): every config is checked the same
        # way without each subclass having to call super().
        super().__init_subclass__(**kwargs)
        own = cls.__dict__.get("__post_init__")
        if own is not None and not getattr(own, "__evorob_checked__", False):

            def __post_init__(self, _own=own) -> None:
                check_ranges(self)
                _own(self)
                self.validate()

            __post_init__.__evorob_checked__ = True  # type: ignore[attr-defined]
            cls.__post_init__ = __post_init__  # type: ignore[method-assign]

    def __post_init__(self) -> None:
        check_ranges(self)
        self.validate()

    def validate(self) -> None:
        """Cross-field checks (e.g. elitism below the population); the default has none.

        Called after the declared field ranges pass, whenever a config is built.

        Raises:
            ConfigError: naming the dotted key(s), the value and what is accepted.
        """

    @classmethod
    def presets(cls) -> list[str]:
        """Names of this config's presets, e.g. ``["paper", "quick", "smoke"]``."""
        names = []
        for klass in reversed(cls.__mro__):
            for name, attr in vars(klass).items():
                func = getattr(attr, "__func__", None)
                if getattr(func, "__evorob_preset__", False) and name not in names:
                    names.append(name)
        return names

    @classmethod
    def from_preset(cls: type[C], name: str) -> C:
        """The named preset.

        Raises:
            ConfigError: no preset of that name.
        """
        if name not in cls.presets():
            known = ", ".join(cls.presets()) or "none"
            raise ConfigError(f"unknown preset {name!r} for {cls.__name__} (presets: {known})")
        return getattr(cls, name)()

    @classmethod
    def build(
        cls: type[C],
        preset: str,
        config_file: str | Path | None = None,
        overrides: Iterable[str] | None = None,
    ) -> C:
        """The preset, then a TOML file's keys, then ``key=value`` overrides.

        What every command line does with ``--preset``, ``--config`` and ``--set``.

        Raises:
            ConfigError: unknown preset, bad file, or a bad key/value (named;
                an override's message starts with ``--set:``).
        """
        config = cls.from_preset(preset)
        if config_file is not None:
            config = config.replace(cls.load(config_file).to_dict())
        if overrides:
            try:
                config = config.with_overrides(overrides)
            except ConfigError as exc:
                raise ConfigError(f"--set: {exc}") from exc
        return config

    @classmethod
    def from_dict(cls: type[C], data: Mapping[str, Any]) -> C:
        """Build from a nested mapping; every key is checked."""
        return _from_mapping(cls, data)

    def to_dict(self) -> dict[str, Any]:
        """Nested plain-data form (``None`` values are left out)."""
        return _to_toml_value(self)

    def replace(self: C, overrides: Mapping[str, Any]) -> C:
        """A copy with nested ``overrides`` applied and checked."""
        return type(self).from_dict(_merge(self.to_dict(), overrides))

    def with_overrides(self: C, items: Iterable[str]) -> C:
        """A copy with CLI-style ``key=value`` items applied."""
        return self.replace(parse_overrides(items))

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    def save(self, path: str | Path) -> None:
        """Write the config as TOML, atomically."""
        atomic_write_text(Path(path), self.to_toml())

    @classmethod
    def load(cls: type[C], path: str | Path) -> C:
        """Read a TOML config.

        Raises:
            ConfigError: unreadable file, bad TOML, unknown key or wrong type
                (the message names the file and the key).
        """
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read config ({exc.strerror})") from exc
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{path}: {exc}") from exc
        try:
            return cls.from_dict(data)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}") from exc
