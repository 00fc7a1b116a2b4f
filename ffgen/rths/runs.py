"""One evaluated run: the loop, the reference, J1-J9, the ideal floor and the failure record.

:func:`run_task` is what an executor (local processes or Dask workers) runs: a
:class:`Task` holds only picklable values (the frame, the record, the controller's sources),
and the result is a plain dict, so the same task gives the same bytes wherever it runs.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from ffgen.errors import RTHSError
from ffgen.rths.evaluation import criteria
from ffgen.rths.frames import Frame, GroundMotion
from ffgen.rths.loop import run_loop
from ffgen.rths.model import (
    CAPACITY_N,
    FS,
    Parameters,
    loop_model,
    reference_response,
    sensor_noise,
)

__all__ = ["Setup", "Task", "run_task", "shared_inputs", "prime_inputs", "finite_or_none"]


@dataclass(frozen=True, eq=False)
class Setup:
    """What every run of a benchmark shares (validated by :func:`ffgen.rths.benchmark.run`)."""

    frame: Frame
    motion: GroundMotion
    intensity: float = 0.4
    noise: bool = True
    quantization: bool = True
    seed: int = 0

    @property
    def steps(self) -> int:
        return self.motion.steps(FS)

    def key(self) -> tuple:
        return (self.frame.key(), self.motion.key(), self.intensity)


@dataclass(frozen=True, eq=False)
class Task:
    """One run of one controller: run index (0 nominal), plant parameters, code path."""

    setup: Setup
    code: object  # ControllerCode
    index: int
    params: Parameters
    kind: str  # "c" or "python"
    ideal: bool
    traces: bool = False  # return the time histories (for figures)


_CACHE_LOCK = threading.Lock()
_INPUTS: dict = {}
_CACHE_SIZE = 8


def shared_inputs(setup: Setup):
    """Ground acceleration at 4096 Hz and the reference response of ``setup``, once per process.

    Parameters
    ----------
    setup : Setup
        The run's settings (frame, motion, intensity).

    Returns
    -------
    ag, xr : ndarray
        The sampled ground acceleration (n + 1) and the reference floor displacements (n x 3).
    """
    key = setup.key()
    with _CACHE_LOCK:
        if key not in _INPUTS:
            ag = setup.motion.sampled(FS, setup.intensity)
            xr = reference_response(setup.frame, ag[:-1])
            _store(key, (ag, xr))
        return _INPUTS[key]


def prime_inputs(setup: Setup, ag, xr) -> None:
    """Give this process the shared inputs of ``setup`` computed elsewhere (a worker gets the
    parent's instead of computing the reference response again).

    Parameters
    ----------
    setup : Setup
        The run's settings.
    ag, xr : ndarray
        What :func:`shared_inputs` gives for it.
    """
    with _CACHE_LOCK:
        _store(setup.key(), (ag, xr))


def _store(key, value) -> None:
    if len(_INPUTS) > _CACHE_SIZE:
        _INPUTS.clear()
    _INPUTS[key] = value


def finite_or_none(value):
    """A float for JSON: None when it is not finite.

    Parameters
    ----------
    value : float
        A number.
    """
    value = float(value)
    return value if math.isfinite(value) else None


def run_task(task: Task) -> dict:
    """Run and evaluate one task; a failure (capacity, divergence) is a result, not an error.

    Parameters
    ----------
    task : Task
        The run: setup, controller code, plant, code path.
    """
    setup = task.setup
    ag, xr = shared_inputs(setup)
    n = ag.size - 1
    record = {
        "run": task.index,
        "params": task.params.to_dict(),
        "J": None,
        "peak_force_N": None,
        "saturation": {"ad": 0, "da": 0},
        "failed": False,
        "failure": None,
    }
    try:
        model = loop_model(setup.frame, task.params)
    except RTHSError as exc:  # a perturbed draw can leave no valid partition
        record.update(failed=True, failure={"reason": str(exc), "time_s": 0.0})
        return record
    nx, nf = sensor_noise(n, setup.seed, task.index, enabled=setup.noise)
    raw = run_loop(
        task.code,
        model,
        ag,
        nx,
        nf,
        kind=task.kind,
        ideal=task.ideal,
        quantize=setup.quantization,
        capacity=CAPACITY_N,
    )
    record["saturation"] = {"ad": raw["ad_clips"], "da": raw["da_clips"]}
    trace = raw.get("trace")  # an adaptive controller: theta, updates, clipped per sample
    theta = None if trace is None else trace[:, :-2]
    if trace is not None:
        last = trace[-1] if len(trace) else [0.0, 0.0]
        record["adaptive"] = {
            "updates": int(last[-2]),
            "clipped": int(last[-1]),
            "theta_end": [float(v) for v in theta[-1]] if len(theta) else None,
        }
    force = raw["force"]
    if raw["bad"] >= 0:
        record.update(
            failed=True,
            failure={"reason": "diverged (a non-finite value)", "time_s": raw["bad"] / FS},
        )
    else:
        record["J"] = [finite_or_none(v) for v in criteria(raw["xm"], raw["y"], xr, model.floor)]
        record["peak_force_N"] = finite_or_none(np.max(np.abs(force)))
        if raw["over"] >= 0:
            record.update(
                failed=True,
                failure={
                    "reason": f"actuator capacity {CAPACITY_N:g} N exceeded",
                    "time_s": raw["over"] / FS,
                },
            )
    if task.traces:
        m = raw["xm"].size
        record["traces"] = {
            "t": np.arange(m) / FS,
            "y": raw["y"],
            "xm": raw["xm"],
            "xr": xr[:m],
            "u": raw["u"],
            "force": force,
            "va": raw["va"],
            "floor": model.floor,
        }
        if theta is not None:
            record["traces"]["theta"] = theta
    return record
