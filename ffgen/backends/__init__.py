"""Code generators: a registry of (controller kind x target), one printer per language.

Targets: ``c`` (standalone C core), ``sfunction`` (Simulink Level-2 C MEX S-function),
``python`` (standard-library Python module), ``mex`` (MATLAB/Octave MEX gateway), ``fmu``
(FMI 2.0 co-simulation unit). Kinds: ``feedforward``, ``sourced``, ``bank``, ``adaptive``,
``lqg`` and ``feedforward_lqg``. :mod:`ffgen.backends.registry` lists them,
:mod:`ffgen.backends.protocol` says what an entry is, :mod:`ffgen.backends.generate` renders
and writes any registered controller (:func:`render_files`).
"""

from ffgen.backends.generate import TARGETS, generate, render_files, resolve_targets

__all__ = ["TARGETS", "generate", "render_files", "resolve_targets"]
