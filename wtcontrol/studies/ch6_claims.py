"""The claims of Secs. 6.3-6.6 and Ch. 8 on the Chapter 6 runs, each judged by a rule of
:mod:`wtcontrol.studies.judgement` (which names its threshold and source).

:func:`ch6_claims` is called by :func:`wtcontrol.studies.ch6_island.evaluate` on the run
metrics of one wind-series pair (the single-series reproduction, every pair of the
statistics and of the robustness map).  Every row's verdict is the value of its rule on its
values, and its text shows every value with the digits that keep the verdict
(:func:`wtcontrol.studies.judgement.decimals`).
"""

from __future__ import annotations

import re
from typing import Any

from wtcontrol.studies import judgement as J

#: decimals shown at least, per kind of value
_BASE = {"std": 1, "max": 3, "zen": 2, "nad": 2}


def _values(m: dict[str, float], p: str) -> dict[str, float]:
    """The frequency measures of run metrics ``m`` under the prefix ``p`` (judgement's
    names: std [mHz], max |Δf|, zenith and nadir [Hz])."""
    return {f"{p}_std": m["f_std_Hz"] * 1000.0, f"{p}_max": m["max_abs_deviation_Hz"],
            f"{p}_zen": m["zenith_Hz"], f"{p}_nad": m["nadir_Hz"]}


def _base(values: dict[str, Any]) -> dict[str, int]:
    return {k: _BASE.get(k.rsplit("_", 1)[-1], 2) for k in values}


def _text(v: dict[str, float], d: dict[str, int], p: str,
          parts=("nad", "zen", "std", "max")) -> str:
    """The measures of prefix ``p`` as shown (decimals ``d``)."""
    lab = {"nad": ("nadir", "Hz"), "zen": ("zenith", "Hz"), "std": ("std", "mHz"),
           "max": ("max |Δf|", "Hz")}
    return ", ".join(f"{lab[x][0]} {v[f'{p}_{x}']:.{d[f'{p}_{x}']}f} {lab[x][1]}"
                     for x in parts)


