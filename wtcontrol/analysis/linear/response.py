"""Frequency response and stability margins of a loop gain: :func:`freqresp` (Schur form),
:func:`margins` (crossings bracketed on a dense grid and refined on the exact response),
:func:`phase_margin`, and python-control's margins as a cross-check (:func:`ct_margins`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
import scipy.linalg
from scipy.optimize import brentq, minimize_scalar

from ...runtime.files import to_jsonable
from ...runtime.jit import kernel
from .operating import NEUTRAL_TOL

__all__ = [
    "freqresp",
    "Margins",
    "margins",
    "phase_margin",
    "ct_margins",
    "default_grid",
]


def _feedback(L: ct.StateSpace) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of T = L / (1 + L) for a SISO state-space L (negative feedback)."""
    A, B, C, D = (np.asarray(m, float) for m in (L.A, L.B, L.C, L.D))
    g = 1.0 / (1.0 + D[0, 0])
    return A - g * (B @ C), g * B, g * C, g * D


@kernel
def _schur_response(T, d, Bt, Ct, D, s, G):
    """G[k] = Ct (s_k I - T)^-1 Bt + D for upper-triangular T (diagonal ``d``), by back
    substitution at each s_k: (nw, ny, nu) into ``G`` (compiled: no BLAS threads).

    The loops run over all the frequencies at once, innermost (one row of the triangular
    solve for every s_k, contiguous in memory, which the compiler vectorises): 3x faster
    than one frequency after another on the island's 30-state loops, and the same
    arithmetic in the same order for each s_k -- the same bits."""
    n = T.shape[0]
    nw = s.size
    X = np.empty((n, nw), dtype=np.complex128)
    acc = np.empty(nw, dtype=np.complex128)
    for c in range(Bt.shape[1]):
        for i in range(n - 1, -1, -1):
            b = Bt[i, c]
            for k in range(nw):
                acc[k] = b
            for j in range(i + 1, n):
                tij = T[i, j]
                for k in range(nw):
                    acc[k] += tij * X[j, k]
            di = d[i]
            for k in range(nw):
                X[i, k] = acc[k] / (s[k] - di)
        for r in range(Ct.shape[0]):
            dd = D[r, c] + 0j
            for k in range(nw):
                acc[k] = dd
            for j in range(n):
                crj = Ct[r, j]
                for k in range(nw):
                    acc[k] += crj * X[j, k]
            for k in range(nw):
                G[k, r, c] = acc[k]


