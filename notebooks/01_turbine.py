# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 01 · The turbine and its speed and pitch control (thesis Ch. 3, 5)
#
# This notebook walks through one full-converter wind turbine as wtcontrol models it:
#
# 1. the power-coefficient surface $c_p(\lambda, \beta)$ (eq. 2.4, Fig. 6.2);
# 2. the speed-reference curves of the speed controller (eq. 3.4, coefficients from eq. 3.10;
#    Figs. 3.5 and 5.1) and the steady operating points they give;
# 3. the Sec. 5.2 demonstration: wind from above rated down through cut-in (Fig. 5.2);
# 4. reaching signals by name, the pandas view, parameter overrides;
# 5. the python-control system under the hood (`asm.ios`) and a linearisation at 8 m/s.
#
# Imports name the module each function lives in; the most used ones are also at the top
# level (`import wtcontrol as wt; wt.build_turbine(...)`).
#
# Everything here runs in seconds. With the environment variable `WTCONTROL_QUICK=1` (the test
# suite sets it) the comparison with python-control's own simulation in Sec. 5 is shorter.

# %%
import os

import control as ct
import numpy as np
import pandas as pd

from wtcontrol.core.params import ParameterError, SpeedParams
from wtcontrol.models.blocks.speed import speed_reference
from wtcontrol.models.turbine import TurbineConfig, build_turbine, turbine_equilibrium
from wtcontrol.models.wind import demo_series
from wtcontrol.plotting import cp_surface_figure, demo_figure, speed_curve_figure
from wtcontrol.simulation import simulate

QUICK = os.environ.get("WTCONTROL_QUICK", "") not in ("", "0")
print("quick mode" if QUICK else "full mode")

# %% [markdown]
# ## 1. The c_p surface
#
# A `TurbineConfig` holds everything that defines a turbine: its data (`TurbineParams`), the
# $c_p$ surface and the controller parameters. `farm=False` is one 3 MW turbine (base
# 3.075 MVA); the default `farm=True` is the 20-turbine aggregate of Sec. 3.3.
#
# The default surface is an analytic fit that meets the thesis's anchors:
# $c_{p,\max} = 0.50$ at $\lambda = 9$ and $c_p(80/12, 0) = 0.4254$ (Sec. 5.1).

# %%
cfg = TurbineConfig(farm=False)
cp_max, lam_opt = cfg.surface.maximum(beta=0.0)
print(f"c_p,max = {cp_max:.4f} at lambda = {lam_opt:.3f}")
print(f"c_p(80/12, 0) = {cfg.surface(80 / 12, 0.0):.4f}")
print(f"rotor radius {cfg.turbine.radius:.1f} m, rated speed "
      f"{cfg.turbine.omega_n * 30 / np.pi:.2f} rpm")

# %%
fig = cp_surface_figure(cfg.surface)

# %% [markdown]
# ## 2. Speed-reference curves (eq. 3.4, 3.10)
#
# The speed controller follows $\omega_{ref} = A_0 + A_1 P_g + A_2 P_g^2$ (eq. 3.4). The
# coefficients solve eq. 3.10 for three wind speeds in the medium range. `SpeedParams()`
# is the thesis's *modified* curve of Sec. 5.1; `SpeedParams.default_curve()` the SIMPOW
# default of Sec. 3.6.1.

# %%
modified, default = SpeedParams(), SpeedParams.default_curve()
pd.DataFrame({"default (Sec. 3.6.1)": default.coefficients,
              "modified (Sec. 5.1)": modified.coefficients},
             index=["A0", "A1", "A2"])

# %%
p = np.linspace(0.0, 1.0, 300)
fig = speed_curve_figure(p, speed_reference(p, default), "Default speed curve (Fig. 3.5)")
fig = speed_curve_figure(p, speed_reference(p, modified), "Modified speed curve (Fig. 5.1)")

# %% [markdown]
# The steady state of the closed loop at constant wind is known analytically
# (`turbine_equilibrium`): partial load below about 9 m/s, then the speed limit, then full
# load (pitching) above rated wind.

# %%
asm = build_turbine(cfg, regulator="mppt")
winds = [4.0, 6.0, 8.0, 9.0, 9.6, 10.0, 11.0, 12.0, 13.0, 15.0]
rows = [turbine_equilibrium(v, asm.params)[1] for v in winds]
steady = pd.DataFrame(rows).set_index("v")
steady["P_g_MW"] = steady["P_g"] * cfg.turbine.s_base_MVA
steady.round(4)

