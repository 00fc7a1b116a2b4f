"""The options of ``ffgen identify``: test records to an identified plant model."""

from __future__ import annotations

from ffgen.cli.arguments import add_format_argument, comma_pair, positive_float
from ffgen.cli.parsers import add_command, run_in
from ffgen.plotting import PLOT_FORMATS, PLOT_STYLES

_band = comma_pair(float, "LOW,HIGH in Hz (e.g. 0,40)")


def _column(text: str):
    """One column: a 0-based index or a header name (empty: a ValueError)."""
    if not text:
        raise ValueError("empty column")
    return int(text) if text.isdigit() else text


_columns = comma_pair(_column, "COMMAND,MEASURED (indices or names)")


def register(subparsers) -> None:
    p = add_command(
        subparsers,
        "identify",
        description="Estimate the displacement transfer function (H1, Welch) of test records "
        "and fit a stable rational model (Levy/SK start, CasADi refinement).",
    )
    p.add_argument(
        "records",
        metavar="RECORD",
        nargs="+",
        help="CSV (command, measured columns) or .npy (N x 2) test record",
    )
    p.add_argument("--fs", type=positive_float, required=True, help="sampling rate in Hz")
    p.add_argument("--poles", type=int, required=True, help="number of poles of the model")
    p.add_argument("--zeros", type=int, default=0, help="number of zeros (default 0)")
    p.add_argument(
        "--band",
        type=_band,
        default=(0.0, 40.0),
        metavar="LOW,HIGH",
        help="fitted band in Hz (default 0,40)",
    )
    p.add_argument(
        "--segment",
        type=int,
        help="Welch segment length in samples (default: power of two nearest 2 s)",
    )
    p.add_argument("--window", default="hann", help="Welch window (default hann)")
    p.add_argument(
        "--weighting",
        choices=("coherence", "none"),
        default="coherence",
        help="fit weights (default coherence)",
    )
    p.add_argument("--dc-gain", type=float, metavar="G", help="impose the DC gain G(0) = G")
    p.add_argument(
        "--average",
        action="store_true",
        help="also fit one model to the records' averaged frequency response",
    )
    p.add_argument(
        "--label",
        action="append",
        metavar="LABEL",
        help="specimen condition of each record, in order (default: file stems)",
    )
    p.add_argument(
        "--columns",
        type=_columns,
        metavar="C,M",
        help="command and measured columns (0-based indices or header names)",
    )
    p.add_argument("--name", help="model name (default: the label, or 'avg' with --average)")
    p.add_argument("--plot", metavar="FILE", help="write a Fig. 8 style plot (.png, .svg, .pdf)")
    p.add_argument(
        "--plot-format",
        choices=PLOT_FORMATS,
        help="format of --plot (default: from its suffix, else png)",
    )
    p.add_argument("--dpi", type=int, help="resolution of --plot (default 120)")
    p.add_argument(
        "--plot-style",
        choices=PLOT_STYLES,
        help="paper: linear axes as in the paper (default); bode: dB, log frequency",
    )
    p.add_argument(
        "--plant-out",
        metavar="FILE.toml",
        help="write the model as a plant TOML ([plant] num/den) for design files",
    )
    p.add_argument(
        "--frf-out",
        metavar="FILE.csv",
        help="write the measured (or averaged) frequency response as CSV "
        "(freq_hz,re,im,coherence; readable by ffgen fit --frf)",
    )
    p.add_argument("--force", action="store_true", help="replace output files that exist")
    add_format_argument(p)
    p.set_defaults(run=run_in("identify"))