class _Response:
    """G(j omega) of a state-space system from its complex Schur form A = Z T Z^H (T upper
    triangular): G = C Z (j omega I - T)^-1 Z^H B + D by back substitution, O(n^2) a
    frequency, backward stable whatever the eigenvectors' conditioning (the hydro units'
    near-repeated modes make the eigenvector matrix singular); never transfer-function
    polynomials.  ``self.eig``: the eigenvalues (diagonal of T).

    Equal to ``control.frequency_response`` (Laub's method, slycot's tb05ad) to ~1e-10
    relative on the island's loops (a test), and ~20 times cheaper on the margins' 3000-point
    grid, which is evaluated for every loop of every operating point of the stability study.
    """

    def __init__(self, sys: ct.StateSpace):
        A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
        self.n = A.shape[0]
        self.D = np.ascontiguousarray(D, dtype=complex)
        if self.n:
            T, Z = scipy.linalg.schur(A, output="complex")
            self.T, self.eig = np.ascontiguousarray(T), np.diag(T).copy()
            self.Bt = np.ascontiguousarray(Z.conj().T @ B.reshape(self.n, -1))
            self.Ct = np.ascontiguousarray(C.reshape(-1, self.n) @ Z)
        else:
            self.eig = np.zeros(0, complex)
        self._one = np.empty((1, *D.shape), complex)

    def __call__(self, omega) -> np.ndarray:
        """G at each of ``omega`` [rad/s]: (nw, ny, nu) complex."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        if not self.n:
            return np.broadcast_to(self.D, (w.size, *self.D.shape)).copy()
        G = np.empty((w.size, *self.D.shape), complex)
        _schur_response(self.T, self.eig, self.Bt, self.Ct, self.D, 1j * w, G)
        return G

    def at(self, omega: float) -> complex:
        """G(j omega) of a SISO system at one frequency."""
        if not self.n:
            return complex(self.D[0, 0])
        _schur_response(self.T, self.eig, self.Bt, self.Ct, self.D,
                        np.array([1j * omega]), self._one)
        return complex(self._one[0, 0, 0])


def _evaluator(sys: ct.StateSpace) -> _Response:
    """A function omega -> G(j omega) (nw, ny, nu) for a state-space system (:class:`_Response`)."""
    return _Response(sys)


def freqresp(sys: ct.StateSpace, omega: np.ndarray) -> np.ndarray:
    """Frequency response of a state-space system by ``control.frequency_response``.

    python-control evaluates the state space (Laub's method), not polynomials.  The margins
    use :class:`_Response`, the same numbers at a twentieth of the cost.

    Parameters
    ----------
    sys : control.StateSpace
        The system.
    omega : array_like
        Frequencies [rad/s].

    Returns
    -------
    ndarray
        G(j omega), complex: shape (nw,) for a SISO system, (ny, nu, nw) otherwise.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    G = np.asarray(ct.frequency_response(sys, w, squeeze=False).complex)
    if G.shape[0] == 1 and G.shape[1] == 1:
        return G[0, 0]
    return G


@dataclass
class Margins:
    """Stability margins of a loop gain L (negative feedback).

    * gm: upper gain margin, the factor by which L may grow (inf if the phase never
      crosses -180 deg where |L| < 1); gm_low: lower gain margin, the factor < 1 by which
      L may shrink (0 if none; conditionally stable loops).
    * pm [deg]: phase margin, the angle between L(j w_gc) and -1, the smallest over the
      gain crossovers (nan if |L| never crosses 1); pm_signed: the same in python-control's
      convention 180 + arg L wrapped to [-180, 180) (negative when phase *lead* would reach
      -1 first, e.g. a crossover at +90 deg gives -90).
    * dm [s]: delay margin, the smallest phase lag (arg L + 180) mod 360 that would reach
      -1, divided by its crossover frequency.
    * ms = max |S| = 1/min|1 + L|; mt = max |T|.  Frequencies in rad/s.
    * closed_stable: the eigenvalues of the closed loop (neutral ones excluded) lie in the
      open left half plane -- the margins mean what they say only then.

    Parameters
    ----------
    gm : float
        Upper gain margin [-] (inf if none).
    gm_low : float
        Lower gain margin [-] (0 if none).
    w_pc : float
        Phase-crossover frequency of ``gm`` [rad/s] (nan if none).
    pm : float
        Phase margin [deg] (nan without a gain crossover).
    pm_signed : float
        The phase margin in python-control's convention [deg], in [-180, 180).
    w_gc : float
        Gain-crossover frequency of ``pm`` [rad/s] (nan if none).
    dm : float
        Delay margin [s] (inf without a gain crossover).
    ms : float
        Peak sensitivity max |S| [-].
    w_ms : float
        Frequency of ``ms`` [rad/s].
    mt : float
        Peak complementary sensitivity max |T| [-].
    w_mt : float
        Frequency of ``mt`` [rad/s].
    closed_stable : bool
        The closed loop's non-neutral eigenvalues lie in the open left half plane.
    gain_crossovers : list of float
        Every frequency where |L| = 1 [rad/s].
    phase_crossovers : list of tuple of (float, float)
        Every ``(frequency [rad/s], |L| [-])`` where L crosses the negative real axis.
    """

    gm: float
    gm_low: float
    w_pc: float
    pm: float
    pm_signed: float
    w_gc: float
    dm: float
    ms: float
    w_ms: float
    mt: float
    w_mt: float
    closed_stable: bool
    gain_crossovers: list[float] = field(default_factory=list)
    phase_crossovers: list[tuple[float, float]] = field(default_factory=list)

    @property
    def gm_db(self) -> float:
        """The upper gain margin in decibels, 20 log10(gm) [dB] (-inf if gm is 0)."""
        return 20 * math.log10(self.gm) if self.gm > 0 else -math.inf

    def as_dict(self) -> dict[str, Any]:
        """The margins as JSON-ready numbers.

        Returns
        -------
        dict
            Every field, with ``gm_db``; infinities as the project's JSON encoder writes
            them (``"inf"``).
        """
        d = {k: _jsonable(getattr(self, k)) for k in (
            "gm", "gm_low", "w_pc", "pm", "pm_signed", "w_gc", "dm", "ms", "w_ms", "mt", "w_mt",
            "closed_stable")}
        d["gm_db"] = _jsonable(self.gm_db)
        d["gain_crossovers"] = [float(x) for x in self.gain_crossovers]
        d["phase_crossovers"] = [[float(a), float(b)] for a, b in self.phase_crossovers]
        return d


def _jsonable(v):
    # a number as a float, written by the project's one encoder (an infinity as "inf")
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, float, np.floating)):
        return to_jsonable(float(v))
    return v


