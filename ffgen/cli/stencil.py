"""ffgen stencil --derivative K --accuracy P [--method bdm|cdm]: one finite-difference stencil."""

from ffgen.cli.common import add_format_argument, emit
from ffgen.derive.stencils import stencil
from ffgen.report.tables import format_stencil_weights


def register(sub):
    p = sub.add_parser("stencil", help="weights of a BDM (or CDM) derivative stencil")
    p.add_argument("--derivative", "-k", type=int, required=True, help="derivative order k")
    p.add_argument("--accuracy", "-p", type=int, default=2, help="BDM accuracy order (default 2)")
    p.add_argument("--method", choices=("bdm", "cdm"), default="bdm")
    add_format_argument(p)
    p.set_defaults(run=run)


def run(args) -> int:
    st = stencil(args.method, args.derivative, args.accuracy)
    data = st.as_dict()
    data["multiplies"] = f"x[i+offset] / dt^{st.derivative}"
    if args.method == "bdm":
        label = f"BDM, accuracy {st.accuracy}"
    else:
        label = "CDM with linear acceleration extrapolation (Eqs. 26-30)"
    k = st.derivative
    text = f"d^{k}x/dt^{k} at step i ~= {format_stencil_weights(st)}  [{label}]"
    emit(data, text, args.format)
    return 0
