"""Typed exceptions of ffgen.

Every error a user can cause by bad input derives from :class:`FFGenError`; the CLI turns it
into one line on stderr and exit status 2. Each class also derives from the builtin exception
that best describes it, so ``except ValueError`` keeps working for scripts.
"""


class FFGenError(Exception):
    """Base class of every user-facing ffgen error."""


class ModelError(FFGenError, ValueError):
    """A plant model is malformed (bad coefficients, degenerate polynomial, ...)."""


class ModelSyntaxError(ModelError):
    """A model expression string does not follow the grammar."""


class UnknownModelError(ModelError, KeyError):
    """A built-in model name is not known."""

    def __str__(self):  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class DesignError(FFGenError, ValueError):
    """A design request cannot be met (bad fs, accuracy, RHP zeros without ZPETC, ...)."""


class StencilError(DesignError):
    """A finite-difference stencil was asked for outside what its method provides."""


class DesignFileError(FFGenError, ValueError):
    """A TOML design file is unreadable or does not follow the schema."""


class CodegenError(FFGenError, ValueError):
    """Code generation was refused (bad name, unwritable folder, differing file, ...)."""


class LTIError(FFGenError, ValueError):
    """An LTI computation was given an ill-posed system (improper, a[0] = 0, bad filter order
    or cut-off, ...)."""


class FitError(FFGenError, ValueError):
    """A discrete fit is ill-posed, infeasible or did not converge."""


class DataFileError(FFGenError, ValueError):
    """A user data file (reference, record, FRF) is malformed."""


class EvaluationError(FFGenError, ValueError):
    """A tracking simulation or report request is ill-posed."""


class PrecisionError(EvaluationError, CodegenError):
    """A design's arithmetic is not precise enough for the requested type (float refused),
    or the precision report's assumptions are invalid; a refusal of code generation too."""


class IdentificationError(FFGenError, ValueError):
    """System identification from a test record is ill-posed or failed."""


class RTHSError(FFGenError, ValueError):
    """An RTHS benchmark run is ill-posed (case, ground motion, frame, controller, executor)."""


class FFGenWarning(UserWarning):
    """Something the user should know that does not stop the work (e.g. an unstable pole)."""
