"""Sec. 5.2 reproduction: the modified speed controller from above rated wind to cut-in.

Reproduces Figs. 3.5 and 5.1 (the default and modified speed-reference curves, eq. 3.4
with coefficients from eq. 3.10) and Fig. 5.2 (wind, c_p and pitch; speed against its
reference; power) for one unregulated turbine, and checks the thesis's numbers:

* both coefficient vectors (Sec. 3.6.1 and 5.1);
* c_p held at its maximum up to about 9 m/s, about 0.42 at 12 m/s;
* the reference reaches 1.0 pu from about 0.5 pu power;
* the turbine shuts down when the wind reaches cut-in (2 m/s);
* 1.83 MW at a constant 9.6 m/s for one 3 MW turbine (Sec. 7.2).

Writes ``<out>/sec5_2/summary.json`` and PNG figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wtcontrol.core.params import SpeedParams
from wtcontrol.models.turbine import TurbineConfig, build_turbine, turbine_equilibrium
from wtcontrol.models.wind import demo_series
from wtcontrol.plotting import cp_surface_figure, demo_figure, save_cached, speed_curve_figure
from wtcontrol.runtime.files import write_frame_atomic, write_json_atomic
from wtcontrol.simulation.run import simulate

THESIS = {
    "default_A": [0.370047, 1.098151, -0.468198],
    "modified_A": [0.420989, 1.912509, -1.466922],
    "cp_within_1pct_up_to_ms": 9.0,
    "cp_at_12_ms": 0.42,
    "omega_ref_1pu_from_power_pu": 0.5,
    "rated_speed_time_s": 220.0,
    "shutdown_before_s": 1200.0,
    "steady_power_9_6_ms_MW": 1.83,
}


def steady_curve(cfg: TurbineConfig, winds: np.ndarray) -> dict[str, np.ndarray]:
    """The quasi-static power curve: the turbine's equilibrium over wind speed.

    Parameters
    ----------
    cfg : TurbineConfig
        The turbine.
    winds : numpy.ndarray
        Wind speeds [m/s].

    Returns
    -------
    dict of str to numpy.ndarray
        ``omega`` [pu], ``beta`` [deg], ``P_g`` [pu], ``c_p`` and ``lam`` (tip-speed ratio)
        at each wind speed.
    """
    asm = build_turbine(cfg)
    rows = [turbine_equilibrium(float(v), asm.params)[1] for v in winds]
    return {k: np.array([r[k] for r in rows]) for k in ("omega", "beta", "P_g", "c_p", "lam")}


def main(quick: bool = False, out: str | Path = "results") -> dict:
    """Run the Sec. 5.2 demonstration of the modified speed controller on one 3 MW turbine.

    Writes ``<out>/sec5_2/summary.json``, ``timeseries.csv`` and Figs. 3.5, 5.1, 5.2 and 6.2.

    Parameters
    ----------
    quick : bool
        Accepted for the studies' common signature; the study is the same.
    out : str or pathlib.Path
        The results folder.

    Returns
    -------
    dict
        The summary: the speed curves' coefficients, c_p checks, the times at and back to
        rated speed, the shutdown (if any), the steady power at 9.6 m/s, the turbine's data,
        the thesis's values and the figures.
    """
    out = Path(out) / "sec5_2"
    out.mkdir(parents=True, exist_ok=True)
    cfg = TurbineConfig(farm=False)  # one 3 MW turbine as in Sec. 5.2
    modified = SpeedParams()
    default = SpeedParams.default_curve()
    a_mod, a_def = modified.coefficients, default.coefficients

    # quasi-static checks from the equilibria
    winds = np.arange(3.0, 12.0 + 1e-9, 0.01)
    sc = steady_curve(cfg, winds)
    cp_max = cfg.surface.maximum(0.0)[0]
    within = winds[sc["c_p"] >= 0.99 * cp_max]
    v_cp_1pct = float(within.max())
    asm = build_turbine(cfg)
    cp_12 = float(turbine_equilibrium(12.0, asm.params)[1]["c_p"])
    p_96 = float(turbine_equilibrium(9.6, asm.params)[1]["P_g"]) * cfg.turbine.s_base_MVA
    # power at which omega_ref reaches 1.0 pu (smallest root of the curve = 1)
    pgrid = np.linspace(0.0, 1.0, 100001)
    from wtcontrol.models.blocks.speed import speed_reference

    wref = speed_reference(pgrid, modified)
    p_knee = float(pgrid[np.argmax(wref >= 1.0 - 1e-9)])

    # the dynamic demonstration
    wind = demo_series()
    t_end = 400.0 if quick else float(wind.t[-1])
    if quick:
        wind = wind.window(0.0, t_end)
    res = simulate(asm, {"v": wind}, t_end)
    i_rated = np.flatnonzero(res["omega"] >= 0.999)
    t_rated = float(res.t[i_rated[0]]) if i_rated.size else None
    # the run starts at rated speed (13 m/s): report the first return to rated speed after
    # the first dip below it, as the thesis's "reaches nominal speed at ~220 s"
    dips = np.flatnonzero(res["omega"] < 0.99)
    t_rated_again = None
    p_at_rated_again = None
    if dips.size:
        after = np.flatnonzero((res.t > res.t[dips[0]]) & (res["omega"] >= 0.999))
        if after.size:
            t_rated_again = float(res.t[after[0]])
            p_at_rated_again = float(res["P_g"][after[0]])
    shutdown = next((e for e in res.events if e["kind"] == "shutdown"), None)

    summary = {
        "study": "Sec. 5.2 demonstration of the modified speed controller",
        "speed_curve_default_A": [float(a) for a in a_def],
        "speed_curve_modified_A": [float(a) for a in a_mod],
        "cp_max": cp_max,
        "cp_within_1pct_of_max_up_to_wind_ms": v_cp_1pct,
        "cp_steady_at_12_ms": cp_12,
        "omega_ref_reaches_1pu_at_power_pu": p_knee,
        "rated_speed_regained_time_s": t_rated_again,
        "power_when_rated_speed_regained_pu": p_at_rated_again,
        "first_time_at_rated_speed_s": t_rated,
        "shutdown_time_s": shutdown["t"] if shutdown else None,
        "shutdown_message": shutdown["message"] if shutdown else None,
        "run_status": res.status,
        "steady_power_at_9_6_ms_MW": p_96,
        "steady_power_at_9_6_ms_pu": p_96 / cfg.turbine.s_base_MVA,
        "turbine": {"radius_m": cfg.turbine.radius, "omega_n_rad_s": cfg.turbine.omega_n,
                    "omega_n_rpm": cfg.turbine.omega_n * 30 / np.pi,
                    "farm_radius_m": cfg.turbine.farm_radius,
                    "farm_omega_n_rpm": cfg.turbine.farm_omega_n * 30 / np.pi},
        "quick": quick,
        "thesis": THESIS,
    }

    p = np.linspace(0, 1, 400)
    # each drawn from its data, or copied from the user cache when this code drew it before
    figs = {
        "fig_3_5_default_speed_curve.png": (speed_curve_figure, (
            p, speed_reference(p, default), "Default speed curve (Fig. 3.5, Sec. 3.6.1)"),
            {}),
        "fig_5_1_modified_speed_curve.png": (speed_curve_figure, (
            p, speed_reference(p, modified), "Modified speed curve (Fig. 5.1, Sec. 5.1)"),
            {"knee": p_knee}),
        "fig_5_2_demonstration.png": (demo_figure, (res, wind.t, wind.v), {}),
        "fig_6_2_cp_curves.png": (cp_surface_figure, (cfg.surface,), {}),
    }
    for name, (draw, args, kw) in figs.items():
        save_cached(out / name, draw, *args, **kw)
    summary["figures"] = list(figs)
    write_json_atomic(out / "summary.json", summary)
    write_frame_atomic(out / "timeseries.csv", res.to_dataframe())
    return summary
