"""Build the loop with a controller's generated C into a shared library and load it (cffi).

The library is ``kernel.c`` (the loop) + ffgen's emitted C of the controller + the glue,
compiled with the system's C compiler (``$CC``, else ``cc``, else ``gcc``) as
``-O2 -std=c99 -ffp-contract=off -fPIC -shared -fvisibility=hidden`` and opened with ``cffi``
in ABI mode (no Python headers needed).

Libraries are kept in the temporary folder ``ffgen-rths-<uid>`` (mode 0700, checked to be
the user's own), named by a hash of the sources, the flags and the compiler, so worker
processes and later runs load a controller without building it again. A build happens in a
private subfolder and the library is moved into place atomically. Where that folder cannot
be used safely, a private folder of the process is used and removed at exit.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import signal
import stat
import subprocess
import tempfile
import threading
from pathlib import Path

import numpy as np

from ffgen.errors import RTHSError
from ffgen.toolchain import c_compiler

__all__ = ["compiler", "available", "NativeLoop", "load", "CFLAGS"]

KERNEL = Path(__file__).resolve().parent / "kernel.c"
CFLAGS = ("-O2", "-std=c99", "-ffp-contract=off", "-fPIC", "-shared", "-fvisibility=hidden")
BUILD_TIMEOUT_S = 120

_CDEF = """
long rths_run(long n, const double *Ad, const double *Bd, const double *ag,
              const double *nx, const double *nf, int ideal, int quantize,
              int floor_index, const double *par, const double *acc,
              double *y_out, double *xm_out, double *f_out, double *u_out, double *va_out,
              long *info, double *trace_out);
long rths_trace_width(void);
"""

_LOCK = threading.Lock()
_LOADED: dict = {}
_FOLDER: list = []


def compiler() -> list | None:
    """The C compiler command (see :func:`ffgen.toolchain.c_compiler`), or None."""
    return c_compiler()


def available() -> bool:
    """Whether the C path can run here: a compiler and cffi."""
    if compiler() is None:
        return False
    try:
        import cffi  # noqa: F401
    except ImportError:
        return False
    return True


def _private_folder() -> Path:
    path = tempfile.mkdtemp(prefix="ffgen-rths-")
    atexit.register(shutil.rmtree, path, True)
    return Path(path)


def _folder() -> Path:
    """The library cache: the user's own ``ffgen-rths-<uid>``, else a private folder."""
    if not _FOLDER:
        folder = None
        if hasattr(os, "getuid"):
            root = Path(tempfile.gettempdir()) / f"ffgen-rths-{os.getuid()}"
            try:
                root.mkdir(mode=0o700, exist_ok=True)
                info = os.lstat(root)
                if (
                    stat.S_ISDIR(info.st_mode)
                    and info.st_uid == os.getuid()
                    and not info.st_mode & 0o077
                ):
                    folder = root
            except OSError:
                folder = None
        _FOLDER.append(folder or _private_folder())
    return _FOLDER[0]


def _library_key(code, cc) -> str:
    digest = hashlib.sha256()
    for part in (code.key, KERNEL.read_text(encoding="utf-8"), " ".join(CFLAGS), " ".join(cc)):
        digest.update(part.encode() + b"\0")
    return digest.hexdigest()[:24]


