"""The build file ``<name>.mk`` of a C unit: one object per source, host and PowerPC, with the
flags that keep the bits (template ``c/build.mk.j2``)."""

from __future__ import annotations

from ffgen.backends.layout import rewrap_comments
from ffgen.backends.templating import render_template

BUILD_TEMPLATE = "c/build.mk.j2"


def build_file(name: str, units, banner) -> str:
    """The text of ``<name>.mk``, which compiles ``<unit>.c`` for every unit of ``units``.

    Parameters
    ----------
    name : str
        The name of the build file (``<name>.mk``), the first unit's as a rule.
    units : sequence of str
        The C units to build, each ``<unit>.c`` with its header ``<unit>.h`` (every object
        depends on every header: the units include one another).
    banner : sequence of str
        The banner lines, each printed as a ``#`` comment.
    """
    units = list(units)
    text = render_template(
        BUILD_TEMPLATE,
        name=name,
        banner=list(banner),
        units=units,
        sources=[f"{u}.c" for u in units],
        headers=[f"{u}.h" for u in units],
        objects=[f"{u}.o" for u in units],
        ppc_objects=[f"{u}_ppc.o" for u in units],
    )
    return rewrap_comments(text)
