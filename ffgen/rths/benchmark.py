"""The benchmark: controllers x (nominal + perturbed plants) on one frame and ground motion.

:func:`evaluate` validates everything first (nothing runs on bad input), builds each
controller's code once, runs the nominal plant here (with time histories for figures) and
the perturbed plants on the chosen executor, and adds the ideal transfer system's J2 and J4
of the same run (same plant, same noise) for the ratios J2/J2_ideal and J4/J4_ideal.

Examples
--------
>>> result = evaluate(["sample"], case=1, motion="elcentro")
>>> nominal = result.controllers[0]["nominal"]
>>> round(nominal["J"][1], 1), round(nominal["J2_ratio"], 1), nominal["failed"]
(10.4, 4.1, False)
"""

from __future__ import annotations

import math
import numbers
import re
import warnings
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from ffgen.errors import FFGenWarning, RTHSError
from ffgen.rths import controllers as ctl
from ffgen.rths import native
from ffgen.rths.evaluation import J_NAMES, summarize
from ffgen.rths.executors import check_executor, connect_dask, map_tasks
from ffgen.rths.frames import Frame, load_case, load_motion
from ffgen.rths.kinds.feedforward import design_controller
from ffgen.rths.loop import CODES
from ffgen.rths.model import FS, NOMINAL, Parameters, draw_parameters, partition
from ffgen.rths.names import NameOptions, resolve
from ffgen.rths.runs import Setup, Task, run_task
from ffgen.rths.table import text_table

__all__ = ["evaluate", "Benchmark", "controller", "design_controller", "make_setup"]

MAX_PERTURBED = 10000


def controller(
    spec,
    feedback: str | None = None,
    *,
    pi_gains=ctl.PI_GAINS,
    adaptive_options=None,
    setup=None,
    load=None,
    **design_options,
) -> ctl.Controller:
    """A loop controller from what a user names (the grammar of :mod:`ffgen.rths.names`).

    Parameters
    ----------
    spec : str, Controller or design
        A Controller (returned as it is); a design (DiscreteFeedforward, SourcedFeedforward,
        AdaptiveFeedforward); or a name: ``"sample"``, ``"ideal"``, ``"plant"`` (a design of
        the nominal control plant with ``design_options``), ``"bdmN"`` (BDM of accuracy N of
        it), ``"cdm"``, a built-in model name or an expression in s (designed at 4096 Hz),
        ``"adaptive"`` or ``"adaptive:MODEL"`` (:func:`ffgen.rths.adaptive_loop.loop_adaptive`
        on the nominal plant or MODEL), ``"auto"`` (:func:`ffgen.rths.auto.choose` for
        ``setup``); a suffix ``+pi`` or ``+lqg`` adds feedback.
    feedback : {None, "pi", "lqg"}
        Default feedback of the kinds that take one (feedforward, auto), when the name has no
        suffix; the others ignore it.
    pi_gains : (float, float)
        Kp, Ki of the PI feedback.
    adaptive_options : dict, optional
        ``design_adaptive`` keywords for an adaptive controller.
    setup : Setup, optional
        The run an ``auto`` controller is chosen for (default: :func:`make_setup`'s).
    load : callable, optional
        ``load(name)`` -> a design read from a file, or None (then the name is a model).
    **design_options
        ``ffgen.design`` keywords for a feedforward named by a model.
    """
    options = NameOptions(
        feedback=feedback,
        pi_gains=pi_gains,
        design_options=design_options,
        adaptive_options=dict(adaptive_options or {}),
        setup=setup,
        load=load,
    )
    return resolve(spec, options)


def make_setup(
    case=1, frame=None, motion="elcentro", intensity=0.4, noise=True, quantization=True, seed=0
) -> Setup:
    """The validated settings shared by every run (RTHSError on bad input).

    Parameters
    ----------
    case : int
        Partitioning case 1-4 (when ``frame`` is None).
    frame : Frame, optional
        A frame instead of a case.
    motion : str, Path or GroundMotion
        "elcentro", "kobe", "morgan" or a file in the benchmark's layout.
    intensity : float
        Scale of the ground acceleration (positive).
    noise : bool
        Sensor noise.
    quantization : bool
        18-bit quantization of the converters.
    seed : int
        Seeds the perturbed plants and each run's noise (>= 0).
    """
    if frame is None:
        frame_obj = load_case(case)
    elif isinstance(frame, Frame):
        frame_obj = frame
    else:
        raise RTHSError(
            f"frame must be a Frame (read a frame file with "
            f"ffgen.config.rths_files.read_frame), got {frame!r}"
        )
    motion_obj = load_motion(motion)
    if (
        isinstance(intensity, bool)
        or not isinstance(intensity, numbers.Real)
        or not math.isfinite(intensity)
        or intensity <= 0
    ):
        raise RTHSError(f"intensity must be a positive finite number, got {intensity!r}")
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise RTHSError(f"seed must be an integer >= 0, got {seed!r}")
    setup = Setup(
        frame_obj, motion_obj, float(intensity), bool(noise), bool(quantization), int(seed)
    )
    partition(frame_obj, NOMINAL)  # refuses a frame the specimen leaves indefinite
    return setup


