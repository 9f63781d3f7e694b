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
# # 07 · Which conclusions survive what the thesis left open? (the robustness map)
#
# The thesis's conclusions rest on parameters it never states: the hydro units' water
# starting time and governor gains, the wind's turbulence, the farm's coherence, the island's
# inertia and load damping. This notebook walks through the robustness map
# (`wtcontrol.analysis.uncertainty`, `wtcontrol.studies.robustness`, `wtcontrol robustness`):
#
# 1. the table of uncertain parameters, each with its range and where the range comes from;
# 2. a design over them and what one design point changes in the model;
# 3. a small map run through the sweep machinery (resumable), the per-claim share of wind
#    series holding at each point, and the verdict rule;
# 4. the crossover wind share where f-reg overtakes P-reg (thesis Ch. 8: "about 25 %");
# 5. the least deloading with its band; how to run the full map (and on a Dask cluster);
# 6. the full map published with wtcontrol: every claim's verdict, the crossover, the bands.
#
# `WTCONTROL_QUICK=1` makes the map tiny (2 points, 1 seed pair, 30-s runs).

# %%
import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from wtcontrol.analysis import uncertainty as rb
from wtcontrol.studies import robustness as study

QUICK = os.environ.get("WTCONTROL_QUICK", "") not in ("", "0")

# %% [markdown]
# ## 1. The uncertain parameters
#
# Six span the map; the wind share is the axis of the crossover search (the claims are
# defined at the thesis's 22 % and 36 %).

# %%
pd.DataFrame([{"name": p.name, "range": f"{p.lo:g} - {p.hi:g}", "unit": p.unit,
               "nominal": round(p.nominal, 4), "used in": p.used_in, "source": p.source}
              for p in rb.PARAMETERS]).set_index("name")

# %% [markdown]
# ## 2. A design and one of its points
#
# `rb.design` gives a Latin hypercube, a scrambled Sobol sequence, or SALib's Saltelli sample
# (the one the Sobol indices need); values are rounded to each parameter's grid so that runs
# and wind fields are shared. A point becomes parameter overrides: T_w with the governor gains
# recomputed by Kundur's rule, scaled by the gain factor; the inertia of every unit; the load
# damping; the normal wind's TI; the farm-scale wind's spacing, layout, coherence decay and
# low-frequency level; and the speed PI's and the regulators' gains.

# %%
X = rb.design("lhs", 8, seed=1)
pd.DataFrame(X, columns=[p.name for p in rb.MAP_PARAMETERS])

# %%
point = dict(zip([p.name for p in rb.MAP_PARAMETERS], X[0], strict=True))
print(point)
print({k: round(v, 4) for k, v in rb.model_overrides(point, "22%").items() if k.startswith(
    ("h1_", "h5_", "isl_"))})
print(rb.wind_overrides(point, "normal"))

# %% [markdown]
# ## 3. A small map
#
# `study.main` builds every case the claims, the crossover and the deloading search need for
# each point and seed pair, runs them through `wtcontrol.runs.sweep.run_sweep` (one file per case:
# run it again and only the missing cases run) and judges every claim of Secs. 6.3-6.6 and
# Ch. 8 at every point. The verdict rule is `rb.verdict` (see its docstring).

# %%
out = tempfile.mkdtemp(prefix="wtcontrol-robustness-")
kw = (dict(points=2, seeds=1, duration=30.0, workers=1) if QUICK  # in this process
      else dict(points=6, seeds=2, duration=120.0))
res = study.main(quick=True, out=out, progress=False, **kw)
print(f"{res['cases']} runs ({res['ran_now']} run now), {res['wall_s']:.0f} s")
again = study.main(quick=True, out=out, progress=False, make_figures=False, **kw)
print(f"run again: {again['ran_now']} runs")  # resumed: nothing missing

# %%
pd.DataFrame([{"claim": c["claim"][:70], "kind": c["kind"],
               "share per point": [None if s is None else round(s, 2) for s in c["shares"]],
               "verdict": c["v_verdict"]} for c in res["claims"]])

# %% [markdown]
# The rule on hand-made shares: a claim that holds only where T_w is short.

