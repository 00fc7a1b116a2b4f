"""Regenerate the committed example output in ``generated/``.

    python -m ffgen.backends.update_generated            # rewrite generated/ in the repository
    python -m ffgen.backends.update_generated --check    # exit 1 if generated/ is out of date
    python -m ffgen.backends.update_generated --out DIR  # write the tree somewhere else

The designs are the paper's three identified models (Eqs. 38-40: 0.0A, 2.5A, avgA) with CDM
and second-order BDM at 2000 Hz, each in ``generated/<design name>/`` with every target
(``ffgen.backends.TARGETS``). Files no longer generated are
removed from those folders.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ffgen import design
from ffgen.backends import TARGETS
from ffgen.backends.generate import render_files
from ffgen.files.atomic import write_files

__all__ = ["designs", "expected_tree", "differences", "update", "main"]

PLANTS = ("0.0A", "2.5A", "avgA")
METHODS = (("cdm", None), ("bdm", 2))
FS = 2000.0
README = "README.md"


def designs() -> list:
    """The DiscreteFeedforward objects of ``generated/``."""
    out = []
    for plant in PLANTS:
        for method, accuracy in METHODS:
            kwargs = {"accuracy": accuracy} if accuracy else {}
            out.append(design(plant, fs=FS, method=method, **kwargs))
    return out


def _readme(items, targets) -> str:
    lines = ["# generated/ — committed output of ffgen (generated, do not edit)", "",
             "Regenerate with `python -m ffgen.backends.update_generated` (check with `--check`);",
             "`tests/test_generated.py` fails when this folder is out of date.", "",
             f"Targets: {', '.join(targets)}. Sampling rate {FS:g} Hz.", "",
             "| folder | plant | method | taps b | a |", "|---|---|---|---|---|"]
    for ff in items:
        method = ff.method + (f" (accuracy {ff.accuracy})" if ff.accuracy else "")
        lines.append(f"| {ff.name} | {ff.plant.name} | {method} | {len(ff.b)} | {len(ff.a)} |")
    return "\n".join(lines) + "\n"


def expected_tree() -> dict:
    """``{relative path: text}`` of the whole generated/ folder."""
    targets = list(TARGETS)
    items = designs()
    tree = {README: _readme(items, targets)}
    for ff in items:
        files, _ = render_files(ff, targets)
        for name, text in files.items():
            tree[f"{ff.name}/{name}"] = text
    return tree


def _actual_tree(root: Path, folders) -> dict:
    out = {}
    if (root / README).is_file():
        out[README] = (root / README).read_bytes()
    for folder in folders:
        for path in sorted((root / folder).glob("*")) if (root / folder).is_dir() else ():
            if path.is_file():
                out[f"{folder}/{path.name}"] = path.read_bytes()
    return out


def differences(root, tree: dict | None = None) -> list:
    """Relative paths that are missing, stale or differ in ``root`` (empty: up to date)."""
    root = Path(root)
    tree = expected_tree() if tree is None else tree
    folders = sorted({p.split("/")[0] for p in tree if "/" in p})
    actual = _actual_tree(root, folders)
    names = sorted(set(tree) | set(actual))
    return [n for n in names if n not in actual or n not in tree
            or actual[n] != tree[n].encode("utf-8")]


def update(root, tree: dict | None = None) -> list:
    """Write the tree into ``root`` (each folder all-or-nothing); returns the paths changed."""
    root = Path(root)
    tree = expected_tree() if tree is None else tree
    changed = differences(root, tree)
    folders = {}
    for rel, text in tree.items():
        folder, _, name = rel.rpartition("/")
        folders.setdefault(folder, {})[name] = text
    for folder, files in sorted(folders.items()):
        write_files(root / folder if folder else root, files, force=True)
        if folder:
            for path in (root / folder).glob("*"):
                if path.is_file() and path.name not in files:
                    path.unlink()
    return changed


def _default_root() -> Path | None:
    repo = Path(__file__).resolve().parents[2]
    return repo / "generated" if (repo / "pyproject.toml").is_file() else None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ffgen.backends.update_generated",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="folder to write (default: generated/ of this checkout)")
    parser.add_argument("--check", action="store_true",
                        help="only compare; exit 1 when anything differs")
    args = parser.parse_args(argv)
    root = args.out or _default_root()
    if root is None:
        parser.error("not running from a checkout; give --out DIR")
    if args.check:
        diff = differences(root)
        for rel in diff:
            print(f"out of date: {rel}")
        return 1 if diff else 0
    for rel in update(root):
        print(f"updated {rel}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