class NativeLoop:
    """The loop of one controller as compiled C; :meth:`run` is one simulation.

    Parameters
    ----------
    ffi : cffi.FFI
        The interface the library was opened with.
    lib : object
        The opened library.
    path : Path
        Where the library is.
    """

    def __init__(self, ffi, lib, path: Path):
        self._ffi, self._lib, self.path = ffi, lib, path

    def run(self, model, ag, nx, nf, *, ideal: bool, quantize: bool, capacity: float):
        """Arrays (y n x 3, x_m, F, u, va n x 2, the controller's trace n x W or None), the
        converter counts and the failure indices.

        Parameters
        ----------
        model : LoopModel
            The loop's one-step map for the run's frame and plant.
        ag : ndarray
            Ground acceleration at the samples (n + 1 values).
        nx, nf : ndarray
            Displacement and force sensor noise per sample (n values).
        ideal : bool
            The ideal transfer system (x_e = y; the controller is not called).
        quantize : bool
            18-bit quantization of the converters (their clipping stays).
        capacity : float
            The actuator's force capacity (N): a run reaching it is failed.
        """
        n = nx.size
        ffi = self._ffi
        y, va = np.zeros((n, 3)), np.zeros((n, 2))
        xm, force, u = np.zeros(n), np.zeros(n), np.zeros(n)
        info = (
            np.zeros(4, dtype=np.int64) if ffi.sizeof("long") == 8 else np.zeros(4, dtype=np.int32)
        )
        par = np.array([model.m_e, model.c_e, model.k_e, capacity])
        width = int(self._lib.rths_trace_width())
        trace = np.zeros((n, width)) if width and not ideal else None
        inputs = [
            np.ascontiguousarray(a, dtype=float)
            for a in (model.Ad, model.Bd, ag, nx, nf, par, model.acc)
        ]
        buf = lambda a: ffi.from_buffer("double[]", a)  # noqa: E731
        recorded = self._lib.rths_run(
            n,
            *(buf(a) for a in inputs[:5]),
            int(ideal),
            int(quantize),
            int(model.floor),
            buf(inputs[5]),
            buf(inputs[6]),
            buf(y),
            buf(xm),
            buf(force),
            buf(u),
            buf(va),
            ffi.from_buffer("long[]", info),
            ffi.NULL if trace is None else buf(trace),
        )
        return {
            "y": y[:recorded],
            "xm": xm[:recorded],
            "force": force[:recorded],
            "u": u[:recorded],
            "va": va[:recorded],
            "trace": None if trace is None else trace[:recorded],
            "ad_clips": int(info[0]),
            "da_clips": int(info[1]),
            "over": int(info[2]),
            "bad": int(info[3]),
        }


def load(code) -> NativeLoop:
    """The compiled loop for a :class:`~ffgen.rths.controllers.ControllerCode` (built once).

    Parameters
    ----------
    code : ControllerCode
        The controller's sources (the library is named by their hash).
    """
    with _LOCK:
        cc = compiler()
        if cc is None:
            raise RTHSError("no C compiler found (set CC, or install cc/gcc); use code='python'")
        key = _library_key(code, cc)
        if key in _LOADED:
            return _LOADED[key]
        import cffi  # only the C path needs it

        library = _folder() / f"{key}.so"
        if not library.is_file():
            _build(code, cc, library)
        ffi = cffi.FFI()
        ffi.cdef(_CDEF)
        loop = NativeLoop(ffi, ffi.dlopen(str(library)), library)
        _LOADED[key] = loop
        return loop


def _compile(command, folder: Path, label: str) -> tuple:
    """Run the compiler in its own process group; on the time limit the whole group is killed
    (the driver's cc1/as children too, which a plain timeout leaves running)."""
    try:
        proc = subprocess.Popen(
            command,
            cwd=folder,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
    except OSError as exc:
        raise RTHSError(f"C build of controller {label!r} failed: {exc}") from None
    try:
        _, stderr = proc.communicate(timeout=BUILD_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise RTHSError(
            f"C build of controller {label!r} took more than {BUILD_TIMEOUT_S} s; use "
            "code='python' (--code python) or fewer taps"
        ) from None
    return proc.returncode, stderr


def _build(code, cc, library: Path) -> None:
    """Compile into a private subfolder, then move the library into place atomically."""
    build = Path(tempfile.mkdtemp(prefix="build-", dir=library.parent))
    try:
        for name, text in code.c_files.items():
            (build / name).write_text(text, encoding="utf-8")
        shutil.copyfile(KERNEL, build / KERNEL.name)
        sources = [KERNEL.name] + sorted(n for n in code.c_files if n.endswith(".c"))
        command = [*cc, *CFLAGS, "-o", "loop.so", *sources, "-lm"]
        returncode, stderr = _compile(command, build, code.label)
        if returncode != 0:
            first = (stderr.strip().splitlines() or ["(no message)"])[0]
            raise RTHSError(f"C build of controller {code.label!r} failed: {first}")
        os.replace(build / "loop.so", library)
    finally:
        shutil.rmtree(build, ignore_errors=True)