# %%
Xh = rb.design("lhs", 40, seed=0)
shares = np.where(Xh[:, 0] < 1.6, 1.0, 0.0)
print(rb.verdict(shares, Xh)["text"])
print(rb.verdict(np.full(40, 0.95), Xh)["text"])

# %% [markdown]
# ## 4. The crossover wind share
#
# At each point and seed, f-reg and P-reg run at 3.3° with the farm scaled to wind shares of
# 15-45 % of the 22 % island's hydro capacity. The margin is positive where f-reg has the
# lower frequency std *and* the lower max |Δf| (the report's rule for "f-reg beats P-reg");
# the crossover is the share above which it stays positive.

# %%
cr = res["crossover"]
for c in cr["values"]:
    print(f"point {c['point']}, seed {c['seed']}: margins "
          f"{[round(m, 3) for m in c['margins']]} -> crossover {c['share']:.1%} "
          f"{c['censored']}")
print(f"median {cr.get('median', float('nan')):.1%} beside the thesis's {cr['thesis']:.0%}")

# %%
fig, ax = plt.subplots(figsize=(5, 3))
for c in cr["values"]:
    ax.plot(np.array(cr["shares"]) * 100, c["margins"], "o-", ms=3)
ax.axhline(0, color="k", lw=0.8)
ax.axvline(25, color="0.5", ls="--", label="thesis ~25 %")
ax.set_xlabel("wind share [%]")
ax.set_ylabel("f-reg margin over P-reg")
ax.legend()
plt.show()

# %% [markdown]
# ## 5. The least deloading, as a band
#
# Per point and regulator: the least pitch offset at which the frequency criterion holds in
# ≥ 95 % of the series, median [5 %, 95 %] over the points (`None`: not met up to the largest
# offset tried).

# %%
rows = []
for cname, d in res["deloading"].items():
    for reg, e in d["per_regulator"].items():
        b = e["offset_band"]
        rows.append({"criterion": cname, "regulator": reg, "p5": b["p5"], "median": b["p50"],
                     "p95": b["p95"], "points not met": b["not_met"]})
pd.DataFrame(rows)

# %% [markdown]
# The report section (`study.report_section`) is what `wtcontrol reproduce` includes (its quick
# version). The full map -- a Latin hypercube of 200 points × 20 seed pairs of 600 s (228 000
# runs; first-order sensitivity indices by RBD-FAST) -- runs from the command line,
# resumable, on all local cores or a Dask cluster, and states its own run time:
#
# ```bash
# wtcontrol robustness --out results                          # the full map
# wtcontrol robustness --out results --points 8 --seeds 4     # a medium run (Latin hypercube)
# wtcontrol robustness --out results --design saltelli --points 32   # Sobol total indices too
# wtcontrol robustness --out results --scheduler tcp://host:8786
# ```

# %%
print(study.report_section(res)[:1500])

# %% [markdown]
# ## 6. The full map, as published with wtcontrol
#
# One full map ships with the package (`wtcontrol/data/robustness_full.json`, made by
# `analyses/publish_robustness.py` from a `wtcontrol robustness` run): its publication record
# says which commit made it, on what machine and in how long; `study.published_is_current`
# whether the installed code is that code. Its verdicts, the crossover share and the
# deloading bands:

# %%
pub = study.published()
if pub is None:
    print("no published full map in this installation")
else:
    print(pub["publication"])
    print("made by the installed code:", study.published_is_current(pub))
    print(f"{len(pub['design'])} points x {pub['pairs']} seed pairs, {pub['cases']} runs")
    cr_full = pub["crossover"]
    print(f"crossover: median {cr_full['median']:.1%} [5-95 %: {cr_full['p5']:.1%}-"
          f"{cr_full['p95']:.1%}] beside the thesis's {cr_full['thesis']:.0%}")
    band_rows = [{"criterion": cname, "regulator": reg,
                  **{k: e["offset_band"].get(k) for k in ("p5", "p50", "p95", "not_met")}}
                 for cname, d in pub["deloading"].items()
                 for reg, e in d["per_regulator"].items()]
    print(pd.DataFrame(band_rows).to_string(index=False))

# %%
pd.DataFrame([{"claim": c["claim"], "kind": c["kind"], "mean share": round(c["mean_share"], 2),
               "verdict": c["v_text"]} for c in (pub or {}).get("claims", [])])
