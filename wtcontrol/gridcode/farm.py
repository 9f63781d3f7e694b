"""The farm alone on a stiff bus, driven by a test frequency, judged against its baseline.

The turbine/farm model (:func:`wtcontrol.build_turbine`, Ch. 3-5 of the thesis) with a
regulator that reads the frequency (f-reg, c-reg or a user's) is run with the wind and, as
the frequency its regulator measures, the test signal after the measurement model and the
product's law::

    f_test --> F_FME --> f_meas --> product law --> dP_req [MW] --> adapter --> f [pu] --> farm
                                                                 (static inverse)

The **adapter** (chosen, not in the thesis: how a wind park's plant controller would offer
a product with the thesis's regulators) turns the requested power into the regulator's
frequency input, f = 1 - k(dP_req), with k the inverse of the farm's own steady-state
response: the response dP_ss(k) to a held frequency deviation k [pu] is simulated once
(:meth:`Farm.static_curve`, holds of :data:`STATIC_HOLD_S`), so that a held request is met
in steady state, and the regulator's dynamics are the farm's.  Where the request exceeds
what the farm can give (the headroom), k stays at the curve's end.

Every response is the test run minus the **baseline**, the same farm with the same wind at
50 Hz (FCR-TR v1.1 §3.8: a provider without a fixed set point needs a baseline); the
**available power** is the same farm undeloaded (the thesis's "0 deg", beta0 = -1 deg,
Sec. 3.7) in the same wind, and the headroom available - baseline bounds every upward
capacity.

F(s) two ways: from simulated sine tests (:mod:`wtcontrol.gridcode.evaluate`) and from the
linearised farm at the sine test's operating point (:meth:`Farm.linear_F`: python-control's
frequency response of the linear model from the regulator's frequency to the delivered
power, times the adapter's and the product law's slopes and F_FME).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .editions import FcrEdition, GridcodeError
from .signals import DT, TestSignal, fme

__all__ = ["Farm", "StaticCurve", "Response", "STATIC_HOLD_S", "REFERENCE_BETA0",
           "wind_spec"]

#: hold of each step of the static curve [s]: chosen equal to the FCR-D programme's 300-s
#: holds (FCR-TP 2025), five times the pitch integral's 60-s leak
STATIC_HOLD_S = 300.0
#: the static curve's frequency deviations [pu] (chosen: 1 mHz to 6 Hz equivalent,
#: geometric, 24 a side; with the monotone cubic inverse the sine tests agree with the
#: linear F to < 1 % on the thesis's farm, 16 linear points left a 2-3 % offset)
STATIC_K = np.geomspace(2e-5, 0.12, 24)
#: the undeloaded reference offset [deg]: the thesis's "0 deg" (Sec. 3.7, 6.3)
REFERENCE_BETA0 = -1.0
#: settling run before a linearisation [s] (chosen: 15 times the pitch leak's 60 s)
SETTLE_S = 900.0


def wind_spec(spec, duration: float | None = None):
    """A wind for the farm from a number, a turbulent specification, a CSV file or a series.

    Parameters
    ----------
    spec : float, str or WindSeries
        A number (a constant wind [m/s], also as a string), ``"turbulent:V[:SEED]"`` (IEC NTM
        class B around V m/s, seed SEED, default 0), the path of a wind CSV file (time_s,
        wind_ms: the farm average) or a :class:`~wtcontrol.models.wind.WindSeries`.
    duration : float, optional
        Not used (the length of a turbulent series is set by :meth:`Farm.wind_input`).

    Returns
    -------
    float, tuple or WindSeries
        The constant wind [m/s], ``("turbulent", V, SEED)``, or the series.

    Raises
    ------
    GridcodeError
        If ``spec`` is none of these, or a turbulent specification is malformed.
    """
    from .. import read_wind_csv
    from ..models.wind import WindSeries

    if isinstance(spec, WindSeries):
        return spec
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        return float(spec)
    s = str(spec).strip()
    try:
        return float(s)
    except ValueError:
        pass
    if s.startswith("turbulent:"):
        parts = s.split(":")[1:]
        try:
            v = float(parts[0])
            seed = int(parts[1]) if len(parts) > 1 else 0
        except (ValueError, IndexError):
            raise GridcodeError(f"wind {spec!r}: write turbulent:V or turbulent:V:SEED "
                                "(mean wind [m/s], integer seed)") from None
        return ("turbulent", v, seed)
    from pathlib import Path

    if Path(s).is_file():
        return read_wind_csv(s, represents="farm")
    raise GridcodeError(f"wind {spec!r}: give a speed in m/s, turbulent:V[:SEED] or a wind "
                        "CSV file (time_s, wind_ms; the farm average)")


@dataclass
class StaticCurve:
    """The farm's steady-state response to a held regulator frequency deviation.

    The response dP_ss [MW] to a held deviation k [pu] (f = 1 - k), both signs, monotone (made
    so: a step that gives less than the one before, at the saturation, counts as the one
    before).

    Parameters
    ----------
    k : numpy.ndarray
        The held deviations [pu], ascending, 0 included.
    dp : numpy.ndarray
        The steady responses [MW], monotone, one per deviation.
    raw : numpy.ndarray
        The responses as simulated, before they were made monotone [MW].
    """

    k: np.ndarray
    dp: np.ndarray
    raw: np.ndarray

    @property
    def up_max(self) -> float:
        """The largest upward steady response [MW] (the headroom the regulator reaches)."""
        return float(self.dp[-1])

    @property
    def down_max(self) -> float:
        """The largest downward steady response [MW], as a positive number."""
        return float(-self.dp[0])

    @cached_property
    def _pchip(self):
        from scipy.interpolate import PchipInterpolator

        x, y = self.dp, self.k
        keep = np.r_[True, np.diff(x) > 1e-9]
        if keep.sum() < 2:  # no response at all (no headroom): k = 0 for any request
            return None, x[keep], y[keep]
        return PchipInterpolator(x[keep], y[keep], extrapolate=False), x[keep], y[keep]

    def inverse(self, dp_req):
        """The deviation k [pu] that gives a requested response, by the curve's monotone inverse.

        Parameters
        ----------
        dp_req : array_like
            The requested response [MW].

        Returns
        -------
        numpy.ndarray
            The deviation k [pu], by monotone cubic (PCHIP) interpolation through the
            curve's points; beyond the curve's ends its end; zero for a curve without any
            response.
        """
        f, x, y = self._pchip
        dp_req = np.asarray(dp_req, float)
        d = np.clip(dp_req, x[0], x[-1])
        k = np.zeros_like(d) if f is None else f(d)
        # no request is no deviation: the curve passes through (0, 0) by construction, a
        # point the PCHIP's de-duplication may have dropped where the curve is flat there
        return np.where(dp_req == 0.0, 0.0, k)

    def slope_inverse(self, dp: float) -> float:
        """The slope dk/d(dP) [pu/MW] of the inverse curve at a response.

        Parameters
        ----------
        dp : float
            The response [MW] (clipped to the curve's range).

        Returns
        -------
        float
            The PCHIP's derivative [pu/MW]; zero for a curve without any response.
        """
        f, x, _ = self._pchip
        return 0.0 if f is None else float(f.derivative()(np.clip(dp, x[0], x[-1])))


@dataclass
class Response:
    """One test run against its baseline.

    Parameters
    ----------
    signal : TestSignal
        The test signal run.
    capacity : float
        The capacity tested [MW] (RfG: the reference power P_ref).
    t : numpy.ndarray
        Times of the run [s].
    f_test : numpy.ndarray
        The test frequency [Hz].
    f_meas : numpy.ndarray
        The measured frequency, after the measurement model F_FME [Hz].
    dp_req : numpy.ndarray
        The product law's request [MW].
    f_reg : numpy.ndarray
        The regulator's frequency input [pu], from the adapter.
    p : numpy.ndarray
        The farm's delivered power in the test [MW].
    p_base : numpy.ndarray
        The baseline's power (same farm and wind at 50 Hz) [MW].
    beta : numpy.ndarray
        Pitch angle [deg].
    omega : numpy.ndarray
        Rotor speed [pu].
    status : str
        The run's status (``"ok"`` or why it stopped).
    message : str
        The run's summary line.
    meta : dict
        Further information (the run's ``events``).
    """

    signal: TestSignal
    capacity: float
    t: np.ndarray
    f_test: np.ndarray
    f_meas: np.ndarray
    dp_req: np.ndarray
    f_reg: np.ndarray
    p: np.ndarray
    p_base: np.ndarray
    beta: np.ndarray
    omega: np.ndarray
    status: str
    message: str
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def dp(self) -> np.ndarray:
        """Delivered response [MW]: test power minus baseline."""
        return self.p - self.p_base

    def to_frame(self):
        """The run's traces as a table indexed by time.

        Returns
        -------
        pandas.DataFrame
            Columns ``f_test_Hz``, ``f_meas_Hz``, ``dP_req_MW``, ``f_reg_pu``, ``P_MW``,
            ``P_baseline_MW``, ``dP_MW``, ``beta_deg`` and ``omega_pu``; index ``t_s`` [s].
        """
        import pandas as pd

        return pd.DataFrame({
            "f_test_Hz": self.f_test, "f_meas_Hz": self.f_meas, "dP_req_MW": self.dp_req,
            "f_reg_pu": self.f_reg, "P_MW": self.p, "P_baseline_MW": self.p_base,
            "dP_MW": self.dp, "beta_deg": self.beta, "omega_pu": self.omega},
            index=pd.Index(self.t, name="t_s"))


class Farm:
    """A farm (or one turbine) with a regulator at a deloading and a wind, alone on a stiff bus.

    Parameters
    ----------
    cfg : TurbineConfig or str or None
        The turbine/farm (default the thesis's 60 MW farm); a turbine file or a shipped
        turbine's name (``"IEA-15-240-RWT"``).
    regulator : str or python-control system
        ``"f-reg"``, ``"c-reg"`` or a user's regulator reading ``f`` (P-reg and MPPT do
        not read the frequency: an error).
    beta0 : float
        Pitch offset [deg], in [-10, 45] (the deloading, Sec. 6.3).
    wind : float, str or WindSeries
        See :func:`wind_spec`; its mean must lie between cut-in and cut-out.
    params : dict, optional
        Further parameter overrides by prefixed name.
    ed : FcrEdition, optional
        The FCR edition, for T_FME and f0 (default ``FcrEdition()``).
    label : str, optional
        The farm's name in reports (default: turbine, regulator, offset and wind).
    static_sides : {"both", "up", "down"}
        Which side of the static curve to compute (an upward product needs only "up";
        a request on the side not computed gets no response).

    Raises
    ------
    GridcodeError
        If the regulator does not read the frequency, ``beta0`` or ``static_sides`` is out
        of range, or the wind is below cut-in, not below cut-out or malformed.
    ParameterError
        If ``params`` names a parameter the system does not have.
    """

    def __init__(self, cfg=None, regulator="f-reg", beta0: float = 3.3, wind=12.0,
                 params: dict | None = None, ed: FcrEdition | None = None,
                 label: str | None = None, static_sides: str = "both") -> None:
        from .. import TurbineConfig, build_turbine, load_turbine_toml

        if cfg is None:
            cfg = TurbineConfig()
        elif not isinstance(cfg, TurbineConfig):
            cfg = load_turbine_toml(cfg)
        self.cfg = cfg
        self.ed = ed or FcrEdition()
        if static_sides not in ("both", "up", "down"):
            raise GridcodeError(f"static_sides {static_sides!r}: 'both', 'up' or 'down'")
        self.static_sides = static_sides
        if isinstance(regulator, str) and regulator in ("p-reg", "mppt"):
            raise GridcodeError(
                f"regulator {regulator!r} does not read the frequency (P-reg follows the "
                "farm's own power set point, Sec. 4.2; MPPT has no regulator): it gives no "
                "frequency response to qualify; choose f-reg, c-reg or a regulator that "
                "reads f")
        self.asm = build_turbine(cfg, regulator)
        self.regulator = str(self.asm.meta["regulator"])  # the name, or a user's label
        if "f" not in self.asm.inputs:
            raise GridcodeError(
                f"regulator {self.regulator!r} does not read the frequency f (its inputs: "
                f"{self.asm.inputs}): it gives no frequency response to qualify")
        if not np.isfinite(beta0) or not -10.0 <= beta0 <= 45.0:
            raise GridcodeError(f"deloading beta0 = {beta0!r} deg out of range [-10, 45]")
        self.beta0 = float(beta0)
        self.params = {**(params or {}), "pitch_beta0": self.beta0}
        self.asm.check_params(self.params)  # unknown keys: an error naming them
        self._wind = wind_spec(wind)
        self._series = None
        self.label = label or self._default_label()
        self._check_wind(self.v_mean, "mean wind")
        self._baseline = None
        self._available = None

    # -- the farm's data ---------------------------------------------------------------
    @property
    def base_MVA(self) -> float:
        """The power base of the model [MVA]: the farm's rating, or one turbine's."""
        t = self.cfg.turbine
        return t.farm_MVA if self.cfg.farm else t.s_base_MVA

    @property
    def eta(self) -> float:
        """The generator efficiency (1 for the thesis's turbine; a datasheet's value otherwise)."""
        return float(self.cfg.turbine.generator_efficiency)

    @property
    def rated_MW(self) -> float:
        """The farm's maximum capacity [MW]: the power-order limit, electrical."""
        return float(self.asm.params["speed_p_max"] * self.base_MVA * self.eta)

    @property
    def turbulent(self) -> bool:
        """Whether the wind varies (a turbulent specification or a series), not a constant."""
        return not isinstance(self._wind, float)

    @property
    def v_mean(self) -> float:
        """The mean wind speed [m/s]."""
        w = self._wind
        if isinstance(w, float):
            return w
        if isinstance(w, tuple):
            return float(w[1])
        return float(w.mean)

    def _default_label(self) -> str:
        name = "thesis farm" if self.cfg.datasheet is None and self.cfg.farm else (
            "IEA-15-240-RWT" if self.cfg.datasheet is not None else "turbine")
        w = self._wind
        wind = (f"{w:g} m/s" if isinstance(w, float) else
                f"turbulent {w[1]:g} m/s (seed {w[2]})" if isinstance(w, tuple) else w.name)
        return f"{name}, {self.regulator}, beta0 = {self.beta0:g} deg, {wind}"

    def _check_wind(self, v: float, what: str) -> None:
        t = self.cfg.turbine
        if not v > t.v_cut_in:
            raise GridcodeError(f"{what} {v:g} m/s is not above the cut-in {t.v_cut_in:g} "
                                "m/s: the farm does not run")
        if v >= t.v_cut_out:
            raise GridcodeError(f"{what} {v:g} m/s is not below the cut-out "
                                f"{t.v_cut_out:g} m/s")

    def wind_input(self, duration: float):
        """The wind input for a run of a given length.

        A turbulent specification is synthesised on first use (at least 1200 s long).

        Parameters
        ----------
        duration : float
            The run's length [s].

        Returns
        -------
        float or WindSeries
            The constant wind [m/s], or a series covering ``duration``.

        Raises
        ------
        GridcodeError
            If a given series is shorter than ``duration``, or a series' minimum is not above
            cut-in or not below cut-out.
        """
        w = self._wind
        if isinstance(w, float):
            return w
        if isinstance(w, tuple):
            if self._series is None or self._series.t[-1] < duration:
                from .. import synthesise

                self._series = synthesise("normal", w[2], duration=float(np.ceil(
                    max(duration, 1200.0))), v_mean=w[1], method="filter", band=None)
                self._check_wind(float(self._series.v.min()), "turbulent wind (its minimum)")
            return self._series
        if w.t[-1] < duration:
            raise GridcodeError(f"wind series {w.name!r} covers {w.t[-1]:g} s; the test "
                                f"needs {duration:g} s")
        self._check_wind(float(w.v.min()), f"wind series {w.name!r} (its minimum)")
        return w

    def power_MW(self, res) -> np.ndarray:
        """Delivered (electrical) power of a result.

        Parameters
        ----------
        res : Result
            A run of the farm's system.

        Returns
        -------
        numpy.ndarray
            ``P_g`` times the power base and the generator efficiency [MW].
        """
        return np.asarray(res["P_g"]) * self.base_MVA * self.eta

    # -- runs ----------------------------------------------------------------------------
    def simulate(self, f_reg, duration: float, asm=None, params=None):
        """One run with the wind and a given regulator frequency input.

        The solver's largest step is the test signals' sample time :data:`~.signals.DT` (the
        default, the shortest input interval, would be a ramp's corner next to a sample).

        Parameters
        ----------
        f_reg : float, tuple or dict
            The regulator's frequency input [pu]: a constant, ``(t, values)`` or any input form
            of :func:`~wtcontrol.simulation.simulate`.
        duration : float
            The run's length [s].
        asm : Assembly, optional
            The system run (default the farm's).
        params : dict, optional
            Parameter overrides (default the farm's).

        Returns
        -------
        Result
            The simulation result.
        """
        from .. import SolverPolicy, simulate

        asm = asm or self.asm
        inputs = {"v": self.wind_input(duration)}
        if "f" in asm.inputs:
            inputs["f"] = f_reg
        return simulate(asm, inputs, duration, params=params or self.params,
                        policy=SolverPolicy(max_step=DT))

    def _reference(self, which: str, duration: float):
        cached = self._baseline if which == "baseline" else self._available
        if cached is None or cached[0][-1] < duration - 1e-9:
            d = max(duration, 1200.0)
            if which == "baseline":
                res = self.simulate(1.0, d)
            else:
                mppt = self._mppt_asm
                prm = {k: v for k, v in self.params.items() if k in mppt.params}
                res = self.simulate(1.0, d, asm=mppt,
                                    params={**prm, "pitch_beta0": REFERENCE_BETA0})
            if res.status not in ("ok",):
                raise GridcodeError(f"{self.label}: the {which} run failed: "
                                    f"{res.summary_line()}")
            cached = (np.asarray(res.t), self.power_MW(res))
            if which == "baseline":
                self._baseline = cached
            else:
                self._available = cached
        return cached

    @cached_property
    def _mppt_asm(self):
        from .. import build_turbine

        return build_turbine(self.cfg, "mppt")

    def baseline(self, t: np.ndarray) -> np.ndarray:
        """Baseline power at given times: the same farm and wind at 50 Hz.

        Parameters
        ----------
        t : numpy.ndarray
            Times [s].

        Returns
        -------
        numpy.ndarray
            The baseline power [MW], interpolated from one cached run.

        Raises
        ------
        GridcodeError
            If the baseline run fails.
        """
        tb, pb = self._reference("baseline", float(np.max(t)))
        return np.interp(t, tb, pb)

    def available(self, t: np.ndarray) -> np.ndarray:
        """Available power at given times: the farm undeloaded in the same wind.

        Undeloaded is the thesis's "0 deg", beta0 = -1 deg (:data:`REFERENCE_BETA0`).

        Parameters
        ----------
        t : numpy.ndarray
            Times [s].

        Returns
        -------
        numpy.ndarray
            The available power [MW], interpolated from one cached run.

        Raises
        ------
        GridcodeError
            If the undeloaded run fails.
        """
        tb, pb = self._reference("available", float(np.max(t)))
        return np.interp(t, tb, pb)

    def headroom(self, duration: float = 1200.0) -> dict[str, float]:
        """Available minus baseline power over a time span; constant in constant wind.

        Parameters
        ----------
        duration : float
            The span [s], sampled every second.

        Returns
        -------
        dict of str to float
            ``min_MW`` and ``mean_MW`` of the headroom, ``baseline_MW`` and ``available_MW`` (the
            means) and ``energy_cost`` (1 - baseline / available, the deloading's energy cost).

        Raises
        ------
        GridcodeError
            If the baseline or the undeloaded run fails.
        """
        t = np.arange(0.0, duration + 1e-9, 1.0)
        pa, pb = self.available(t), self.baseline(t)
        h = pa - pb
        return {"min_MW": float(h.min()), "mean_MW": float(h.mean()),
                "baseline_MW": float(pb.mean()), "available_MW": float(pa.mean()),
                "energy_cost": float(1.0 - pb.mean() / pa.mean()) if pa.mean() > 0 else 0.0}

    @cached_property
    def static_curve(self) -> StaticCurve:
        """The steady response dP_ss(k) [MW] to held deviations f = 1 - k, constant wind at
        the mean speed (in turbulent wind too: the adapter is set on the mean)."""
        from .. import simulate

        n = STATIC_K.size
        ks = np.concatenate([-STATIC_K[::-1], STATIC_K])
        t_end = 1.0 + STATIC_HOLD_S
        dps = []
        for i, k in enumerate(ks):
            if (self.static_sides == "up" and i < n) or (self.static_sides == "down"
                                                         and i >= n):
                dps.append(0.0)  # the side not asked for: no response
                continue
            res = simulate(self.asm, {"v": self.v_mean,
                                      "f": {"steps": [(0.0, 1.0), (1.0, 1.0 - k)]}},
                           t_end, params=self.params)
            if not res.ok:
                raise GridcodeError(f"{self.label}: the static-curve run at f = 1 - {k:g} pu "
                                    f"failed: {res.summary_line()}")
            p = self.power_MW(res)
            dps.append(float(np.mean(p[res.t >= t_end - 10.0]) - p[0]))
        raw = np.array(dps)
        k_all = np.concatenate([ks[:n], [0.0], ks[n:]])
        dp_all = np.concatenate([raw[:n], [0.0], raw[n:]])
        # the sign is judged on the small deviations (the first quarter of each side);
        # at extreme deviations a farm may give less again (an overdriven power order
        # slows the rotor off its optimum): the curve is cut at its largest response
        # (a response within 1e-4 of the rating either way is none: a farm without headroom,
        # on its power limit, answers with numerical noise)
        q = max(n // 4, 1)
        up_small, down_small = raw[n:n + q], raw[n - q:n]
        tol = 1e-4 * self.rated_MW
        if (self.static_sides != "down" and np.max(up_small) < -tol) or (
                self.static_sides != "up" and np.min(down_small) > tol):
            raise GridcodeError(
                f"{self.label}: the regulator answers a held low frequency with less power "
                f"(dP = {up_small[-1]:.3g} MW at f = 1 - {ks[n + q - 1]:g} pu): it does not "
                "contain the frequency")
        # only the sides computed (a side not asked for would be a flat line of zeros)
        keep = np.ones(k_all.size, bool)
        if self.static_sides == "up":
            keep[:n] = False
        elif self.static_sides == "down":
            keep[n + 1:] = False
        k_all, dp_all = k_all[keep], dp_all[keep]
        # monotone from the centre outwards: the running maximum to the right of k = 0,
        # the running minimum to its left (each side cut at its largest response)
        c = int(np.flatnonzero(k_all == 0.0)[0])
        mono = dp_all.copy()
        mono[c:] = np.maximum.accumulate(dp_all[c:])
        mono[:c + 1] = np.minimum.accumulate(dp_all[:c + 1][::-1])[::-1]
        return StaticCurve(k_all, mono, dp_all)

    def respond(self, sig: TestSignal, capacity: float, product: str, *,
                f_act: float | None = None, rfg=None, ffr=None,
                t_fme: float | None = None, t_act: float = 1.3,
                ramp_s: float | None = None) -> Response:
        """Run a test signal for a product at a capacity and return the response against the baseline.

        Parameters
        ----------
        sig : TestSignal
            The test frequency.
        capacity : float
            The capacity tested [MW] (RfG: the reference power P_ref).
        product : str
            The product whose law turns the measured frequency into a request
            (:func:`~.signals.request`).
        f_act : float, optional
            The FFR activation frequency [Hz].
        rfg : RfgParams, optional
            The RfG mode's parameters.
        ffr : FfrEdition, optional
            The FFR edition.
        t_fme : float, optional
            The measurement lag [s] (default the edition's; FFR has its own).
        t_act : float
            The FFR activation time [s].
        ramp_s : float, optional
            A ramp time of the request [s] (see :func:`~.signals.request`).

        Returns
        -------
        Response
            The run against its baseline.

        Raises
        ------
        GridcodeError
            If the test does not start with no request, or a reference run fails.
        """
        from .signals import request

        t_fme = self.ed.t_fme if t_fme is None else float(t_fme)
        cache = sig.meta.setdefault("_fme", {})  # the same signal at several capacities
        if t_fme not in cache:
            cache[t_fme] = fme(sig.t, sig.f, t_fme)
        f_meas = cache[t_fme]
        dp_req = request(product, sig.t, f_meas, capacity, self.ed, rfg, ffr, f_act, t_act,
                         ramp_s)
        # rounding (f0 - 0.1 - 49.9 is not 0 in floating point) must not move the start
        # off the equilibrium at 1 pu: a request of rounding size is no request (where the
        # static curve is flat, its inverse would turn 1e-13 MW into a finite frequency)
        dp_req = np.where(np.abs(dp_req) < 1e-9 * max(1.0, abs(float(capacity))), 0.0, dp_req)
        f_reg = 1.0 - self.static_curve.inverse(dp_req)
        f_reg = np.where(np.abs(f_reg - 1.0) < 1e-9, 1.0, f_reg)
        if f_reg[0] != 1.0:
            raise GridcodeError(f"{sig.name}: the test must start with no request (it asks "
                                f"{dp_req[0]:.3g} MW at t = 0)")
        t_in, u_in = sig.t, f_reg
        if t_fme > 0:  # the lag's output is continuous: no repeated times needed
            keep = np.r_[True, np.diff(t_in) > 0]
            t_in, u_in = t_in[keep], u_in[keep]
        res = self.simulate((t_in, u_in), sig.duration)
        t = np.asarray(res.t)
        p = self.power_MW(res)
        return Response(sig, float(capacity), t, np.interp(t, sig.t, sig.f),
                        np.interp(t, sig.t, f_meas), np.interp(t, sig.t, dp_req),
                        np.interp(t, t_in, u_in), p, self.baseline(t),
                        np.asarray(res["beta"]), np.asarray(res["omega"]), res.status,
                        res.summary_line(), {"events": res.events})

    # -- linear F ------------------------------------------------------------------------
    def operating_point(self, dp_centre: float):
        """The farm settled at a requested response, in constant mean wind with a held frequency.

        Parameters
        ----------
        dp_centre : float
            The request [MW] the farm is settled at (through the static curve's inverse).

        Returns
        -------
        tuple of OperatingPoint and float
            The :class:`~wtcontrol.analysis.linear.OperatingPoint` and the largest remaining
            abs(dx/dt) (the settling's residual).
        """
        from .. import simulate
        from ..analysis.linear import OperatingPoint

        k = float(self.static_curve.inverse(dp_centre))
        f_c = 1.0 - k
        res = simulate(self.asm, {"v": self.v_mean, "f": {"steps": [(0.0, 1.0),
                                                                     (1.0, f_c)]}},
                       SETTLE_S, params=self.params)
        x = np.array([res[n][-1] for n in self.asm.state_names], dtype=float)
        prm = dict(res.params)
        u = np.array([{"v": self.v_mean, "f": f_c}[n] for n in self.asm.inputs])
        dx = np.empty(self.asm.layout.nx)
        p = self.asm.layout.pack_params(prm)
        self.asm.eval_rhs(x, u, p, np.zeros(self.asm.layout.nw), dx)
        opp = OperatingPoint(self.asm, {"v": self.v_mean, "f": f_c}, x, prm,
                             dict(self.params), {"branch": "settled by simulation",
                                                 "k_pu": k, "dp_centre_MW": dp_centre})
        return opp, float(np.max(np.abs(dx)))

    def linear_F(self, omega: np.ndarray, dp_centre: float, act_slope: float,
                 norm: float) -> tuple[np.ndarray, dict[str, Any]]:
        """F(j omega) of the linearised farm, normalised, at the sine test's operating point.

        From the test frequency's deviation (f_ref - f) [Hz] to the delivered power [MW]: the
        linear model's frequency response (python-control's state space of the fused system at
        the settled point, :func:`wtcontrol.analysis.linear.linearize`, evaluated by
        ``control.frequency_response``), times the adapter's slope dk/d(dP_req) from the static
        curve at ``dp_centre``, the product law's slope and F_FME(j omega), divided by ``norm``.

        Parameters
        ----------
        omega : numpy.ndarray
            Angular frequencies [rad/s].
        dp_centre : float
            The request at the operating point [MW].
        act_slope : float
            The product law's slope d(dP_req)/d(f_ref - f) [MW/Hz].
        norm : float
            The normalisation [MW/Hz] (the measured stationary response per Hz, as the sine tests
            are normalised).

        Returns
        -------
        tuple of numpy.ndarray and dict
            F at each ``omega`` (complex, in the caller's order) and ``residual``,
            ``k_slope_pu_per_MW``, ``dc_gain_MW_per_pu``, ``max_real_eig`` (of the linear
            model's A), ``states`` and ``f_reg_pu``.
        """
        import control as ct

        from ..analysis.linear import linearize

        opp, resid = self.operating_point(dp_centre)
        lin = linearize(opp)
        i_out = list(lin.output_labels).index("P_g")
        i_in = list(lin.input_labels).index("f")
        sub = ct.ss(lin.A, lin.B[:, [i_in]], lin.C[[i_out], :], lin.D[[i_out], [i_in]])
        # control.frequency_response returns the frequencies sorted: evaluate on the
        # sorted unique set and put the values back in the caller's order
        wu, back = np.unique(np.asarray(omega, float), return_inverse=True)
        h = np.asarray(ct.frequency_response(sub, wu).complex).reshape(-1)[back] \
            * self.base_MVA * self.eta  # MW per pu of f
        kprime = self.static_curve.slope_inverse(dp_centre)
        fme_jw = 1.0 / (self.ed.t_fme * 1j * np.asarray(omega) + 1.0)
        F = -h * kprime * act_slope * fme_jw / norm
        eig = np.linalg.eigvals(lin.A)
        return F, {"residual": resid, "k_slope_pu_per_MW": kprime,
                   "dc_gain_MW_per_pu": float(np.real(-h[np.argmin(omega)])),
                   "max_real_eig": float(np.max(eig.real)), "states": lin.nstates,
                   "f_reg_pu": opp.inputs["f"]}
