# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 06 · Bring your own regulator
#
# The thesis compares three regulators (Ch. 4). Any python-control system can take their
# place: its inputs are published signals (`wtcontrol.core.signals`: `f`, `dfdt`, `P_g`, `omega`,
# `P_set`, `v` ...), its outputs the two injection points the thesis's regulators use --
# `P_aux` [pu], the correction of the speed controller's power order (Figs. 4.1, 4.3), and
# `beta_aux` [deg], the correction of the pitch command (Figs. 4.2, 4.4). It sees each
# input as its deviation from the operating point at t = 0 and must rest at zero output
# there.
#
# Two worked examples, set beside MPPT, f-reg, P-reg and c-reg on the 22 % and 36 % islands
# over several wind seeds:
#
# * **synthetic inertia** -- ΔP = −K_i·df/dt through a washout, the textbook fast frequency
#   response (`wtcontrol.examples.synthetic_inertia`, a `control.tf`);
# * **a loop-shaped droop** -- a lead-lag frequency droop shaped on the linearised island to
#   a gain margin of 2.5 on its own loop (`wtcontrol.examples.loopshaped_droop`, a
#   `control.StateSpace`).
#
# `WTCONTROL_QUICK=1` runs 2 seeds of 120 s instead of 6 seeds of 600 s.

# %%
import os

import control as ct
import matplotlib.pyplot as plt
import pandas as pd

from wtcontrol import examples
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.runs.scenario import Scenario, run_many
from wtcontrol.simulation import simulate
from wtcontrol.testing import check_frequency_in_band, check_nadir_above, check_stable

QUICK = os.environ.get("WTCONTROL_QUICK", "") not in ("", "0")
SEEDS = [0, 1] if QUICK else list(range(6))
DURATION = 120.0 if QUICK else 600.0

# %% [markdown]
# ## 1. The plug
#
# A transfer function with named input and output is all it takes; `build_island`,
# `build_turbine` and `build_black_start` accept it where they accept `"f-reg"`.

# %%
si = ct.tf([-10.0, 0.0], [0.5, 1.0], inputs="f", outputs="P_aux", name="inertia")
asm = build_island(regulator=si)                 # compiled to a state-space kernel
step = {"steps": [(0.0, 203.0), (5.0, 213.0)]}   # +10 MW load at 5 s [MW]
res = simulate(asm, island_inputs(asm, 9.0, step), 30.0)
print(res.meta["path"], res.status, f"nadir {res['f_Hz'].min():.3f} Hz")
print([k for k in asm.params if k.startswith("user_")])

# %% [markdown]
# A bad plug is an error that names the signal, e.g. a unit that differs from the table's:

# %%
try:
    build_island(regulator=ct.tf([1.0], [1.0, 1.0], inputs="f [Hz]", outputs="P_aux"))
except ValueError as exc:
    print(exc)

# %% [markdown]
# ## 2. The two worked examples
#
# The loop-shaped droop: K(s) = −k (1 + s a T)/((1 + s T)(1 + s t_m)), the lead (a = 4)
# centred on the island's least-damped mode (the hydro governor mode), the gain k set so that
# the loop opened at the frequency into the regulator has gain margin 2.5 (8 dB). It drives
# both injection points (the pitch side scaled by 50 deg/pu).

# %%
ls = examples.loopshaped_droop()
k, t_m, w_c, a = examples.loopshaped_design(examples.LS_GM_TARGET, "22%", 9.0)  # (cached)
print(f"k = {k:.3f} pu/pu, lead centred at {w_c:.3f} rad/s, states {ls.nstates}")

regs = {"synthetic inertia": examples.synthetic_inertia(), "loop-shaped droop": ls,
        "f-reg": "f-reg"}
rows = {}
for name, reg in regs.items():
    for case, load in (("22%", 203.0), ("36%", 143.0)):
        isl = build_island(regulator=reg, case=case)
        c = check_stable(isl, {"v": 9.0, "P_load": load}, gm=1.0, pm_deg=0.0)
        pa = c.details["analysis"]
        mg = {n: m for n, m in pa.margins.items() if m is not None}
        own = "user f" if "user f" in mg else "freg f"
        rows[(name, case)] = {"stable": bool(c), "worst damping": pa.worst.zeta,
                              "own loop GM": mg[own].gm, "frequency loop GM": mg["frequency"].gm,
                              "frequency loop PM [deg]": mg["frequency"].pm}
pd.DataFrame(rows).T.round(3)

