"""Design names as C identifiers: validation and defaults.

A design name prefixes every exported C symbol (``<name>_step``, ``<name>_state``, ...), names
the generated files and, upper-cased, the macros (``<NAME>_NB``). It must therefore be a C
identifier that is not a keyword of C89, C99 or C++ (the S-function may be built as C++),
not a reserved identifier (leading underscore), and short enough that ``<name>_reset`` stays
within the 63 significant characters C99 guarantees for internal identifiers.
"""

from __future__ import annotations

import re

from ffgen.errors import CodegenError

__all__ = [
    "C_KEYWORDS",
    "check_name",
    "default_design_name",
    "macro_prefix",
    "MAX_NAME_LENGTH",
]

C89_KEYWORDS = frozenset(
    """
    auto break case char const continue default do double else enum extern float for goto if
    int long register return short signed sizeof static struct switch typedef union unsigned
    void volatile while""".split()
)
C99_KEYWORDS = C89_KEYWORDS | frozenset("inline restrict _Bool _Complex _Imaginary".split())
# Also refused: C11/C23 keywords and C++ keywords a C file compiled as C++ would trip over.
OTHER_RESERVED = frozenset(
    """
    _Alignas _Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local bool true false
    nullptr alignas alignof static_assert thread_local typeof constexpr
    asm catch class delete explicit friend mutable namespace new operator private protected
    public template this throw try typename virtual""".split()
)
C_KEYWORDS = C99_KEYWORDS | OTHER_RESERVED

MAX_NAME_LENGTH = 48
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def check_name(name) -> str:
    """Return ``name`` if it is usable as a design name, else raise :class:`CodegenError`.

    Parameters
    ----------
    name : str
        The design name to check.

    Examples
    --------
    >>> check_name("ff_avgA_bdm2")
    'ff_avgA_bdm2'
    >>> check_name("double")
    Traceback (most recent call last):
    ...
    ffgen.errors.CodegenError: design name 'double' is a C keyword; choose another name
    """
    if not isinstance(name, str) or not name:
        raise CodegenError("design name is empty; give a C identifier such as ff_avgA_bdm2")
    if not _IDENTIFIER.match(name):
        raise CodegenError(
            f"design name {name!r} is not a C identifier "
            "(letters, digits and '_', not starting with a digit)"
        )
    if name in C_KEYWORDS:
        raise CodegenError(f"design name {name!r} is a C keyword; choose another name")
    if name.startswith("_"):
        raise CodegenError(
            f"design name {name!r} starts with '_' (reserved in C); choose another name"
        )
    if len(name) > MAX_NAME_LENGTH:
        raise CodegenError(f"design name {name!r} is longer than {MAX_NAME_LENGTH} characters")
    return name


def default_design_name(plant_name: str, method: str, accuracy: int | None) -> str:
    """The name :func:`ffgen.derive.design.design` gives a design when the user gives none.

    Parameters
    ----------
    plant_name : str
        The plant's name ("0.0A" becomes "0p0A").
    method : str
        The design method.
    accuracy : int or None
        The BDM accuracy order (None: not part of the name).

    Examples
    --------
    >>> default_design_name("0.0A", "cdm", None), default_design_name("avgA", "bdm", 2)
    ('ff_0p0A_cdm', 'ff_avgA_bdm2')
    """
    stem = re.sub(r"[^A-Za-z0-9_]", "_", plant_name.replace(".", "p")) or "plant"
    return f"ff_{stem}_{method}{accuracy if accuracy is not None else ''}"


def macro_prefix(name: str) -> str:
    """Prefix of the generated macros: the name upper-cased (``ff_avgA_bdm2`` ->
    ``FF_AVGA_BDM2``).

    Parameters
    ----------
    name : str
        The design name.
    """
    return name.upper()
