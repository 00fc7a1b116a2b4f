"""The reference frames (cases 1-4 or a TOML file) and the ground motions of the benchmark.

A :class:`Frame` is the full 3-story structure (M, K, C, SI units) with the floor that holds the
experimental substructure; a :class:`GroundMotion` is a record of time (s) and ground
acceleration (m/s^2), linearly interpolated between its samples.

A frame may also come from a TOML file (:func:`ffgen.config.rths_files.read_frame`, declared
by :class:`ffgen.config.schema.FrameFile`).

Ground-motion files have the layout of the benchmark's ``*AccelNoScaling.mat``: a 2 x N
array, row 0 the time (s, starting at 0, strictly increasing), row 1 the acceleration (m/s^2):
a ``.mat`` file holding one such array, a ``.npy`` file of shape (2, N), or a ``.csv`` file
of two rows (comma or white space separated; ``#`` comments).

Examples
--------
>>> frame = load_case(1)
>>> frame.floor, frame.M.shape
(1, (3, 3))
>>> motion = load_motion("elcentro")
>>> round(motion.duration, 2)
41.18
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffgen.errors import RTHSError
from ffgen.files.limits import MiB, read_bytes_limited

__all__ = ["Frame", "GroundMotion", "load_case", "load_motion", "CASES", "MOTIONS", "DATA_DIR"]

DATA_DIR = Path(__file__).resolve().parent / "data"
CASES = (1, 2, 3, 4)
MOTIONS = {
    "elcentro": ("ElCentroAccelNoScaling.mat", "El Centro"),
    "kobe": ("KobeAccelNoScaling.mat", "Kobe"),
    "morgan": ("MorganAccelNoScaling.mat", "Morgan Hill"),
}
"""Built-in ground motions: key -> (file in DATA_DIR, title)."""

MAX_FILE_BYTES = 64 * MiB
MAX_DURATION_S = 600.0  # 2.5 million loop steps at 4096 Hz
MIN_DURATION_S = 1.0
"""Shortest ground motion the loop evaluates (s): J1 correlates over it, J2-J9 normalize by it."""


@dataclass(frozen=True, eq=False)
class Frame:
    """The reference structure: ``M``, ``K``, ``C`` (3 x 3, SI) and the specimen's floor.

    Attributes
    ----------
    M, K, C : numpy.ndarray
        Mass (kg), stiffness (N/m) and damping (N s/m) matrices of the full frame.
    floor : int
        Floor (1..3) where the experimental substructure sits; its displacement is the
        desired displacement y^(floor).
    name : str
        "case 1", ..., or the file's ``name`` (else its stem).
    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    floor: int = 1
    name: str = "frame"

    def __post_init__(self):
        for label in ("M", "K", "C"):
            value = np.array(getattr(self, label), dtype=float)
            if value.shape != (3, 3):
                raise RTHSError(
                    f"frame {self.name!r}: {label} must be 3 x 3, got shape {value.shape}"
                )
            if not np.all(np.isfinite(value)):
                raise RTHSError(f"frame {self.name!r}: {label} has non-finite entries")
            if not np.allclose(value, value.T, rtol=1e-9, atol=0.0):
                raise RTHSError(f"frame {self.name!r}: {label} is not symmetric")
            value = 0.5 * (value + value.T)
            value.setflags(write=False)
            object.__setattr__(self, label, value)
        if (
            isinstance(self.floor, bool)
            or not isinstance(self.floor, (int, np.integer))
            or not 1 <= int(self.floor) <= 3
        ):
            raise RTHSError(f"frame {self.name!r}: floor must be 1, 2 or 3, got {self.floor!r}")
        object.__setattr__(self, "floor", int(self.floor))
        for label in ("M", "K"):
            if not is_positive_definite(getattr(self, label)):
                raise RTHSError(f"frame {self.name!r}: {label} is not positive definite")

    def key(self) -> tuple:
        """A hashable identity (for caches of the reference response)."""
        return (self.M.tobytes(), self.K.tobytes(), self.C.tobytes(), self.floor)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "floor": self.floor,
            "M": self.M.tolist(),
            "K": self.K.tolist(),
            "C": self.C.tolist(),
        }


def is_positive_definite(matrix, semi: bool = False) -> bool:
    """Whether a symmetric matrix is positive definite (or semidefinite, to rounding).

    Parameters
    ----------
    matrix : array_like
        A symmetric matrix.
    semi : bool
        Accept a semidefinite matrix.
    """
    eig = np.linalg.eigvalsh(matrix)
    if semi:
        return bool(eig[0] >= -1e-9 * max(abs(eig[-1]), 1e-300))
    return bool(eig[0] > 1e-12 * abs(eig[-1]))


def load_case(case) -> Frame:
    """One of the benchmark's partitioning cases 1-4 (the reference frame of Table 1).

    Parameters
    ----------
    case : int or str
        1-4.
    """
    if (
        isinstance(case, bool)
        or not isinstance(case, (int, np.integer, str))
        or str(case).strip() not in {str(c) for c in CASES}
    ):
        raise RTHSError(f"unknown case {case!r}; the benchmark has cases 1, 2, 3 and 4")
    data = _loadmat(DATA_DIR / f"Case_{int(case)}.mat", "case file")
    return Frame(data["M"], data["K"], data["C"], floor=1, name=f"case {int(case)}")