@dataclass
class Benchmark:
    """Result of :func:`evaluate`: settings, one result per controller, nominal traces."""

    settings: dict
    controllers: list
    traces: dict = field(default_factory=dict, repr=False)

    @property
    def any_failed(self) -> bool:
        return any(c["summary"]["failed"] for c in self.controllers)

    def to_dict(self) -> dict:
        """JSON-ready: one controller's keys at the top level, or ``controllers`` (several)."""
        out = dict(self.settings)
        if len(self.controllers) == 1:
            out.update(self.controllers[0])
        else:
            out["controllers"] = self.controllers
        return out

    def text(self) -> str:
        """The table of J1-J9, the ratios, peak force, saturation and failures."""
        return text_table(self)


def _check_code(code: str) -> str:
    if code not in ("auto",) + CODES:
        raise RTHSError(f"unknown code {code!r}; choose auto, c or python")
    if code == "c" and not native.available():
        raise RTHSError("code 'c' needs a C compiler (cc/gcc or $CC) and cffi")
    if code == "auto":
        return "c" if native.available() else "python"
    return code


def _build(ctrl: ctl.Controller, path: str):
    """The controller's code and the path it runs on (auto: C unless the build fails)."""
    code = ctrl.code()
    if path == "c":
        try:
            native.load(code)
        except RTHSError as exc:
            warnings.warn(
                f"{exc}; running the generated Python instead", FFGenWarning, stacklevel=3
            )
            return code, "python"
    return code, path


def evaluate(
    controllers=("sample",),
    *,
    case=1,
    frame=None,
    motion="elcentro",
    intensity=0.4,
    noise=True,
    quantization=True,
    seed=0,
    perturbed=0,
    plants=(),
    jobs=1,
    executor="local",
    scheduler=None,
    code="auto",
    feedback=None,
    progress=False,
    design_options=None,
    adaptive_options=None,
) -> Benchmark:
    """Run the benchmark loop for each controller on the nominal and ``perturbed`` plants.

    Parameters
    ----------
    controllers : sequence
        Anything :func:`controller` takes ("sample", "ideal", a DiscreteFeedforward, "bdm3",
        a model, a Controller); all see the same plants and the same noise.
    case, frame : int, Frame or path
        Case 1-4, or a frame (a :class:`Frame` or a TOML file) instead.
    motion : str or path
        "elcentro", "kobe", "morgan" or a file in the same layout.
    intensity : float
        Scale of the ground acceleration (the benchmark's 0.4).
    noise, quantization : bool
        Sensor noise; 18-bit quantization of the converters (their +-3.8 clipping stays).
    seed : int
        Seeds the perturbed plants and each run's noise.
    perturbed : int
        Perturbed plants drawn from Table 2 (the benchmark asks for at least 20).
    plants : sequence of Parameters
        Named plants (e.g. ``NOMINAL.scaled(k_e=0.5)``) run after the drawn ones, as
        perturbed runs ``perturbed + 1 ...``.
    jobs, executor, scheduler
        ``jobs`` local processes, or ``executor="dask"`` on ``scheduler`` (an address,
        a cluster or a Client; None: a new local cluster of ``jobs`` workers).
    code : {"auto", "c", "python"}
        Run the emitted C (compiled, needs a compiler and cffi) or the emitted Python.
    feedback : {None, "pi", "lqg"}
        Feedback added to every feedforward controller.
    progress : bool
        A progress bar (tqdm) on stderr.
    design_options : dict, optional
        Options of ``ffgen.design`` for controllers named by a model (method, accuracy...).
    adaptive_options : dict, optional
        ``design_adaptive`` keywords for the ``adaptive`` controllers.

    Returns
    -------
    Benchmark
    """
    setup = make_setup(case, frame, motion, intensity, noise, quantization, seed)
    if (
        isinstance(perturbed, bool)
        or not isinstance(perturbed, numbers.Integral)
        or not 0 <= perturbed <= MAX_PERTURBED
    ):
        raise RTHSError(
            f"the number of perturbed runs must be an integer in 0..{MAX_PERTURBED},"
            f" got {perturbed!r}"
        )
    plants = tuple(plants or ())
    if not all(isinstance(p, Parameters) for p in plants):
        raise RTHSError("plants must be ffgen.rths.Parameters (e.g. NOMINAL.scaled(k_e=0.5))")
    if perturbed + len(plants) > MAX_PERTURBED:
        raise RTHSError(f"at most {MAX_PERTURBED} perturbed and named plants")
    jobs = check_executor(executor, jobs)
    path = _check_code(code)
    if isinstance(controllers, str) or not isinstance(controllers, Iterable):
        controllers = [controllers]  # one controller
    specs = [
        controller(
            c,
            feedback,
            adaptive_options=adaptive_options,
            setup=setup,
            **(design_options or {}),
        )
        for c in controllers
    ]
    if not specs:
        raise RTHSError("no controller to run")
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise RTHSError(f"controller names repeat: {', '.join(labels)}")
    client, owned = connect_dask(scheduler, jobs) if executor == "dask" else (None, False)
    try:
        return _evaluate(
            setup, specs, int(perturbed), plants, path, executor, jobs, client, progress
        )
    finally:
        if owned:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()


