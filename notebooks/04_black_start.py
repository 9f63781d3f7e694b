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
# # 04 · Black start with an induction motor (thesis Ch. 7)
#
# Can the wind turbine alone hold a small grid's frequency? Fig. 7.1: one 3 MW turbine, a
# synchronous generator (SG) behind a breaker and a 3 MVA induction motor. The SG trips at
# 45 s; from then on the turbine is the only source and the motor's rotor the only rotating
# mass, and the frequency follows from the balance between the converter's injection and
# the motor's absorption. At 100-125 s the motor's load torque is ramped down by 10 %.
#
# 1. the system and the motor's torque-speed curve (Fig. 7.2);
# 2. Sec. 7.2.1: the unregulated turbine (MPPT) at a constant 9.6 m/s (Figs. 7.3-7.5);
# 3. Sec. 7.2.2: with f-reg (Fig. 7.6);
# 4. Sec. 7.2.3: f-reg in a fluctuating wind with pitch offsets (Fig. 7.7) -- and what
#    happens when the deloading is too small.
#
# `WTCONTROL_QUICK=1` shortens the runs from 300 s to 200 s and tries fewer offsets.

# %%
import os

import matplotlib.pyplot as plt
import pandas as pd

from wtcontrol.models.blackstart import (
    RAMP,
    T_TRIP,
    V_CONSTANT,
    black_start_inputs,
    build_black_start,
    matched_load_torque,
    torque_for_power,
)
from wtcontrol.models.plants.motor import MotorParams, torque_speed_curve
from wtcontrol.models.wind import reference_series
from wtcontrol.simulation import simulate

QUICK = os.environ.get("WTCONTROL_QUICK", "") not in ("", "0")
T_END = 200.0 if QUICK else 300.0
print(f"trip at {T_TRIP:g} s, load-torque ramp {RAMP} s, runs of {T_END:g} s")