def ch6_claims(M: dict[str, dict[str, float]], t62: dict, t63: dict,
               calib: dict | None) -> list[dict[str, Any]]:
    """Every claim row of Secs. 6.3-6.6 and Ch. 8 from the run metrics and the energy tables.

    Each row's verdict is its rule of :mod:`wtcontrol.studies.judgement` on its values.

    Parameters
    ----------
    M : dict of str to dict
        The run metrics (:func:`wtcontrol.analysis.metrics.summary`) by case key
        (:func:`wtcontrol.studies.ch6_keys.key`).
    t62 : dict
        Table 6.2 as computed: energy yield (0-1) per regulator label and offset.
    t63 : dict
        Table 6.3 as computed: energy yield (0-1) per regulator label and wind kind.
    calib : dict or None
        The deloading calibration's results (accepted for the caller's signature; the rows
        do not use it).

    Returns
    -------
    list of dict
        The claim rows (:func:`wtcontrol.studies.claims.claim`), in the thesis's order.
    """
    from wtcontrol.studies.ch6_keys import OFFSETS, REG_LABEL, key
    from wtcontrol.studies.claims import claim

    claims: list[dict[str, Any]] = []

    def add(text, thesis, rule, values, ours, note, kind="validation", base=None):
        """A row whose verdict is ``rule`` on ``values``; ``ours(d)`` its text with the
        decimals ``d`` (from :func:`judgement.decimals`)."""
        # judged on the values at 6 decimals, far below every threshold, which a row can
        # show: a difference of 1e-14 beyond a threshold is a tie, not a difference
        values = {k: round(x, 6) if isinstance(x, float) else x for k, x in values.items()}
        holds = bool(J.evaluate(rule, values))
        d = J.decimals(rule, values, {**_base(values), **(base or {})})
        claims.append(claim(text, thesis, ours(d), holds, note, kind=kind, values=values,
                            rule=rule))

    def pair(text, thesis, a, b, la, lb, rule, note, parts=("nad", "zen", "std", "max")):
        """A comparison of runs ``a`` and ``b`` (metrics), shown as la ... vs lb ..."""
        v = {**_values(a, "a"), **_values(b, "b")}
        used = _used(rule, v)
        add(text, thesis, rule, used,
            lambda d: f"{la} {_text(v, {**_base(v), **d}, 'a', parts)} vs {lb} "
                      f"{_text(v, {**_base(v), **d}, 'b', parts)}", note)

    res_f = f"{J.F_RESOLUTION.value * 1000:g} mHz"
    # ---- Sec. 6.3 ---------------------------------------------------------------------
    m0 = M[key("mppt", "0°")]
    v = {"nadir": m0["nadir_Hz"]}
    add("MPPT (0°) in normal wind: frequency dips to about 49.6 Hz (Sec. 6.3.1)",
        "nadir ≈ 49.6 Hz", J.about("nadir", 49.6, J.ABOUT_HZ), v,
        lambda d: f"nadir {v['nadir']:.{d['nadir']}f} Hz, std "
                  f"{m0['f_std_Hz'] * 1000:.1f} mHz",
        f"'about': within {J.ABOUT_HZ.value:g} Hz; the anchor of the T_w calibration (its "
        "median over 50 seeds is 49.6 Hz by construction)", kind="calibrated")
    m6 = M[key("mppt", "6.0°")]
    v6 = {"nadir": m6["nadir_Hz"]}
    add("MPPT with 6.0° offset: minimum frequency about 49.9 Hz (Sec. 6.3.1)",
        "nadir ≈ 49.9 Hz", J.about("nadir", 49.9, J.ABOUT_HZ), v6,
        lambda d: f"nadir {v6['nadir']:.{d['nadir']}f} Hz",
        f"'about': within {J.ABOUT_HZ.value:g} Hz")
    for reg in ("mppt", "f-reg", "p-reg"):
        ms = [M[key(reg, off)] for off in OFFSETS]
        vals = {**_values(ms[0], "d0"), **_values(ms[1], "d33"), **_values(ms[2], "d60")}
        rule = f"{J.smoother('d33', 'd0')} and {J.smoother('d60', 'd33')}"
        note = f"each step: {J.smoother_note()}"
        if reg == "mppt":  # "significantly decrease ... clearly seen" (Sec. 6.3.1)
            rule += f" and {J.smoother('d60', 'd0', clearly=True)}"
            note += "; 0° → 6.0° 'significantly': std ≤ " \
                    f"{1 - J.CLEARLY.value:.0%} of the 0° std"
        vals = _used(rule, vals)
        add(f"{REG_LABEL[reg]}: frequency excursions decrease with deloading 0 → 3.3 → 6.0° "
            "(Secs. 6.3.1-6.3.4)", "yes", rule, vals,
            lambda d, vals=vals: "std " + " → ".join(
                f"{vals[f'{p}_std']:.{d[f'{p}_std']}f}" for p in ("d0", "d33", "d60"))
            + " mHz; max |Δf| " + " → ".join(
                f"{vals[f'{p}_max']:.{d[f'{p}_max']}f}" for p in ("d0", "d33", "d60")) + " Hz",
            note)
    for off in OFFSETS:  # "clearly is effective, independent of the deloading level; at 0°
        # distinctly improved" (Sec. 6.3.2)
        pair(f"f-reg improves the frequency over MPPT at {off} (Sec. 6.3.2)", "yes",
             M[key("f-reg", off)], M[key("mppt", off)], "f-reg", "MPPT",
             J.smoother("a", "b", clearly=True),
             f"'clearly', 'distinctly': {J.smoother_note(clearly=True)}")
    e_order = {_ek(r, o): t62[r][o] * 100 for r in t62 for o in OFFSETS}
    rule = " and ".join(f"{r}_0 > {r}_33 > {r}_60" for r in ("mppt", "freg", "Preg"))
    add("Energy yield falls with deloading 0° > 3.3° > 6.0° for every control "
        "(Table 6.2, Ch. 8)", "yes", rule, e_order,
        lambda d: "; ".join(f"{r} " + "/".join(
            f"{e_order[_ek(r, o)]:.{d[_ek(r, o)]}f}%" for o in OFFSETS) for r in t62),
        "pitching away from the optimum lowers c_p: true for a c_p falling monotonically "
        "with β", kind="consistency")
    d_f = {f"d{j}": (t62["f-reg"][o] - t62["MPPT"][o]) * 100 for j, o in enumerate(OFFSETS)}
    lim = 1.0 + J.ENERGY_RESOLUTION.value
    add("f-reg costs at most about 1 percentage point of energy against MPPT at the same offset "
        "(Table 6.2)", "−1, −1, 0 pp", f"min(d0, d1, d2) >= -{lim:g}", d_f,
        lambda d: ", ".join(f"{d_f[k]:+.{d[k]}f} pp" for k in d_f),
        f"'about 1 pp': every loss ≤ 1 pp + {J.ENERGY_RESOLUTION.value:g} pp (the thesis's "
        "whole per cent)")
    # "it is evident that the power feedback control effectively smooths the frequency
    # curve, even without turbine deloading" (Sec. 6.3.3)
    pair("P-reg smooths the frequency even without deloading (Sec. 6.3.3)", "yes",
         M[key("p-reg", "0°")], M[key("mppt", "0°")], "P-reg 0°:", "MPPT 0°:",
         J.smoother("a", "b", clearly=True),
         f"'evident', 'effectively': {J.smoother_note(clearly=True)}")
    pair("At 0° P-reg mitigates the dips better than f-reg (Sec. 6.3.3)", "P-reg nadir higher",
         M[key("p-reg", "0°")], M[key("f-reg", "0°")], "P-reg", "f-reg",
         J.dips_shallower("a", "b"),
         f"dips (50 − min f): P-reg's shallower by more than {res_f}", parts=("nad",))
    ep = {"p": t62["P-reg"]["0°"] * 100, "f": t62["f-reg"]["0°"] * 100}
    add("P-reg at 0° yields about 1 pp less energy than f-reg (Table 6.2)", "98 % vs 99 %",
        J.lower("p", "f", J.ENERGY_RESOLUTION), ep,
        lambda d: f"{ep['p']:.{d['p']}f}% vs {ep['f']:.{d['f']}f}%",
        f"P-reg lower by more than {J.ENERGY_RESOLUTION.value:g} pp")
    # ---- Sec. 6.4 ---------------------------------------------------------------------
    for wind in ("normal", "extreme"):
        ref_m = M[key("mppt", "0°", wind)]
        regs = {r: M[key(r, "3.3°", wind)] for r in ("f-reg", "p-reg", "c-reg")}
        vals = {**_values(ref_m, "mppt")}
        for r, m in regs.items():
            vals.update(_values(m, r.replace("-", "")))
        # "significantly better frequency stability than the unregulated case" (6.4.1);
        # "clearly improve the frequency curve" (6.4.2)
        rule = " and ".join(J.smoother(r, "mppt", clearly=True) for r in ("freg", "preg", "creg"))
        vs = _used(rule, vals)
        add(f"{wind} wind: all three regulators at 3.3° give clearly better frequency than "
            "MPPT 0° (Secs. 6.4.1, 6.4.2)", "yes", rule, vs,
            lambda d, vs=vs, regs=regs: "; ".join(
                f"{REG_LABEL[r]} std {vs[r.replace('-', '') + '_std']:.{d[r.replace('-', '') + '_std']}f}"
                f" mHz, max |Δf| {vs[r.replace('-', '') + '_max']:.{d[r.replace('-', '') + '_max']}f} Hz"
                for r in regs) + f"; MPPT 0° std {vs['mppt_std']:.{d['mppt_std']}f} mHz, "
                f"max |Δf| {vs['mppt_max']:.{d['mppt_max']}f} Hz",
            f"'significantly', 'clearly': each regulator against MPPT 0°, "
            f"{J.smoother_note(clearly=True)}")
        # "P-reg tends to give the highest frequency peaks and the largest dips" (6.4.1);
        # "somewhat higher frequency peaks and greater dips" (6.4.2): highs and lows apart
        rule = (f"{J.peaks_lower('freg', 'preg')} and {J.peaks_lower('creg', 'preg')} and "
                f"{J.dips_shallower('freg', 'preg')} and {J.dips_shallower('creg', 'preg')}")
        vs2 = _used(rule, vals)
        add(f"{wind} wind: P-reg gives the highest peaks and largest dips of the three (Secs. "
            "6.4.1, 6.4.2)", "P-reg worst", rule, vs2,
            lambda d, vs2=vs2, regs=regs: ", ".join(
                f"{REG_LABEL[r]} zenith {vs2[r.replace('-', '') + '_zen']:.{d[r.replace('-', '') + '_zen']}f}"
                f" Hz, nadir {vs2[r.replace('-', '') + '_nad']:.{d[r.replace('-', '') + '_nad']}f} Hz"
                for r in regs),
            f"peaks (max f − 50) and dips (50 − min f) judged apart: P-reg's higher peak and "
            f"deeper dip than each other, by more than {res_f}")
        mp = max(m["max_pitch_deg"] for m in regs.values())
        thesis_p = 6.0 if wind == "normal" else 10.0
        vb = {"beta": mp}
        add(f"{wind} wind, 3.3°: maximum pitch about {thesis_p:g}° (Secs. 6.4.1, 6.4.2)",
            f"≈ {thesis_p:g}°", J.about("beta", thesis_p, J.ABOUT_REL, relative=True), vb,
            lambda d, vb=vb: f"{vb['beta']:.{d['beta']}f}°",
            f"'about': within {J.ABOUT_REL.value:.0%}")
        if wind == "extreme":
            # "The f-reg and c-reg methods are quite comparable, though the f-reg method
            # seems to give slightly lower frequency apexes, and the c-reg method performs
            # slightly better in case of frequency dips" (6.4.2)
            a, b = regs["f-reg"], regs["c-reg"]
            pair("extreme wind: f-reg and c-reg quite comparable (Sec. 6.4.2)", "yes", a, b,
                 "f-reg", "c-reg", J.similar_frequency("a", "b"),
                 f"'comparable': {J.similar_note()}", parts=("std", "max"))
            pair("extreme wind: f-reg gives slightly lower peaks, c-reg slightly shallower dips "
                 "(Sec. 6.4.2)", "yes", a, b, "f-reg", "c-reg",
                 f"{J.peaks_lower('a', 'b')} and {J.dips_shallower('b', 'a')}",
                 f"peaks and dips apart: f-reg's zenith lower and c-reg's nadir higher, each "
                 f"by more than {res_f}", parts=("zen", "nad"))
    regs_n = {r: M[key(r, "3.3°")] for r in ("f-reg", "p-reg", "c-reg")}
    vn = {r.replace("-", ""): m["f_std_Hz"] * 1000 for r, m in regs_n.items()}
    rule = (f"{J.lower('creg', 'freg', J.STD_RESOLUTION)} and "
            f"{J.lower('creg', 'preg', J.STD_RESOLUTION)}")
    add("normal wind: c-reg gives a marginally smoother frequency than the other two "
        "(Sec. 6.4.1)", "c-reg (scarcely significant)", rule, vn,
        lambda d: ", ".join(f"{REG_LABEL[r]} {vn[r.replace('-', '')]:.{d[r.replace('-', '')]}f} mHz"
                            for r in regs_n),
        f"'marginally': c-reg's std the lowest, by more than {J.STD_RESOLUTION.value:g} mHz")
    mx = M[key("mppt", "0°", "extreme")]
    ext = {"mppt": mx["nadir_Hz"], **{r.replace("-", ""): M[key(r, "3.3°", "extreme")]["nadir_Hz"]
                                      for r in ("f-reg", "p-reg", "c-reg")}}
    ve = {"lowest": min(M[k]["nadir_Hz"] for k in M if "|extreme|" in k), **ext}
    add("extreme wind: the severest dips go below 49.0 Hz (Sec. 6.4.2)", "< 49.0 Hz",
        J.lower("lowest", "49.0", J.F_RESOLUTION), ve,
        lambda d: f"lowest nadir of the extreme-wind runs {ve['lowest']:.{d['lowest']}f} Hz "
                  f"(MPPT 0°: {ve['mppt']:.{d['mppt']}f} Hz; regulators at 3.3°: "
                  + ", ".join(f"{REG_LABEL[r]} {ve[r.replace('-', '')]:.{d[r.replace('-', '')]}f}"
                              for r in ("f-reg", "p-reg", "c-reg")) + " Hz)",
        f"lowest nadir over the extreme-wind runs below 49.0 Hz by more than {res_f}")
    e3 = {"p": t63["P-reg"]["extreme"] * 100, "f": t63["f-reg"]["extreme"] * 100,
          "c": t63["c-reg"]["extreme"] * 100}
    add("extreme wind: P-reg yields more energy than f-reg and c-reg (Table 6.3)",
        "92 % vs 90 %", f"p > max(f, c) + {J.ENERGY_RESOLUTION.value:g}", e3,
        lambda d: f"P-reg {e3['p']:.{d['p']}f}%, f-reg {e3['f']:.{d['f']}f}%, "
                  f"c-reg {e3['c']:.{d['c']}f}%",
        f"P-reg highest by more than {J.ENERGY_RESOLUTION.value:g} pp")
    pm = {"beta": M[key("mppt", "0°")]["max_pitch_deg"]}
    add("MPPT 0° in normal wind: the blades stay unpitched (Fig. 6.9)", "β = 0",
        f"beta < {J.UNPITCHED_DEG.value:g}", pm,
        lambda d: f"max β {pm['beta']:.{d['beta']}f}°",
        f"max β < {J.UNPITCHED_DEG.value:g}°", base={"beta": 3})
    dw = {"dw": max(abs(M[key(r, "3.3°")]["omega_min_pu"] - M[key("mppt", "3.3°")]["omega_min_pu"])
                    for r in ("f-reg", "p-reg", "c-reg"))}
    add("The rotor speed differs very little between MPPT and the regulated cases (Sec. 6.4.1)",
        "very small", f"dw < {J.SPEED_VERY_LITTLE_PU.value:g}", dw,
        lambda d: f"largest difference of the minimum speed at 3.3°: "
                  f"{dw['dw']:.{d['dw']}f} pu",
        f"'very little': < {J.SPEED_VERY_LITTLE_PU.value:g} pu", base={"dw": 4})
    # ---- Sec. 6.5 ---------------------------------------------------------------------
    m22 = {r: M[key(r, "3.3°")] for r in ("f-reg", "p-reg", "c-reg")}
    m36 = {r: M[key(r, "3.3°", case="36%")] for r in ("f-reg", "p-reg", "c-reg")}
    v56 = {}
    for r in m22:
        v56.update(_values(m22[r], f"{r.replace('-', '')}22"))
        v56.update(_values(m36[r], f"{r.replace('-', '')}36"))
    rule = " and ".join(J.smoother(f"{r}22", f"{r}36") for r in ("freg", "preg", "creg"))
    v56 = _used(rule, v56)
    add("36 % share: frequency excursions larger than at 22 % (Sec. 6.5)", "yes", rule, v56,
        lambda d: ", ".join(
            f"{REG_LABEL[r]} std {v56[p + '22_std']:.{d[p + '22_std']}f} → "
            f"{v56[p + '36_std']:.{d[p + '36_std']}f} mHz, max |Δf| "
            f"{v56[p + '22_max']:.{d[p + '22_max']}f} → {v56[p + '36_max']:.{d[p + '36_max']}f} Hz"
            for r, p in (("f-reg", "freg"), ("p-reg", "preg"), ("c-reg", "creg"))),
        f"'overall larger': each regulator, at 22 % {J.smoother_note()} than at 36 %")
    # "The inferior performance of the P-ref method when the frequency peaks ... is worsened
    # ... The result during the frequency dips ... is similarly aggravated" (6.5); "the
    # frequency control is shown to be superior" above ~25 % (Ch. 8)
    pair("36 % share: f-reg beats P-reg (Sec. 6.5; Ch. 8: f-reg superior above ~25 % wind "
         "share)", "yes", m36["f-reg"], m36["p-reg"], "f-reg", "P-reg",
         f"{J.smoother('a', 'b')} and {J.peaks_lower('a', 'b')} and {J.dips_shallower('a', 'b')}",
         f"{J.smoother_note()}; and peaks and dips apart, each by more than {res_f}")
    gap = {"g22": (m22["p-reg"]["f_std_Hz"] - m22["f-reg"]["f_std_Hz"]) * 1000,
           "g36": (m36["p-reg"]["f_std_Hz"] - m36["f-reg"]["f_std_Hz"]) * 1000}
    r_std = J.STD_RESOLUTION.value
    add("P-reg's shortfall against f-reg grows with the wind share (Sec. 6.5)", "yes",
        f"g36 > g22 + {r_std:g} and g36 > {r_std:g}", gap,
        lambda d: f"std gap P-reg − f-reg {gap['g22']:+.{d['g22']}f} mHz at 22 %, "
                  f"{gap['g36']:+.{d['g36']}f} mHz at 36 %",
        f"the std gap exceeds {r_std:g} mHz at 36 % and grows by more than {r_std:g} mHz")
    # "The result of the combined frequency and active power feedback control is almost
    # identical to the frequency control" (6.5)
    pair("36 % share: c-reg almost identical to f-reg (Sec. 6.5)", "yes", m36["c-reg"],
         m36["f-reg"], "c-reg", "f-reg", J.similar_frequency("a", "b"),
         f"'almost identical': {J.similar_note()}", parts=("std", "max"))
    # ---- Sec. 6.6 ---------------------------------------------------------------------
    gaps = {}
    for off in ("0°", "3.3°"):
        on, off_ = M[key("p-reg", off)], M[key("p-reg", off, pitch=False)]
        gaps[off] = (off_["f_std_Hz"] - on["f_std_Hz"]) * 1000
        # 0°: "it is obvious that the frequency curve without regulated pitch controller is
        # worse"; 3.3°: "preferable ... the difference is not as significant" (6.6.1, 6.6.2)
        clearly = off == "0°"
        pair(f"P-reg at {off}: frequency worse without the regulated pitch controller (Secs. "
             "6.6.1, 6.6.2)", "yes", on, off_, "with", "without",
             J.smoother("a", "b", clearly=clearly),
             ("'obvious': " if clearly else "'preferable': ") + "with the regulated pitch, "
             + J.smoother_note(clearly=clearly))
    g = {"g0": gaps["0°"], "g33": gaps["3.3°"]}
    add("The regulated pitch matters less at 3.3° than at 0° (Sec. 6.6.2)", "yes",
        J.lower("g33", "g0", J.STD_RESOLUTION), g,
        lambda d: f"std gap without − with: {g['g0']:.{d['g0']}f} mHz at 0°, "
                  f"{g['g33']:.{d['g33']}f} mHz at 3.3°",
        f"smaller std gap at 3.3°, by more than {J.STD_RESOLUTION.value:g} mHz")
    if calib:
        for tgt, th in ((0.95, 3.3), (0.80, 6.0)):
            c = calib[f"{tgt:.2f}"]
            vc = {"beta0": c["beta0_deg"]}
            add(f"Deloading calibration: {tgt:.0%} of the MPPT energy in normal wind (Sec. 6.3)",
                f"β0 = {th}°", f"abs(beta0 - {th}) <= 0.5", vc,
                lambda d, vc=vc: f"β0 = {vc['beta0']:.{d['beta0']}f}°",
                "within 0.5°; the c_p β-shape was fitted to these two targets "
                "(wtcontrol.models.aero.analytic_surface)", kind="calibrated", base={"beta0": 3})
    return claims


def _used(rule: str, values: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``values`` whose names appear in ``rule``."""
    names = set(re.findall(r"[A-Za-z_]\w*", rule))
    return {k: x for k, x in values.items() if k in names}


def _ek(r: str, o: str) -> str:
    """The value name of the energy-order row for regulator label ``r`` at offset ``o``."""
    return f"{r.replace('-', '').replace('MPPT', 'mppt')}_{o.replace('°', '').replace('.', '')}"
