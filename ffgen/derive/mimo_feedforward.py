"""The discrete MIMO feedforward: a p x p matrix of SISO designs, and its coupling report.

:func:`design_mimo` makes the full design, every entry of G^-1 = P/Q
(:func:`ffgen.derive.mimo_inverse.mimo_inverse`) discretized on its own by the SISO path
(:func:`ffgen.derive.design.design`: BDM of any accuracy or CDM for the derivative terms,
Tustin or matched pole-zero for the proper parts, closed forms like Eq. 34 per entry), or the
decentralized one, diag(G_11^-1, ..., G_pp^-1), one SISO inverse per actuator. Entry (i, j)
maps the desired displacement x_{j+1} to the command u_{i+1}:

    u_i = sum_j H_ij(z) x_j.

An entry of G^-1 is handed to the SISO design as the plant whose inverse it is, Q / P_ij (in
lowest terms), so its taps, exact values and closed forms are those of a SISO design; a zero
entry is the zero filter (``method == "zero"``).

:func:`coupling_report` gives the figure to report beside the per-channel errors: the largest
singular value of I - G(j w) H(e^{j w dt}) over a band (0 for a perfect inverse, the relative
tracking error the coupling and the discretization leave), and per channel the magnitude and
phase of (G H)_ii.

Examples
--------
>>> ff = design_mimo([["1/(s+1)", "0"], ["1/(s+2)", "1/(s+3)"]], fs=100, accuracy=1)
>>> ff.kind, [p.name for p in ff.input_ports], [p.name for p in ff.output_ports]
('mimo', ['x1', 'x2'], ['u1', 'u2'])
>>> ff.entry(0, 0).b
(101.0, -100.0)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace

from ffgen.controller import Port
from ffgen.derive.design import design
from ffgen.derive.exact import to_fraction
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.mimo_inverse import MimoInverse, mimo_inverse
from ffgen.derive.mimo_plant import MimoPlant, as_mimo_plant
from ffgen.derive.naming import check_name
from ffgen.derive.plant import Plant
from ffgen.errors import DesignError, FFGenError, FFGenWarning
from ffgen.lti import lfilter

__all__ = ["MimoFeedforward", "CouplingReport", "design_mimo", "coupling_report", "STRUCTURES"]

STRUCTURES = ("full", "decentralized")
"""Which inverse :func:`design_mimo` discretizes: all of G^-1, or diag(G)^-1."""


@dataclass(frozen=True)
class MimoFeedforward:
    """A p x p discrete feedforward, u_i = sum_j H_ij(z) x_j.

    Attributes
    ----------
    entries : tuple of tuple of DiscreteFeedforward
        ``entries[i][j]`` is H_ij, from x_{j+1} to u_{i+1}.
    fs : float
        Sampling rate in Hz.
    plant : MimoPlant
        The plant inverted.
    structure : str
        ``"full"`` (G^-1) or ``"decentralized"`` (diag(G)^-1).
    name : str
        Design name, a C identifier.
    inverse : MimoInverse or None
        The exact inverse of a full design.
    """

    entries: tuple
    fs: float
    plant: MimoPlant
    structure: str
    name: str = "ffgen_mimo"
    inverse: MimoInverse | None = field(default=None, compare=False)

    kind = "mimo"
    """Registry key of this controller kind (:class:`ffgen.controller.Controller`)."""

    @property
    def size(self) -> int:
        """p: inputs and outputs."""
        return len(self.entries)

    @property
    def dt(self) -> float:
        """Sampling period 1/fs in seconds."""
        return 1.0 / self.fs

    @property
    def input_ports(self) -> tuple:
        """x1..xp, the desired displacements, in the order ``step`` takes them."""
        return tuple(
            Port(f"x{j + 1}", "m", f"desired displacement of actuator {j + 1}")
            for j in range(self.size)
        )

    @property
    def output_ports(self) -> tuple:
        """u1..up, the actuator commands."""
        return tuple(
            Port(f"u{i + 1}", "command", f"command of actuator {i + 1}") for i in range(self.size)
        )

    def entry(self, i: int, j: int) -> DiscreteFeedforward:
        """H_ij (0-based), from x_{j+1} to u_{i+1}.

        Parameters
        ----------
        i, j : int
            Row (command) and column (desired displacement), from 0.
        """
        return self.entries[i][j]

    def with_name(self, name: str) -> MimoFeedforward:
        """The same controller under another name; the entries are renamed with it.

        Parameters
        ----------
        name : str
            The new design name.
        """
        return replace(self, name=name, entries=_named_entries(self.entries, name))

    def noise_gains(self) -> tuple:
        """sqrt(sum h^2) of each entry H_ij, row by row (0 for an entry without coupling)."""
        return tuple(
            e.noise_gains()[0] if e is not None else 0.0 for row in self.entries for e in row
        )

    def freqresp(self, f_hz):
        """H(e^{j w dt}) at frequencies in Hz: array of shape ``(len(f_hz), p, p)``.

        Parameters
        ----------
        f_hz : array_like
            Frequencies in Hz.
        """
        return self._response(f_hz, lambda e, f: e.freqresp(f))

    def target_freqresp(self, f_hz):
        """The continuous inverse the design approximates, shape ``(len(f_hz), p, p)``.

        Parameters
        ----------
        f_hz : array_like
            Frequencies in Hz.
        """
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        def one(e, f):
            return np.zeros(len(f), complex) if e.method == "zero" else e.target_freqresp(f)

        return self._response(f_hz, one)

    def _response(self, f_hz, entry_response):
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        out = np.empty((len(f), self.size, self.size), dtype=complex)
        for i, row in enumerate(self.entries):
            for j, e in enumerate(row):
                out[:, i, j] = entry_response(e, f)
        return out

    def filter(self, x):
        """Run the controller from rest over desired displacements ``x`` of shape (n, p).

        Parameters
        ----------
        x : array_like
            One row per sample, one column per input x_j.

        Returns
        -------
        numpy.ndarray
            Commands, shape (n, p).
        """
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        x = np.asarray(x, dtype=float)
        if x.ndim != 2 or x.shape[1] != self.size:
            raise DesignError(f"x must have shape (n, {self.size}), got {x.shape}")
        u = np.zeros_like(x)
        for i, row in enumerate(self.entries):
            for j, e in enumerate(row):
                if e.method != "zero":
                    u[:, i] += lfilter(e.b, e.a, x[:, j])
        return u

    def to_dict(self, closed_forms: bool = True) -> dict:
        """JSON-ready description: the entries' designs, the plant, the exact inverse.

        Parameters
        ----------
        closed_forms : bool
            Include each entry's closed forms and exact values.
        """
        return {
            "kind": self.kind,
            "name": self.name,
            "fs": self.fs,
            "dt": self.dt,
            "structure": self.structure,
            "size": self.size,
            "plant": self.plant.to_dict(),
            "inverse": self.inverse.to_dict() if self.inverse is not None else None,
            "entries": [[e.to_dict(closed_forms) for e in row] for row in self.entries],
        }


def _named_entries(entries, name: str) -> tuple:
    return tuple(
        tuple(e.with_name(f"{name}_{i + 1}{j + 1}") for j, e in enumerate(row))
        for i, row in enumerate(entries)
    )


def _zero_entry(fs: float, name: str) -> DiscreteFeedforward:
    """The zero filter: an entry of the inverse that vanishes."""
    return DiscreteFeedforward(b=(0.0,), a=(1.0,), fs=fs, method="zero", name=name)


def design_mimo(
    plant,
    fs=1024.0,
    method: str = "bdm",
    accuracy: int = 2,
    discretization: str = "tustin",
    prewarp_hz: float = 0.0,
    structure: str = "full",
    name: str | None = None,
) -> MimoFeedforward:
    """Design the discrete MIMO feedforward of a p x p plant, entry by entry.

    Parameters
    ----------
    plant : MimoPlant or anything :func:`ffgen.derive.mimo_plant.as_mimo_plant` takes
        G(s).
    fs : float
        Sampling rate in Hz.
    method : {"bdm", "cdm", "proper"}
        How each entry's derivative terms are made causal (see
        :func:`ffgen.derive.design.design`).
    accuracy : int
        BDM accuracy order.
    discretization : {"tustin", "matched"}
        For each entry's proper part.
    prewarp_hz : float
        Tustin prewarp frequency (0: none).
    structure : {"full", "decentralized"}
        Discretize G^-1 = adj(G)/det(G), or one SISO inverse G_ii^-1 per actuator.
    name : str, optional
        Design name (a C identifier), by default like ``ff_maRTHS_full_bdm2``; entry (i, j) is
        named ``<name>_<i><j>`` (from 1).

    Returns
    -------
    MimoFeedforward
        The p x p controller.
    """
    plant = as_mimo_plant(plant)
    if structure not in STRUCTURES:
        raise DesignError(f"unknown structure {structure!r}; choose full or decentralized")
    if method not in ("bdm", "cdm", "proper"):
        raise DesignError(f"unknown MIMO method {method!r}; choose bdm, cdm or proper")
    if name is None:
        suffix = f"{method}{accuracy}" if method == "bdm" else method
        name = f"ff_{plant.name}_{structure}_{suffix}".replace(".", "_").replace("-", "_")
    try:
        check_name(name)
    except FFGenError as exc:
        raise DesignError(str(exc)) from None
    options = dict(
        fs=fs,
        method=method,
        accuracy=accuracy,
        discretization=discretization,
        prewarp_hz=prewarp_hz,
    )
    p = plant.size
    inverse = mimo_inverse(plant) if structure == "full" else None
    rows = []
    for i in range(p):
        row = []
        for j in range(p):
            entry_name = f"{name}_{i + 1}{j + 1}"
            if structure == "full" and not inverse.is_zero(i, j):
                row.append(_entry_design(inverse, i, j, entry_name, options))
            elif structure == "decentralized" and i == j:
                if plant.is_zero(i, i):
                    raise DesignError(f"G_{i + 1}{i + 1} is zero: no decentralized inverse")
                row.append(design(plant.entry(i, i), name=entry_name, **options))
            else:
                row.append(_zero_entry(float(fs), entry_name))
        rows.append(tuple(row))
    fs_used = next(e.fs for row in rows for e in row if e.method != "zero")
    return MimoFeedforward(tuple(rows), fs_used, plant, structure, name, inverse)


def _entry_design(inverse: MimoInverse, i: int, j: int, name: str, options: dict):
    """Entry (i, j) of G^-1 by the SISO path: the design of the plant Q / P_ij it inverts."""
    target = inverse.entry_target(i, j)
    # ascending Rationals -> the descending Fractions of a Plant; its D is P_ij, its N is Q
    plant = Plant(
        tuple(to_fraction(c) for c in reversed(target.den)),
        tuple(to_fraction(c) for c in reversed(target.num)),
        name=f"{inverse.plant.name}_inv{i + 1}{j + 1}",
        source=f"1/entry ({i + 1},{j + 1}) of adj(G)/det(G) of {inverse.plant.name}",
    )
    with warnings.catch_warnings():
        # the "unstable poles" of this plant are zeros of the inverse entry: nothing cancels
        warnings.filterwarnings("ignore", "the plant has unstable poles", FFGenWarning)
        return design(plant, name=name, **options)


@dataclass(frozen=True)
class CouplingReport:
    """How far G H is from the identity over a band.

    Attributes
    ----------
    f_hz : numpy.ndarray
        Frequencies in Hz.
    sigma_max : numpy.ndarray
        Largest singular value of I - G(j w) H at each frequency.
    channel_magnitude : numpy.ndarray
        |(G H)_ii|, shape (len(f_hz), p).
    channel_phase_deg : numpy.ndarray
        The phase of (G H)_ii in degrees, shape (len(f_hz), p).
    """

    f_hz: object
    sigma_max: object
    channel_magnitude: object
    channel_phase_deg: object

    def summary(self) -> dict:
        """Largest coupling error and per-channel magnitude and phase errors over the band."""
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        return {
            "band_hz": [float(self.f_hz[0]), float(self.f_hz[-1])],
            "max_sigma": float(np.max(self.sigma_max)),
            "max_mag_error": [float(v) for v in np.max(np.abs(self.channel_magnitude - 1), 0)],
            "max_phase_error_deg": [float(v) for v in np.max(np.abs(self.channel_phase_deg), 0)],
        }


def coupling_report(
    controller: MimoFeedforward, f_hz, plant=None, *, continuous: bool = False
) -> CouplingReport:
    """sigma_max(I - G(j w) H) and the per-channel response (G H)_ii over frequencies.

    Parameters
    ----------
    controller : MimoFeedforward
        The design H.
    f_hz : array_like
        Frequencies in Hz (below the Nyquist frequency).
    plant : MimoPlant, optional
        The plant G (default: the one the controller was designed for; give another to see
        the effect of a model error).
    continuous : bool
        Use the continuous inverse the design approximates instead of the discrete filter
        (the coupling error of the structure alone, without discretization).

    Returns
    -------
    CouplingReport
        Per frequency: the largest singular value and the diagonal of G H.
    """
    import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

    g = as_mimo_plant(plant if plant is not None else controller.plant)
    if g.size != controller.size:
        raise DesignError(f"the plant is {g.size} x {g.size}, the controller {controller.size}")
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if np.any(f < 0) or np.any(f >= controller.fs / 2):
        raise DesignError("the frequencies must lie in 0 .. the Nyquist frequency")
    h = controller.target_freqresp(f) if continuous else controller.freqresp(f)
    gh = g.freqresp(f) @ h
    error = np.eye(g.size) - gh
    sigma = np.linalg.svd(error, compute_uv=False)[:, 0]
    diagonal = np.diagonal(gh, axis1=1, axis2=2)
    return CouplingReport(f, sigma, np.abs(diagonal), np.degrees(np.angle(diagonal)))
