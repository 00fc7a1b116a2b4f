"""What the FMU target needs beyond text: a C compiler, the FMI 2.0 headers, a zip archive.

The binary of an FMU is compiled at generation time, so ``--target fmu`` needs a C compiler
(``$CC``, else ``cc``, ``gcc`` or ``clang`` on the PATH) and the FMI 2.0 headers
(``fmi2Functions.h``, ``fmi2FunctionTypes.h``, ``fmi2TypesPlatform.h``; 2-clause BSD, shipped
by FMPy in ``fmpy/c-code``). Both are looked up before anything is compiled and their absence
is a :class:`~ffgen.errors.CodegenError` (``ffgen generate`` exits 2 with one line).

Reproducible bytes: the sources are compiled in a fresh temporary folder under relative file
names (no path of this machine ends up in the binary), and :func:`deterministic_zip` writes
sorted entries with fixed timestamps and permissions. The same sources, compiler and zlib
give the same ``.fmu`` byte for byte.
"""

from __future__ import annotations

import importlib.util
import io
import os
import platform
import struct
import subprocess
import tempfile
import zipfile
from pathlib import Path

from ffgen.errors import CodegenError
from ffgen.toolchain import c_compiler

__all__ = [
    "COMPILE_FLAGS",
    "FMI2_HEADERS",
    "find_compiler",
    "fmi2_headers",
    "platform_binary",
    "compile_shared",
    "deterministic_zip",
]

FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")

COMPILE_FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared", "-fvisibility=hidden")
"""Flags of the FMU binary: C99 without FMA contraction (the bits of the C target), position
independent, only the fmi2 functions exported (the headers mark them visible)."""

_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # the earliest time a zip entry can carry
_COMPILE_TIMEOUT_S = 300


def find_compiler() -> list:
    """The C compiler command (:func:`ffgen.toolchain.c_compiler`).

    Raises
    ------
    CodegenError
        No compiler found, or ``$CC`` names a program that is not there.
    """
    words = c_compiler()
    if words is None:
        chosen = os.environ.get("CC", "").strip()
        if chosen:
            raise CodegenError(
                f"the fmu target compiles the FMU's binary, but CC={chosen!r} "
                "is not an executable on the PATH"
            )
        raise CodegenError(
            "the fmu target compiles the FMU's binary and needs a C compiler: "
            "none found (set CC, or install cc, gcc or clang)"
        )
    return words


def fmi2_headers() -> Path:
    """The folder with the FMI 2.0 headers that FMPy ships (``fmpy/c-code``).

    FMPy is located without importing it (importing costs time and loads its logging
    library).

    Raises
    ------
    CodegenError
        FMPy is not installed, or its folder lacks one of :data:`FMI2_HEADERS`.
    """
    spec = importlib.util.find_spec("fmpy")
    if spec is None or spec.origin is None:
        raise CodegenError(
            "the fmu target compiles against the FMI 2.0 headers shipped by "
            "FMPy, which is not installed (pip install fmpy)"
        )
    folder = Path(spec.origin).parent / "c-code"
    missing = [h for h in FMI2_HEADERS if not (folder / h).is_file()]
    if missing:
        raise CodegenError(
            f"FMPy's folder {str(folder)!r} lacks the FMI 2.0 header {missing[0]}; reinstall FMPy"
        )
    return folder


def platform_binary() -> tuple:
    """``(folder, suffix)`` of the binary for this machine under ``binaries/``.

    Only Linux is supported (``linux64`` or ``linux32``, ``.so``): that is where the FMU is
    built and tested.
    """
    if platform.system() != "Linux":
        raise CodegenError(
            f"the fmu target builds Linux binaries only; this is "
            f"{platform.system() or 'an unknown system'}"
        )
    return ("linux64" if struct.calcsize("P") == 8 else "linux32"), ".so"


def compile_shared(sources: dict, output: str, *, compiler=None, include=None) -> bytes:
    """Compile the ``.c`` files of ``sources`` (``{file name: text}``) into a shared library.

    Parameters
    ----------
    sources : dict of str to str
        Every file the build reads (sources and headers), by plain file name.
    output : str
        File name of the library (e.g. ``ff_avgA_bdm2.so``).
    compiler : list of str, optional
        Compiler command; default :func:`find_compiler`.
    include : path-like, optional
        Folder of the FMI 2.0 headers; default :func:`fmi2_headers`.

    Returns
    -------
    bytes
        The library.

    Raises
    ------
    CodegenError
        The compiler is missing or fails (with the first lines of its message).
    """
    compiler = list(compiler) if compiler is not None else find_compiler()
    include = Path(include) if include is not None else fmi2_headers()
    units = sorted(n for n in sources if n.endswith(".c"))
    with tempfile.TemporaryDirectory(prefix="ffgen-fmu-") as tmp:
        for name, text in sources.items():
            (Path(tmp) / name).write_text(text, encoding="utf-8")
        cmd = [*compiler, *COMPILE_FLAGS, "-I", str(include), "-o", output, *units]
        try:
            done = subprocess.run(
                cmd,
                cwd=tmp,
                capture_output=True,
                text=True,
                timeout=_COMPILE_TIMEOUT_S,
                env={**os.environ, "LC_ALL": "C"},
            )
        except OSError as exc:
            raise CodegenError(
                f"cannot run the C compiler {compiler[0]!r}: {exc.strerror or exc}"
            ) from None
        except subprocess.TimeoutExpired:
            raise CodegenError(
                f"the C compiler {compiler[0]!r} did not finish in {_COMPILE_TIMEOUT_S} s"
            ) from None
        if done.returncode != 0:
            detail = " | ".join((done.stderr or done.stdout).strip().splitlines()[:3])
            raise CodegenError(f"compiling the FMU with {compiler[0]!r} failed: {detail}")
        return (Path(tmp) / output).read_bytes()


def deterministic_zip(entries: dict) -> bytes:
    """A zip archive of ``{path in the archive: bytes}``, the same bytes for the same input:
    entries sorted, each dated 1980-01-01 00:00, mode 0644 (0755 for libraries), deflated.

    Parameters
    ----------
    entries : dict of str to bytes
        The archive's files by path.
    """
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3  # Unix, so the permissions below are read as such
            mode = 0o755 if name.endswith((".so", ".dylib", ".dll")) else 0o644
            info.external_attr = (0o100000 | mode) << 16
            archive.writestr(info, entries[name], compresslevel=9)
    return buffer.getvalue()
