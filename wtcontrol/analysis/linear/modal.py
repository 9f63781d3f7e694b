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
    """One eigenvalue with its damping, natural frequency and participating states.

    Complex pairs appear once, with Im >= 0; participation factors |w_k v_k| are normalised
    to sum 1.  Neutral modes (|lambda| < ``NEUTRAL_TOL``) are reported together as one entry
    with their ``multiplicity`` and the participation of the neutral subspace.

    Parameters
    ----------
    eig : complex
        The eigenvalue [rad/s] (for the neutral entry: the largest |lambda| among them).
    zeta : float
        Damping ratio -Re(lambda) / |lambda| [-] (1 for the neutral entry).
    wn : float
        Natural frequency |lambda| [rad/s].
    neutral : bool
        True for the entry of the neutral modes.
    participation : dict of str to float
        Participation factor [-] of each state, normalised to sum 1.
    multiplicity : int
        Number of eigenvalues the entry stands for (the neutral modes'; 1 otherwise).
    """

    eig: complex
    zeta: float
    wn: float
    neutral: bool
    participation: dict[str, float]
    multiplicity: int = 1

    @property
    def f_hz(self) -> float:
        """Frequency of oscillation |Im(lambda)| / (2 pi) [Hz] (0 for a real mode)."""
        return abs(self.eig.imag) / (2 * math.pi)

    @property
    def tau(self) -> float:
        """Time constant 1/|Re| [s] (inf for neutral modes)."""
        return math.inf if self.eig.real == 0 else -1.0 / self.eig.real

    def top(self, n: int = 3, min_share: float = 0.05) -> list[tuple[str, float]]:
        """The states that take part most, largest share first.

        Parameters
        ----------
        n : int
            At most this many states.
        min_share : float
            Smallest participation factor [-] listed.

        Returns
        -------
        list of tuple of (str, float)
            ``(state, participation)`` pairs; the largest alone if none reaches
            ``min_share``.
        """
        items = sorted(self.participation.items(), key=lambda kv: -kv[1])
        return [(k, v) for k, v in items[:n] if v >= min_share] or items[:1]

    def describe(self) -> str:
        """One line: the eigenvalue, its damping ratio and the top participating states.

        Returns
        -------
        str
            E.g. ``"-0.12 +/- 0.8j (zeta 0.15): pitch_x_int 0.61, rotor_omega 0.30"``; for the
            neutral entry its multiplicity and largest |lambda|.
        """
        parts = ", ".join(f"{k} {v:.2f}" for k, v in self.top())
        if self.neutral:
            k = f" x{self.multiplicity}" if self.multiplicity > 1 else ""
            return f"neutral{k} (|lambda| <= {abs(self.eig):.0e}): {parts}"
        im = f" +/- {abs(self.eig.imag):.3g}j" if self.eig.imag else ""
        return f"{self.eig.real:.3g}{im} (zeta {self.zeta:.2f}): {parts}"

    def as_dict(self) -> dict[str, Any]:
        """The mode as JSON-ready numbers.

        Returns
        -------
        dict
            ``re``, ``im`` [rad/s], ``zeta`` [-], ``wn`` [rad/s], ``f_hz`` [Hz], ``neutral``,
            ``multiplicity`` and ``participation`` (the top five states with a share of at
            least 0.01).
        """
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
        The system, or its square state matrix A.
    state_names : sequence of str, optional
        Names of the states (default the system's state labels, or ``x0``, ``x1``, ... for
        a matrix).
    neutral_tol : float
        Eigenvalues with |lambda| below this [rad/s] are neutral and reported as one entry.

    Returns
    -------
    list of Mode
        The neutral entry first (if any), then the others by decreasing real part (the
        slowest first); empty for a system without states.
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
        Modes, as :func:`modes` returns them.

    Returns
    -------
    Mode or None
        The non-neutral mode with the smallest damping ratio; None if all are neutral.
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
    """Closed-loop eigenvalues for each value of one parameter (a root locus over a gain).

    For each gain the analytic equilibrium is recomputed (it may depend on the gain, e.g.
    a regulator's or the set point's) and the fused system re-linearised; the eigenvalues
    are those of A(k), sorted by real part.

    Parameters
    ----------
    opp : OperatingPoint
        The operating point whose inputs and parameter overrides are kept.
    key : str
        The parameter varied (a name of the assembly's parameters, e.g. ``"reg_k_fs"``).
    gains : sequence of float
        The values of ``key`` [the parameter's unit].
    **lin_kw
        ``path``, ``sides``, ``setpoint_mode`` for :func:`linearize`.

    Returns
    -------
    ndarray
        The eigenvalues [rad/s], shape (len(gains), nx), complex, each row in increasing
        real part.

    Raises
    ------
    ParameterError
        ``key`` is not a parameter of the assembly, or the builder rejects a value.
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
