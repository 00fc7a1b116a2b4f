"""``ffgen rths``: the RTHS benchmark loop (Silva et al. 2020) with ffgen's controllers.

Exit status: 0 when every run completed within the actuator's capacity, 3 when some run
failed (capacity exceeded or diverged: the results are still printed, with the failures),
2 on bad input (one line on stderr, nothing run or written).
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import replace
from pathlib import Path

from ffgen import rths
from ffgen.cli.adaptive_options import adaptive_kwargs
from ffgen.cli.common import emit, spec_from_args
from ffgen.cli.fit import fit_from_spec
from ffgen.config.rths_files import is_external_file, read_external, read_frame
from ffgen.errors import RTHSError
from ffgen.progress import show_progress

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
    spec = spec_from_args(
        argparse.Namespace(
            model=path,
            fs=None,
            method=args.method,
            accuracy=args.accuracy,
            discretization=args.discretization,
            prewarp=None,
            zpetc=args.zpetc,
            lowpass_order=args.lowpass_order,
            lowpass_cutoff=args.lowpass_cutoff,
            name=None,
        )
    )
    return fit_from_spec(spec) if spec.fit is not None else spec.design()


def _controller(token: str, args):
    token = token.strip()
    base, suffix = token, None
    for tail in ("+pi", "+lqg"):
        if token.endswith(tail):
            base, suffix = token[: -len(tail)].strip(), tail[1:]
    if _is_adaptive(base):
        if suffix or args.feedback != "none":
            raise RTHSError(f"controller {token!r}: the adaptive feedforward takes no feedback")
        return rths.controller(base, adaptive_options=adaptive_kwargs(args))
    if base.lower() in ("sample", "ideal"):  # --feedback is for feedforward controllers
        return rths.controller(token)
    if base.lower() == "auto":
        return _auto(suffix, args)
    feedback = suffix or (None if args.feedback == "none" else args.feedback)
    label = token if suffix or not feedback else f"{token}+{feedback}"
    pi = {"pi_gains": args.pi} if args.pi else {}
    if base.lower().endswith(".toml"):
        return rths.feedforward(_from_file(base, args), feedback, label=label, **pi)
    ctrl = rths.controller(base, feedback, **pi, **_design_options(args))
    return replace(ctrl, label=label)


def _auto(feedback, args):
    """The chooser's controller (ffgen.rths.auto); its table goes with the results."""
    from ffgen.rths.auto import choose

    setup = rths.make_setup(
        args.case,
        read_frame(args.frame) if args.frame else None,
        args.motion,
        args.intensity,
        not args.no_noise,
        not args.no_quantization,
        args.seed,
    )
    choice = choose(
        setup, feedbacks=(feedback,) if feedback else (None, "pi", "lqg"), seed=args.seed
    )
    args.auto_choices = getattr(args, "auto_choices", []) + [choice]
    return choice.controller


def _is_adaptive(token: str) -> bool:
    return token.strip().lower().partition(":")[0] == "adaptive"


def _adaptive_tokens(args, tokens: list) -> list:
    """``--adaptive`` alone means ``--controller adaptive``; tuning needs such a controller."""
    if args.adaptive and not args.compare and args.controller == "sample":
        tokens = ["adaptive"]
    adaptive = any(_is_adaptive(t.partition("+")[0]) for t in tokens)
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
    tokens = [
        t for t in (args.compare.split(",") if args.compare else [args.controller]) if t.strip()
    ]
    if not tokens:
        raise RTHSError("--compare needs at least one controller")
    tokens = _adaptive_tokens(args, tokens)
    controllers = [_controller(t, args) for t in tokens]
    if args.out:
        _check_out(args.out)
    progress = show_progress(args.format)
    result = rths.evaluate(
        controllers,
        case=args.case,
        frame=read_frame(args.frame) if args.frame else None,
        motion=args.motion,
        intensity=args.intensity,
        noise=not args.no_noise,
        quantization=not args.no_quantization,
        seed=args.seed,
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
    choices = getattr(args, "auto_choices", [])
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