# %% [markdown]
# ## 3. The Sec. 5.2 demonstration (Fig. 5.2)
#
# `demo_series()` is a deterministic 1200-s wind: 13 m/s (above rated), down to 7.5 m/s,
# back up to 12 m/s, then a staircase down to 1.5 m/s, below the cut-in speed of 2 m/s.
# `simulate` starts from the equilibrium at the first wind value. A run that stops early
# says so: here `status` is `"shutdown"`, with the time in `events`.

# %%
wind = demo_series()
res = simulate(asm, {"v": wind}, 1200.0)
print(res.summary_line())
res.events

# %%
fig = demo_figure(res, wind.t, wind.v)

# %% [markdown]
# ## 4. Signals by name, pandas, parameters
#
# Every block output, input and state is in the result by name; `P_g_MW` and `f_Hz` are
# derived. `res.meta` records the solver, the operating point and the package versions.

# %%
print(res.names())
print("omega range:", res["omega"].min().round(3), "-", res["omega"].max().round(3), "pu")
print("largest power:", res["P_g_MW"].max().round(3), "MW")
res.meta["versions"]

# %%
df = res.to_dataframe()  # each column named with its unit (res["omega"] by the bare name)
df[["v_m_per_s", "omega_pu", "omega_ref_pu", "beta_deg", "P_g_pu", "c_p"]].iloc[::1000]

# %%
os.makedirs("results", exist_ok=True)
df.to_csv("results/01_demo_timeseries.csv")

# %% [markdown]
# Parameters are overridden at simulation time by their prefixed name (every block's
# parameters carry its prefix: `speed_`, `pitch_`, `conv_`, `aero_`, ...). A misspelt name
# is an error, not silently ignored as in plain python-control:

# %%
deloaded = simulate(asm, {"v": 8.0}, 60.0, params={"pitch_beta0": 3.3})
print(f"8 m/s at beta0 = 3.3 deg: P_g = {deloaded['P_g'][-1]:.4f} pu "
      f"(vs {steady.loc[8.0, 'P_g']:.4f} pu at the default offset)")
try:
    simulate(asm, {"v": 8.0}, 60.0, params={"pitch_bet0": 3.3})
except ParameterError as exc:
    print("ParameterError:", exc)

# %%
pd.DataFrame(SpeedParams.describe()).head(8)

# %% [markdown]
# ## 5. The python-control system and a linearisation at 8 m/s
#
# `asm.ios` is a `control.InterconnectedSystem` built from one `nlsys` per thesis block,
# connected by signal name. `simulate` normally takes the compiled fast path; the
# python-control system is the reference it is tested against (`path="interconnect"`).

# %%
asm.ios

# %%
t_cmp = 60.0 if QUICK else 180.0
short = demo_series().window(0.0, t_cmp)
fast = simulate(asm, {"v": short}, t_cmp)
ref = simulate(asm, {"v": short}, t_cmp, path="interconnect")
print("largest speed difference fast vs python-control:",
      f"{np.max(np.abs(fast['omega'] - ref['omega'])):.2e} pu")

# %% [markdown]
# Linearise the python-control system at the 8 m/s equilibrium with `control.linearize`
# (`copy_names=True` keeps the signal names). The DC gain from wind to power agrees with
# the slope of the steady power curve; the poles are the closed loop's modes.
# Notebook 03 does this properly with `wtcontrol.analysis.linear` (checked operating points, loops,
# margins, root loci).

# %%
x0, op = asm.equilibrium({"v": 8.0}, asm.params)
print(op)
lin = ct.linearize(asm.ios, x0, [8.0], params=asm.params, copy_names=True)
print("states:", lin.state_labels)
wn, zeta, poles = ct.damp(lin, doprint=False)
pd.DataFrame({"pole": poles, "wn [rad/s]": wn, "zeta": zeta})

# %%
g = lin["P_g", "v"]
dv = 0.01
slope = (turbine_equilibrium(8.0 + dv, asm.params)[1]["P_g"]
         - turbine_equilibrium(8.0 - dv, asm.params)[1]["P_g"]) / (2 * dv)
print(f"dP_g/dv: DC gain {ct.dcgain(g):.5f} pu/(m/s), steady curve {slope:.5f} pu/(m/s)")