def default_grid(sys: ct.StateSpace | None = None, n: int = 3000) -> np.ndarray:
    """Dense log grid [rad/s]: 1e-4 .. 1e3, widened to a decade beyond the system's poles.

    Parameters
    ----------
    sys : control.StateSpace, optional
        The system whose non-neutral poles (|lambda| > ``NEUTRAL_TOL``) widen the grid.
    n : int
        Number of frequencies.

    Returns
    -------
    ndarray
        ``n`` logarithmically spaced frequencies [rad/s].
    """
    lo, hi = 1e-4, 1e3
    if sys is not None and np.asarray(sys.A).size:
        ev = np.abs(np.linalg.eigvals(np.asarray(sys.A, float)))
        ev = ev[ev > NEUTRAL_TOL]
        if ev.size:
            lo = min(lo, ev.min() / 10)
            hi = max(hi, ev.max() * 10)
    return np.logspace(math.log10(lo), math.log10(hi), n)


def _grid(resp: _Response, n: int = 3000) -> np.ndarray:
    """:func:`default_grid` from the eigenvalues ``resp.eig``."""
    lo, hi = 1e-4, 1e3
    ev = np.abs(resp.eig)
    ev = ev[ev > NEUTRAL_TOL]
    if ev.size:
        lo = min(lo, ev.min() / 10)
        hi = max(hi, ev.max() * 10)
    return np.logspace(math.log10(lo), math.log10(hi), n)


def _gain_crossovers(resp: _Response, w: np.ndarray, g: np.ndarray):
    """|L| = 1 crossings bracketed on the grid and refined on log|L|, with 180 + arg L
    (wrapped to [-180, 180)) and the phase lag that would reach -1 at each."""
    logm = np.log(np.maximum(np.abs(g), 1e-300))
    gcs: list[float] = []
    for i in np.flatnonzero(np.sign(logm[:-1]) * np.sign(logm[1:]) < 0):
        gcs.append(_refine(lambda lw: math.log(abs(resp.at(math.exp(lw)))), w[i], w[i + 1]))
    pms, lags = [], []
    for wc in gcs:
        ph = math.degrees(np.angle(resp.at(wc)))
        pms.append(ph % 360.0 - 180.0)  # 180 + phase wrapped to [-180, 180)
        lags.append((ph + 180.0) % 360.0)  # phase lag that would reach -1 [deg]
    return gcs, pms, lags


def phase_margin(L: ct.StateSpace, omega: np.ndarray | None = None) -> float:
    """The phase margin [deg] of :func:`margins` alone (nan without a gain crossover).

    The same grid and refinement, without the gain margins and peaks.

    Parameters
    ----------
    L : control.StateSpace
        SISO loop gain (negative feedback).
    omega : array_like, optional
        Frequency grid [rad/s] the crossings are bracketed on (default :func:`default_grid`
        of ``L``).

    Returns
    -------
    float
        The phase margin [deg], the smallest over the gain crossovers; nan if |L| never
        crosses 1 on the grid.
    """
    resp = _Response(L)
    w = _grid(resp) if omega is None else np.asarray(omega, float)
    gcs, pms, _ = _gain_crossovers(resp, w, resp(w)[:, 0, 0])
    return abs(pms[int(np.argmin(np.abs(pms)))]) if pms else math.nan


