"""``ffgen rths``: the RTHS benchmark loop (Silva et al. 2020) with ffgen's controllers.

Exit status: 0 when every run completed within the actuator's capacity, 3 when some run
failed (capacity exceeded or diverged: the results are still printed, with the failures),
2 on bad input (one line on stderr, nothing run or written).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ffgen import rths
from ffgen.cli.adaptive_options import adaptive_kwargs
from ffgen.cli.common import emit
from ffgen.config.described import load_controller
from ffgen.config.rths_files import is_external_file, read_external, read_frame
from ffgen.errors import RTHSError
from ffgen.progress import show_progress
from ffgen.rths.names import parse_name

EXIT_FAILED_RUNS = 3


def _design_options(args) -> dict:
    return {
        k: v
        for k, v in dict(
            method=args.method,
            accuracy=args.accuracy,
            discretization=args.discretization,
            zpetc=args.zpetc,
            lowpass_order=args.lowpass_order,
            lowpass_cutoff_hz=args.lowpass_cutoff,
        ).items()
        if v is not None
    }


def _from_file(path: str, args):
    """The feedforward of a TOML file: an external b, a, a design or a fit."""
    if not Path(path).is_file():
        raise RTHSError(f"controller file {path!r} not found")
    if is_external_file(path):
        return read_external(path)
    # the controller every command makes of the file ([fit] included), at the file's fs
    return load_controller(path, design=_design_options(args)).controller


def _load(name: str, args):
    """A design file's feedforward (TOML), or None: the name is no file, rths designs it."""
    return _from_file(name, args) if name.lower().endswith(".toml") else None


def _controller(token: str, args, setup):
    """The controller a --controller/--compare name gives (the grammar of ffgen.rths.names)."""
    return rths.controller(
        token,
        None if args.feedback == "none" else args.feedback,
        **({"pi_gains": args.pi} if args.pi else {}),
        adaptive_options=adaptive_kwargs(args),
        setup=setup,
        load=lambda name: _load(name, args),
        **_design_options(args),
    )


def _is_adaptive(token: str) -> bool:
    return parse_name(token).kind == "adaptive"


def _adaptive_tokens(args, tokens: list) -> list:
    """``--adaptive`` alone means ``--controller adaptive``; tuning needs such a controller."""
    if args.adaptive and not args.compare and args.controller == "sample":
        tokens = ["adaptive"]
    adaptive = any(_is_adaptive(t) for t in tokens)
    if args.adaptive and not adaptive:
        raise RTHSError(
            "--adaptive: name the controller adaptive[:MODEL] in --controller/--compare"
        )
    if adaptive_kwargs(args) and not adaptive:
        raise RTHSError(
            "the adaptive options tune an adaptive controller: --controller adaptive[:MODEL]"
        )
    return tokens


def run(args) -> int:
    """Run ``ffgen rths``: the exit status (0, or 3 when some run failed).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments.
    """
    tokens = [
        t for t in (args.compare.split(",") if args.compare else [args.controller]) if t.strip()
    ]
    if not tokens:
        raise RTHSError("--compare needs at least one controller")
    tokens = _adaptive_tokens(args, tokens)
    setup = rths.make_setup(
        args.case,
        read_frame(args.frame) if args.frame else None,
        args.motion,
        args.intensity,
        not args.no_noise,
        not args.no_quantization,
        args.seed,
    )
    controllers = [_controller(t, args, setup) for t in tokens]
    if args.out:
        _check_out(args.out)
    progress = show_progress(args.format)
    result = rths.evaluate(
        controllers,
        frame=setup.frame,
        motion=setup.motion,
        intensity=setup.intensity,
        noise=setup.noise,
        quantization=setup.quantization,
        seed=setup.seed,
        perturbed=args.perturbed,
        jobs=args.jobs,
        executor=args.executor,
        scheduler=args.scheduler,
        code=args.code,
        progress=progress,
    )
    if args.out:
        written = rths.write_figures(result, args.out)
        if args.format != "json":
            print("\n".join(f"wrote {p}" for p in written), file=sys.stderr)
    data, text = result.to_dict(), result.text()
    # an auto controller carries the chooser's table of candidates
    choices = [c.choice for c in controllers if getattr(c, "choice", None) is not None]
    if choices:
        data["auto"] = [c.to_dict() for c in choices]
        text = "\n\n".join([c.text() for c in choices] + [text])
    lines = [rths.adaptive_summary(c) for c in result.controllers if "adaptive" in c]
    if lines:
        text = "\n".join([text, *lines])
    emit(data, text, args.format)
    return EXIT_FAILED_RUNS if result.any_failed else 0


def _check_out(out: str) -> None:
    """Refuse an output folder that cannot be used before anything runs."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise RTHSError(f"--out {out!r} exists and is not a folder")
    parent = path if path.exists() else next((q for q in path.parents if q.exists()), Path("."))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise RTHSError(f"--out {out!r}: {str(parent)!r} is not writable")
