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
# # 02 · The island and the three regulators (thesis Ch. 4, 6)
#
# The 60 MW wind farm runs in an island of six hydro units (Sec. 6.1, Table 6.1). Its
# fluctuating power moves the island frequency; the regulators of Ch. 4 use the turbine's
# speed and pitch controllers to damp that:
#
# * **MPPT** -- no regulator (maximum power point tracking);
# * **f-reg** -- frequency droop on the power order and the pitch (Figs. 4.1, 4.2);
# * **P-reg** -- feedback of the power's deviation from a slowly varying set point
#   (Figs. 4.3-4.5);
# * **c-reg** -- both combined (Figs. 4.7, 4.8).
#
# All three need headroom: the turbine is *deloaded* by a pitch offset $\beta_0$ (Sec. 6.3).
# This notebook builds the island, runs the four controls at 3.3° in the normal wind
# (Sec. 6.4.1), compares frequency and energy, shows a load step, and calibrates the pitch
# offset that gives 95 % of the MPPT energy.
#
# `WTCONTROL_QUICK=1` shortens the runs from 600 s to 200 s.

# %%
import os

import matplotlib.pyplot as plt
import pandas as pd

from wtcontrol.analysis.deload import calibrate_pitch_offset
from wtcontrol.models.island import TABLE_6_1, build_island, island_case, island_inputs
from wtcontrol.models.turbine import build_turbine
from wtcontrol.models.wind import reference_series
from wtcontrol.plotting import traces_figure
from wtcontrol.runs.scenario import THESIS_OFFSETS, Scenario, run_scenario
from wtcontrol.simulation import simulate

QUICK = os.environ.get("WTCONTROL_QUICK", "") not in ("", "0")
DURATION = 200.0 if QUICK else 600.0
print(f"runs of {DURATION:g} s")

# %% [markdown]
# ## 1. The island (Sec. 6.1)
#
# Six hydro units with PID governors, a gate servo and a water column, one frequency bus,
# constant-power loads, and the wind farm (`farm=True`: 20 × 3.075 MVA = 61.5 MVA).
# `"22%"` is the base case; `"36%"` takes G2 and G5 out (Sec. 6.5).

# %%
pd.DataFrame(TABLE_6_1, index=["rating [MVA]", "H [s]"]).rename(columns=lambda i: f"G{i}")

# %%
case = island_case("22%")
print(case.description)
print(f"hydro capacity {case.capacity_MVA:g} MVA, rotating energy {case.kinetic_energy_MWs:g} MWs")

asm = build_island(regulator="mppt", case="22%")
print("inputs:", asm.inputs)
print("outputs:", asm.outputs)
print("monitors:", sorted({m.kind for m in asm.monitors}))

# %% [markdown]
# Every run starts in steady state: the farm at its analytic equilibrium for the first wind
# value, the hydro units sharing the rest of the load in proportion to rating, 50 Hz.

# %%
x0, op = asm.equilibrium({"v": 8.0, "P_load": 203.0}, asm.params)
pd.Series({k: v for k, v in op.items() if k.startswith("P_") or k in ("loading", "branch")})

# %% [markdown]
# ## 2. One run by hand: MPPT in the normal wind
#
# `reference_series("normal")` is the shipped 600-s, farm-averaged normal wind (a seeded
# synthetic stand-in for the thesis's measured series, Sec. 3.9). `island_inputs` fills in
# the case's load. The thesis's "0°" is the default pitch controller with $\beta_0 = -1°$
# (`THESIS_OFFSETS`).

# %%
wind = reference_series("normal", duration=DURATION)
print(f"{wind.name}: mean {wind.mean:.2f} m/s, std {wind.std:.2f} m/s")
print("thesis offsets:", THESIS_OFFSETS)

res = simulate(asm, island_inputs(asm, wind), DURATION, params={"pitch_beta0": -1.0})
print(res.summary_line())

fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
axes[0].plot(res.t, res["v"], color="tab:blue")
axes[0].set_ylabel("wind [m/s]", color="tab:blue")
power_axis = axes[0].twinx()
power_axis.plot(res.t, res["P_wind"], color="tab:green")
power_axis.set_ylabel("wind-farm power [MW]", color="tab:green")
axes[0].set_title("MPPT at the default offset, normal wind")
axes[1].plot(res.t, res["f_Hz"])
axes[1].axhspan(49.9, 50.1, color="0.9")
axes[1].set(xlabel="time [s]", ylabel="frequency [Hz]")
for ax in axes:
    ax.grid(alpha=0.3)

