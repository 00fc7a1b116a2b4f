"""Code generators: one module per target, each with ``render(ff, **options) -> {filename: text}``.

Targets: ``c`` (standalone C core), ``sfunction`` (Simulink Level-2 C MEX S-function),
``python`` (standard-library Python module), ``mex`` (MATLAB/Octave MEX gateway).
"""

TARGETS = {
    "c": "ffgen.backends.c",
    "sfunction": "ffgen.backends.sfunction",
    "python": "ffgen.backends.python",
    "mex": "ffgen.backends.mex",
}

from ffgen.backends.base import generate, resolve_targets
