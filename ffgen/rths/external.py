"""A controller made elsewhere: b, a (ascending powers of z^-1) at 4096 Hz in a TOML file.

File layout::

    name = "my_fir"     # optional: a C identifier (default: the file's stem)
    fs = 4096.0         # optional; anything but 4096 is refused
    b = [1.2, -0.3]     # numerator, ascending powers of z^-1
    a = [1.0]           # optional (default [1.0]); a[0] must be 1

It maps the desired displacement (m) to the command (V), as an ffgen feedforward does, and
runs as the code ffgen emits for these taps.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.errors import RTHSError
from ffgen.files.limits import MiB, read_bytes_limited
from ffgen.rths.model import FS

__all__ = ["read_external", "is_external_file", "MAX_TAPS"]

MAX_TAPS = 4096
_KEYS = {"name", "fs", "b", "a"}


def _load(path: Path) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    raw = read_bytes_limited(path, 4 * MiB, "controller file", RTHSError)
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise RTHSError(f"{path}: not valid TOML ({exc})") from None


def is_external_file(path) -> bool:
    """Whether a TOML file is an external controller (top-level ``b``), not a design file."""
    return "b" in _load(Path(path))


def _taps(data: dict, key: str, path: Path) -> tuple:
    values = data[key]
    if not isinstance(values, list) or not values or len(values) > MAX_TAPS:
        raise RTHSError(f"{path}: {key} must be a list of 1..{MAX_TAPS} numbers")
    out = []
    for value in values:
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise RTHSError(f"{path}: {key} must hold finite numbers, got {value!r}")
        out.append(float(value))
    return tuple(out)


def read_external(path) -> DiscreteFeedforward:
    """The controller of an external TOML file, as a DiscreteFeedforward (method "external")."""
    path = Path(path)
    data = _load(path)
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise RTHSError(f"{path}: unknown keys {', '.join(unknown)} (known: name, fs, b, a)")
    if "b" not in data:
        raise RTHSError(f"{path}: no b (numerator taps, ascending powers of z^-1)")
    fs = data.get("fs", FS)
    if isinstance(fs, bool) or not isinstance(fs, (int, float)) or float(fs) != FS:
        raise RTHSError(f"{path}: the controller is for fs = {fs!r} Hz; the benchmark loop runs "
                        f"at {FS:g} Hz")
    b = _taps(data, "b", path)
    a = _taps(data, "a", path) if "a" in data else (1.0,)
    if a[0] != 1.0:
        raise RTHSError(f"{path}: a[0] must be 1 (divide b and a by a[0]), got {a[0]!r}")
    stem = re.sub(r"\W", "_", path.stem)
    name = data.get("name", stem if stem.isidentifier() else f"ext_{stem}")
    if not isinstance(name, str) or not name.isidentifier():
        raise RTHSError(f"{path}: name must be a C identifier, got {name!r}")
    return DiscreteFeedforward(b=b, a=a, fs=FS, method="external", name=name,
                               info=(("source", str(path)),))
