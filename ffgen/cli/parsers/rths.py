"""The options of ``ffgen rths``: the virtual RTHS benchmark."""

from __future__ import annotations

import argparse

from ffgen.cli.arguments import (
    add_adaptive_arguments,
    add_format_argument,
    comma_pair,
    positive_float,
)
from ffgen.cli.parsers import add_command, run_in
from ffgen.derive.choices import DISCRETIZATIONS, METHODS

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


_gains = comma_pair(float, "two numbers 'KP,KI'")


def register(subparsers) -> None:
    p = add_command(
        subparsers,
        "rths",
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
    design.add_argument("--method", choices=METHODS)
    design.add_argument("--accuracy", type=int)
    design.add_argument("--discretization", choices=DISCRETIZATIONS)
    design.add_argument("--zpetc", action="store_true", default=None)
    design.add_argument("--lowpass-order", type=int)
    design.add_argument("--lowpass-cutoff", type=positive_float, metavar="HZ")
    add_adaptive_arguments(p)
    p.add_argument("--out", metavar="DIR", help="write PNG figures into DIR")
    add_format_argument(p)
    p.set_defaults(run=run_in("rths"))
