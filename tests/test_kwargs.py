"""Unknown keyword arguments are refused: a misspelt option must not be ignored silently.

Like python-control's ``control/tests/kwargs_test.py``: every public function (or method of a
public class) that takes ``**kwargs`` has an entry in :data:`KWARG_CALLS`, which calls it with
an unknown keyword and expects a TypeError naming it; a new such function without an entry
fails :func:`test_every_kwargs_function_has_a_check`.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import numpy as np
import pytest

import ffgen


def _public_kwargs_functions() -> set:
    """``module.name`` (or ``module.Class.method``) of the public callables with ``**kwargs``."""
    found = set()
    for info in pkgutil.walk_packages(ffgen.__path__, "ffgen."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name, None)
            if getattr(obj, "__module__", None) != module.__name__:
                continue  # re-exported: checked where it is defined
            members = [(name, obj)] if inspect.isfunction(obj) else []
            if inspect.isclass(obj):
                members += [
                    (f"{name}.{key}", getattr(value, "__func__", value))
                    for key, value in vars(obj).items()
                    if not key.startswith("_") or key == "__init__"
                ]
            for label, func in members:
                if not inspect.isfunction(func):
                    continue
                kinds = [p.kind for p in inspect.signature(func).parameters.values()]
                if inspect.Parameter.VAR_KEYWORD in kinds:
                    found.add(f"{module.__name__}.{label}")
    return found


def _run(plant="avgA"):
    from ffgen.analysis import blwn, simulate_tracking

    x = blwn((0, 5), 1e-4, 0.5, seed=0, fs=2000.0)
    return simulate_tracking(ffgen.design(plant, fs=2000.0), plant, x, 2000.0)


def _described(**kwargs):
    import argparse

    from ffgen.cli.common import described_from_args

    return described_from_args(argparse.Namespace(model="avgA"), **kwargs).controller


def _fit_candidate_factory(**kwargs):
    from ffgen.designers.selection import fit_candidate

    return fit_candidate("avgA", 2000.0, "fit", "recipe", **kwargs)[2]()


# name -> a call that passes the keyword arguments it is given (valid ones work: see below)
KWARG_CALLS = {
    "ffgen.designers.selection.fit_candidate": _fit_candidate_factory,
    "ffgen.analysis.simulate.TrackingRun.metrics": lambda **kw: _run().metrics(**kw),
    "ffgen.fit.fitting.fit_fir": lambda **kw: ffgen.fit.fit_fir("avgA", 2000.0, 5, **kw),
    "ffgen.fit.fitting.fit_iir": lambda **kw: ffgen.fit.fit_iir("avgA", 2000.0, 2, 2, **kw),
    "ffgen.rths.adaptive_loop.loop_adaptive": lambda **kw: ffgen.rths.loop_adaptive(**kw),
    "ffgen.rths.kinds.feedforward.design_controller": lambda **kw: ffgen.rths.design_controller(
        **kw
    ),
    "ffgen.backends.generate.render_bank_files": lambda **kw: ffgen.backends.render_bank_files(
        "bank", [ffgen.design("avgA", fs=2000.0)], ["a"], **kw
    ),
    "ffgen.cli.common.described_from_args": lambda **kw: _described(**kw),
    "ffgen.defaults.set_defaults": lambda **kw: ffgen.defaults.set_defaults(**kw),
    "ffgen.rths.benchmark.controller": lambda **kw: ffgen.rths.controller("plant", **kw),
    "ffgen.rths.model.Parameters.scaled": lambda **kw: ffgen.rths.NOMINAL.scaled(**kw),
}
# **kwargs that are open by design: what they accept is not a fixed set of names
OPEN_KWARGS = {
    "ffgen.backends.templating.render_template": "the template's context: any names it uses",
    "ffgen.cli.parsers.add_command": "argparse's add_parser options, passed on",
    "ffgen.controller.Controller.__init__": "typing.Protocol's own __init__",
}
# refused, but not yet with a TypeError: a fix belongs to the module's owner
NOT_TYPE_ERROR = {
    "ffgen.rths.model.Parameters.scaled": "raises RTHSError (an FFGenError) for unknown names",
    "ffgen.defaults.set_defaults": "raises KeyError for a key not in the table, as a dict would",
}
# valid keywords, to show the calls above work when the keyword is known
VALID = {
    "ffgen.analysis.simulate.TrackingRun.metrics": {"fei_exponent": 2.0},
    "ffgen.rths.adaptive_loop.loop_adaptive": {"gain": 0.1},
    "ffgen.rths.kinds.feedforward.design_controller": {"name": "ff_kw"},
    "ffgen.rths.benchmark.controller": {"accuracy": 3},
    "ffgen.rths.model.Parameters.scaled": {"k_e": 0.5},
}


def test_every_kwargs_function_has_a_check():
    found = _public_kwargs_functions()
    assert found, "the search found no **kwargs function at all"
    unchecked = sorted(found - set(KWARG_CALLS) - set(OPEN_KWARGS))
    assert not unchecked, f"add these to KWARG_CALLS (or OPEN_KWARGS with a reason): {unchecked}"
    stale = sorted((set(KWARG_CALLS) | set(OPEN_KWARGS)) - found)
    assert not stale, f"no longer public **kwargs functions: {stale}"


@pytest.mark.parametrize("name", sorted(KWARG_CALLS))
def test_unknown_keyword_is_refused(name):
    call = KWARG_CALLS[name]
    if name in NOT_TYPE_ERROR:
        pytest.xfail(NOT_TYPE_ERROR[name])
    with pytest.raises(TypeError, match="unknown_keyword"):
        call(unknown_keyword=1)


@pytest.mark.parametrize("name", sorted(VALID))
def test_known_keyword_is_accepted(name):
    result = KWARG_CALLS[name](**VALID[name])
    assert result is not None
    if name.endswith("scaled"):  # the factor applies: independent arithmetic
        assert np.isclose(result.k_e, 0.5 * ffgen.rths.NOMINAL.k_e)
