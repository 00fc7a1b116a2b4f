"""All-or-nothing writing of generated files.

:func:`write_files` checks everything first (folder writable, no existing file that differs
unless ``force``), then writes each file to a temporary sibling and renames it into place.
If anything fails, files already replaced are restored and temporaries removed, so a failed
generation leaves the folder as it was. :func:`write_atomic` does the same for one file.

Nothing that is not a regular file is ever replaced (a device node, a FIFO, a folder, a
symbolic link), whatever ``force`` says; :func:`check_output` is the one check every command
makes before it computes anything: the folder exists, the target is absent or a regular file
that ``force`` allows to replace, and it is none of the command's inputs.
"""

from __future__ import annotations

import os
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ffgen.errors import CodegenError

__all__ = ["WriteResult", "write_files", "write_atomic", "check_output"]


@dataclass(frozen=True)
class WriteResult:
    """Paths written (new or changed) and paths left alone because their bytes were equal."""

    written: tuple
    unchanged: tuple

    @property
    def paths(self) -> list:
        return sorted(self.written + self.unchanged)


def _check_folder(out_dir: Path) -> Path | None:
    """Raise unless ``out_dir`` exists as a writable folder or can be created.

    Returns the first missing ancestor to create (None when the folder exists)."""
    if out_dir.exists():
        if not out_dir.is_dir():
            raise CodegenError(f"output folder {str(out_dir)!r} exists and is not a folder")
        if not os.access(out_dir, os.W_OK | os.X_OK):
            raise CodegenError(f"output folder {str(out_dir)!r} is not writable")
        return None
    missing = out_dir
    parent = out_dir.parent
    while not parent.exists():
        missing, parent = parent, parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise CodegenError(
            f"output folder {str(out_dir)!r} cannot be created "
            f"({str(parent)!r} is not a writable folder)"
        )
    return missing


def _plan(out_dir: Path, files: dict, force: bool):
    """(changed, unchanged) lists of (path, bytes); raises on a differing file without force."""
    changed, unchanged = [], []
    for name in sorted(files):
        if Path(name).name != name or name in ("", ".", ".."):
            raise CodegenError(f"generated file name {name!r} is not a plain file name")
        data = files[name] if isinstance(files[name], bytes) else files[name].encode("utf-8")
        path = out_dir / name
        if path.is_dir():
            raise CodegenError(f"{str(path)!r} is a folder; cannot write a file there")
        if path.exists():
            try:
                old = path.read_bytes()
            except OSError as exc:
                raise CodegenError(f"cannot read existing {str(path)!r}: {exc.strerror}") from None
            if old == data:
                unchanged.append((path, data))
                continue
            if not force:
                raise CodegenError(
                    f"{str(path)!r} exists and differs from the generated file; "
                    "use --force (force=True) to overwrite"
                )
        changed.append((path, data))
    return changed, unchanged


def write_files(out_dir, files: dict, *, force: bool = False) -> WriteResult:
    """Write ``{file name: text or bytes}`` into ``out_dir`` atomically (all files or none).

    Parameters
    ----------
    out_dir : path-like
        Destination folder; created (with parents) if missing.
    files : dict of str to str or bytes
        Plain file names (no folders) and their text (written as UTF-8, newlines as given)
        or, for binary files such as an FMU, their bytes (written as they are).
    force : bool
        Overwrite existing files whose bytes differ; otherwise refuse before writing anything.

    Raises
    ------
    CodegenError
        Folder not writable, differing file without ``force``, or an OS error while writing
        (after restoring the folder).
    """
    out_dir = Path(out_dir)
    created = _check_folder(out_dir)
    changed, unchanged = _plan(out_dir, files, force)
    if not changed:
        return WriteResult((), tuple(p for p, _ in unchanged))
    temps, replaced = [], []
    try:
        if created is not None:
            out_dir.mkdir(parents=True)
        for path, data in changed:
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=out_dir)
            temps.append((Path(tmp), path))  # before the write: a full disk fails there
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.chmod(tmp, 0o644)
        for tmp, path in temps:
            backup = path.read_bytes() if path.exists() else None
            os.replace(tmp, path)
            replaced.append((path, backup))
    except OSError as exc:
        _roll_back(temps, replaced, created)
        raise CodegenError(f"cannot write into {str(out_dir)!r}: {exc.strerror or exc}") from None
    return WriteResult(tuple(p for p, _ in changed), tuple(p for p, _ in unchanged))


