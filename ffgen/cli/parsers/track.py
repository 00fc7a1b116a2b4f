"""The options of ``ffgen track``: a virtual tracking test of a design."""

from __future__ import annotations

from ffgen.cli.arguments import add_adaptive_arguments, add_design_arguments, add_format_argument
from ffgen.cli.parsers import add_command, run_in


def register(sub):
    p = add_command(
        sub,
        "track",
        description="Simulate the design driving a plant model (the 'true' "
        "specimen) and report tracking metrics: RMS error (Eq. 41), "
        "peak error, J1-J3 of the RTHS benchmark, TI and FEI.",
    )
    add_design_arguments(p)
    p.add_argument(
        "--plant",
        metavar="PLANT",
        help="the plant driven (built-in name or expression in s; default: the design's model)",
    )
    src = p.add_mutually_exclusive_group()
    src.add_argument(
        "--reference",
        metavar="FILE",
        help="desired displacement (m) at fs: one column, CSV without header or .npy",
    )
    src.add_argument(
        "--blwn",
        metavar="BAND,RMS,SECONDS,SEED",
        help="band-limited white noise, e.g. 0-5,0.000254,60,0 (band in Hz, RMS in "
        "m; default 0-5 Hz, 0.254 mm, 60 s, seed 0)",
    )
    p.add_argument(
        "--hold",
        choices=("zoh", "none"),
        help="zoh: real DAC, exact ZOH sampling (default); none: Tustin, no hold delay",
    )
    p.add_argument(
        "--pulse",
        metavar="PLANT2,HZ,DUTY",
        help="current pulse: switch between --plant and PLANT2 at HZ with DUTY (0-1)",
    )
    p.add_argument(
        "--noise",
        type=float,
        metavar="STD",
        help="standard deviation (m) of noise on the measurement fed back",
    )
    p.add_argument("--feedback", choices=("none", "lqg"), help="feedback controller (default none)")
    p.add_argument("--lqg", action="store_true", help="same as --feedback lqg")
    p.add_argument(
        "--no-feedforward",
        action="store_true",
        help="send the desired displacement as the command (the 'None' row)",
    )
    p.add_argument(
        "--init",
        choices=("rest", "steady"),
        dest="initial",
        help="start at rest (default) or in equilibrium at the first reference value",
    )
    p.add_argument(
        "--taper",
        type=float,
        metavar="SECONDS",
        help="ramp the start of a reference file in over SECONDS",
    )
    p.add_argument(
        "--start-as-is",
        action="store_true",
        help="accept a reference that does not start at rest (warning only)",
    )
    p.add_argument(
        "--band",
        type=float,
        metavar="HZ",
        help="band of the frequency figures of merit (default: the BLWN band or 50 Hz)",
    )
    p.add_argument(
        "--fei-exponent",
        type=float,
        default=2.0,
        metavar="L",
        help="exponent l of the frequency evaluation index (default 2)",
    )
    p.add_argument(
        "--save",
        metavar="FILE",
        help="write t, desired, command, measured (and theta_k with --adaptive) (.csv or .npz)",
    )
    p.add_argument(
        "--plot",
        metavar="FILE",
        help="figure of the tracking error (and theta / theta0 with --adaptive): png, svg, pdf",
    )
    p.add_argument("--force", action="store_true", help="replace --save/--plot files that exist")
    add_adaptive_arguments(p)
    add_format_argument(p)
    p.set_defaults(run=run_in("track"))
