"""The options of ``ffgen report``: the evaluation report folder."""

from __future__ import annotations

from ffgen.cli.arguments import add_format_argument, positive_float
from ffgen.cli.parsers import add_command, run_in
from ffgen.plotting import PLOT_FORMATS, PLOT_STYLES


def register(sub):
    p = add_command(sub, "report")
    p.add_argument(
        "design",
        metavar="DESIGN",
        nargs="?",
        default=None,
        help="TOML design file (its [report] table sets the plants, pulse, BLWN), "
        "or a model (built-in name or expression in s); omitted: the paper's "
        "setting (avgA / 0.0A / 2.5A at 2000 Hz)",
    )
    p.add_argument(
        "--out",
        default="ffgen-report",
        metavar="DIR",
        help="report folder to create (default ffgen-report)",
    )
    p.add_argument(
        "--force", action="store_true", help="replace an existing non-empty report folder"
    )
    p.add_argument(
        "--seconds",
        type=positive_float,
        metavar="S",
        help="BLWN record length in seconds (default 30)",
    )
    p.add_argument(
        "--plot-format",
        choices=PLOT_FORMATS,
        default="png",
        help="format of the figures (default png)",
    )
    p.add_argument("--dpi", type=int, default=120, help="resolution of the figures (default 120)")
    p.add_argument(
        "--plot-style",
        choices=PLOT_STYLES,
        default="paper",
        help="paper: linear axes as in the paper (default); bode: dB, log frequency",
    )
    add_format_argument(p)
    p.set_defaults(run=run_in("report"))