# %% [markdown]
# ## 3. The four controls at 3.3° (Sec. 6.4.1, Figs. 6.7-6.10, Table 6.3)
#
# A `Scenario` describes one run (system, regulator, offset, wind, duration, events);
# `run_scenario` simulates it and returns its metrics. The same scenarios can be written as
# TOML files (`load_scenario`) and run with `wtcontrol simulate`. Energy yield is relative
# to MPPT at the default offset, as in the thesis's tables.

# %%
reference = run_scenario(Scenario(name="MPPT 0°", regulator="mppt", beta0=THESIS_OFFSETS["0°"],
                                  wind="normal", duration=DURATION))
e_ref = reference["metrics"]["energy_MWh"]

runs = {}
for reg in ("mppt", "f-reg", "p-reg", "c-reg"):
    sc = Scenario(name=f"{reg} 3.3°", regulator=reg, beta0=THESIS_OFFSETS["3.3°"],
                  wind="normal", duration=DURATION)
    runs[sc.name] = run_scenario(sc, traces=True, reference_energy_MWh=e_ref)
    print(f"{sc.name:12s} {runs[sc.name]['status']}")

# %%
band = {"49.9 Hz": (49.9, ":"), "50.1 Hz": (50.1, ":")}
results = {name: r["result"] for name, r in runs.items()}
fig = traces_figure(results, "f_Hz", "frequency [Hz]",
                    "Island frequency, normal wind, 3.3° offset (cf. Figs. 6.7-6.10)",
                    reference=band)
fig = traces_figure(results, "P_wind", "wind-farm power [MW]", "Wind-farm power")
fig = traces_figure(results, "beta", "pitch [deg]", "Pitch angle")

# %%
columns = {
    "energy_yield": "energy yield [-]",
    "nadir_Hz": "nadir [Hz]",
    "zenith_Hz": "zenith [Hz]",
    "f_std_Hz": "f std [Hz]",
    "max_abs_deviation_Hz": "max |Δf| [Hz]",
    "time_outside_49_9_50_1_s": "outside 49.9-50.1 Hz [s]",
    "max_pitch_deg": "max pitch [deg]",
    "pitch_travel_deg": "pitch travel [deg]",
    "max_ramp_60s_MW": "max 60-s ramp [MW]",
}
table = pd.DataFrame({name: r["metrics"] for name, r in runs.items()}).T
table[list(columns)].rename(columns=columns).round(3)

# %% [markdown]
# Our wind is synthetic and several gains are our choices, so the numbers differ from the
# thesis's; `wtcontrol island` runs every Chapter 6 study and judges each claim of the
# thesis by a stated rule.
#
# ## 4. An event: a load step
#
# Events that change the system are inputs given as steps: `{"steps": [(t0, v0), (t1, v1)]}`.
# Here the load rises by 5 MW at 20 s under constant 8 m/s wind; with f-reg the deloaded
# farm helps the hydro units.

# %%
step = {"steps": [(0.0, 203.0), (20.0, 208.0)]}
stepped = {}
for reg in ("mppt", "f-reg"):
    isl = build_island(regulator=reg)
    stepped[reg] = simulate(isl, island_inputs(isl, 8.0, P_load=step), 80.0,
                            params={"pitch_beta0": 3.3})
    print(f"{reg:6s} nadir {stepped[reg]['f_Hz'].min():.3f} Hz")
fig = traces_figure(stepped, "f_Hz", "frequency [Hz]", "5 MW load step at 20 s")

# %% [markdown]
# ## 5. Deloading calibration (Sec. 6.3)
#
# The thesis chose 3.3° and 6.0° because they give 95 % and 80 % of the MPPT energy on its
# wind. `calibrate_pitch_offset` finds the offset for a target share on *our* wind, by
# bracketing root finding on runs of the unregulated farm (the farm alone gives the same
# energy as in the island: MPPT does not see the frequency).

# %%
farm = build_turbine()  # the 60 MW farm, MPPT
targets = (0.95,) if QUICK else (0.95, 0.80)
calib = {t: calibrate_pitch_offset(farm, wind, t, xtol=0.05 if QUICK else 0.01) for t in targets}
pd.DataFrame({f"{t:.0%}": {"beta0 [deg]": c.beta0_deg, "energy share": c.energy_share,
                           "runs": len(c.runs)} for t, c in calib.items()})
