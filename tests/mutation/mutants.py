"""The mutation check's list: realistic bugs, each with the tests that must catch it.

A mutant is a snippet of the code (or of shipped data) and its replacement -- never a file
and a line, so that it survives modules being moved -- and the pytest node ids that must
fail with it, cheapest first (the driver stops at the first failure).  ``variants`` holds
more than one (snippet, replacement) pair where the code exists in more than one form
(exactly one must apply).  ``tests/mutation/run.py`` applies them; ``tests/test_mutation.py``
checks that every snippet applies and that every named test exists.

The first three are the bugs that passed the whole suite before these tests were written:
a claim whose verdict and rule are flipped together (Sec. 6.5), Table 6.3's extreme column
over the normal wind's MPPT energy, and the load damping's sign.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mutant:
    name: str
    what: str
    variants: tuple[tuple[str, str], ...]
    tests: tuple[str, ...]
    #: why the tests named are not in this tree yet (they come with other work); such a
    #: mutant stays on the list, survives until they come, and is left out of the daily
    #: sample
    pending: str = ""
    #: in the daily sample of the suite (False: its tests take minutes, e.g. a whole study)
    daily: bool = True


def _m(name: str, what: str, old: str | tuple[tuple[str, str], ...], new: str | None = None,
       *tests: str, pending: str = "", daily: bool = True) -> Mutant:
    variants = old if isinstance(old, tuple) else ((old, new),)
    return Mutant(name, what, variants, tests, pending, daily)


T = "tests/"
MUTANTS: tuple[Mutant, ...] = (
    # -------------------------------------------------------------- the three that survived
    _m("claim-creg-flipped",
       "Sec. 6.5 'c-reg almost identical to f-reg': verdict and rule flipped together",
       (('rel < 0.1, "within 10 %",\n                        values={"rel": rel * 100}, '
         'rule="rel < 10"))',
         'rel >= 0.1, "within 10 %",\n                        values={"rel": rel * 100}, '
         'rule="rel >= 10"))'),
        ('m36["f-reg"], "c-reg", "f-reg", J.similar_frequency("a", "b"),',
         'm36["f-reg"], "c-reg", "f-reg", "not (" + J.similar_frequency("a", "b") + ")",')),
       None,
       T + "test_claim_directions.py"),
    _m("table63-normal-reference",
       "Table 6.3's extreme-wind column divided by the normal-wind MPPT energy",
       'e[key(reg, "3.3°", w)] / ref[w] for w in ("normal", "extreme")',
       'e[key(reg, "3.3°", w)] / ref["normal"] for w in ("normal", "extreme")',
       T + "test_tables.py::test_table_6_3_divides_each_wind_by_its_own_mppt_energy"),
    _m("d-load-sign",
       "island bus: the load damping's sign flipped (isl_d_load > 0 destabilises)",
       "p_sum = u[0] - u[1] * (1.0 + d_load * (f - 1.0))",
       "p_sum = u[0] - u[1] * (1.0 - d_load * (f - 1.0))",
       T + "test_physics.py::test_load_damping_without_governors_is_a_first_order_lag",
       T + "test_island.py::test_fused_and_interconnect_linearise_alike"),
    # -------------------------------------------------------------- blocks
    _m("pitch-rate-limit-removed", "pitch lag without its rate limit (Fig. 3.6)",
       "dx[1] = clip((cmd - beta_f) / t_filter, -rate_max, rate_max)",
       "dx[1] = (cmd - beta_f) / t_filter",
       T + "test_physics.py::test_pitch_rate_limit_in_closed_loop"),
    _m("pitch-integrator-limit-sign", "pitch integrator limits pushed the wrong way",
       "quotient(clip(x_int, int_min, int_max) - x_int, t_int)",
       "quotient(x_int - clip(x_int, int_min, int_max), t_int)",
       T + "test_blocks.py::test_pitch_integrator_may_go_negative_while_blades_sit_at_zero",
       T + "test_blocks.py::test_pitch_limits_rate_and_integrator_limits"),
    _m("freg-droop-sign", "f-reg's power droop with the wrong sign (Sec. 4.1)",
       "    y[0] = -k_fs * df\n    y[1] = pitch_on * k_fp * df",
       "    y[0] = k_fs * df\n    y[1] = pitch_on * k_fp * df",
       T + "test_blocks.py::test_freg_droop_signs"),
    _m("setpoint-falling-side", "P_set follows drops with the rising side's gains (Sec. 4.2.1)",
       "k_dn = k_fall_slow + (k_fall_mid - k_fall_slow) * s1 + (k_fall_fast - k_fall_mid) * s2",
       "k_dn = k_up",
       T + "test_island.py::test_set_point_follows_power_drops_in_the_normal_series"),
    _m("preg-pitch-sign", "P-reg's pitch term with the wrong sign (Fig. 4.4)",
       "    y[0] = -k_ps * e\n    y[1] = pitch_on * k_pp * e",
       "    y[0] = -k_ps * e\n    y[1] = -pitch_on * k_pp * e",
       T + "test_blocks.py::test_preg_and_creg"),
    _m("speed-curve-vertex", "speed reference ignores the curve's vertex limit (Sec. 5.1)",
       "pc = p_g if p_g < p_vertex else p_vertex", "pc = p_g",
       T + "test_blocks.py::test_speed_reference_curve"),
    # -------------------------------------------------------------- plants
    _m("bus-inertia-factor-2", "swing equation without its factor 2: E_k f df/dt = dP",
       "dx[0] = p_sum / (2.0 * floor(ek, _EK_FLOOR) * floor(f, _F_FLOOR))",
       "dx[0] = p_sum / (floor(ek, _EK_FLOOR) * floor(f, _F_FLOOR))",
       T + "test_physics.py::test_initial_rocof_after_a_load_step_is_dp_over_2ek"),
    _m("trip-keeps-kinetic-energy", "a tripped unit's kinetic energy stays on the island",
       "y[1] = on * rating * h_inertia", "y[1] = rating * h_inertia",
       T + "test_physics.py::test_a_unit_trip_removes_its_kinetic_energy"),
    _m("water-column-no-hammer", "hydro turbine without the water hammer (P = gate)",
       "p_pu = 3.0 * x[2] - 2.0 * clip(x[1], g_min, g_max)", "p_pu = x[2]",
       T + "test_plants.py::test_hydro_linearisation_matches_the_hand_transfer_function"),
    _m("rotor-inertia-2h", "rotor swing equation with H instead of 2H (eq. 2.1)",
       "dx[0] = (u[0] - u[1] / floor(omega, _OMEGA_FLOOR)) / (2.0 * h_inertia)",
       "dx[0] = (u[0] - u[1] / floor(omega, _OMEGA_FLOOR)) / h_inertia",
       T + "test_golden.py::test_golden_trace[turbine_pitch_rate_limit]"),
    _m("motor-leakage-not-scaled",
       "induction motor: rotor leakage reactance not scaled with frequency (Ch. 7)",
       "    x = xth + f * x_lr\n    a = rth * s + r_r",
       "    x = xth + x_lr\n    a = rth * s + r_r",
       T + "test_physics.py::test_motor_torque_from_the_equivalent_circuit_at_off_nominal_"
           "frequency",
       T + "test_golden.py::test_golden_trace[black_start_mppt_off_nominal]"),
    _m("aero-power-cube", "aerodynamic power with v^2 instead of v^3 (eq. 2.4)",
       "p_aero = k_power * cp * v * v * v", "p_aero = k_power * cp * v * v",
       T + "test_blocks.py::test_aero_static_map_matches_eq_2_4"),
    # -------------------------------------------------------------- wind
    _m("ntm-offset", "normal turbulence always with the 90 % offset (IEC 61400-1 6.3.1.3)",
       "return i_ref * (0.75 * v_hub + NTM_OFFSET[percentile])",
       "return i_ref * (0.75 * v_hub + 5.6)",
       T + "test_wind.py::test_turbulence_is_declared_by_class_and_percentile"),
    _m("kaimal-exponent", "Kaimal spectrum with exponent 2/3 instead of 5/3",
       "return sigma**2 * 4.0 * lv / (1.0 + 6.0 * f * lv) ** (5.0 / 3.0)",
       "return sigma**2 * 4.0 * lv / (1.0 + 6.0 * f * lv) ** (2.0 / 3.0)",
       T + "test_wind.py::test_kaimal_psd_integrates_to_variance"),
    _m("input-zero-order-hold", "inputs held between samples instead of interpolated",
       "            out[i] = U[i, lo] + a * (U[i, hi] - U[i, lo])",
       "            out[i] = U[i, lo]",
       T + "test_integrators_common.py::test_interp_rows_interpolate_the_record"),
    _m("bs23-input-zero-order-hold",
       "BS23's stage inputs held between samples instead of interpolated",
       "            u[i] = UT[lo, i] + a * (UT[hi, i] - UT[lo, i])",
       "            u[i] = UT[lo, i]",
       T + "test_integrators_common.py::test_bs23_stage_inputs_interpolate_the_record",
       T + "test_golden.py::test_golden_trace[turbine_preg_3p3]"),
    # -------------------------------------------------------------- metrics
    _m("energy-mwh-units", "energy in MWh divided by 60 instead of 3600",
       "return energy(t, p_mw) / 3600.0", "return energy(t, p_mw) / 60.0",
       T + "test_metrics.py::test_energy_mwh_of_a_constant_and_a_ramp"),
    _m("deviation-from-mean", "max |Δf| measured from the mean instead of 50 Hz",
       "return float(np.max(np.abs(fa - f0)))", "return float(np.max(np.abs(fa - fa.mean())))",
       T + "test_metrics.py::test_nadir_zenith_deviation_std_of_sine"),
    _m("band-time-one-side", "time outside the band counts only the upper side",
       "frac = _frac_above(a, b, hi) + _frac_below(a, b, lo)",
       "frac = _frac_above(a, b, hi)",
       T + "test_metrics.py::test_time_outside_band_ramp_step_sine"),
    # -------------------------------------------------------------- claims and report tables
    _m("claim-check-ignores-digits",
       "the claim checker accepts a verdict that cannot be read from the digits shown",
       "        if got_shown != target:\n            probs.append(",
       "        if False:\n            probs.append(",
       T + "test_claims.py::test_too_few_digits_to_read_the_verdict_is_caught"),
    _m("table62-extreme-reference", "Table 6.2 over the extreme wind's MPPT energy",
       "e[key(reg, off)] / ref[\"normal\"] for off in OFFSETS",
       "e[key(reg, off)] / ref[\"extreme\"] for off in OFFSETS",
       T + "test_tables.py::test_table_6_2_is_each_energy_over_the_normal_mppt_energy"),
    _m("report-table63-column", "the report prints the normal column under 'extreme'",
       "f\"{row['extreme']:.1%} / {th['extreme']:.0%} |\"",
       "f\"{row['normal']:.1%} / {th['extreme']:.0%} |\"",
       T + "test_tables.py::test_the_report_prints_the_computed_yields_beside_the_thesis"),
    _m("stats-yield-reference", "statistics: energy yield against MPPT 3.3° instead of 0°",
       '(d["beta0"] == -1.0) & (d["gain_scale"] == 1.0)',
       '(d["beta0"] == 3.3) & (d["gain_scale"] == 1.0)',
       T + "test_tables.py::test_statistics_energy_yield_is_over_the_same_series_mppt_energy"),
    _m("stats-unregulated-pitch-runs",
       "statistics: the 'without regulated pitch' runs picked with the regulated pitch",
       '"beta0": OFFSETS[off],\n                                                "pitch": False}',
       '"beta0": OFFSETS[off],\n                                                "pitch": True}',
       T + "test_statistics.py::test_every_claim_of_the_single_series_study_is_judged",
       daily=False),
    _m("blackstart-ramp-depth", "black start: the load torque ramped down by twice 10 %",
       "vals = [t_load0, t_load0, t_load0 * (1.0 - ramp_fraction)]",
       "vals = [t_load0, t_load0, t_load0 * (1.0 - 2.0 * ramp_fraction)]",
       T + "test_blackstart.py::test_analysis_quick_writes_summary"),
    _m("farm-cap-1pu", "the farm's power order capped at 61.5 MW (1 pu), not 60 MW (Sec. 6.1)",
       '60.0 / 61.5, "pu", "thesis Sec. 6.1/6.2',
       '1.0, "pu", "thesis Sec. 6.1/6.2',
       T + "test_turbine.py::test_farm_capped_at_60_MW_in_wind_above_rated"),
    _m("t-w-recalibrated", "the calibrated water starting time moved 0.1 s (2.28 -> 2.18 s)",
       "T_W_CALIBRATED = 2.28\n", "T_W_CALIBRATED = 2.18\n",
       T + "test_calibration.py::test_calibrated_default_reproduces_the_anchor"),
    # -------------------------------------------------------------- the published map
    _m("map-d-load-dropped", "robustness map: the point's load damping not applied",
       'out["isl_d_load"] = v["d_load"]', 'out["isl_d_load"] = 0.0',
       T + "test_published_map.py::test_published_crossover_runs_recomputed_with_the_installed_"
           "code[first]"),
    _m("map-ti-dropped", "robustness map: the point's turbulence intensity not applied",
       '        out["ti"] = val("ti")',
       "        pass",
       T + "test_published_map.py::test_published_crossover_runs_recomputed_with_the_installed_"
           "code[first]"),
    _m("map-data-margin", "published map: a stored run's margin not what the code gives",
       '"margins":[-0.26564,-0.161894,', '"margins":[-0.26564,-0.061894,',
       T + "test_published_map.py::test_published_crossover_runs_recomputed_with_the_installed_"
           "code[first]"),
    _m("map-data-median", "published map: the crossover median not its values' median",
       '"median":0.410814,"p5"', '"median":0.370814,"p5"',
       T + "test_published_map.py::test_published_summaries_follow_from_its_records"),
    # -------------------------------------------------------------- engine (the paths)
    _m("bs23-error-scale", "BS23's error estimate scaled by 100 (steps far too small)",
       "e = BS_E[0] * k0[i] + BS_E[1] * k1[i] + BS_E[2] * k2[i] + BS_E[3] * k3[i]",
       "e = 100.0 * (BS_E[0] * k0[i] + BS_E[1] * k1[i] + BS_E[2] * k2[i] + BS_E[3] * k3[i])",
       T + "test_solver_work.py::test_default_policy_work_on_the_reference_runs"),
    _m("step-cap-margin", "the explicit step cap past the stability region (1.5 of the stable step)",
       "CAP_SAFETY = 0.95", "CAP_SAFETY = 1.5",
       T + "test_solver_work.py::test_default_policy_work_on_the_reference_runs"),
    _m("grid-signal-source",
       "the output grid through rhs_c reads each signal at its own index, not where rhs_c "
       "leaves it (the farm's scratch)",
       "grid_by_rhs(self.rhs, T, X, tu, U, p, w, self.src[sig_idx], Y)",
       "grid_by_rhs(self.rhs, T, X, tu, U, p, w, sig_idx, Y)",
       T + "test_fused.py::test_output_grid_through_rhs_c_is_the_module_s"),
    _m("fused-feedthrough-order", "the fused right-hand side ignores the feedthrough order",
       "                if all(src in ready for src in sl.srcs):",
       "                if True:",
       T + "test_fused.py::test_fused_nlsys_equals_interconnect"),
)
