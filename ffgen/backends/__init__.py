"""Code generation (:mod:`ffgen.backends`): a registry of (controller kind x target), one
printer per language, templates per language.

Targets: ``c`` (standalone C core), ``sfunction`` (Simulink Level-2 C MEX S-function),
``python`` (standard-library Python module), ``mex`` (MATLAB/Octave MEX gateway), ``fmu``
(FMI 2.0 co-simulation unit). Kinds: ``feedforward``, ``sourced``, ``bank``, ``adaptive``,
``lqg``, ``feedforward_lqg`` and ``mimo``. :mod:`ffgen.backends.registry` lists them,
:mod:`ffgen.backends.protocol` says what an entry is, :mod:`ffgen.backends.generate` renders
and writes any registered controller. The names below load their module on first use, except
``generate``: it shares its name with the module :mod:`ffgen.backends.generate`, which an
import would bind in its place, so it is imported here (and with it Jinja2).

Generating code
---------------
   generate              -- render a controller for the targets and write the files, all or none
   render_files          -- {file name: text} of a controller for the targets, nothing written
   render_bank_files     -- one C unit for several designs, switched at run time
   resolve_targets       -- a target list checked, with the targets it implies
   TARGETS               -- the target names, in the order files are rendered
   checked_report        -- the precision report of a design, refused beyond its bounds

Controllers made here
---------------------
   Bank                  -- labelled designs in one unit, switched with <name>_select
   make_bank             -- a Bank of labelled designs, checked

The registry
------------
   REGISTRY              -- every (kind, target) generator of the packages listed
   PACKAGES              -- the backend packages, one line each
   extended              -- the registry with further packages for a with block
   Target                -- a target: its name, printer and required targets
   Kind                  -- a controller kind: its check before rendering
   Generator             -- one (kind, target) cell: its render function and templates
   Registry              -- the lookup of generators by kind and target
   PRECISIONS            -- the arithmetic of the C code: double or float
   REALIZATIONS          -- how a step is evaluated: direct or difference form
"""

from ffgen.backends.generate import generate  # eager: the name of a submodule (see above)
from ffgen.lazy import attach

_getattr, __dir__, __all__ = attach(
    __name__,
    {
        "generate": (
            "render_files",
            "render_bank_files",
            "resolve_targets",
            "TARGETS",
            "checked_report",
        ),
        "bank": ("Bank", "make_bank"),
        "registry": ("REGISTRY", "PACKAGES", "extended"),
        "protocol": ("Target", "Kind", "Generator", "Registry"),
        "checks": ("PRECISIONS", "REALIZATIONS"),
    },
)
__all__ = ["generate", *__all__]
__getattr__ = _getattr