# %% [markdown]
# The margin is met on the loop it was designed for (22 %), but the island's frequency loop
# and its least-damped mode pay for the extra gain -- on the weaker 36 % island (designed on
# the 22 % one) most of all. A margin on the regulator's own loop is not enough: check the
# whole island (`wtcontrol.testing.check_stable` on every loop).
#
# ## 3. A load step

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 3.5))
for name, reg in {"MPPT": "mppt", **regs}.items():
    isl = build_island(regulator=reg)
    r = simulate(isl, island_inputs(isl, 9.0, step), 40.0)
    axes[0].plot(r.t, r["f_Hz"], label=name)
    axes[1].plot(r.t, r["P_aux"], label=name)
axes[0].set_ylabel("f [Hz]")
axes[1].set_ylabel("P_aux [pu]")
for ax in axes:
    ax.set_xlabel("t [s]")
axes[0].legend(fontsize=8)
fig.tight_layout()

# %% [markdown]
# ## 4. Over several wind seeds, 22 % and 36 %
#
# Normal-turbulence wind (synthetic, one seed per row), 3.3° pitch offset for every
# regulator (the thesis's deloading, Sec. 6.3), MPPT at −1° (the thesis's "0°") as the
# energy reference. A scenario names a user's regulator as `"module:factory"`.

# %%
REGS = {"MPPT": "mppt", "f-reg": "f-reg", "P-reg": "p-reg", "c-reg": "c-reg",
        "synthetic inertia": "wtcontrol.examples:synthetic_inertia",
        "loop-shaped droop": "wtcontrol.examples:loopshaped_droop"}
scen, keys = [], []
for case in ("22%", "36%"):
    for seed in SEEDS:
        for lab, reg in REGS.items():
            scen.append(Scenario(name=f"{lab} {case} {seed}", regulator=reg, case=case,
                                 beta0=-1.0 if reg == "mppt" else 3.3, duration=DURATION,
                                 wind={"kind": "normal", "seed": seed}))
            keys.append((lab, case, seed))
out = run_many(scen, workers=1, progress=False)
tab = pd.DataFrame([{**dict(zip(("regulator", "case", "seed"), k, strict=True)),
                     "status": o["status"], **o["metrics"]} for k, o in zip(keys, out, strict=True)])
ref = tab[tab.regulator == "MPPT"].set_index(["case", "seed"])["energy_MWh"]
tab["energy_yield"] = tab.energy_MWh / ref.loc[list(zip(tab.case, tab.seed, strict=True))].values
cols = {"f_std_Hz": "std f [mHz]", "nadir_Hz": "nadir [Hz]",
        "rocof_max_Hz_per_s": "RoCoF [Hz/s]", "energy_yield": "energy [% MPPT]",
        "pitch_travel_deg": "pitch travel [deg]"}
t2 = tab.assign(f_std_Hz=tab.f_std_Hz * 1e3, energy_yield=tab.energy_yield * 100)
summary = t2.groupby(["case", "regulator"], sort=False)[list(cols)].agg(["mean", "std"])
summary.rename(columns=cols).round(3)

# %%
print("runs not ok:", tab[tab.status != "ok"][["regulator", "case", "seed", "status"]]
      .to_dict("records") or "none")

# %% [markdown]
# What the full run (6 seeds × 600 s) gave when this notebook was written: synthetic inertia
# smooths the frequency less than the droops (std f 236 against 187 mHz for f-reg on the
# 22 % island, MPPT 268) but moves the pitch far less (18 against 57° of travel); it takes
# the rotor's kinetic energy and gives it back, so in a load step its nadir comes out
# *lower* than MPPT's (section 3: the rotor's recovery falls into the hydro units' slow
# response). The loop-shaped droop matches f-reg's frequency figures with less damping
# margin, as its linear analysis above said. P-reg and c-reg smooth most, at 90 % of the
# MPPT energy.

# %% [markdown]
# ## 5. Writing a test of your regulator
#
# `wtcontrol.testing` turns such requirements into pytest assertions whose messages say what
# failed, by how much and when:

# %%
isl = build_island(regulator=examples.synthetic_inertia())
r = simulate(isl, island_inputs(isl, 9.0, step), 30.0)
for c in (check_nadir_above(r, 49.0), check_frequency_in_band(r, 49.5, 50.5, share=0.9)):
    print("PASS" if c else "FAIL", "-", c.message)

# %% [markdown]
# A general `control.nlsys` (Python functions) plugs in the same way; it runs on the fused
# and interconnect paths (numba cannot compile its Python functions), and `simulate` says so:

# %%
nl = build_island(regulator=examples.saturated_droop())
r = simulate(nl, island_inputs(nl, 9.0, step), 30.0)
print(r.meta["path"], "-", r.meta["note"])
