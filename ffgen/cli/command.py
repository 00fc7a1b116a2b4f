"""``ffgen command REFERENCE --model MODEL --fs FS --out cmd.csv``: the feedforward command
for a trajectory known in advance, with smooth non-causal derivatives
(:func:`ffgen.analysis.offline.offline_command`).

The CSV has one row per reference sample: ``t_s``, ``x_m`` (the band-limited reference the
plant follows), ``dx1`` .. ``dxK`` (its derivatives up to the plant's relative degree) and
``u`` (the command). Exit status 0, or 2 on bad input (one line on stderr, nothing written):
an unreadable or non-finite reference, one not at rest at its ends, a bad model, cut-off or
converter.
"""

from __future__ import annotations

import io

import numpy as np

from ffgen.analysis.input_noise import Converter, white_rms
from ffgen.analysis.offline import offline_command
from ffgen.analysis.signals import read_reference
from ffgen.cli.common import emit
from ffgen.derive.plant import as_plant
from ffgen.errors import EvaluationError
from ffgen.files.atomic import check_output, write_atomic


def _plant(model: str):
    if model.strip().lower() == "rths":
        from ffgen.rths.model import control_plant  # the benchmark's data: only when asked

        return control_plant()
    return as_plant(model)


def run(args) -> int:
    converter = None
    if args.da_bits is not None or args.da_range is not None:
        converter = Converter(
            bits=args.da_bits if args.da_bits is not None else 16,
            full_scale=10.0 if args.da_range is None else args.da_range,
        )
    check_output(args.out, force=args.force, inputs=[args.reference], error=EvaluationError)
    plant = _plant(args.model)
    x = read_reference(args.reference)
    cmd = offline_command(plant, x, args.fs, cutoff_hz=args.cutoff, tolerance=args.tolerance)
    summary = cmd.summary()
    summary.update(reference=str(args.reference), model=plant.name, out=str(args.out))
    if converter is not None:
        summary["da"] = {
            "bits": converter.bits,
            "full_scale": converter.full_scale,
            "quantization_rms": white_rms(converter.interval),
            "peak_share": cmd.peak_command / converter.full_scale,
        }
        if cmd.peak_command > converter.full_scale:
            raise EvaluationError(
                f"the command peaks at {cmd.peak_command:.4g}, beyond the D/A "
                f"range +-{converter.full_scale:g}; nothing written"
            )
    write_atomic(args.out, _csv(cmd), error=EvaluationError)
    emit(summary, _text(summary), args.format)
    return 0


CSV_BLOCK = 65536
"""Rows formatted at a time: the CSV of a 5e7-sample command streams to disk."""


def _csv(cmd):
    """The command file's text, block by block (a generator of str)."""
    cols = ["t_s", "x_m"] + [f"dx{k}" for k in range(1, cmd.derivatives.shape[0] + 1)] + ["u"]
    yield ",".join(cols) + "\n"
    columns = [cmd.t, cmd.x, *cmd.derivatives, cmd.u]
    for start in range(0, cmd.t.size, CSV_BLOCK):
        block = np.column_stack([c[start : start + CSV_BLOCK] for c in columns])
        buf = io.StringIO()
        np.savetxt(buf, block, delimiter=",", fmt="%.17g")
        yield buf.getvalue()


def _text(s: dict) -> str:
    e = s["error"]
    lines = [
        f"wrote {s['out']}: {s['samples']} samples at {s['fs']:g} Hz, model {s['model']}",
        f"method: {s['method']}",
        f"band limit: 1 up to {s['cutoff_hz']:g} Hz, 0 from {s['rolloff_end_hz']:g} Hz",
        f"error bound (exact model): the band-limit residual, RMS {e['band_residual_rms']:.3g}"
        f" m, peak {e['band_residual_peak']:.3g} m (reference RMS {e['reference_rms']:.3g} m)",
        f"check (plant simulated with the command written): RMS "
        f"{e['simulated_rms_error']:.3g} m, peak {e['simulated_peak_error']:.3g} m",
        f"peak command: {s['peak_command']:.6g}",
    ]
    if "da" in s:
        d = s["da"]
        lines.append(
            f"D/A: {d['bits']} bits, +-{d['full_scale']:g}: quantization "
            f"{d['quantization_rms']:.3g} RMS, peak at {100 * d['peak_share']:.1f}% of "
            "the range"
        )
    return "\n".join(lines)
