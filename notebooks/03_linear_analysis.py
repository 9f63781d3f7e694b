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
# # 03 · Linear analysis: operating points, Bode, margins, root loci (thesis Ch. 3, 4, 6)
#
# The thesis judges its controllers in time-domain simulations. `wtcontrol.analysis.linear` adds the
# linear view at chosen operating points:
#
# 1. **operating points** found by python-control's `find_operating_point`, started from the
#    analytic equilibrium and checked to lie on the expected branch (partial load, speed
#    limit, full load, Fig. 3.4);
# 2. **modes** of the linearised closed loop with the states that take part in them;
# 3. **loops** opened at a named signal (the power order, the pitch, the frequency), their
#    **Bode** plots and **margins** -- computed from the frequency response, not from
#    transfer-function polynomials, which go wrong on the 30-state island;
# 4. **root loci** over a regulator gain, from the eigenvalues of the re-linearised system;
# 5. a check of the linear model against the nonlinear one for a small wind step.
#
# `WTCONTROL_QUICK=1` uses fewer gains in the root locus.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import wtcontrol.analysis.linear as wl
from wtcontrol.models.island import build_island
from wtcontrol.models.turbine import build_turbine

QUICK = os.environ.get("WTCONTROL_QUICK", "") not in ("", "0")


def bode(loops, title, omega=None):
    """Bode plot of loop gains ``{label: Loop}`` with each gain crossover marked."""
    omega = np.logspace(-3, 2.5, 800) if omega is None else omega
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for label, loop in loops.items():
        g = wl.freqresp(loop.L, omega)
        (line,) = ax_m.semilogx(omega, 20 * np.log10(np.abs(g)), label=label)
        ax_p.semilogx(omega, np.degrees(np.unwrap(np.angle(g))), color=line.get_color())
        m = wl.margins(loop.L)
        if np.isfinite(m.w_gc):
            ax_m.axvline(m.w_gc, color=line.get_color(), ls=":", lw=1)
    ax_m.axhline(0.0, color="0.5", lw=0.8)
    ax_p.axhline(-180.0, color="0.5", lw=0.8)
    ax_m.set(ylabel="|L| [dB]", title=title)
    ax_p.set(xlabel="frequency [rad/s]", ylabel="arg L [deg]")
    ax_m.legend(fontsize=8)
    for ax in (ax_m, ax_p):
        ax.grid(alpha=0.3, which="both")
    return fig


def margin_table(margins):
    """Margins ``{label: Margins or None}`` as a DataFrame (None: loop inactive)."""
    rows = {}
    for label, m in margins.items():
        if m is None:
            rows[label] = {"active": False}
            continue
        rows[label] = {"active": True, "gain margin": m.gm, "lower gain margin": m.gm_low,
                       "phase margin [deg]": m.pm, "crossover [rad/s]": m.w_gc,
                       "delay margin [s]": m.dm, "max |S|": m.ms,
                       "closed loop stable": m.closed_stable}
    return pd.DataFrame(rows).T


# %% [markdown]
# ## 1. Operating points of the farm
#
# The unregulated 60 MW farm at 8 m/s (partial load), 10 m/s (rated speed, below rated
# power) and 14 m/s (full load, pitching). `operating_point` reports the residual, any
# *neutral* mode (a continuum of equilibria, handled by holding one state) and *kinks*
# (states sitting exactly on a limit, where the Jacobian is one-sided).

# %%
farm = build_turbine()
points = {v: wl.operating_point(farm, {"v": v}) for v in (8.0, 10.0, 14.0)}
pd.DataFrame({opp.label(): {
    "omega [pu]": opp.signals()["omega"], "beta [deg]": opp.signals()["beta"],
    "P_g [pu]": opp.signals()["P_g"], "residual": opp.residual,
    "neutral modes": len(opp.neutral), "kinks": list(opp.kinks)} for opp in points.values()}).T

# %% [markdown]
# ## 2. Modes
#
# Eigenvalues of the linearised closed loop, slowest first, with participation factors.
# In partial load the pitch sits on its lower limit, so its two states are decoupled
# (their modes are the pitch filter and the integral's leak); in full load the pitch loop
# and the rotor form the slowest mode.

# %%
for opp in points.values():
    print(opp.label())
    for mode in wl.modes(wl.linearize(opp)):
        print("   ", mode.describe())

# %% [markdown]
# ## 3. Loops, Bode plots and margins
#
# `standard_loops` names the loops of an assembly: the speed loop opened at the power order
# `P_ref` (Fig. 3.3) and the pitch loop opened at `beta` (Fig. 3.6). `open_loop` returns the
# loop gain `L` (negative-feedback sign), the sensitivity `S` and `T`; `margins` reads the
# gain, phase and delay margins and the peak sensitivity off the frequency response. A loop
# whose gain is identically zero -- the pitch on its limit below rated -- is *inactive*.

# %%
print(wl.standard_loops(farm))
analyses = {v: wl.analyse_point(opp, cross_check=True) for v, opp in points.items()}
margin_table({f"{name} @ {v:g} m/s": m for v, pa in analyses.items()
              for name, m in pa.margins.items()})

# %%
fig = bode({f"speed loop, {v:g} m/s": analyses[v].loops["speed"] for v in (8.0, 10.0)}
           | {"pitch loop, 14 m/s": analyses[14.0].loops["pitch"]},
           "Farm loop gains (dotted: gain crossover)")

