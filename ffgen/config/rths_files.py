"""The files of ``ffgen rths``: a frame (``--frame``) and a controller made elsewhere.

Frame file (:class:`~ffgen.config.schema.FrameFile`)::

    name = "stiff frame"      # optional
    floor = 1                 # the specimen's floor, 1..3 (default 1)
    M = [[1000.0, 0, 0], [0, 1000.0, 0], [0, 0, 1000.0]]    # kg
    K = [[...], [...], [...]]                               # N/m
    C = [[...], [...], [...]]                               # N s/m

Controller file (:class:`~ffgen.config.schema.ControllerFile`)::

    name = "my_fir"     # optional: a C identifier (default: from the file's name)
    fs = 4096.0         # optional; anything but 4096 is refused
    b = [1.2, -0.3]     # numerator, ascending powers of z^-1
    a = [1.0]           # optional (default [1.0]); a[0] must be 1

Both are read with the strict loader (unknown keys, wrong types: one line naming the key).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ffgen.config.loader import load_table
from ffgen.config.schema import ControllerFile, FrameFile
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.errors import DesignFileError, RTHSError
from ffgen.files.toml import read_toml
from ffgen.rths.external import external_feedforward
from ffgen.rths.frames import Frame
from ffgen.rths.model import FS

__all__ = ["read_frame", "read_external", "is_external_file"]


def _load(cls, path: Path, what: str):
    """The table of ``path`` declared by ``cls``; RTHSError (one line) when it does not fit."""
    try:
        return load_table(cls, read_toml(path, what, RTHSError), path)
    except DesignFileError as exc:
        raise RTHSError(str(exc)) from None


def read_frame(path) -> Frame:
    """The frame of a TOML frame file.

    Parameters
    ----------
    path : str or Path
        A frame file (:class:`~ffgen.config.schema.FrameFile`).

    Raises
    ------
    RTHSError
        A file that does not fit the schema, or matrices that are not 3 x 3.
    """
    path = Path(path)
    table = _load(FrameFile, path, "frame file")
    try:
        matrices = [np.array(m, dtype=float) for m in (table.M, table.K, table.C)]
    except ValueError:  # ragged rows
        raise RTHSError(f"{path}: M, K and C must be 3 x 3 arrays of numbers") from None
    return Frame(
        *matrices, floor=table.floor if table.floor is not None else 1, name=table.name or path.stem
    )


def is_external_file(path) -> bool:
    """Whether a TOML file is a controller file (top-level ``b``), not a design file.

    Parameters
    ----------
    path : str or Path
        A TOML file.
    """
    return "b" in read_toml(Path(path), "controller file", RTHSError)


def read_external(path) -> DiscreteFeedforward:
    """The controller of a controller file, as a DiscreteFeedforward (method "external").

    Parameters
    ----------
    path : str or Path
        A controller file (:class:`~ffgen.config.schema.ControllerFile`).

    Raises
    ------
    RTHSError
        A file that does not fit the schema, or a controller the loop cannot run.
    """
    path = Path(path)
    table = _load(ControllerFile, path, "controller file")
    stem = re.sub(r"\W", "_", path.stem)
    name = table.name or (stem if stem.isidentifier() else f"ext_{stem}")
    try:
        return external_feedforward(
            table.b,
            table.a or [1.0],
            fs=FS if table.fs is None else table.fs,
            name=name,
            source=str(path),
        )
    except RTHSError as exc:
        raise RTHSError(f"{path}: {exc}") from None
