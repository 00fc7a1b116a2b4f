"""The machine's C compiler, for the paths that compile emitted code (RTHS loop, FMU binary).

One place decides which compiler ffgen uses: ``$CC`` (split like a shell word list) when set,
else the first of cc, gcc, clang on the PATH.
"""

from __future__ import annotations

import os
import shlex
import shutil

__all__ = ["c_compiler", "COMPILERS"]

COMPILERS = ("cc", "gcc", "clang")


def c_compiler() -> list | None:
    """The compiler command as a word list, or None when there is none (or ``$CC`` is absent)."""
    chosen = os.environ.get("CC", "").strip()
    if chosen:
        words = shlex.split(chosen)
        return words if words and shutil.which(words[0]) else None
    for name in COMPILERS:
        path = shutil.which(name)
        if path is not None:
            return [path]
    return None