# %% [markdown]
# The margins cross-check against python-control's `stability_margins` (`ct_margins`: its
# polynomial path `ss` and its frequency-response path `frd`). On these 6-state loops they
# agree. Mind the conventions: python-control reports one gain margin, here for the pitch
# loop at 14 m/s the *lower* one (the factor by which the gain may shrink), where wtcontrol
# gives both (`gm`, `gm_low`).

# %%
rows = {}
for v, pa in analyses.items():
    for name, cm in pa.ct.items():
        m = pa.margins[name]
        rows[f"{name} @ {v:g} m/s"] = {
            "gm (wtcontrol)": m.gm, "gm_low (wtcontrol)": m.gm_low, "pm (wtcontrol)": m.pm,
            "gm (ct ss)": cm["ss"][0], "pm (ct ss)": cm["ss"][1],
            "gm (ct frd)": cm["frd"][0], "pm (ct frd)": cm["frd"][1]}
pd.DataFrame(rows).T.round(4)

# %% [markdown]
# ## 4. The island: frequency loops with and without f-reg
#
# The island of Ch. 6 at 8 m/s and a 3.3° offset (Sec. 6.4). Besides the speed and pitch
# loops, `standard_loops` opens the frequency `f` for every consumer (hydro governors and
# regulator: the whole frequency control), for the hydro governors only, and for the
# regulator only (its own loop). Compare MPPT with f-reg.

# %%
island_points = {
    reg: wl.operating_point(build_island(regulator=reg), {"v": 8.0, "P_load": 203.0},
                            {"pitch_beta0": 3.3})
    for reg in ("mppt", "f-reg", "c-reg")}
island = {reg: wl.analyse_point(opp) for reg, opp in island_points.items()}
for reg, pa in island.items():
    print(f"{reg:6s} {pa.lin.nstates} states, stable: {pa.stable}; least damped: "
          f"{pa.worst.describe()}")
margin_table({f"{name} ({reg})": m for reg, pa in island.items()
              for name, m in pa.margins.items()})

# %%
fig = bode({f"frequency loop, {reg}": pa.loops["frequency"] for reg, pa in island.items()}
           | {"f-reg's own loop": island["f-reg"].loops["freg f"]},
           "Island frequency loop at 8 m/s, 3.3° offset")

# %% [markdown]
# ## 5. Root locus over the f-reg droop gain
#
# `gain_locus` recomputes the equilibrium and re-linearises at each value of a parameter,
# then takes the eigenvalues of the state matrix (no polynomials). Here the speed-side droop
# `reg_k_fs` of f-reg from 0 to 40 pu/pu (its default dotted). The fast power-order/converter
# pair (the least-damped mode overall, printed above) hardly moves with the droop; the slow
# frequency-control modes do, so the right panel follows the least-damped mode slower than
# 3 rad/s.

# %%
opp = island_points["f-reg"]
gains = np.linspace(0.0, 40.0, 9 if QUICK else 41)
locus = wl.gain_locus(opp, "reg_k_fs", gains)
print(f"default reg_k_fs = {opp.params['reg_k_fs']:g} pu/pu")

fig, (ax, ax_z) = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
k = np.repeat(gains, locus.shape[1])
sc = ax.scatter(locus.real.ravel(), locus.imag.ravel(), c=k, s=8, cmap="viridis")
ax.set(xlim=(-3.0, 0.2), ylim=(-1.5, 1.5), xlabel="Re [1/s]", ylabel="Im [rad/s]",
       title="closed-loop eigenvalues (zoom on the slow modes)")
ax.axvline(0.0, color="0.5", lw=0.8)
fig.colorbar(sc, ax=ax, label="reg_k_fs [pu/pu]")
zeta_slow = [min(-ev.real / abs(ev) for ev in row if wl.NEUTRAL_TOL < abs(ev) < 3.0)
             for row in locus]
ax_z.plot(gains, zeta_slow, marker="o")
ax_z.axvline(opp.params["reg_k_fs"], color="0.5", ls=":", label="default")
ax_z.set(xlabel="reg_k_fs [pu/pu]", ylabel="least damping ratio [-]",
         title="least-damped mode slower than 3 rad/s")
ax_z.legend()
for a in (ax, ax_z):
    a.grid(alpha=0.3)

# %% [markdown]
# ## 6. Linear against nonlinear
#
# `step_compare` steps an input from the operating point and simulates the nonlinear system
# and its linearisation side by side. A 0.3 m/s wind step at 8 m/s on the farm:

# %%
cmp = wl.step_compare(points[8.0], "v", 0.3, t_end=60.0)
print("relative error:", {k: round(v, 4) for k, v in cmp.rel_error.items()})
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
for ax, name in zip(axes, ("omega", "P_g"), strict=True):
    ax.plot(cmp.t, cmp.y_nl[name], label="nonlinear")
    ax.plot(cmp.t, cmp.y_lin[name], ls="--", label="linear")
    ax.set(xlabel="time [s]", ylabel=f"Δ{name} [pu]", title=f"{name} after a 0.3 m/s step")
    ax.grid(alpha=0.3)
    ax.legend()

# %% [markdown]
# `wtcontrol stability` does all of this over a grid of wind speeds, pitch offsets and
# regulators, with root loci over every gain the thesis leaves open and the tuning targets
# (`from wtcontrol.studies.stability import main; main(quick=True)` writes `results/stability/`).
