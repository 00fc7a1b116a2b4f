"""Regenerate the committed example output in ``generated/``.

    python -m ffgen.backends.update_generated            # rewrite generated/ in the repository
    python -m ffgen.backends.update_generated --check    # exit 1 if generated/ is out of date
    python -m ffgen.backends.update_generated --out DIR  # write the tree somewhere else

The designs are the paper's three identified models (Eqs. 38-40: 0.0A, 2.5A, avgA) with CDM
and second-order BDM at 2000 Hz, each in ``generated/<design name>/`` with every target
(``ffgen.backends.TARGETS``), and the examples of :data:`EXTRAS`: an IIR fit, a matched
pole-zero design, a low-pass design, a forced float design, a difference-form design, a
controller on x, x' and x'' (derivative sources, :data:`SOURCES`), the adaptive
feedforward of avgA (:data:`ADAPTIVE`, every target of the kind ``adaptive``) and a
bank of the three paper models (C only). Files no longer generated are removed from those folders.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ffgen import design
from ffgen.backends import TARGETS
from ffgen.backends.checks import bank_realization, resolve_realization
from ffgen.backends.generate import render_bank_files, render_files
from ffgen.backends.registry import REGISTRY
from ffgen.derive.plant import Plant
from ffgen.derive.sources import design_sources
from ffgen.designers.adaptive import design_adaptive
from ffgen.files.atomic import write_files

__all__ = [
    "designs",
    "extras",
    "sources",
    "expected_tree",
    "differences",
    "update",
    "main",
    "EXTRAS",
    "BANK",
    "SOURCES",
    "ADAPTIVE",
]

PLANTS = ("0.0A", "2.5A", "avgA")
METHODS = (("cdm", None), ("bdm", 2))
FS = 2000.0
README = "README.md"
ZERO_PLANT = "1.6e7*(s+300)/((s+151.7)*(s^2+250.4*s+1.061e5))"

EXTRAS = (
    "ff_avgA_iir3x2",
    "ff_zero_matched",
    "ff_avgA_lp3",
    "ff_avgA_bdm2_float",
    "ff_avgA_bdm2_diff",
    "ff_avgA_bdm2_src2",
    "ff_avgA_adaptive",
)
"""Folders of the examples beyond the paper designs (besides the bank, :data:`BANK`)."""
SOURCES = ("ff_avgA_bdm2_src2", 2, 2, "1/2")
"""The controller on x, x', x'' (derivative sources): folder, given, accuracy, lead."""
ADAPTIVE = "ff_avgA_adaptive"
"""The adaptive feedforward: design_adaptive("avgA", FS) under this name (default tuning)."""
BANK = ("ff_paper_bank", ("a0p0", "a2p5", "avg"))
"""The bank of the paper's three models (BDM2): its name and the labels of its designs."""


def designs() -> list:
    """The DiscreteFeedforward objects of the paper designs in ``generated/``."""
    out = []
    for plant in PLANTS:
        for method, accuracy in METHODS:
            kwargs = {"accuracy": accuracy} if accuracy else {}
            out.append(design(plant, fs=FS, method=method, **kwargs))
    return out


def extras() -> list:
    """``(design, render_files options)`` of the examples of :data:`EXTRAS`."""
    # casadi costs 0.15 s and a fit 0.4 s: only the regeneration needs them
    from ffgen.derive.plant import Plant
    from ffgen.fit.fitting import fit

    bdm2 = design("avgA", fs=FS, method="bdm", accuracy=2)
    return [
        # rho 0.95: a pole-radius bound with margin (at 0.99 the fit's double pole sits on the
        # bound, and the recursion over A, the same in both realizations, limits accuracy)
        # forced: its noise gain 7.3e5 turns the 18-bit input into 1.6 times the command range
        # (generate refuses it); kept as the example of an IIR fit's code, marked FORCED
        (
            fit(Plant.builtin("avgA"), FS, iir=(3, 2), objective="ls", rho=0.95),
            {"force_precision": True},
        ),
        (design(ZERO_PLANT, fs=FS, discretization="matched", name="ff_zero_matched"), {}),
        (
            design(
                "avgA",
                fs=FS,
                method="lowpass",
                lowpass_order=3,
                lowpass_cutoff_hz=100.0,
                name="ff_avgA_lp3",
            ),
            {},
        ),
        (bdm2.with_name("ff_avgA_bdm2_float"), {"precision": "float", "force_float": True}),
        (bdm2.with_name("ff_avgA_bdm2_diff"), {"realization": "difference"}),
    ]


def sources():
    """The SourcedFeedforward of :data:`SOURCES`: the avgA plant at 2000 Hz on x, x', x''."""
    name, given, accuracy, lead = SOURCES
    return design_sources(
        Plant.builtin("avgA"), FS, given=given, accuracy=accuracy, lead=lead, name=name
    )


