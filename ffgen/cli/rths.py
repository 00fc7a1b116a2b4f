"""``ffgen rths``: the RTHS benchmark loop (Silva et al. 2020) with ffgen's controllers.

Exit status: 0 when every run completed within the actuator's capacity, 3 when some run
failed (capacity exceeded or diverged: the results are still printed, with the failures),
2 on bad input (one line on stderr, nothing run or written).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ffgen import rths
from ffgen.cli.adaptive_options import adaptive_kwargs, add_adaptive_arguments
from ffgen.cli.common import add_format_argument, emit, positive_float
from ffgen.config.described import load_controller
from ffgen.config.rths_files import is_external_file, read_external, read_frame
from ffgen.errors import RTHSError
from ffgen.progress import show_progress
from ffgen.rths.names import parse_name

EXIT_FAILED_RUNS = 3

CONTROLLER_HELP = (
    "sample (the benchmark's PI + phase lead), ideal (a perfect transfer system), plant (an "
    "ffgen design of the nominal control plant with the design options), bdmN (BDM of "
    "accuracy N of it), cdm, a built-in model or an expression in s (designed at 4096 Hz), a "
    "TOML design file (a [fit] table makes it a fit), or a TOML file with b, a at 4096 Hz; "
    "append +pi or +lqg for feedback; auto: the candidate with the best predicted J2 and J4 "
    "(designed on the nominal plant, checked on plants of Table 2; auto+pi, auto+lqg fix the "
    "feedback); adaptive or adaptive:MODEL: the adaptive feedforward (ffgen.rths.adaptive_loop, "
    "designed on the nominal plant or MODEL, tuned by the adaptive options). One grammar "
    "with the Python API: KIND[:ARG][+pi|+lqg] (ffgen.rths.names)"
)


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def _jobs(text: str) -> int:
    value = _count(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def _gains(text: str):
    try:
        kp, ki = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not two numbers 'KP,KI'") from None
    return kp, ki


def register(subparsers) -> None:
    """Add ``ffgen rths`` to the command line.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of ``ffgen``.
    """
    p = subparsers.add_parser(
        "rths",
        help="virtual RTHS benchmark (Silva et al. 2020): J1-J9 of a controller",
        description="Run the virtual real-time hybrid simulation benchmark of Silva et al. "
        "(2020) at 4096 Hz with the benchmark's sample controller, an ideal "
        "transfer system or ffgen controllers (run as the generated C, or the "
        "generated Python without a C compiler), and report J1-J9.",
        epilog="Exit status: 0 all runs within the actuator's 8900 N, 3 some run failed "
        "(results printed with the failures), 2 bad input.",
    )
    who = p.add_mutually_exclusive_group()
    who.add_argument("--controller", default="sample", metavar="CTRL", help=CONTROLLER_HELP)
    who.add_argument(
        "--compare",
        metavar="CTRL,CTRL,..",
        help="several controllers on the same plants and noise, one table",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument("--case", type=int, default=1, help="partitioning case 1-4 (default 1)")
    where.add_argument(
        "--frame",
        metavar="FRAME.toml",
        help="a frame: M, K, C (3 x 3, SI) and floor (the specimen's, 1-3)",
    )
    p.add_argument(
        "--motion",
        default="elcentro",
        help="elcentro, kobe, morgan, or a .mat/.npy/.csv file of 2 x N "
        "(time s; ground acceleration m/s^2) (default elcentro)",
    )
    p.add_argument(
        "--intensity",
        type=positive_float,
        default=0.4,
        help="scale of the ground acceleration (default 0.4)",
    )
    p.add_argument("--no-noise", action="store_true", help="no sensor noise")
    p.add_argument(
        "--no-quantization",
        action="store_true",
        help="converters clip to +-3.8 but do not quantize",
    )
    p.add_argument("--seed", type=_count, default=0, help="seed of plants and noise (default 0)")
    p.add_argument(
        "--perturbed",
        type=_count,
        default=0,
        metavar="N",
        help="add N perturbed plants drawn from Table 2 (the benchmark asks >= 20)",
    )
    p.add_argument("--jobs", type=_jobs, default=1, help="parallel runs (default 1)")
    p.add_argument(
        "--executor",
        choices=("local", "dask"),
        default="local",
        help="local processes (default) or a Dask cluster",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler address (default: a local cluster of --jobs workers)",
    )
    p.add_argument(
        "--code",
        choices=("auto", "c", "python"),
        default="auto",
        help="run the generated C (needs a C compiler) or the generated Python "
        "(default: C when possible)",
    )
    p.add_argument(
        "--feedback",
        choices=("none", "pi", "lqg"),
        default="none",
        help="feedback added to feedforward controllers (default none)",
    )
    p.add_argument(
        "--pi",
        type=_gains,
        default=None,
        metavar="KP,KI",
        help="gains of the PI feedback (default 2,95: the sample controller's)",
    )
    design = p.add_argument_group("design options (controllers named by a model or plant)")
    design.add_argument("--method", choices=("bdm", "cdm", "lowpass", "proper"))
    design.add_argument("--accuracy", type=int)
    design.add_argument("--discretization", choices=("tustin", "matched"))
    design.add_argument("--zpetc", action="store_true", default=None)
    design.add_argument("--lowpass-order", type=int)
    design.add_argument("--lowpass-cutoff", type=positive_float, metavar="HZ")
    add_adaptive_arguments(p)
    p.add_argument("--out", metavar="DIR", help="write PNG figures into DIR")
    add_format_argument(p)
    p.set_defaults(run=run)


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