@dataclass(frozen=True, eq=False)
class GroundMotion:
    """A ground-acceleration record: ``t`` (s) and ``ag`` (m/s^2), linear between samples."""

    t: np.ndarray
    ag: np.ndarray
    name: str = "motion"

    def __post_init__(self):
        t, ag = np.asarray(self.t, dtype=float), np.asarray(self.ag, dtype=float)
        where = f"ground motion {self.name!r}"
        if t.ndim != 1 or t.shape != ag.shape or t.size < 2:
            raise RTHSError(f"{where}: need a 2 x N array (time; acceleration), N >= 2")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(ag))):
            raise RTHSError(f"{where}: has non-finite values")
        if abs(t[0]) > 1e-9 or np.any(np.diff(t) <= 0):
            raise RTHSError(f"{where}: the time row must start at 0 and increase strictly")
        if t[-1] > MAX_DURATION_S:
            raise RTHSError(f"{where}: lasts {t[-1]:g} s, more than {MAX_DURATION_S:g} s")
        # J2-J9 divide by the response's RMS or peak, J1 needs a correlation window: a motion
        # without either gives figures like J2 16 329 % that look fine and mean nothing
        if t[-1] < MIN_DURATION_S:
            raise RTHSError(
                f"{where}: lasts {t[-1]:g} s, less than the {MIN_DURATION_S:g} s the "
                "evaluation criteria need"
            )
        if not np.any(ag):
            raise RTHSError(f"{where}: the acceleration is zero everywhere; J1-J9 need a motion")
        for value in (t, ag):
            value.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "ag", ag)

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def steps(self, fs: float) -> int:
        """Samples of a run at ``fs`` covering the record: t_k = k / fs <= duration.

        Parameters
        ----------
        fs : float
            Sampling rate in Hz.
        """
        return int(math.floor(self.duration * fs + 1e-9)) + 1

    def sampled(self, fs: float, intensity: float) -> np.ndarray:
        """Acceleration times ``intensity`` at t_k = k / fs, k = 0 .. steps(fs) (one sample past
        the last, held, so that the step from the last sample has an end point).

        Parameters
        ----------
        fs : float
            Sampling rate in Hz.
        intensity : float
            Scale of the recorded acceleration.
        """
        n = self.steps(fs)
        return intensity * np.interp(np.arange(n + 1) / fs, self.t, self.ag)

    def key(self) -> tuple:
        return (self.t.tobytes(), self.ag.tobytes())


def load_motion(motion) -> GroundMotion:
    """A built-in record (``elcentro``, ``kobe``, ``morgan``) or a file (``.mat``, ``.npy``,
    ``.csv``) in the benchmark's layout.

    Parameters
    ----------
    motion : str, Path or GroundMotion
        A built-in name, a file, or a motion (returned as it is).
    """
    if isinstance(motion, GroundMotion):
        return motion
    if not isinstance(motion, (str, Path)):
        raise RTHSError(f"ground motion must be a name or a file, got {motion!r}")
    text = str(motion)
    key = text.strip().lower().replace("-", "").replace("_", "").replace(" ", "")
    if key in MOTIONS:
        filename, _ = MOTIONS[key]
        return _motion_array(_only_array(_loadmat(DATA_DIR / filename, "ground motion"), text), key)
    path = Path(text)
    suffix = path.suffix.lower()
    if suffix not in (".mat", ".npy", ".csv"):
        raise RTHSError(
            f"unknown ground motion {text!r}; built-in: {', '.join(MOTIONS)}, or a "
            ".mat/.npy/.csv file of 2 x N (time; acceleration)"
        )
    if suffix == ".mat":
        array = _only_array(_loadmat(path, "ground-motion file"), text)
    elif suffix == ".npy":
        raw = read_bytes_limited(path, MAX_FILE_BYTES, "ground-motion file", RTHSError)
        try:
            array = np.load(io.BytesIO(raw), allow_pickle=False)
        except (ValueError, OSError) as exc:
            raise RTHSError(f"{text}: not a NumPy array file ({exc})") from None
    else:
        array = _read_csv(path)
    return _motion_array(array, path.stem)


def _loadmat(path: Path, what: str) -> dict:
    # scipy.io costs about 0.25 s to import: only loading a case or a record needs it
    import scipy.io

    raw = read_bytes_limited(path, MAX_FILE_BYTES, what, RTHSError)
    try:
        data = scipy.io.loadmat(io.BytesIO(raw))
    except (ValueError, TypeError, OSError, NotImplementedError) as exc:
        raise RTHSError(f"{path}: not a MATLAB .mat file ({exc})") from None
    return {k: v for k, v in data.items() if not k.startswith("__")}


def _only_array(data: dict, where: str):
    arrays = [
        v
        for v in data.values()
        if isinstance(v, np.ndarray) and v.dtype.kind in "fiu" and v.ndim == 2 and v.shape[0] == 2
    ]
    if len(arrays) != 1:
        raise RTHSError(
            f"{where}: need exactly one 2 x N numeric array (time; acceleration), "
            f"found variables {', '.join(data) or 'none'}"
        )
    return arrays[0]


def _read_csv(path: Path):
    raw = read_bytes_limited(path, MAX_FILE_BYTES, "ground-motion file", RTHSError)
    rows = []
    for number, line in enumerate(raw.decode("utf-8", errors="replace").splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        try:
            rows.append([float(v) for v in line.replace(",", " ").replace(";", " ").split()])
        except ValueError:
            raise RTHSError(f"{path}:{number}: not a row of numbers") from None
    if len(rows) != 2 or len(rows[0]) != len(rows[1]):
        raise RTHSError(f"{path}: need two rows of equal length (time; acceleration)")
    return np.array(rows)


def _motion_array(array, name: str) -> GroundMotion:
    array = np.asarray(array)
    if array.ndim != 2 or array.shape[0] != 2 or array.dtype.kind not in "fiu":
        raise RTHSError(
            f"ground motion {name!r}: need a 2 x N numeric array (time; "
            f"acceleration), got shape {array.shape}"
        )
    return GroundMotion(array[0], array[1], name=name)
