"""Power-coefficient surfaces c_p(lambda, beta) and rotor aerodynamics (eqs. 2.4, 2.5).

Two kinds of surface, both packed into one flat float vector that the compiled kernel
:func:`cp_eval` reads (so that the same kernel serves the python-control blocks and the
fused fast path):

* :func:`analytic_surface` -- the fit of docs/model.md, Turbine: with x = 1/lambda - 0.035,
  c_p = c1 (c2 x - c3 beta - k beta^2.5 - c4) exp(-c5 x), c1 = 0.2861, c2 = 116,
  c3 = 0.02, k = 0.015, c4 = 2.204, c5 = 17.51.  It meets the thesis's anchors
  c_p,max = 0.50 at lambda = 9 (beta = 0) and c_p(80/12, 0) = 0.4254 (Sec. 5.1), and falls
  monotonically with beta everywhere (the common "0.08 beta, 0.035/(beta^3 + 1)" form
  does not, which flips the sign of the pitch-loop gain).
* :func:`read_cp_ct_cq` -- a tabulated surface from a ROSCO/OpenFAST ``Cp_Ct_Cq`` text
  file (pitch row, TSR row, wind row, then the Cp matrix), so any OpenFAST reference
  turbine can be used.  It is interpolated by bicubic Hermite patches with
  finite-difference slopes: continuous with continuous first derivatives (the solver
  and the linearisation need them).  Outside the table the value at the edge is held.

Negative c_p.  A table's values are kept as they are, negative ones included: public
rotor-performance tables (the NREL ones written by ROSCO) are about half negative at high
pitch and high tip-speed ratio, where the rotor brakes; the aerodynamic torque is then
negative and the rotor model (Sec. 3.2) decelerates, which the solvers handle like any other
torque.  The analytic fit's formula also turns negative at large pitch, but there it is an
artefact of the fit beyond the thesis's curves (Fig. 6.2 shows c_p >= 0); it is floored by a
softplus of width 0.005 (changes c_p > 0.05 by < 1e-6), so the fit never goes negative and
its derivative stays continuous where it reaches zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import EXIT_INPUT, WtcontrolError
from ..engine.interp import locate_interval
from ..runtime.jit import kernel

__all__ = [
    "CpSurface",
    "CpTableError",
    "analytic_surface",
    "read_cp_ct_cq",
    "table_surface",
    "cp_eval",
    "ANALYTIC_COEFFS",
]

#: coefficients of the analytic fit: (c1, c2, c3, k, c4, c5, x-offset, exponent)
ANALYTIC_COEFFS = {
    "c1": (0.2861, "docs/model.md, Turbine: fit to the thesis anchors"),
    "c2": (116.0, "docs/model.md, Turbine"),
    "c3": (0.02, "docs/model.md, Turbine: linear pitch term, monotonic shape"),
    "k": (0.015, "docs/model.md, Turbine: beta^2.5 term, meets 95 %/80 % energy at 3.3/6.0 deg"),
    "c4": (2.204, "docs/model.md, Turbine"),
    "c5": (17.51, "docs/model.md, Turbine"),
    "x0": (0.035, "docs/model.md, Turbine: x = 1/lambda - 0.035"),
    "expo": (2.5, "docs/model.md, Turbine"),
}
_KIND_ANALYTIC = 0.0
_KIND_TABLE = 1.0
_SOFTPLUS = 0.005  # width [-] of the analytic fit's softplus floor; changes c_p > 0.05 by < 1e-6
_NO_FLOOR = 0.0  # tables: no floor, the tabulated values (negative = braking) are kept


class CpTableError(WtcontrolError, ValueError):
    """A Cp_Ct_Cq file cannot be read; the message names the file and line."""

    exit_code = EXIT_INPUT


@dataclass(frozen=True)
class CpSurface:
    """A c_p(lambda, beta) surface packed for the compiled kernel.

    Made by :func:`analytic_surface`, :func:`table_surface` or :func:`read_cp_ct_cq`.
    Calling it, ``surface(lam, beta)``, evaluates c_p [-] at tip-speed ratio ``lam`` [-]
    and pitch ``beta`` [deg] (broadcast; a float for scalars).

    Parameters
    ----------
    name : str
        Where it came from (``"analytic"`` or the file path).
    packed : numpy.ndarray
        Flat float vector read by :func:`cp_eval`.
    lam_range : tuple of float
        The range of tip-speed ratios over which the surface is defined [-].
    beta_range : tuple of float
        The range of pitch angles over which the surface is defined [deg].
    """

    name: str
    packed: np.ndarray = field(repr=False)
    lam_range: tuple[float, float]
    beta_range: tuple[float, float]

    def __call__(self, lam, beta=0.0):
        """c_p at tip-speed ratio ``lam`` [-] and pitch ``beta`` [deg] (broadcasts)."""
        lam_b, beta_b = np.broadcast_arrays(np.asarray(lam, float), np.asarray(beta, float))
        out = np.empty(lam_b.shape)
        flat_l, flat_b, flat_o = lam_b.ravel(), beta_b.ravel(), out.reshape(-1)
        for i in range(flat_l.size):
            flat_o[i] = cp_eval(flat_l[i], flat_b[i], self.packed)
        return out if out.ndim else float(out)

    def maximum(self, beta: float = 0.0) -> tuple[float, float]:
        """The maximum power coefficient at a pitch angle, by a fine search then refinement.

        Parameters
        ----------
        beta : float, optional
            The pitch angle [deg].

        Returns
        -------
        cp_max : float
            The maximum c_p,max [-].
        lam_opt : float
            The tip-speed ratio lambda_opt at which it is reached [-].
        """
        from scipy.optimize import minimize_scalar

        grid = np.linspace(max(self.lam_range[0], 1.0), self.lam_range[1], 400)
        vals = self(grid, beta)
        i = int(np.argmax(vals))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        res = minimize_scalar(lambda x: -self(x, beta), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-8})
        return float(-res.fun), float(res.x)


# ------------------------------------------------------------------------------------------
# compiled evaluation
# ------------------------------------------------------------------------------------------
@kernel
def _softplus(x, s):
    # r = x / s > 40 (below) without the division: x > 40.000000001 s (a normal s > 0)
    # puts the exact quotient above 40 (1 + 2e-11) and so its rounding above 40 -- the
    # same branch, the same value (the c_p of a running turbine: x / s ~ 60-100)
    if s > 1e-300 and x > s * 40.000000001:
        return x
    r = x / s
    if r > 40.0:
        # s log1p(exp(-r)) < x exp(-r) / r < 1e-19 x: below half an ulp of x, so x + it
        # rounds to x exactly -- the same value without the exp and log1p
        return x
    if x > 0.0:
        return x + s * math.log1p(math.exp(-r))
    return s * math.log1p(math.exp(r))


@kernel
def cp_eval(lam, beta, cpv):
    """The power coefficient c_p(lambda, beta) from a packed surface vector.

    An analytic fit (floored smoothly near 0 by a softplus) or a bicubic Hermite
    interpolation of a table (clamped to the table's range).

    Parameters
    ----------
    lam : float
        The tip-speed ratio lambda [-].
    beta : float
        The pitch angle [deg].
    cpv : numpy.ndarray
        The packed surface (:attr:`CpSurface.packed`).

    Returns
    -------
    float
        The power coefficient c_p [-].
    """
    if cpv[0] == 0.0:
        # analytic: [0, c1, c2, c3, k, c4, c5, x0, expo, s]
        lam_s = lam if lam > 0.05 else 0.05
        b = beta if beta > 0.0 else 0.0
        x = 1.0 / lam_s - cpv[7]
        # b ** expo without the pow call at b = 0 (below rated, the usual case), where it
        # is 0 for every positive exponent, and as b b sqrt(b) for the usual 2.5 (a
        # deloaded turbine pitches all the time; the two differ by at most ~2 ulp, tested)
        if b == 0.0 and cpv[8] > 0.0:
            b_pow = 0.0
        elif cpv[8] == 2.5:
            b_pow = b * b * math.sqrt(b)
        else:
            b_pow = b ** cpv[8]
        raw = cpv[1] * (cpv[2] * x - cpv[3] * b - cpv[4] * b_pow - cpv[5]) * math.exp(
            -cpv[6] * x)
        return _softplus(raw, cpv[9])
    # table: [1, nl, nb, s (floor width, 0 = none), lam(nl), beta(nb), F, Fx, Fy, Fxy]
    nl = int(cpv[1])
    nb = int(cpv[2])
    off = 4
    lg = cpv[off:off + nl]
    bg = cpv[off + nl:off + nl + nb]
    base = off + nl + nb
    m = nl * nb
    lam_c = min(max(lam, lg[0]), lg[nl - 1])
    bet_c = min(max(beta, bg[0]), bg[nb - 1])
    i = locate_interval(lg, nl, lam_c)
    j = locate_interval(bg, nb, bet_c)
    dx = lg[i + 1] - lg[i]
    dy = bg[j + 1] - bg[j]
    t = (lam_c - lg[i]) / dx
    u = (bet_c - bg[j]) / dy
    # cubic Hermite basis
    h0t = 2 * t**3 - 3 * t**2 + 1
    h1t = -2 * t**3 + 3 * t**2
    g0t = (t**3 - 2 * t**2 + t) * dx
    g1t = (t**3 - t**2) * dx
    h0u = 2 * u**3 - 3 * u**2 + 1
    h1u = -2 * u**3 + 3 * u**2
    g0u = (u**3 - 2 * u**2 + u) * dy
    g1u = (u**3 - u**2) * dy
    val = 0.0
    for a in range(2):
        ha = h0t if a == 0 else h1t
        ga = g0t if a == 0 else g1t
        for c in range(2):
            hc = h0u if c == 0 else h1u
            gc = g0u if c == 0 else g1u
            k = (i + a) * nb + (j + c)
            val += (ha * hc * cpv[base + k] + ga * hc * cpv[base + m + k]
                    + ha * gc * cpv[base + 2 * m + k] + ga * gc * cpv[base + 3 * m + k])
    if cpv[3] > 0.0:  # a floor width (none for tables read here: braking is kept)
        return _softplus(val, cpv[3])
    return val


# ------------------------------------------------------------------------------------------
# constructors
# ------------------------------------------------------------------------------------------
def analytic_surface(**overrides: float) -> CpSurface:
    """The analytic c_p(lambda, beta) fit to the thesis's anchors, as a surface.

    With x = 1/lambda - x0: c_p = c1 (c2 x - c3 beta - k beta^expo - c4) exp(-c5 x), floored
    by a softplus of width 0.005 where it would turn negative.  The defaults meet
    c_p,max = 0.50 at lambda = 9 and c_p(80/12, 0) = 0.4254 (Sec. 5.1), fall monotonically
    with the pitch, and give 95 % and 80 % of the MPPT energy at 3.3 and 6.0 deg on the normal
    wind (Sec. 6.3); :doc:`/model`, section *Turbine*, gives the derivation.

    Parameters
    ----------
    **overrides : float
        Coefficients to change by name: ``c1``, ``c2``, ``c3``, ``k``, ``c4``, ``c5``,
        ``x0``, ``expo`` (:data:`ANALYTIC_COEFFS` has the defaults and their sources).

    Returns
    -------
    CpSurface
        The surface over lambda 0.5-20 and beta 0-45 deg, callable as ``surface(lam, beta)``.

    Raises
    ------
    KeyError
        If an override names no coefficient.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> cp = wt.analytic_surface()
    >>> round(cp(9.0, 0.0), 3), round(cp(80 / 12, 0.0), 4)
    (0.5, 0.4253)
    >>> bool(cp(8.0, 3.3) < cp(8.0, 0.0))  # pitching lowers c_p
    True
    """
    coeffs = {k: v for k, (v, _) in ANALYTIC_COEFFS.items()}
    unknown = set(overrides) - set(coeffs)
    if unknown:
        raise KeyError(f"analytic_surface: unknown coefficient(s) {sorted(unknown)}; "
                       f"allowed {sorted(coeffs)}")
    coeffs.update(overrides)
    packed = np.array([_KIND_ANALYTIC, coeffs["c1"], coeffs["c2"], coeffs["c3"], coeffs["k"],
                       coeffs["c4"], coeffs["c5"], coeffs["x0"], coeffs["expo"], _SOFTPLUS])
    return CpSurface("analytic", packed, (0.5, 20.0), (0.0, 45.0))


def table_surface(lam: np.ndarray, beta: np.ndarray, cp: np.ndarray,
                  name: str = "table") -> CpSurface:
    """A surface from a grid: ``cp[i, j]`` at ``lam[i]`` [-] and ``beta[j]`` [deg].

    The values are interpolated as they are (bicubic Hermite, derivatives by finite
    differences on the grid): negative entries (aerodynamic braking) stay negative, nodes
    are reproduced exactly.

    Parameters
    ----------
    lam : numpy.ndarray
        The tip-speed ratios [-], strictly increasing, at least 2.
    beta : numpy.ndarray
        The pitch angles [deg], strictly increasing, at least 2.
    cp : numpy.ndarray
        The power coefficients [-], one row per tip-speed ratio, finite.
    name : str, optional
        Where the grid came from, for the surface and the error messages.

    Returns
    -------
    CpSurface
        The surface, defined over the grid's ranges.

    Raises
    ------
    CpTableError
        If the grid is too small, the shapes do not match, a vector is not increasing or
        a value is not finite.

    Examples
    --------
    >>> lam = np.array([4.0, 8.0, 12.0])
    >>> beta = np.array([0.0, 10.0])
    >>> cp = np.array([[0.30, 0.10], [0.45, 0.20], [0.35, 0.05]])
    >>> surface = table_surface(lam, beta, cp, name="demo")
    >>> surface(8.0, 0.0), surface.lam_range
    (0.45, (4.0, 12.0))
    """
    lam = np.asarray(lam, float)
    beta = np.asarray(beta, float)
    cp = np.asarray(cp, float)
    if lam.ndim != 1 or beta.ndim != 1 or lam.size < 2 or beta.size < 2:
        raise CpTableError(f"{name}: need at least 2 TSR and 2 pitch values")
    if cp.shape != (lam.size, beta.size):
        raise CpTableError(f"{name}: Cp matrix is {cp.shape}, expected "
                           f"({lam.size} TSR rows, {beta.size} pitch columns)")
    for label, g in (("TSR", lam), ("pitch", beta)):
        if not np.all(np.diff(g) > 0):
            raise CpTableError(f"{name}: {label} vector is not strictly increasing")
    if not np.all(np.isfinite(cp)):
        raise CpTableError(f"{name}: Cp matrix has non-finite values")
    fx = np.gradient(cp, lam, axis=0)
    fy = np.gradient(cp, beta, axis=1)
    fxy = np.gradient(fx, beta, axis=1)
    packed = np.concatenate([[_KIND_TABLE, lam.size, beta.size, _NO_FLOOR], lam, beta,
                             cp.ravel(), fx.ravel(), fy.ravel(), fxy.ravel()])
    return CpSurface(name, packed, (float(lam[0]), float(lam[-1])),
                     (float(beta[0]), float(beta[-1])))


def read_cp_ct_cq(path: str | Path) -> CpSurface:
    """Read the power-coefficient table of a ROSCO/OpenFAST ``Cp_Ct_Cq`` text file.

    The file has comment lines ``# Pitch angle vector ... (deg)``, ``# TSR vector ...``,
    ``# Wind speed vector ...``, ``# Power coefficient``, then (optionally) thrust and
    torque tables; the Cp matrix has one row per TSR and one column per pitch angle.
    Negative entries (braking) are kept (see the module docstring).  The table is
    interpolated by bicubic Hermite patches (continuous first derivatives) and held at its
    edge outside it.

    Parameters
    ----------
    path : str or path-like
        The ``Cp_Ct_Cq`` text file.

    Returns
    -------
    CpSurface
        The power-coefficient surface, named after the file.

    Raises
    ------
    CpTableError
        If the file is missing, lacks a section, or has a matrix whose shape does not match
        its vectors or values that are not numbers; the message names the file and line.

    Examples
    --------
    >>> from importlib import resources
    >>> import wtcontrol as wt
    >>> table = resources.files("wtcontrol") / "data" / "turbines" / "Cp_Ct_Cq.IEA15MW.txt"
    >>> with resources.as_file(table) as path:
    ...     cp = wt.read_cp_ct_cq(path)
    >>> cp.name.endswith("Cp_Ct_Cq.IEA15MW.txt"), 0.4 < cp(9.0, 0.0) < 0.5
    (True, True)
    """
    p = Path(path)
    if not p.is_file():
        raise CpTableError(f"{p}: no such file")
    sections: dict[str, list[list[float]]] = {}
    current = None
    keys = {"pitch angle": "pitch", "tsr": "tsr", "wind speed": "wind",
            "power coefficient": "cp", "thrust coefficient": "ct", "torque coefficient": "cq"}
    with p.open() as fh:
        for lineno, line in enumerate(fh, 1):
            s = line.strip()
            if not s:
                continue
            if s.startswith("#"):
                low = s.lower()
                current = next((v for k, v in keys.items() if k in low), None)
                if current is not None:
                    sections[current] = []
                continue
            if current is None:
                raise CpTableError(f"{p}:{lineno}: numbers before any section header")
            try:
                sections[current].append([float(tok) for tok in s.split()])
            except ValueError:
                raise CpTableError(f"{p}:{lineno}: not a row of numbers: {s[:60]!r}") from None
    for need in ("pitch", "tsr", "cp"):
        if need not in sections or not sections[need]:
            raise CpTableError(f"{p}: missing section '{need}' (pitch, TSR and Power "
                               "coefficient are required)")
    pitch = np.concatenate([np.array(r) for r in sections["pitch"]])
    tsr = np.concatenate([np.array(r) for r in sections["tsr"]])
    rows = sections["cp"]
    if any(len(r) != pitch.size for r in rows) or len(rows) != tsr.size:
        raise CpTableError(
            f"{p}: Power coefficient table is {len(rows)} rows of "
            f"{sorted({len(r) for r in rows})} values; expected {tsr.size} rows (TSR) of "
            f"{pitch.size} values (pitch)")
    return table_surface(tsr, pitch, np.array(rows), name=str(p))


def write_cp_ct_cq(path: str | Path, lam: np.ndarray, beta: np.ndarray, cp: np.ndarray,
                   wind: float = 10.0) -> None:
    """Write a ``Cp_Ct_Cq`` file (Cp table only, thrust/torque as zeros) -- for tests/tools."""
    lines = ["# ----- Rotor performance tables written by wtcontrol -----", "",
             f"# Pitch angle vector, {len(beta)} entries - x axis (matrix columns) (deg)",
             " ".join(f"{b:.4f}" for b in beta),
             f"# TSR vector, {len(lam)} entries - y axis (matrix rows) (-)",
             " ".join(f"{x:.4f}" for x in lam),
             "# Wind speed vector - z axis (m/s)", f"{wind:.4f}", "", "# Power coefficient", ""]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in np.asarray(cp)]
    for title in ("Thrust coefficient", "Torque coefficient"):
        lines += ["", f"#  {title}", ""]
        lines += [" ".join("0.000000" for _ in beta) for _ in lam]
    from ..runtime.files import write_text_atomic

    write_text_atomic(path, "\n".join(lines) + "\n")