def margins(L: ct.StateSpace, omega: np.ndarray | None = None) -> Margins:
    """Gain, phase and delay margins and peak sensitivities of the loop gain ``L``.

    Computed from the frequency response on a dense log grid (``omega``, default
    :func:`default_grid`): |L| = 1 crossings are bracketed on the grid and refined with
    ``brentq`` on log|L(j w)| of the exact response; phase crossovers (L on the negative real
    axis) likewise on Im L; the minima of |1 + L| and maxima of |T| refined with a bounded
    scalar search around the best grid point.  The response is the state space's, from its
    Schur form (:class:`_Response`).

    Parameters
    ----------
    L : control.StateSpace
        SISO loop gain (negative feedback, as :func:`open_loop` makes it).
    omega : array_like, optional
        Frequency grid [rad/s] (default :func:`default_grid` of ``L``).

    Returns
    -------
    Margins
        Gain, phase and delay margins, peak sensitivities, their frequencies and the
        closed loop's stability.
    """
    resp = _Response(L)
    w = _grid(resp) if omega is None else np.asarray(omega, float)
    g = resp(w)[:, 0, 0]
    Lw = resp.at
    mag = np.abs(g)
    gcs, pms, lags = _gain_crossovers(resp, w, g)
    # phase crossovers: L crosses the negative real axis
    im = g.imag
    pcs: list[tuple[float, float]] = []
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        if g.real[i] >= 0 and g.real[i + 1] >= 0:
            continue
        wp = _refine(lambda lw: Lw(math.exp(lw)).imag, w[i], w[i + 1])
        val = Lw(wp)
        if val.real < 0:
            pcs.append((wp, abs(val)))
    ups = [(1 / m, wp) for wp, m in pcs if m < 1]
    downs = [(1 / m, wp) for wp, m in pcs if m > 1]
    gm, w_pc = min(ups) if ups else (math.inf, math.nan)
    gm_low = max(downs)[0] if downs else 0.0
    if pms:
        j = int(np.argmin(np.abs(pms)))
        pm_signed, w_gc = pms[j], gcs[j]
        pm = abs(pm_signed)
        dm = min(math.radians(lag) / wc for lag, wc in zip(lags, gcs, strict=True))
    else:
        pm = pm_signed = w_gc = math.nan
        dm = math.inf
    ms, w_ms = _peak(lambda x: 1.0 / abs(1.0 + Lw(x)), w, 1.0 / np.abs(1.0 + g))
    mt, w_mt = _peak(lambda x: abs(Lw(x)) / abs(1.0 + Lw(x)), w, mag / np.abs(1.0 + g))
    At = _feedback(L)[0]
    ev = np.linalg.eigvals(At) if At.size else np.array([])
    ev = ev[np.abs(ev) > NEUTRAL_TOL]
    stable = bool(np.all(ev.real < 0))
    return Margins(gm, gm_low, w_pc, pm, pm_signed, w_gc, dm, ms, w_ms, mt, w_mt, stable,
                   gcs, pcs)


def _refine(fun, a, b) -> float:
    la, lb = math.log(a), math.log(b)
    try:
        return math.exp(brentq(fun, la, lb, xtol=1e-12))
    except ValueError:
        return math.sqrt(a * b)


def _peak(fun, w, vals) -> tuple[float, float]:
    i = int(np.argmax(vals))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    if hi <= lo:
        return float(vals[i]), float(w[i])
    r = minimize_scalar(lambda lw: -fun(math.exp(lw)), bounds=(math.log(lo), math.log(hi)),
                        method="bounded", options={"xatol": 1e-10})
    if -r.fun >= vals[i]:
        return float(-r.fun), float(math.exp(r.x))
    return float(vals[i]), float(w[i])


def ct_margins(L: ct.StateSpace, omega: np.ndarray | None = None) -> dict[str, Any]:
    """The margins of python-control's ``stability_margins``, to cross-check :func:`margins`.

    By its polynomial path (``ss``) and by its frequency-response path (``frd`` on a log
    grid, 800 points by default: its spline evaluation is slow).

    Parameters
    ----------
    L : control.StateSpace
        SISO loop gain (negative feedback).
    omega : array_like, optional
        Frequency grid [rad/s] of the ``frd`` path (default :func:`default_grid` of ``L``
        with 800 points).

    Returns
    -------
    dict
        ``{"ss": (gm, pm, sm, wpc, wgc, wms), "frd": (...)}``: gain margin [-], phase
        margin [deg], stability margin [-] and their frequencies [rad/s]; an error of
        either path is reported as its string rather than raised.
    """
    w = default_grid(L, 800) if omega is None else np.asarray(omega, float)
    out: dict[str, Any] = {}
    # python-control's warnings reach the caller (none was seen over the stability grid;
    # a warning here is information about the cross-check, not noise)
    try:
        out["ss"] = tuple(float(v) for v in ct.stability_margins(L))
    except Exception as exc:  # noqa: BLE001 - reported, not hidden
        out["ss"] = f"{type(exc).__name__}: {exc}"
    try:
        frd = ct.frd(freqresp(L, w), w)
        out["frd"] = tuple(float(v) for v in ct.stability_margins(frd))
    except Exception as exc:  # noqa: BLE001
        out["frd"] = f"{type(exc).__name__}: {exc}"
    return out