def _sources_row(ff) -> list[str]:
    method = ff.method + (f" (accuracy {ff.accuracy})" if ff.accuracy else "")
    method += f", inputs {', '.join(ff.inputs)}"
    _, chosen = resolve_realization(ff, "double")
    return [
        ff.name,
        ff.plant.name,
        method,
        "/".join(str(len(p.b)) for p in ff.parts),
        "/".join(str(len(p.a)) for p in ff.parts),
        f"double, {chosen}",
    ]


def _readme(rows, targets) -> str:
    lines = [
        "# generated/ — committed output of ffgen (generated, do not edit)",
        "",
        "Regenerate with `python -m ffgen.backends.update_generated` (check with `--check`);",
        "`tests/backends/test_update_generated.py` fails when this folder is out of date.",
        "",
        f"Targets: {', '.join(targets)} (a bank: c only). Sampling rate {FS:g} Hz.",
        "",
        "| folder | plant | method | taps b | a | code |",
        "|---|---|---|---|---|---|",
    ]
    lines += [f"| {' | '.join(row)} |" for row in rows]
    return "\n".join(lines) + "\n"


def _row(ff, report, precision, realization) -> list[str]:
    method = ff.method + (f" (accuracy {ff.accuracy})" if ff.accuracy else "")
    method += f", {ff.discretization}" if ff.discretization else ""
    plant = ff.plant.name if ff.plant is not None else "-"
    code = f"{precision}, {realization}" + (
        ", forced" if report.refused(precision, realization) else ""
    )
    return [ff.name, plant, method, str(len(ff.b)), str(len(ff.a)), code]


def expected_tree() -> dict:
    """``{relative path: text}`` of the whole generated/ folder."""
    # compiled outputs depend on the toolchain: generated/ keeps the text targets
    targets = [t for t in TARGETS if not REGISTRY.targets[t].binary]
    tree, rows = {}, []
    for ff, options in [(ff, {}) for ff in designs()] + extras():
        files, report = render_files(ff, targets, **options)
        precision = options.get("precision", "double")
        realization = options.get("realization") or report.default_realization(precision)
        rows.append(_row(ff, report, precision, realization))
        for name, text in files.items():
            tree[f"{ff.name}/{name}"] = text
    src = sources()
    rows.append(_sources_row(src))
    for name, text in render_files(src, targets)[0].items():
        tree[f"{src.name}/{name}"] = text
    adf = design_adaptive("avgA", FS, name=ADAPTIVE)
    rows.append(
        [adf.name, adf.plant.name, f"adaptive ({adf.law}), inputs x, x_m", "-", "-", "double"]
    )
    for name, text in render_files(adf, REGISTRY.targets_of("adaptive"))[0].items():
        tree[f"{adf.name}/{name}"] = text
    bank_name, labels = BANK
    members = [design(p, fs=FS, method="bdm", accuracy=2) for p in PLANTS]
    files, reports = render_bank_files(bank_name, members, labels, ["c"])
    realization = bank_realization(reports, "double")
    rows.append(
        [
            bank_name,
            " / ".join(PLANTS),
            "bank of bdm (accuracy 2)",
            "/".join(str(len(ff.b)) for ff in members),
            "1",
            f"double, {realization}",
        ]
    )
    for name, text in files.items():
        tree[f"{bank_name}/{name}"] = text
    tree[README] = _readme(rows, targets)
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
    """Relative paths that are missing, stale or differ in ``root`` (empty: up to date).

    Parameters
    ----------
    root : str or Path
        The folder to compare (a checkout's generated/).
    tree : dict, optional
        The expected files, ``{relative path: bytes}`` (default: :func:`expected_tree`).
    """
    root = Path(root)
    tree = expected_tree() if tree is None else tree
    folders = sorted({p.split("/")[0] for p in tree if "/" in p})
    actual = _actual_tree(root, folders)
    names = sorted(set(tree) | set(actual))
    return [n for n in names if n not in actual or n not in tree or actual[n] != _bytes(tree[n])]


def _bytes(content) -> bytes:
    """A file's content as bytes (text targets give str, binary ones bytes)."""
    return content if isinstance(content, bytes) else content.encode("utf-8")


def update(root, tree: dict | None = None) -> list:
    """Write the tree into ``root`` (each folder all-or-nothing); returns the paths changed.

    Parameters
    ----------
    root : str or Path
        The folder to write.
    tree : dict, optional
        The files, ``{relative path: bytes}`` (default: :func:`expected_tree`).
    """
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
    """``python -m ffgen.backends.update_generated``: regenerate or check generated/.

    Parameters
    ----------
    argv : list of str, optional
        The command line (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(
        prog="python -m ffgen.backends.update_generated", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder to write (default: generated/ of this checkout)",
    )
    parser.add_argument(
        "--check", action="store_true", help="only compare; exit 1 when anything differs"
    )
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
