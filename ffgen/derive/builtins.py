"""The built-in plant models, by name: Eqs. 38-40 of the paper and the Fig. 5 example.

Eqs. 38-40 were identified with the MR damper at 0.0 A, 2.5 A and their average; for Fig. 5
the paper gives the feedforward coefficients G_FF = a0 + a1 s + a2 s^2 + a3 s^3, so the plant
is 1/(a3 s^3 + a2 s^2 + a1 s + a0). Each model is kept as the model string the paper prints;
:meth:`ffgen.derive.plant.Plant.builtin` parses it.

Examples
--------
>>> builtin_names()
['0.0A', '2.5A', 'avgA', 'fig5']
>>> builtin_model("AVGA")[:2]
('avgA', '1.600e7/((s+151.7)*(s^2+250.4*s+1.061e5))')
"""

from __future__ import annotations

from ffgen.errors import UnknownModelError

__all__ = ["BUILTIN_MODELS", "builtin_names", "builtin_model", "is_builtin"]

BUILTIN_MODELS = {  # name: (model string, where it comes from)
    "0.0A": ("1.730e7/((s+182.7)*(s^2+225.3*s+9.499e4))", "Eq. 38 (MR damper at 0.0 A)"),
    "2.5A": ("1.613e7/((s+134.2)*(s^2+324.6*s+1.211e5))", "Eq. 39 (MR damper at 2.5 A)"),
    "avgA": ("1.600e7/((s+151.7)*(s^2+250.4*s+1.061e5))", "Eq. 40 (average of 0.0 A and 2.5 A)"),
    "fig5": (
        "1/(6.210e-8*s^3 + 2.497e-5*s^2 + 8.950e-3*s + 1.000)",
        "Fig. 5 example (a0 = 1.000, a1 = 8.950e-3, a2 = 2.497e-5, a3 = 6.210e-8)",
    ),
}


def builtin_names() -> list[str]:
    """Names accepted by :meth:`~ffgen.derive.plant.Plant.builtin`."""
    return list(BUILTIN_MODELS)


def is_builtin(name: str) -> bool:
    """True when ``name`` (case-insensitive, surrounding blanks ignored) is a built-in model.

    Parameters
    ----------
    name : str
        The name to look up.
    """
    return _canonical(name) is not None


def builtin_model(name: str) -> tuple[str, str, str]:
    """``(name as listed, model string, source)`` of a built-in model (case-insensitive).

    Raises :class:`~ffgen.errors.UnknownModelError`, listing the known names, for any other.

    Parameters
    ----------
    name : str
        A built-in model's name, in any case ("avga" finds "avgA").
    """
    known = _canonical(name)
    if known is None:
        raise UnknownModelError(
            f"unknown model {name!r}; built-in models are: " + ", ".join(BUILTIN_MODELS)
        )
    text, source = BUILTIN_MODELS[known]
    return known, text, source


def _canonical(name: str) -> str | None:
    key = name.strip().lower()
    return next((known for known in BUILTIN_MODELS if known.lower() == key), None)
