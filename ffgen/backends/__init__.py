"""Code generators: one package per target, each a :class:`~ffgen.backends.base.Backend`.

Targets: ``c`` (standalone C core), ``sfunction`` (Simulink Level-2 C MEX S-function),
``python`` (standard-library Python module), ``mex`` (MATLAB/Octave MEX gateway); ``lqg``
renders the LQG feedback compensator (an :class:`~ffgen.analysis.lqg.LQGController`, not a
feedforward). :mod:`ffgen.backends.registry` lists the targets, :mod:`ffgen.backends.generate`
renders and writes them.
"""

from ffgen.backends.generate import TARGETS, generate, render_files, resolve_targets

__all__ = ["TARGETS", "generate", "render_files", "resolve_targets"]
