"""A report folder written all at once: staged in a temporary sibling, renamed into place.

The report replaces a whole folder (its old content goes, PNGs are written by matplotlib to
paths), so it is built in a temporary sibling folder that is renamed to the target at the end;
an old folder is moved aside first and removed only once the new one is in place. On any
error the temporary folder is removed and the old folder (if any) is left as it was.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from ffgen.errors import EvaluationError

__all__ = ["check_report_folder", "staged_folder"]


def check_report_folder(out_dir: Path, force: bool) -> None:
    """Raise EvaluationError unless ``out_dir`` can be (re)placed: absent, an empty folder, or
    a non-empty folder with ``force``; its parent must be a writable folder.

    Parameters
    ----------
    out_dir : pathlib.Path
        The folder a report will occupy.
    force : bool
        Accept a non-empty folder (it will be replaced).
    """
    if out_dir.exists():
        if not out_dir.is_dir():
            raise EvaluationError(f"{str(out_dir)!r} exists and is not a folder")
        if any(out_dir.iterdir()) and not force:
            raise EvaluationError(
                f"report folder {str(out_dir)!r} exists and is not empty; use --force to replace it"
            )
    parent = out_dir.resolve().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise EvaluationError(f"cannot write the report: {str(parent)!r} is not a writable folder")


@contextmanager
def staged_folder(out_dir: Path):
    """Yield a temporary sibling folder of ``out_dir``; it replaces ``out_dir`` when the block
    ends normally and is removed when the block raises.

    Parameters
    ----------
    out_dir : pathlib.Path
        The folder the staged one replaces at the end of the block.
    """
    parent = out_dir.resolve().parent
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=parent))
    except OSError as exc:
        raise EvaluationError(
            f"cannot create report folder in {str(parent)!r}: {exc.strerror}"
        ) from None
    try:
        yield tmp
        _install(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _install(tmp: Path, out_dir: Path) -> None:
    """Rename the finished temporary folder to out_dir (replacing an old one last)."""
    old = None
    if out_dir.exists():
        old = out_dir.with_name(f".{out_dir.name}.old-{os.getpid()}")
        os.rename(out_dir, old)
    try:
        os.rename(tmp, out_dir)
    except OSError as exc:
        if old is not None:
            os.rename(old, out_dir)
        raise EvaluationError(f"cannot write {str(out_dir)!r}: {exc.strerror}") from None
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
