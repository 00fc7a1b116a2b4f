"""ffgen stencil --derivative K --accuracy P [--method bdm|cdm]: one finite-difference stencil."""

from ffgen.cli.common import emit
from ffgen.derive.stencils import stencil
from ffgen.report.tables import format_stencil_weights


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
