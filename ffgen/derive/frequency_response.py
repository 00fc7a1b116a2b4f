"""Frequency responses of models at given frequencies, kept as a name for existing imports.

The one implementation lives in :mod:`ffgen.lti` (frequencies in Hz; continuous ``num``,
``den`` in descending powers of s; discrete ``b``, ``a`` in ascending powers of z^-1):

* :func:`continuous_response`: N(s)/D(s) at s = j 2 pi f (a :class:`~ffgen.derive.plant.Plant`,
  a continuous target, an identified model);
* :func:`discrete_response`: B(z^-1)/A(z^-1) at z = e^{j 2 pi f / fs} (a
  :class:`~ffgen.derive.feedforward.DiscreteFeedforward`, a fitted filter);
* :func:`state_space_response`: C (zI - A)^-1 B + D at z = e^{j 2 pi f / fs} (a sampled plant,
  a feedback compensator).
"""

from __future__ import annotations

from ffgen.lti import continuous_response, discrete_response, state_space_response

__all__ = ["continuous_response", "discrete_response", "state_space_response"]