def black_start_figure(results, title):
    """Frequency, powers and motor speed of black-start runs ``{label: Result}``."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for label, res in results.items():
        (line,) = axes[0].plot(res.t, res["f_Hz"], label=label)
        axes[1].plot(res.t, res["P_wind"], color=line.get_color(), label=f"turbine, {label}")
        axes[1].plot(res.t, res["P_sg"], color=line.get_color(), ls=":", label=f"SG, {label}")
        axes[2].plot(res.t, res["omega_m"], color=line.get_color(), label=label)
        for ev in res.events:
            axes[0].axvline(ev["t"], color=line.get_color(), ls="--", lw=0.8)
    axes[0].set(ylabel="frequency [Hz]", title=title)
    axes[1].set(ylabel="power [MW]")
    axes[2].set(ylabel="motor speed [pu]", xlabel="time [s]")
    for ax in axes:
        ax.axvline(T_TRIP, color="0.5", lw=0.8)
        ax.axvspan(*RAMP, color="0.93")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    return fig


# %% [markdown]
# ## 1. The system (Fig. 7.1) and the motor (Fig. 7.2)
#
# `build_black_start` assembles the turbine's blocks (one turbine, `farm=False`), explicit
# base changes between the turbine's 3.075 MVA, MW and the motor's 3 MVA, the bus, the
# motor, the SG with its governor and an under-frequency relay. Its inputs are the wind,
# the breaker (1 closed, 0 open) and the load torque; `black_start_inputs` builds the
# thesis's trip and ramp.

# %%
asm = build_black_start(regulator="mppt")
print("inputs:", asm.inputs)
print("outputs:", asm.outputs)
print("monitors:", [m.kind for m in asm.monitors])
print(f"{asm.layout.nx} states: {asm.state_names}")

# %%
curve = torque_speed_curve(MotorParams())
fig, ax = plt.subplots(figsize=(6, 3.6))
ax.plot(curve["omega_m"], curve["T_e"], label="torque T_e [pu]")
ax.plot(curve["omega_m"], curve["P_in"], label="power drawn P_in [pu]")
ax.plot(curve["omega_m"], curve["I_s"], label="stator current [pu]")
ax.axhline(0.0, color="0.5", lw=0.8)
ax.set(xlabel="motor speed [pu]", title="Induction motor at 50 Hz (cf. Fig. 7.2)")
ax.legend(fontsize=8)
ax.grid(alpha=0.3)

# %% [markdown]
# ## 2. Sec. 7.2.1: the unregulated turbine at 9.6 m/s
#
# At 9.6 m/s the turbine makes 1.83 MW. The load torque is matched to it
# (`matched_load_torque`) so that the SG carries nothing before the trip and the trip is
# smooth. The turbine does not react to the frequency: when the load torque is ramped
# down, nothing brings the frequency back.

# %%
t_load = matched_load_torque(asm, V_CONSTANT)
print(f"matched load torque {t_load:.4f} pu")
mppt = simulate(asm, black_start_inputs(V_CONSTANT, t_load, T_END), T_END)
print(mppt.summary_line(), f"; P_wind(0) = {mppt['P_wind'][0]:.3f} MW, "
      f"P_sg(0) = {mppt['P_sg'][0]:.4f} MW")

# %% [markdown]
# ## 3. Sec. 7.2.2: with f-reg
#
# The same run with the frequency regulator: the turbine now lowers its power when the
# frequency rises, and the frequency settles close to 50 Hz.

# %%
freg_asm = build_black_start(regulator="f-reg")
freg = simulate(freg_asm, black_start_inputs(V_CONSTANT, matched_load_torque(freg_asm), T_END),
                T_END)
print(freg.summary_line())
constant = {"MPPT (7.2.1)": mppt, "f-reg (7.2.2)": freg}
fig = black_start_figure(constant, "Constant 9.6 m/s (cf. Figs. 7.3, 7.6)")


# %%
def after_trip(res):
    a = res.t >= T_TRIP
    return {"status": res.status, "f min [Hz]": res["f_Hz"][a].min(),
            "f max [Hz]": res["f_Hz"][a].max(), "f at end [Hz]": res["f_Hz"][-1],
            "pitch max [deg]": res["beta"][a].max()}


pd.DataFrame({k: after_trip(r) for k, r in constant.items()}).T

# %% [markdown]
# ## 4. Sec. 7.2.3: f-reg in a fluctuating wind
#
# The thesis uses its normal wind *without* the farm filter; here the shipped
# `normal_turbine` series, scaled to a mean of 9.6 m/s. To raise power when the frequency
# falls the turbine needs headroom, so it runs deloaded by a pitch offset (6.0° in the
# thesis). The motor's load is matched to the turbine's power at the moment of the trip:
# run up to the trip with the SG connected, read the turbine's power, and take the load
# torque at which the motor draws it.
#
# A lull after the trip with too little headroom lets the frequency fall until the
# under-frequency relay's monitor stops the run (`status` says so, with the time).

# %%
# scaled over its first 300 s (as `wtcontrol blackstart` does), then cut to the run
wind = reference_series("normal_turbine").window(0.0, 300.0).scaled(V_CONSTANT)
wind = wind.window(0.0, T_END)
print(f"wind: mean {wind.mean:.2f} m/s, std {wind.std:.2f} m/s, "
      f"{wind.v.min():.2f}-{wind.v.max():.2f} m/s")

# at 15° the turbine has almost no power left at the trip (c_p <= 0.07): 12° is the last
offsets = (6.0, 12.0) if QUICK else (6.0, 9.0, 12.0)
fluct = {}
for beta0 in offsets:
    prm = {"pitch_beta0": beta0}
    pre_trip = black_start_inputs(wind, matched_load_torque(freg_asm, wind.v[0], prm), T_TRIP,
                                  t_trip=None, ramp=None)
    pre = simulate(freg_asm, pre_trip, T_TRIP, params=prm)
    t_load = torque_for_power(freg_asm, pre["P_wind"][-1], pre["f"][-1], prm)
    res = simulate(freg_asm, black_start_inputs(wind, t_load, T_END), T_END, params=prm)
    fluct[f"beta0 = {beta0:g}°"] = res
    print(f"beta0 = {beta0:4.1f} deg: load torque {t_load:.4f} pu; {res.summary_line()}")

# %%
fig = black_start_figure(fluct, "f-reg, fluctuating wind (cf. Fig. 7.7)")
pd.DataFrame({k: after_trip(r) for k, r in fluct.items()}).T

# %% [markdown]
# `wtcontrol blackstart` runs the three cases of the thesis, judges the claims of
# Sec. 7.2.4 and searches for the least pitch offset that keeps the frequency within ±1 %
# and within the 47.5-51.5 Hz survival band (`wtcontrol blackstart --quick`).
