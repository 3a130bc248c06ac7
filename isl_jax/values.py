"""Settings values as text: the parsers of the CLI's and config files' values (an integer also written 4e6,
comma lists, ``KEY=VALUE`` env options, true/false), the field kinds that pick them, the CLI's sections
(``SECTIONS``), a config file's mapping, and the one error every bad value raises."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path


class SettingsError(ValueError):
    """A setting (flag, config-file entry or run folder) a job cannot run with: the CLI prints
    its message as one line and exits 2."""


def positive(name, value):
    if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
        raise SettingsError(f"{name} must be a positive integer, got {value!r}")


def parse_int(text) -> int:
    """An integer, also written as 4e6 or 4_000_000."""
    if isinstance(text, bool):
        raise SettingsError(f"expected an integer, got {text!r}")
    if isinstance(text, int):
        return text
    try:
        value = float(str(text).replace("_", ""))
    except ValueError:
        raise SettingsError(f"expected an integer, got {text!r}") from None
    if not math.isfinite(value) or value != int(value):
        raise SettingsError(f"expected an integer, got {text!r}")
    return int(value)


def parse_ints(text) -> tuple:
    if isinstance(text, (list, tuple)):
        return tuple(parse_int(t) for t in text)
    parts = [p for p in str(text).replace(" ", "").split(",") if p]
    if not parts:
        raise SettingsError(f"expected comma-separated integers, got {text!r}")
    return tuple(parse_int(p) for p in parts)


def _ints_or_none(text, none_words: tuple) -> tuple:
    """Comma-separated integers, or () for one of ``none_words`` or an empty list."""
    if isinstance(text, str) and text.strip().lower() in none_words:
        return ()
    if isinstance(text, (list, tuple)) and not text:
        return ()
    return parse_ints(text)


def parse_hidden(text) -> tuple:
    """Hidden layer widths: comma-separated integers, or linear / none (no hidden layer)."""
    return _ints_or_none(text, ("linear", "none", ""))


def parse_periods(text) -> tuple:
    """Clock periods: comma-separated integers (steps; ``Settings`` checks they are >= 2), or none."""
    return _ints_or_none(text, ("none", ""))


def parse_split(text) -> tuple:
    """Three counts (5,3,2) or three fractions (0.5,0.3,0.2)."""
    parts = list(text) if isinstance(text, (list, tuple)) else [p for p in str(text).replace(" ", "").split(",") if p]
    if not all(isinstance(p, (int, float, str)) and not isinstance(p, bool) for p in parts):
        raise SettingsError(f"expected comma-separated counts or fractions, got {text!r}")
    if any("." in str(p) or "e" in str(p).lower() for p in parts):
        return tuple(parse_float(p) for p in parts)
    return parse_ints(parts)


def _option_value(text: str):
    word = text.strip()
    if "," in word:
        return tuple(parse_float(p) for p in word.split(",") if p.strip())
    if word.lower() in ("true", "false"):
        return word.lower() == "true"
    try:
        return int(word)
    except ValueError:
        pass
    try:
        return parse_float(word)
    except SettingsError:
        return word


def parse_options(value) -> tuple:
    """Env options as sorted ``((key, value), ...)``: from ``KEY=VALUE;KEY=VALUE`` text or a mapping
    (a config file's or ``config.json``'s). Values: int, float, a tuple of floats (comma list),
    bool (true/false) or a word."""
    if isinstance(value, dict):
        items = [(str(k), tuple(v) if isinstance(v, list) else v) for k, v in value.items()]
    elif isinstance(value, (list, tuple)) and all(isinstance(i, (list, tuple)) and len(i) == 2 for i in value):
        items = [(str(k), tuple(v) if isinstance(v, list) else v) for k, v in value]
    elif isinstance(value, str):
        items = []
        for part in (p.strip() for p in value.split(";")):
            if not part:
                continue
            key, eq, text = part.partition("=")
            if not eq or not key.strip() or not text.strip():
                raise SettingsError(f"expected KEY=VALUE;KEY=VALUE, got {value!r}")
            items.append((key.strip(), _option_value(text)))
    else:
        raise SettingsError(f"expected KEY=VALUE;KEY=VALUE, got {value!r}")
    keys = [k for k, _ in items]
    if len(set(keys)) != len(keys):
        raise SettingsError(f"an option given twice in {value!r}")
    if not all(k.isidentifier() for k in keys):
        raise SettingsError(f"option names must be identifiers, got {', '.join(keys)}")
    return tuple(sorted(items))


def format_options(options: tuple) -> str:
    """``parse_options``'s inverse: ``KEY=VALUE;KEY=VALUE``."""
    def text(v):
        return ",".join(map(str, v)) if isinstance(v, tuple) else str(v).lower() if isinstance(v, bool) else str(v)

    return ";".join(f"{k}={text(v)}" for k, v in options)


def parse_bool(text) -> bool:
    """true/false, also written as on/off, yes/no or 1/0."""
    if isinstance(text, bool):
        return text
    word = str(text).strip().lower()
    if word in ("true", "on", "yes", "1"):
        return True
    if word in ("false", "off", "no", "0"):
        return False
    raise SettingsError(f"expected true or false, got {text!r}")


def parse_float(text) -> float:
    if isinstance(text, bool):
        raise SettingsError(f"expected a number, got {text!r}")
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise SettingsError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise SettingsError(f"expected a finite number, got {text!r}")
    return value


def kind(f: dataclasses.Field) -> str:
    """The parser kind of a settings field: int, ints, hidden, float, str, bool, flag, split or options."""
    if f.metadata.get("flag"):
        return "flag"
    if f.metadata.get("kind"):
        return f.metadata["kind"]
    if isinstance(f.default, tuple):
        return "ints"
    if isinstance(f.default, float):
        return "float"
    if isinstance(f.default, str):
        return "str"
    return "int"


PARSERS = {"bool": parse_bool, "ints": parse_ints, "hidden": parse_hidden, "split": parse_split,
           "periods": parse_periods, "options": parse_options, "float": parse_float}


def coerce(f: dataclasses.Field, value):
    """Convert a config-file or CLI value to the field's type, or raise SettingsError."""
    k = kind(f)
    try:
        if value is None and f.default is None:
            return None
        if k == "flag":  # True from the option itself, or true/false as text (a section's KEY=VALUE)
            return parse_bool(value)
        if k in PARSERS:
            return PARSERS[k](value)
        if k == "str":
            if not isinstance(value, str):
                raise SettingsError(f"expected a string, got {value!r}")
            return value
        return parse_int(value)
    except (TypeError, ValueError) as err:
        raise SettingsError(f"{f.name}: {err}") from None


def load_file(path: str) -> dict:
    """Settings overrides from a JSON or YAML file."""
    p = Path(path)
    if not p.is_file():
        raise SettingsError(f"config file not found: {path}")
    try:
        text = p.read_text()
    except OSError as err:
        raise SettingsError(f"cannot read config file {path}: {err.strerror or err}") from None
    try:
        if p.suffix in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
        else:
            data = json.loads(text)
    except Exception as err:  # noqa: BLE001 - any parse failure is a bad file
        raise SettingsError(f"cannot parse config file {path}: {str(err).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise SettingsError(f"config file {path} must hold a mapping of settings")
    return data
