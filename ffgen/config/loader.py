"""The one strict loader: a TOML table -> the dataclass that declares it (:mod:`.schema`).

Unknown keys are refused at every level with the closest valid key suggested; values must
have the declared type (an int is accepted where a float is declared, nothing else is coerced);
every message names the file, the table and the key.
"""

import dataclasses
import difflib
import math
import types
import typing
from pathlib import Path

from ffgen.errors import DesignFileError

__all__ = ["load_table", "where"]

_TYPE_NAMES = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
_PLURALS = {bool: "booleans", int: "integers", float: "numbers", str: "strings"}


def where(path, table: str, key: str | None = None) -> str:
    """``design.toml: [fit] taps`` — the place a message is about.

    Parameters
    ----------
    path : str or Path
        The file.
    table : str
        Dotted name of the table (``""``: the top level).
    key : str, optional
        The key inside the table.
    """
    place = f"[{table}]" if table else ""
    if key is not None:
        place = f"{place} {key}".strip()
    return f"{path}: {place}" if place else str(path)


def load_table(cls, data, path, table: str = ""):
    """An instance of the dataclass ``cls`` from the TOML table ``data``.

    Parameters
    ----------
    cls : type
        A dataclass of :mod:`ffgen.config.schema`: its annotations are the schema.
    data : dict
        The parsed TOML table.
    path : str or Path
        The design file (for messages and for resolving file names).
    table : str
        Dotted name of the table (``""`` for the top level).

    Raises
    ------
    DesignFileError
        An unknown key (the closest valid one suggested), a missing key, a value of the
        wrong type.
    """
    if not isinstance(data, dict):
        raise DesignFileError(f"{where(path, table)} must be a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = unknown[0]
        close = difflib.get_close_matches(key, fields, n=1, cutoff=0.6)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise DesignFileError(
            f"{where(path, table)}: unknown key {key!r} ({hint}known keys: {', '.join(fields)})"
        )
    hints = typing.get_type_hints(cls)
    values = {}
    for name, f in fields.items():
        if name not in data:
            no_default = (
                f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
            )
            if no_default:
                raise DesignFileError(f"{where(path, table)}: missing key {name!r}")
            continue
        value = _convert(hints[name], data[name], path, table, name)
        if f.metadata.get("path") and value is not None:
            value = str(Path(path).parent / value)
        values[name] = value
    return cls(**values)


def _convert(kind, value, path, table, key):
    """``value`` checked against the annotation ``kind`` (recursively)."""
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in args if a is not type(None)]
        tables = [o for o in options if dataclasses.is_dataclass(o)]
        if isinstance(value, dict) and tables:  # a table: its own errors are the clearest
            return _convert(tables[0], value, path, table, key)
        if len(options) == 1:
            return _convert(options[0], value, path, table, key)
        for option in options:
            try:
                return _convert(option, value, path, table, key)
            except DesignFileError:
                pass
        wanted = " or ".join(_describe(o) for o in options)
        raise DesignFileError(f"{where(path, table, key)} must be {wanted}, got {value!r}")
    if origin is typing.Literal:
        if isinstance(value, str) and value in args:
            return value
        raise DesignFileError(
            f"{where(path, table, key)} must be one of "
            f"{', '.join(repr(a) for a in args)}, got {value!r}"
        )
    if origin is list:
        if not isinstance(value, list):
            raise DesignFileError(
                f"{where(path, table, key)} must be {_describe(kind)}, got {value!r}"
            )
        return [_convert(args[0], v, path, table, f"{key}[{i}]") for i, v in enumerate(value)]
    if dataclasses.is_dataclass(kind):
        inner = f"{table}.{key}" if table else key
        return load_table(kind, value, path, inner)
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if ok and not math.isfinite(value):
            raise DesignFileError(f"{where(path, table, key)} must be finite, got {value!r}")
        if ok:
            return float(value)
    elif isinstance(value, kind) and not (isinstance(value, bool) and kind is not bool):
        return value
    raise DesignFileError(f"{where(path, table, key)} must be {_describe(kind)}, got {value!r}")


def _describe(kind) -> str:
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin is list:
        return f"a list of {_PLURALS.get(args[0], 'values')}"
    if dataclasses.is_dataclass(kind):
        return "a table"
    return _TYPE_NAMES.get(kind, getattr(kind, "__name__", str(kind)))
