"""Modes of a linear model (eigenvalues with damping, frequency and participation factors:
:func:`modes`, :func:`worst_damping`) and root loci over a gain (:func:`gain_locus`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
import scipy.linalg

from .linearisation import linearize
from .operating import NEUTRAL_TOL, OperatingPoint
from .response import _jsonable

__all__ = [
    "Mode",
    "modes",
    "worst_damping",
    "gain_locus",
]


@dataclass
class Mode:
    """One eigenvalue (complex pairs once, Im >= 0) with damping, frequency and the states
    that take part in it (participation factors |w_k v_k| normalised to sum 1).

    Neutral modes (|lambda| < ``NEUTRAL_TOL``) are reported together as one entry with their
    ``multiplicity`` and the participation of the neutral subspace.
    """

    eig: complex
    zeta: float
    wn: float
    neutral: bool
    participation: dict[str, float]
    multiplicity: int = 1

    @property
    def f_hz(self) -> float:
        return abs(self.eig.imag) / (2 * math.pi)

    @property
    def tau(self) -> float:
        """Time constant 1/|Re| [s] (inf for neutral modes)."""
        return math.inf if self.eig.real == 0 else -1.0 / self.eig.real

    def top(self, n: int = 3, min_share: float = 0.05) -> list[tuple[str, float]]:
        items = sorted(self.participation.items(), key=lambda kv: -kv[1])
        return [(k, v) for k, v in items[:n] if v >= min_share] or items[:1]

    def describe(self) -> str:
        parts = ", ".join(f"{k} {v:.2f}" for k, v in self.top())
        if self.neutral:
            k = f" x{self.multiplicity}" if self.multiplicity > 1 else ""
            return f"neutral{k} (|lambda| <= {abs(self.eig):.0e}): {parts}"
        im = f" +/- {abs(self.eig.imag):.3g}j" if self.eig.imag else ""
        return f"{self.eig.real:.3g}{im} (zeta {self.zeta:.2f}): {parts}"

    def as_dict(self) -> dict[str, Any]:
        return {"re": float(self.eig.real), "im": float(self.eig.imag),
                "zeta": _jsonable(self.zeta), "wn": float(self.wn), "f_hz": self.f_hz,
                "neutral": bool(self.neutral), "multiplicity": int(self.multiplicity),
                "participation": {k: float(v) for k, v in self.top(5, 0.01)}}


def modes(sys_or_A, state_names: Sequence[str] | None = None,
          neutral_tol: float = NEUTRAL_TOL) -> list[Mode]:
    """Modes of a state matrix (or state-space system), slowest first.

    Participation factor of state k in mode i: p_ki = w_ki v_ki with right eigenvector v_i
    and left eigenvector w_i normalised so that w_i^T v_i = 1 (Kundur, Power System
    Stability and Control, Sec. 12.2); reported as |p_ki| / sum_k |p_ki|.

    Parameters
    ----------
    sys_or_A : control.StateSpace or array_like
        The system or its (n, n) state matrix.
    state_names : sequence of str, optional
        The states' names (default: the system's state labels, else ``x0``, ``x1``, ...).
    neutral_tol : float
        Eigenvalues with |lambda| below this [rad/s] are flagged neutral.

    Returns
    -------
    list of Mode
        One per eigenvalue (a complex pair once), slowest first; empty for no states.
    """
    if isinstance(sys_or_A, ct.StateSpace):
        A = np.asarray(sys_or_A.A, float)
        names = list(state_names or sys_or_A.state_labels)
    else:
        A = np.asarray(sys_or_A, float)
        names = list(state_names or [f"x{i}" for i in range(A.shape[0])])
    if A.size == 0:
        return []
    lam, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    out = []
    k0 = int(np.sum(np.abs(lam) < neutral_tol))
    if k0:
        # a repeated zero eigenvalue has no unique eigenvectors: participation in the neutral
        # subspace from its spectral projector P = V (W^H V)^-1 W^H (null spaces by SVD)
        U, _, Vh = np.linalg.svd(A)
        V, W = Vh[-k0:].conj().T, U[:, -k0:]
        P = V @ np.linalg.solve(W.conj().T @ V, W.conj().T)
        p = np.abs(np.diag(P))
        p = p / p.sum() if p.sum() > 0 else p
        z = complex(np.max(np.abs(lam[np.abs(lam) < neutral_tol])))
        out.append(Mode(z, 1.0, float(abs(z)), True,
                        {n: float(v) for n, v in zip(names, p, strict=True)}, k0))
    for i, ev in enumerate(lam):
        if abs(ev) < neutral_tol:
            continue
        if ev.imag < -1e-12 * max(1.0, abs(ev)):
            continue
        p = vl[:, i].conj() * vr[:, i]
        c = np.sum(p)
        p = np.abs(p / c) if abs(c) > 1e-300 else np.abs(p)
        p = p / p.sum() if p.sum() > 0 else p
        wn = abs(ev)
        out.append(Mode(complex(ev.real, abs(ev.imag) if abs(ev.imag) > 1e-12 else 0.0),
                        float(-ev.real / wn), float(wn), False,
                        {n: float(v) for n, v in zip(names, p, strict=True)}))
    out.sort(key=lambda m: (not m.neutral, -m.eig.real))
    return out


def worst_damping(ms: Sequence[Mode]) -> Mode | None:
    """The least-damped non-neutral mode (ties: the slower).

    Parameters
    ----------
    ms : sequence of Mode
        Modes (:func:`modes`).

    Returns
    -------
    Mode or None
        The mode, or None if every mode is neutral.
    """
    live = [m for m in ms if not m.neutral]
    if not live:
        return None
    return min(live, key=lambda m: (round(m.zeta, 9), -m.eig.real))


# ------------------------------------------------------------------------------------------
# Root loci over a gain
# ------------------------------------------------------------------------------------------
def gain_locus(opp: OperatingPoint, key: str, gains: Sequence[float],
               **lin_kw) -> np.ndarray:
    """Closed-loop eigenvalues for each value of parameter ``key`` (a root locus).

    For each gain the analytic equilibrium is recomputed (it may depend on the gain, e.g.
    a regulator's or the set point's) and the fused system re-linearised; the eigenvalues
    are those of A(k), sorted by real part.

    Parameters
    ----------
    opp : OperatingPoint
        The operating point whose inputs and other parameters are kept.
    key : str
        The parameter's prefixed name (``"reg_k_fs"``).
    gains : sequence of float
        Its values.
    **lin_kw
        Passed to :func:`~wtcontrol.analysis.linear.linearisation.linearize` (``path``,
        ``sides``, ``setpoint_mode``).

    Returns
    -------
    numpy.ndarray
        (len(gains), nx) complex eigenvalues [rad/s].
    """
    asm = opp.asm
    out = np.empty((len(gains), asm.layout.nx), dtype=complex)
    for j, k in enumerate(gains):
        prm = dict(opp.overrides)
        prm[key] = float(k)
        full = asm.check_params(prm)
        x0, info, full = asm.start(dict(opp.inputs), full, given=prm)
        o = OperatingPoint(asm, dict(opp.inputs), np.asarray(x0, float), full, prm, info)
        A = np.asarray(linearize(o, **lin_kw).A)
        ev = np.linalg.eigvals(A)
        out[j] = ev[np.argsort(ev.real)]
    return out
