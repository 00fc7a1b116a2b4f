"""The targets ``ffgen generate --target`` knows: one line per backend package."""

from ffgen.backends import c, fmu, mex, python, sfunction

BACKENDS = {
    backend.name: backend
    for backend in (c.BACKEND, sfunction.BACKEND, python.BACKEND, mex.BACKEND, fmu.BACKEND)
}
"""Target name -> :class:`ffgen.backends.base.Backend`, in the order files are rendered."""