def _evaluate(setup, specs, drawn, plants, path, executor, jobs, client, progress) -> Benchmark:
    rng = np.random.default_rng([setup.seed, 0])
    params = [NOMINAL] + [draw_parameters(rng) for _ in range(drawn)] + list(plants)
    perturbed = len(params) - 1
    ideal = next((s for s in specs if s.perfect), ctl.ideal())
    runs = [ideal] + [s for s in specs if s is not ideal]
    built = [_build(s, path) for s in runs[1:]]
    # the ideal transfer system calls no controller: it runs in any controller's library
    built.insert(0, built[0] if built else _build(ideal, path))
    nominal = {
        s.label: run_task(Task(setup, code, 0, NOMINAL, k, s.perfect, True))
        for s, (code, k) in zip(runs, built)
    }
    tasks = [
        Task(setup, code, i, params[i], k, s.perfect)
        for s, (code, k) in zip(runs, built)
        for i in range(1, perturbed + 1)
    ]
    done = map_tasks(tasks, executor, jobs, client, progress)
    by_label = {
        s.label: [nominal[s.label]] + done[j * perturbed : (j + 1) * perturbed]
        for j, s in enumerate(runs)
    }
    floor = by_label[ideal.label]
    traces = {}
    results = []
    for spec, (_, k) in zip(runs, built):
        records = by_label[spec.label]
        for record, base in zip(records, floor):
            _ratios(record, base)
        traces[spec.label] = records[0].pop("traces", None)
        if spec in specs:
            results.append(
                (
                    specs.index(spec),
                    {
                        "controller": spec.label,
                        "code": k,
                        # the ideal system runs in another controller's library
                        "structure": spec.structure,
                        "nominal": records[0],
                        "perturbed": records[1:],
                        "summary": summarize(records),
                        **spec.record(),
                    },
                )
            )
    results = [r for _, r in sorted(results, key=lambda item: item[0])]
    settings = {
        "benchmark": "RTHS benchmark (Silva et al. 2020), virtual loop of ffgen.rths",
        "case": _case_label(setup),
        "frame": setup.frame.name,
        "specimen_floor": setup.frame.floor,
        "motion": setup.motion.name,
        "intensity": setup.intensity,
        "noise": setup.noise,
        "quantization": setup.quantization,
        "seed": setup.seed,
        "fs": FS,
        "steps": setup.steps,
        "perturbed_runs": perturbed,
        "J_names": list(J_NAMES),
    }
    return Benchmark(
        settings, results, {label: traces[label] for label in [s.label for s in specs]}
    )


def _case_label(setup):
    name = setup.frame.name
    return int(name.split()[1]) if re.fullmatch(r"case [1-4]", name) else name


def _ratios(record: dict, base: dict) -> None:
    """J2/J2_ideal and J4/J4_ideal of the same run (None where undefined)."""
    ideal_j = base.get("J")
    record["J2_ideal"] = ideal_j[1] if ideal_j else None
    record["J4_ideal"] = ideal_j[3] if ideal_j else None
    for key, i in (("J2_ratio", 1), ("J4_ratio", 3)):
        value = None
        if record["J"] is not None and ideal_j and ideal_j[i] and record["J"][i] is not None:
            value = record["J"][i] / ideal_j[i]
        record[key] = value