def _roll_back(temps, replaced, created) -> None:
    for path, backup in reversed(replaced):
        try:
            if backup is None:
                path.unlink()
            else:
                path.write_bytes(backup)
        except OSError:
            pass
    for tmp, _ in temps:
        try:
            tmp.unlink()
        except OSError:
            pass
    if created is not None:
        _remove_empty_tree(created)


def _remove_empty_tree(top: Path) -> None:
    for folder in sorted((p for p in top.rglob("*") if p.is_dir()), reverse=True):
        try:
            folder.rmdir()
        except OSError:
            return
    try:
        top.rmdir()
    except OSError:
        pass


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _not_regular(path: Path) -> str | None:
    """What ``path`` is when it exists and is not a regular file (None otherwise)."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"unreadable ({exc.strerror or exc})"
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    return "a device, FIFO or socket"


def check_output(path, *, force: bool = False, inputs=(), error: type[Exception] = CodegenError):
    """Refuse an output path before any work is done; returns it as a Path.

    Parameters
    ----------
    path : path-like
        The file a command will write.
    force : bool
        Allow replacing an existing regular file (``--force``).
    inputs : iterable of path-like
        The command's input files: an output that is one of them is refused even with force.
    error : exception type
        Raised with a one-line reason.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise error(f"cannot write {str(path)!r}: folder {str(path.parent)!r} does not exist")
    what = _not_regular(path)
    if what is not None:
        raise error(f"{str(path)!r} is {what}; ffgen replaces only regular files")
    if path.exists():
        for given in inputs:
            try:
                same = os.path.samefile(path, given)
            except (OSError, ValueError):  # an input that names no file
                same = False
            if same:
                raise error(f"output {str(path)!r} is an input of this command; choose another")
        if not force:
            raise error(f"output {str(path)!r} exists; use --force to replace it")
    return path


def write_atomic(path, data, *, error: type[Exception] = CodegenError) -> None:
    """Write ``data`` (bytes, or str written as UTF-8) to ``path`` all or nothing.

    The bytes go to a temporary file in the same folder, which is then renamed over ``path``
    (``os.replace``); on any failure the temporary file is removed and ``path`` is as before.
    A ``path`` that exists and is not a regular file is refused (see :func:`check_output` for
    the existing-file policy the commands apply first).

    Parameters
    ----------
    path : path-like
        Destination file; its folder must exist.
    data : bytes, str or iterable of them
        The content (str is written as UTF-8); an iterable (e.g. a generator of CSV blocks)
        is written chunk by chunk, so a long record never sits in memory as one string.
    error : exception type
        Raised (with the reason) when the folder is missing or the write fails.
    """
    path = Path(path)
    what = _not_regular(path)
    if what is not None:
        raise error(f"{str(path)!r} is {what}; ffgen replaces only regular files")
    if isinstance(data, (str, bytes, bytearray, memoryview)):
        chunks = (data,)
    elif hasattr(data, "__iter__"):
        chunks = data  # streamed: a large file is never held in memory whole
    else:
        raise TypeError(f"write_atomic writes bytes or str, not {type(data).__name__}")
    if not path.parent.is_dir():
        raise error(f"folder {str(path.parent)!r} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise error(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            for chunk in chunks:
                fh.write(chunk.encode("utf-8") if isinstance(chunk, str) else chunk)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise error(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
        raise
