"""Chapter 7 black start, the report: the claims of Sec. 7.2.1-7.2.4 judged on the runs'
metrics, the figure captions and the Markdown section of the reproduction report.
"""

from __future__ import annotations

from typing import Any

from wtcontrol.core.signals import F_NOMINAL_HZ
from wtcontrol.models.blackstart import (
    RAMP,
    V_CONSTANT,
)
from wtcontrol.studies.claims import CLAIM_KINDS
from wtcontrol.studies.formatting import fixed

from .compute import BETA0_FLUCT, RIDE_THROUGH_MAJORITY, RIDE_THROUGH_S

__all__ = ["FIGURE_CAPTIONS", "claims", "report_section"]

# ------------------------------------------------------------------------------------------
# Claims (Sec. 7.2.1-7.2.4)
# ------------------------------------------------------------------------------------------
def claims(cases: dict[str, dict[str, Any]], offsets: dict[str, Any],
           ensemble: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The Ch. 7 statements as claim rows (:mod:`wtcontrol.studies.claims`).

    The 7.2.3 statements are judged on the ride-through ``ensemble`` when given (else on the
    one reference trace).

    Parameters
    ----------
    cases : dict
        The metrics of each case by key (``"7.2.1"``, ``"7.2.2"``, ``"7.2.3"``).
    offsets : dict
        The least-offset results (``"tight"``, ``"survival"``).
    ensemble : dict, optional
        The ride-through ensemble of the study's load.

    Returns
    -------
    list of dict
        Rows {claim, thesis, ours, holds, note, kind, values, rule}.
    """
    c1, c2, c3 = cases["7.2.1"], cases["7.2.2"], cases["7.2.3"]
    rows = []

    def row(claim, thesis, ours, holds, note="", kind="validation", values=None, rule=None):
        if kind not in CLAIM_KINDS:
            raise ValueError(f"claim kind {kind!r}; choose one of {sorted(CLAIM_KINDS)}")
        rows.append({"claim": claim, "thesis": thesis, "ours": ours, "holds": bool(holds),
                     "note": note, "kind": kind, "values": dict(values or {}), "rule": rule})

    at_ramp = c1["f_at_ramp_start_Hz"] is not None
    dev45 = abs(c1["f_at_ramp_start_Hz"] - 50) if at_ramp else \
        max(abs(c1["f_before_trip_max_Hz"] - 50), abs(c1["f_after_trip_min_Hz"] - 50))
    row("Matched motor loading makes the trip smooth: the SG carries ~0 MW before 45 s "
        "(Sec. 7.2)", "load torque matched to 1.83 MW; spikes at 45 s only from the "
        "electromagnetic trip transient",
        f"P_sg(45 s) = {fixed(c1['P_sg_at_trip_MW'], 4, 'MW')}; "
        + (f"f at 100 s = {fixed(c1['f_at_ramp_start_Hz'], 4, 'Hz')}" if at_ramp else
           f"largest |f - 50 Hz| around the trip {fixed(dev45, 4, 'Hz')}"),
        abs(c1["P_sg_at_trip_MW"]) < 0.01 and dev45 < 0.01,
        "no electromagnetic transients in this active-power model, so no spikes; true by "
        "construction: the load torque is matched to the turbine's power at the trip",
        kind="consistency",
        values={"p_sg": c1["P_sg_at_trip_MW"],
                **({"f100": c1["f_at_ramp_start_Hz"]} if at_ramp else {"dev": dev45})},
        rule=("abs(p_sg) < 0.01 and abs(f100 - 50) < 0.01" if at_ramp
              else "abs(p_sg) < 0.01 and dev < 0.01"))
    up = (c1["f_at_end_Hz"] or 0) - (c1["f_at_ramp_start_Hz"] or 0)
    row("Load-torque decrease raises the frequency without control (7.2.1)",
        "yes: 'an undesired increase in the system frequency' (Fig. 7.3)",
        f"{fixed(c1['f_at_ramp_start_Hz'], 3)} -> {fixed(c1['f_at_end_Hz'], 3)} Hz; run "
        f"{c1['status']}",
        c1["status"] == "ok" and up > 0.05,
        "constant turbine power, constant-torque load: omega_m rises by ~1/0.9; holds if the "
        "run ends ok and f rises by more than 0.05 Hz",
        values={"f0": c1["f_at_ramp_start_Hz"], "f1": c1["f_at_end_Hz"],
                "status": c1["status"]},
        rule="status == 'ok' and f0 is not None and f1 is not None and f1 - f0 > 0.05")
    p_chg = None
    if c1["P_motor_at_end_MW"] is not None and c1["P_motor_at_ramp_start_MW"]:
        p_chg = c1["P_motor_at_end_MW"] / c1["P_motor_at_ramp_start_MW"] - 1.0
    row("Without control the motor power stays constant while its speed rises and its "
        "torque falls (7.2.1)", "yes: 'the product of the torque and speed, being power, "
        "remains constant'",
        f"P_motor {fixed(c1['P_motor_at_ramp_start_MW'], 4)} -> "
        f"{fixed(c1['P_motor_at_end_MW'], 4)} MW ({fixed(None if p_chg is None else p_chg * 100, 3)}"
        f" %), omega_m {fixed(c1['omega_m_at_ramp_start_pu'], 4)} -> "
        f"{fixed(c1['omega_m_at_end_pu'], 4)} pu, T_e {fixed(c1['T_motor_at_ramp_start_pu'], 3)}"
        f" -> {fixed(c1['T_motor_at_end_pu'], 3)} pu",
        p_chg is not None and abs(p_chg) < 0.005
        and c1["omega_m_at_end_pu"] > c1["omega_m_at_ramp_start_pu"]
        and c1["T_motor_at_end_pu"] < c1["T_motor_at_ramp_start_pu"],
        "holds if P_motor changes by less than 0.5 %, omega_m rises and T_e falls; with the "
        "turbine's power constant the motor's follows by the power balance (consistency)",
        kind="consistency",
        values={"dp": None if p_chg is None else p_chg * 100,
                "w0": c1["omega_m_at_ramp_start_pu"], "w1": c1["omega_m_at_end_pu"],
                "t0": c1["T_motor_at_ramp_start_pu"], "t1": c1["T_motor_at_end_pu"]},
        rule="dp is not None and abs(dp) < 0.5 and w1 > w0 and t1 < t0")
    row("The motor stays subsynchronous (motoring) before and after the torque change "
        "(7.2.1)", "yes", f"slip after the trip {fixed(c1['slip_after_trip_min'], 4)} - "
        f"{fixed(c1['slip_after_trip_max'], 4)}", c1["slip_after_trip_min"] > 0,
        "smallest slip after the trip > 0", values={"s": c1["slip_after_trip_min"]},
        rule="s > 0")
    e1, e2 = c1["ramp_excursion_max_Hz"], c2["ramp_excursion_max_Hz"]
    row("f-reg limits the frequency excursion vs no control (7.2.2)",
        "yes: 'the system frequency deviation is less than in the unregulated case'",
        f"max abs(f - f(100 s)): MPPT {fixed(e1, 3)} Hz, f-reg {fixed(e2, 3)} Hz",
        e1 is not None and e2 is not None and e2 < e1, "smaller excursion with f-reg",
        values={"e1": e1, "e2": e2}, rule="e1 is not None and e2 is not None and e2 < e1")
    row("With f-reg the turbine power falls during the ramp, through the pitch rising "
        "(7.2.2)", "yes (Fig. 7.6)",
        f"P_wind {fixed(c2['P_wind_at_ramp_start_MW'], 3)} -> {fixed(c2['P_wind_at_end_MW'], 3)}"
        f" MW, pitch {fixed(c2['beta_at_ramp_start_deg'], 2)} -> "
        f"{fixed(c2['beta_at_end_deg'], 2)} deg; run {c2['status']}",
        c2["status"] == "ok" and c2["P_wind_at_end_MW"] < c2["P_wind_at_ramp_start_MW"]
        and c2["beta_at_end_deg"] > c2["beta_at_ramp_start_deg"] + 0.5,
        "holds if the run ends ok, P_wind falls and the pitch rises by more than 0.5 deg",
        values={"status": c2["status"], "p0": c2["P_wind_at_ramp_start_MW"],
                "p1": c2["P_wind_at_end_MW"], "b0": c2["beta_at_ramp_start_deg"],
                "b1": c2["beta_at_end_deg"]},
        rule="status == 'ok' and p1 < p0 and b1 > b0 + 0.5")
    ts = c2["settled_after_s"]
    row("With f-reg a new steady state is reached soon after the ramp ends (7.2.2)",
        "yes: 'after approximately 125 seconds'",
        f"within 0.05 Hz of the final value from {fixed(ts, 1)} s (ramp ends at "
        f"{RAMP[1]:g} s)", ts is not None and ts <= RAMP[1] + 25.0,
        "f-reg is a proportional droop: the frequency settles above 50 Hz; holds if settled "
        "within 25 s of the ramp's end", values={"ts": ts, "ramp_end": float(RAMP[1])},
        rule="ts is not None and ts <= ramp_end + 25.0")
    fmin3 = c3["f_after_trip_min_Hz"]
    p_m = c3["load_matching"].get("P_matched_MW")
    setup = (f"motor matched to the deloaded power {fixed(p_m, 2, 'MW')} at {V_CONSTANT:g} m/s; "
             f"P_sg at the trip {fixed(c3['P_sg_at_trip_MW'], 2, 'MW')} in the reference trace")
    ref = (f"reference trace: min f {fixed(fmin3, 2)} Hz, {c3['status']}"
           + (f" at {fixed(c3['events'][-1]['t'], 1)} s" if c3["events"] else "")
           + f" (wind {fixed(c3['wind_at_trip_ms'], 1)} -> "
           f"{fixed(c3['wind_min_15s_after_trip_ms'], 1)} m/s within 15 s of the trip)")
    if ensemble and ensemble["n"]:
        n = ensemble["n"]
        dip, k = ensemble["dips_below_0.9pu"], ensemble["ride_through"]
        row("Fluctuating wind with beta0 = 6 deg drives the frequency below 0.9 pu (7.2.3)",
            "yes: 'drop to less than 0.9 pu'",
            f"{dip}/{n} seeds dip below 0.9 pu; {ref}", dip / n >= RIDE_THROUGH_MAJORITY,
            f"judged over {n} seeded series ({ensemble['wind']}); holds if at least "
            f"{RIDE_THROUGH_MAJORITY:.0%} of them (chosen); {setup}",
            values={"dip": dip, "n": n},
            rule=f"dip / n >= {RIDE_THROUGH_MAJORITY!r}")
        row("With beta0 = 6 deg the system rides through the fluctuating wind without a "
            "collapse (7.2.3)", "yes, implicitly: Fig. 7.7 runs on past 160 s, with f below "
            "0.9 pu at times",
            f"{k}/{n} seeds ride through to {ensemble['t_end_s']:g} s "
            f"({k / n:.0%}; {ensemble['dip_and_ride_through']} of them after a dip below "
            f"0.9 pu); {ref}", k / n >= RIDE_THROUGH_MAJORITY,
            f"rides through = no monitor fired (relay below 0.8 pu, stalls) before "
            f"{ensemble['t_end_s']:g} s; holds if at least {RIDE_THROUGH_MAJORITY:.0%} of the "
            f"seeds (chosen); constant-torque load; {setup}"
            + (f"; {ensemble['excluded_no_operating_point']} seed(s) without an initial "
               "operating point not counted" if ensemble["excluded_no_operating_point"] else ""),
            values={"k": k, "n": n}, rule=f"k / n >= {RIDE_THROUGH_MAJORITY!r}")
    else:
        row("Fluctuating wind with beta0 = 6 deg drives the frequency below 0.9 pu (7.2.3)",
            "yes: 'drop to less than 0.9 pu'", f"{ref}; 0.9 pu = {0.9 * F_NOMINAL_HZ:g} Hz",
            fmin3 < 0.9 * F_NOMINAL_HZ, f"one trace only; {setup}",
            values={"fmin": fmin3}, rule=f"fmin < {0.9 * F_NOMINAL_HZ!r}")
        row("With beta0 = 6 deg the system rides through the fluctuating wind without a "
            "collapse (7.2.3)", "yes, implicitly: Fig. 7.7 runs on past 160 s, with f below "
            "0.9 pu at times", f"{c3['status']}, run ends at {fixed(c3['t_end_s'], 1)} s "
            f"(needs {RIDE_THROUGH_S:g} s)",
            c3["status"] == "ok" and c3["t_end_s"] >= RIDE_THROUGH_S,
            f"one trace only; holds if the run reaches {RIDE_THROUGH_S:g} s ok; {setup}",
            values={"status": c3["status"], "t_end": c3["t_end_s"],
                    "t_need": float(RIDE_THROUGH_S)},
            rule="status == 'ok' and t_end >= t_need")
    tz = c3["pitch_first_zero_after_trip_s"]
    row("The pitch decreases rapidly to zero after the trip under fluctuating wind (7.2.3)",
        "yes; down to zero between 85 and 160 s", f"first zero at {fixed(tz, 1)} s; zero "
        f"intervals {c3['pitch_zero_intervals_s'][:4]}", tz is not None,
        "different wind series: times differ; holds if the pitch reaches zero",
        values={"tz": tz}, rule="tz is not None")
    td = c3["f_first_below_0.98pu_s"]
    row("The large frequency drop starts when the blades are completely unpitched (7.2.3)",
        "yes: both at ~85 s", f"pitch zero at {fixed(tz, 1)} s, f < 0.98 pu at {fixed(td, 1)} s",
        tz is not None and td is not None and tz - 1.0 <= td <= tz + 10.0,
        "holds if the drop starts between 1 s before and 10 s after the pitch reaches zero",
        values={"tz": tz, "td": td},
        rule="tz is not None and td is not None and tz - 1.0 <= td <= tz + 10.0")
    surv, tight = offsets.get("survival"), offsets.get("tight")
    if surv is not None and tight is not None:
        row("A larger deloading could mitigate the frequency deviation (7.2.3)",
            "'possibly'", f"least beta0 for 47.5-51.5 Hz: "
            f"{fixed(surv['beta0_deg'] if surv['found'] else None, 2)} deg (the thesis's "
            f"{BETA0_FLUCT:g} deg); for 49.5-50.5 Hz: "
            f"{fixed(tight['beta0_deg'] if tight['found'] else None, 2)} deg",
            bool(surv["found"]) and (surv["beta0_deg"] or 0) > BETA0_FLUCT,
            "beyond the thesis: bisection over beta0 (least_pitch_offset); holds if an offset "
            f"above {BETA0_FLUCT:g} deg keeps 47.5-51.5 Hz",
            values={"b": surv["beta0_deg"] if surv["found"] else None,
                    "b_thesis": float(BETA0_FLUCT)},
            rule="b is not None and b > b_thesis")
        if tight["found"]:
            ours = (f"at the least offset for +-1 % ({fixed(tight['beta0_deg'], 2)} deg, the "
                    f"thesis's {BETA0_FLUCT:g} deg) the "
                    f"turbine gives {fixed(tight.get('P_matched_MW'), 2)} MW at {V_CONSTANT:g} "
                    f"m/s vs {fixed(c3['load_matching'].get('P_matched_MW'), 2)} MW at 6 deg")
            vals = {"b": tight["beta0_deg"], "b_thesis": float(BETA0_FLUCT)}
            rule = "b is not None and b > b_thesis"
        else:
            ours = (f"no offset up to {tight['beta_range_deg'][1]:g} deg keeps +-1 %; "
                    f"{fixed(c3['load_matching'].get('P_matched_MW'), 2)} MW at 6 deg")
            vals = {"none": "no offset"}
            rule = "none == 'no offset'"
        row("Fluctuating wind demands a large power reserve (7.2.4, Ch. 8)", "yes", ours,
            not tight["found"] or (tight["beta0_deg"] or 0) > BETA0_FLUCT,
            "holds when more than the thesis's 6 deg, or no offset at all, is needed",
            values=vals, rule=rule)
    return rows


# ------------------------------------------------------------------------------------------
# Summary, report, main
# ------------------------------------------------------------------------------------------
#: the figures of the report, with their captions, grouped by what they support
FIGURE_CAPTIONS = {
    "fig_7_2_torque_speed.png": "Fig. 7.2 — the induction motor's torque-speed curve with the "
                                "load torque before and after the ramp and in 7.2.3: the "
                                "operating points the cases settle to.",
    "fig_7_3_grid_unregulated.png": "Fig. 7.3 — 7.2.1, unregulated turbine: bus frequency, "
                                    "turbine power and pitch; dashed: the SG trip, dotted: "
                                    "the load-torque ramp.",
    "fig_7_4_motor_unregulated.png": "Fig. 7.4 — 7.2.1: motor speed and torques.",
    "fig_7_5_powers_unregulated.png": "Fig. 7.5 — 7.2.1: SG and turbine power around the trip.",
    "fig_7_6_grid_freg.png": "Fig. 7.6 — 7.2.2, f-reg: bus frequency, turbine power and pitch.",
    "fig_7_6_motor_freg.png": "Fig. 7.6 (motor) — 7.2.2: motor speed and torques.",
    "fig_7_7_grid_fluctuating.png": "Fig. 7.7 — 7.2.3, f-reg in the fluctuating wind: bus "
                                    "frequency, turbine power and pitch.",
    "fig_7_7_motor_fluctuating.png": "Fig. 7.7 (motor) — 7.2.3: motor speed and torques.",
    "fig_7_7_powers_fluctuating.png": "Fig. 7.7 (powers) — 7.2.3: SG and turbine power.",
    "fig_compare_frequency.png": "The bus frequency of the three cases on one axis.",
    "fig_least_offset.png": "Least pitch offset under the fluctuating wind: frequency extremes "
                            "against β0, with the two bands.",
}
_CASE_FIGURES = ("fig_7_2_torque_speed.png", "fig_7_3_grid_unregulated.png",
                 "fig_7_4_motor_unregulated.png", "fig_7_5_powers_unregulated.png",
                 "fig_7_6_grid_freg.png", "fig_7_6_motor_freg.png",
                 "fig_7_7_grid_fluctuating.png", "fig_7_7_motor_fluctuating.png",
                 "fig_7_7_powers_fluctuating.png", "fig_compare_frequency.png")


def report_section(summary: dict[str, Any], prefix: str = "ch7/") -> str:
    """The Ch. 7 results as a Markdown section of the main report.

    Each figure beside the table or claim it supports.

    Parameters
    ----------
    summary : dict
        The summary (``summary.json``'s content) or what
        :func:`~wtcontrol.studies.ch7_black_start.main` returns.
    prefix : str
        Prefix of the figure links (relative to the report).

    Returns
    -------
    str
        The Markdown.
    """
    from wtcontrol.report import figure_md

    if "cases" not in summary and "summary" in summary:
        summary = summary["summary"]
    cs = summary["cases"]
    written = set(summary["figures"])

    def figs(names) -> list[str]:
        return [figure_md(f"{prefix}{n}", FIGURE_CAPTIONS.get(n, n)) for n in names
                if n in written]

    lines = [
        "## Black start with an induction-motor load (Ch. 7)",
        "",
        "One 3 MW turbine (3.075 MVA base), an SG that trips at 45 s and a 3 MVA induction "
        "motor (Krause's 2250 hp data, H = "
        f"{summary['parameters']['motor']['h']:g} s, {summary.get('load', 'constant-torque')} "
        "load) whose load torque falls 10 % between 100 and 125 s.  After the trip the bus "
        "frequency is solved exactly from P_motor(f, omega_m) = P_turbine.  Voltage and "
        "reactive power are not modelled (|V| = 1 pu).  Runs of "
        f"{summary['t_end_s']:g} s{' (quick mode)' if summary['quick'] else ''}.",
        "",
        "| case | status | f after trip min/max [Hz] | f at 100 s -> end [Hz] | "
        "ramp excursion [Hz] | omega_m 100 s -> end [pu] | P_wind 100 s -> end [MW] | "
        "pitch min/max after trip [deg] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key in ("7.2.1", "7.2.2", "7.2.3"):
        c = cs[key]
        st = c["status"] + (f" at {c['events'][-1]['t']:.1f} s" if c["events"] else "")
        lines.append(
            f"| {key} {c['title']} | {st} | {fixed(c['f_after_trip_min_Hz'], 2)} / "
            f"{fixed(c['f_after_trip_max_Hz'], 2)} | {fixed(c['f_at_ramp_start_Hz'], 2)} -> "
            f"{fixed(c['f_at_end_Hz'], 2)} | {fixed(c['ramp_excursion_max_Hz'], 3)} | "
            f"{fixed(c['omega_m_at_ramp_start_pu'], 4)} -> {fixed(c['omega_m_at_end_pu'], 4)} | "
            f"{fixed(c['P_wind_at_ramp_start_MW'], 3)} -> {fixed(c['P_wind_at_end_MW'], 3)} | "
            f"{fixed(c['beta_after_trip_min_deg'], 2)} / {fixed(c['beta_after_trip_max_deg'], 2)} |")
    lines += [""] + figs(_CASE_FIGURES)
    val = [r for r in summary["claims"] if r.get("kind", "validation") == "validation"]
    lines += ["", f"Claims of Sec. 7.2 / 7.2.4 ({sum(r['holds'] for r in val)} of {len(val)} "
              "validation claims hold; consistency rows are shown, marked in the kind column, "
              "and not counted):", "",
              "| claim | kind | thesis | ours | holds | note |", "|---|---|---|---|---|---|"]
    for r in summary["claims"]:
        lines.append(f"| {r['claim']} | {r.get('kind', 'validation')} | {r['thesis']} | "
                     f"{r['ours']} | {'yes' if r['holds'] else 'no'} | {r['note']} |")
    w = summary["wind"]
    c3 = cs["7.2.3"]
    lines += ["", "Set-up of 7.2.3 (as the thesis describes it): beta0 = "
              f"{c3['beta0_deg']:g} deg, f-reg; motor loading matched to the deloaded "
              f"turbine's steady power at {V_CONSTANT:g} m/s, "
              f"{fixed(c3['load_matching'].get('P_matched_MW'), 2, 'MW')} (undeloaded 1.83 MW); "
              f"wind: {w['source']}, rotor filter only (no farm filter), **scaled by "
              f"{w['scale_factor']:.4f}** so that its mean over 0-{w['window_s']:g} s is "
              f"{w['mean_ms']:.2f} m/s."]
    ens = summary.get("ride_through", {})
    if ens:
        lines += ["", "Ride-through of 7.2.3 over seeded wind series (rotor filter only, mean "
                  f"parameter {V_CONSTANT:g} m/s, not scaled; to "
                  f"{next(iter(ens.values()))['t_end_s']:g} s):", "",
                  "| motor load | seeds | ride through | share | dip below 0.9 pu | "
                  "matched power [MW] |", "|---|---|---|---|---|---|"]
        for load, e in ens.items():
            lines.append(f"| {load} | {e['n']} | {e['ride_through']} | "
                         f"{fixed(e['share'], 2)} | {e['dips_below_0.9pu']} | "
                         f"{fixed(e['P_matched_MW'], 3)} |")
    lo = summary["least_pitch_offset"]
    lines += ["", "Least pitch offset under the fluctuating wind (beyond the thesis): "
              + lo["tight"]["criterion"] + ".", ""]
    for key, name in (("tight", "49.5-50.5 Hz (+-1 %)"), ("survival", "47.5-51.5 Hz")):
        r = lo[key]
        if r["found"]:
            lines.append(f"- {name}: beta0 = {r['beta0_deg']:.2f} deg (f {fixed(r['f_min_Hz'], 2)}"
                         f"-{fixed(r['f_max_Hz'], 2)} Hz; deloaded power at {V_CONSTANT:g} "
                         f"m/s {fixed(r['P_matched_MW'], 2)} MW; every grid point above "
                         f"passes: {'yes' if r['monotone_above'] else 'no'})")
        else:
            lines.append(f"- {name}: not found up to {r['beta_range_deg'][1]:g} deg")
    lines += [""] + figs(["fig_least_offset.png"])
    shown = set(_CASE_FIGURES) | {"fig_least_offset.png"}
    lines += figs([n for n in summary["figures"] if n not in shown])
    lines += [f"Wind of 7.2.3: {w['source']}; {w['note']} (std {w['std_ms']:.2f} m/s, "
              f"{w['min_ms']:.1f}-{w['max_ms']:.1f} m/s)."]
    return "\n".join(lines) + "\n"
