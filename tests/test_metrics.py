"""Tests for wtcontrol.analysis.metrics: hand-computed sine, ramp and step cases with exact answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wtcontrol.analysis import metrics as m

# ----------------------------------------------------------------------------- energy


def test_energy_constant_ramp_nonuniform() -> None:
    t = np.linspace(0.0, 10.0, 11)
    assert m.energy(t, np.full(11, 2.0)) == pytest.approx(20.0)
    assert m.energy(t, t) == pytest.approx(50.0)  # trapezoid is exact for a ramp
    tn = np.array([0.0, 1.0, 4.0, 10.0])
    assert m.energy(tn, 3.0 * tn) == pytest.approx(150.0)
    assert m.energy_mwh(np.array([0.0, 3600.0]), np.array([1.0, 1.0])) == pytest.approx(1.0)


def test_energy_yield() -> None:
    t = np.linspace(0.0, 600.0, 601)
    p_ref = 30.0 + 5.0 * np.sin(t / 40.0)
    assert m.energy_yield(t, 0.95 * p_ref, t, p_ref) == pytest.approx(0.95)
    # different sampling over the same span: a ramp integrates exactly on both grids
    t2 = np.linspace(0.0, 600.0, 61)
    assert m.energy_yield(t2, 0.5 * t2, t, t) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="different spans"):
        m.energy_yield(t[:300], p_ref[:300], t, p_ref)
    with pytest.raises(ValueError, match="positive"):
        m.energy_yield(t, p_ref, t, np.zeros_like(t))


# ----------------------------------------------------------------------------- frequency


def _sine_case() -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(200.0)  # two whole periods of 100 s, no repeated end point
    return t, 50.0 - 0.4 * np.sin(2 * np.pi * t / 100.0)


def test_nadir_zenith_deviation_std_of_sine() -> None:
    t, f = _sine_case()
    val, when = m.nadir(t, f)
    assert val == pytest.approx(49.6) and when == 25.0
    val, when = m.zenith(t, f)
    assert val == pytest.approx(50.4) and when == 75.0
    assert m.max_abs_deviation(f) == pytest.approx(0.4)
    assert m.max_abs_deviation(f, f0=49.6) == pytest.approx(0.8)
    # a sampled sine over whole periods has variance A^2/2 exactly
    assert m.std(f) == pytest.approx(0.4 / math.sqrt(2.0), rel=1e-12)


def test_rocof_ramp_step_sine() -> None:
    t = np.linspace(0.0, 20.0, 201)
    assert m.rocof_max(t, 50.0 - 0.2 * t) == pytest.approx(0.2, rel=1e-9)
    # step 50 -> 49 Hz between samples 10 s and 11 s: linear in between, slope -1 Hz/s
    ts = np.arange(21.0)
    fs = np.where(ts <= 10.0, 50.0, 49.0)
    assert m.rocof_max(ts, fs, window=0.5) == pytest.approx(1.0, rel=1e-9)
    # a 2-s window over the 1-s transition, regression on the 0.2-s grid from t = 0: the best
    # windows [9.4, 11.4] and [9.6, 11.6] see y = 0 0 0 .2 .4 .6 .8 1 1 1 1 (in Hz below 50) at
    # x = -1 .. 1 s, so the slope is sum(x y) / sum(x^2) = 2.8 / 4.4 = 7/11 Hz/s
    assert m.rocof_max(ts, fs, window=2.0) == pytest.approx(7.0 / 11.0, rel=1e-12)
    # sine A sin(w t): at the steepest point the 11-point regression over offsets
    # x_k = (k - 5) W / 10 gives A sum(x sin(w x)) / sum(x^2) (continuous limit
    # A w 3 (sin z - z cos z) / z^3 with z = w W / 2, 4.6e-4 lower here); the windows centred
    # on t = 5 s lie on the grid, and the linear interpolation of 1-ms samples errs by ~1e-8
    a, w, win = 0.1, 2 * np.pi * 0.1, 0.5
    tt = np.linspace(0.0, 50.0, 50001)
    xk = (np.arange(11) - 5) * win / 10
    expected = a * np.sum(xk * np.sin(w * xk)) / np.sum(xk**2)
    assert m.rocof_max(tt, 50.0 + a * np.sin(w * tt), window=win) == pytest.approx(
        expected, rel=1e-6
    )
    with pytest.raises(ValueError, match="shorter than the RoCoF window"):
        m.rocof_max(np.array([0.0, 0.2]), np.array([50.0, 50.0]), window=0.5)


def test_time_outside_band_ramp_step_sine() -> None:
    # one segment 49.8 -> 50.2 Hz over 4 s crosses 49.9 at 1 s and 50.1 at 3 s
    assert m.time_outside_band(np.array([0.0, 4.0]), np.array([49.8, 50.2])) == pytest.approx(2.0)
    assert m.fraction_outside_band(np.array([0.0, 4.0]), np.array([49.8, 50.2])) == pytest.approx(
        0.5
    )
    # step 50 -> 49.5 Hz between 10 and 11 s: below 49.9 from 10.2 s to the end (20 s)
    ts = np.arange(21.0)
    fs = np.where(ts <= 10.0, 50.0, 49.5)
    assert m.time_outside_band(ts, fs) == pytest.approx(9.8)
    # sample exactly on a limit counts as inside
    assert m.time_outside_band(np.array([0.0, 1.0, 2.0]), np.array([50.0, 50.1, 50.0])) == 0.0
    # sine 50 + 0.2 sin: |sin| > 1/2 for 2/3 of the time; linear interpolation error O(dt^2)
    t = np.linspace(0.0, 100.0, 100001)
    f = 50.0 + 0.2 * np.sin(2 * np.pi * t / 10.0)
    assert m.fraction_outside_band(t, f) == pytest.approx(2.0 / 3.0, abs=1e-5)
    assert m.time_outside_band(t, f, lo=49.0, hi=51.0) == 0.0
    with pytest.raises(ValueError, match="lo < hi"):
        m.time_outside_band(t, f, lo=50.1, hi=49.9)


# ----------------------------------------------------------------------------- pitch, ramps


def test_pitch_max_and_travel() -> None:
    t = np.array([0.0, 5.0, 10.0, 13.0])
    beta = np.array([0.0, 5.0, 0.0, 3.0])
    assert m.max_pitch(beta) == 5.0
    assert m.pitch_travel(t, beta) == pytest.approx(13.0)
    tt = np.linspace(0.0, 100.0, 10001)  # 3 deg amplitude, 5 periods: travel 5 * 4 * 3
    assert m.pitch_travel(tt, 3.0 * np.sin(2 * np.pi * tt / 20.0)) == pytest.approx(60.0, rel=1e-6)


def test_max_ramp_ramp_step_sine() -> None:
    t = np.linspace(0.0, 100.0, 101)
    assert m.max_ramp(t, 2.0 * t, 60.0) == pytest.approx(120.0)
    assert m.max_ramp(t, 2.0 * t, 1.0) == pytest.approx(2.0)
    assert m.max_ramp(t, 2.0 * t, 0.25) == pytest.approx(0.5)  # between samples
    step = np.where(t <= 50.0, 0.0, 1.0)
    assert m.max_ramp(t, step, 1.0) == pytest.approx(1.0)
    assert m.max_ramp(t, step, 60.0) == pytest.approx(1.0)
    assert m.max_ramp(t, step, 0.5) == pytest.approx(0.5)
    ts = np.arange(241.0)
    assert m.max_ramp(ts, np.sin(2 * np.pi * ts / 120.0), 60.0) == pytest.approx(2.0)
    # non-uniform samples: the breakpoints t_i - window are needed for the exact maximum
    tn = np.array([0.0, 1.0, 1.5, 10.0])
    pn = np.array([0.0, 0.0, 3.0, 3.0])
    assert m.max_ramp(tn, pn, 0.25) == pytest.approx(1.5)
    with pytest.raises(ValueError, match="longer than the record"):
        m.max_ramp(t, t, 200.0)


# ----------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: m.energy([0.0, 1.0, 2.0], [1.0, 2.0]), "3 samples but p has 2"),
        (lambda: m.nadir([0.0, 1.0, 1.0], [50.0, 49.0, 50.0]), "strictly increasing"),
        (lambda: m.zenith([0.0, 1.0], [50.0, np.nan]), "f is not finite at index 1"),
        (lambda: m.pitch_travel([0.0], [1.0]), "at least 2"),
        (lambda: m.std(np.zeros((2, 2))), "1-D"),
        (lambda: m.max_ramp([0.0, 1.0], [0.0, 1.0], -1.0), "positive"),
    ],
)
def test_validation(call, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call()


# ----------------------------------------------------------------------------- summary


def test_energy_mwh_of_a_constant_and_a_ramp() -> None:
    """3 MW for two hours is 6 MWh; a ramp 0 -> 2 MW over two hours is 2 MWh (the trapezoid
    is exact on it); and the summary's energy, computed on its own path, is the same."""
    t = np.linspace(0.0, 7200.0, 7201)
    assert m.energy_mwh(t, np.full(t.size, 3.0)) == pytest.approx(6.0, rel=1e-12)
    ramp = t / 3600.0
    assert m.energy_mwh(t, ramp) == pytest.approx(2.0, rel=1e-12)
    s = m.summary(t, np.full(t.size, 50.0), ramp, np.zeros(t.size))
    assert s["energy_MWh"] == pytest.approx(m.energy_mwh(t, ramp), rel=1e-12)


def test_summary_keys_and_values() -> None:
    t = np.linspace(0.0, 200.0, 2001)
    f = 50.0 - 0.2 * np.sin(2 * np.pi * t / 100.0)
    p = 30.0 + 0.1 * t  # MW
    beta = np.clip(np.sin(2 * np.pi * t / 50.0), 0.0, None) * 4.0
    s = m.summary(t, f, p, beta, t_ref=t, p_ref_MW=2.0 * p)
    assert s["energy_MWh"] == pytest.approx((30.0 * 200.0 + 0.05 * 200.0**2) / 3600.0)
    assert s["energy_yield"] == pytest.approx(0.5)
    assert s["nadir_Hz"] == pytest.approx(49.8) and s["nadir_time_s"] == pytest.approx(25.0)
    assert s["zenith_Hz"] == pytest.approx(50.2) and s["zenith_time_s"] == pytest.approx(75.0)
    assert s["max_abs_deviation_Hz"] == pytest.approx(0.2)
    assert s["rocof_max_Hz_per_s"] == pytest.approx(0.2 * 2 * np.pi / 100.0, rel=1e-4)
    # |sin| > 1/2 for 2/3 of the time
    assert s["time_outside_49_9_50_1_s"] == pytest.approx(200.0 * 2.0 / 3.0, rel=1e-4)
    assert s["fraction_outside_49_9_50_1"] == pytest.approx(2.0 / 3.0, rel=1e-4)
    assert s["max_pitch_deg"] == pytest.approx(4.0)
    assert s["pitch_travel_deg"] == pytest.approx(4 * 2 * 4.0, rel=1e-6)  # 4 humps up and down
    assert s["max_ramp_1s_MW"] == pytest.approx(0.1)
    assert s["max_ramp_60s_MW"] == pytest.approx(6.0)
    assert s["p_mean_MW"] == pytest.approx(40.0)
    assert s["f_std_Hz"] == pytest.approx(np.std(f))
    assert all(isinstance(v, float) for v in s.values())


def test_summary_without_reference_and_short_record() -> None:
    t = np.linspace(0.0, 30.0, 31)
    s = m.summary(t, np.full(31, 50.0), np.full(31, 3.0), np.zeros(31))
    assert math.isnan(s["energy_yield"])
    assert math.isnan(s["max_ramp_60s_MW"])  # window longer than the record
    assert s["max_ramp_1s_MW"] == 0.0
    assert s["time_outside_49_9_50_1_s"] == 0.0
    with pytest.raises(ValueError, match="both"):
        m.summary(t, np.full(31, 50.0), np.full(31, 3.0), np.zeros(31), t_ref=t)
    with pytest.raises(ValueError, match="31 samples but p_MW has 30"):
        m.summary(t, np.full(31, 50.0), np.full(30, 3.0), np.zeros(31))


def test_summary_checks_once_and_the_metrics_still_check_alone() -> None:
    """summary checks its arrays once and lets the metrics it calls skip the same checks
   ; the skip ends with the call: the metrics alone still reject bad input, and
    summary gives each metric's own value."""
    t = np.linspace(0.0, 100.0, 1001)
    f = 50.0 + 0.05 * np.sin(t / 3.0)
    p = 20.0 + np.cos(t / 7.0)
    beta = np.abs(np.sin(t / 11.0))
    s = m.summary(t, f, p, beta, t_ref=t, p_ref_MW=p)
    assert s["nadir_Hz"] == m.nadir(t, f)[0]
    assert s["pitch_travel_deg"] == m.pitch_travel(t, beta)
    assert s["max_ramp_1s_MW"] == m.max_ramp(t, p, 1.0)
    assert s["time_outside_49_9_50_1_s"] == m.time_outside_band(t, f)
    s = m.summary(t, f, p, beta, band_Hz=(49.97, 50.03))  # a band f leaves
    assert 0.0 < s["fraction_outside_49_97_50_03"] == m.fraction_outside_band(t, f, 49.97,
                                                                              50.03)
    bad = f.copy()
    bad[10] = np.nan
    with pytest.raises(ValueError, match="f_Hz is not finite at index 10"):
        m.summary(t, bad, p, beta)
    with pytest.raises(ValueError, match="not finite at index 10"):
        m.nadir(t, bad)  # after summary: checked again
    with pytest.raises(ValueError, match="strictly increasing"):
        m.energy(t[::-1], p)


def test_max_ramp_uniform_grid_shortcut_equals_the_interpolation() -> None:
    # on a uniform grid with a whole number of steps per window, max_ramp takes
    # p[i + k] - p[i]; the general interpolation over the breaks gives the same to rounding
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 600.0 + 1e-9, 0.1)
    p = np.cumsum(rng.normal(0.0, 0.3, t.size))
    for window in (0.1, 1.0, 60.0, 599.9):
        fast = m.max_ramp(t, p, window)
        s = np.concatenate([t[t + window <= t[-1]], t[t - window >= t[0]] - window])
        slow = float(np.max(np.abs(np.interp(s + window, t, p) - np.interp(s, t, p))))
        assert fast == pytest.approx(slow, rel=1e-12, abs=1e-12)
    # off the grid (0.25 s on 0.1-s steps) and on a non-uniform record: the general path
    assert m.max_ramp(t, 2.0 * t, 0.25) == pytest.approx(0.5)
    tn = np.r_[t[:100], t[100:] + 0.05]
    assert m.max_ramp(tn, 2.0 * tn, 1.0) == pytest.approx(2.0)


def test_summary_is_the_metrics_each_alone_bit_for_bit() -> None:
    """summary shares its differences, energy and uniform-step test between the metrics
    and takes the largest deviation from the extremes: each entry is the float the metric
    gives alone (signs of zeros included), on uniform and non-uniform records, traces on
    and across the band's limits, a segment through both limits, other bands and windows."""
    rng = np.random.default_rng(3)
    for trial in range(150):
        n = int(rng.integers(3, 3000))
        t = (np.arange(n) * 0.1 if trial % 3 == 0 else
             np.cumsum(rng.uniform(0.01, 0.3, n)) if trial % 3 == 1 else
             np.linspace(0.0, rng.uniform(0.3, 700.0), n))
        f = 50.0 + rng.choice([0.001, 0.05, 0.3, 2.0]) * np.cumsum(rng.normal(size=n)) / n**0.5
        if trial % 4 == 0:
            f = np.round(f, 1)  # samples exactly on 49.9 and 50.1
        if trial % 9 == 0:
            f[n // 2] = 51.0 if f[n // 2 - 1] < 50.0 else 49.0  # through both limits
        p = 40.0 + np.cumsum(rng.normal(size=n)) / 10.0
        b = np.abs(np.cumsum(rng.normal(size=n)) / 10.0)
        lo, hi, f0, win, rw = (49.9, 50.1, 50.0, (1.0, 60.0), 0.5) if trial % 2 else \
            (49.95, 50.02, 49.99, (0.5, 5.0, 1e4), 0.2)
        if t[-1] - t[0] < rw:
            continue
        s = m.summary(t, f, p, b, f0_Hz=f0, band_Hz=(lo, hi), rocof_window_s=rw,
                      ramp_windows_s=win)
        key = m._band_key(lo, hi)
        alone = {"energy_MWh": m.energy_mwh(t, p), "nadir_Hz": m.nadir(t, f)[0],
                 "nadir_time_s": m.nadir(t, f)[1], "zenith_Hz": m.zenith(t, f)[0],
                 "zenith_time_s": m.zenith(t, f)[1],
                 "max_abs_deviation_Hz": m.max_abs_deviation(f, f0), "f_std_Hz": m.std(f),
                 "rocof_max_Hz_per_s": m.rocof_max(t, f, rw),
                 f"time_outside_{key}_s": m.time_outside_band(t, f, lo, hi),
                 f"fraction_outside_{key}": m.fraction_outside_band(t, f, lo, hi),
                 "max_pitch_deg": m.max_pitch(b), "pitch_travel_deg": m.pitch_travel(t, b),
                 "p_mean_MW": m.energy(t, p) / float(t[-1] - t[0]), "p_std_MW": m.std(p)}
        for w in win:
            alone[f"max_ramp_{w:g}s_MW".replace(".", "_")] = (
                m.max_ramp(t, p, w) if w <= t[-1] - t[0] else math.nan)
        for k, v in alone.items():
            assert (math.isnan(v) and math.isnan(s[k])) or (
                s[k] == v and math.copysign(1.0, s[k]) == math.copysign(1.0, v)), (k, v, s[k])


# ------------------------------------------------------------------ the compiled pass


def _numpy_summary(t, f, p, b, **kw) -> dict[str, float]:
    """summary's numpy path (the functions above), without the compiled pass."""
    args = dict(f0_Hz=50.0, band_Hz=(49.9, 50.1), rocof_window_s=0.5,
                ramp_windows_s=(1.0, 60.0)) | kw
    return m._summary(t, f, p, b, None, None, args["f0_Hz"], args["band_Hz"],
                      args["rocof_window_s"], args["ramp_windows_s"])


def _same(a: dict[str, float], b: dict[str, float]) -> None:
    assert list(a) == list(b)
    for k in a:
        x, y = a[k], b[k]
        assert type(x) is float and type(y) is float, k
        assert (math.isnan(x) and math.isnan(y)) or (
            x == y and math.copysign(1.0, x) == math.copysign(1.0, y)), (k, x, y)


def test_compiled_pass_is_numpy_bit_for_bit() -> None:
    """The compiled pass (analysis._metrics_kernel) gives the numpy path's floats, key
    order and signs of zeros: 600-s output grids as a simulation gives them, non-uniform
    and short records, a constant frequency (every RoCoF window a candidate: numpy's whole
    correlation), a ramp (equal slopes), a pitch of zero, other bands and windows."""
    from wtcontrol.analysis import _metrics_kernel as mk
    from wtcontrol.runtime.jit import JIT

    if not JIT:
        pytest.skip("the compiled pass needs numba (WTCONTROL_NO_JIT is set)")
    assert mk.ready(compile_now=True) and mk.agrees()
    rng = np.random.default_rng(11)
    n_fast = 0
    for trial in range(120):
        n = int(rng.choice([2, 3, 12, 600, 6001]))
        t = (np.arange(0.0, (n - 1) * 0.1 + 1e-9, 0.1) if trial % 3 == 0 else
             np.cumsum(rng.uniform(0.01, 0.3, n)) if trial % 3 == 1 else
             np.linspace(0.0, 600.0, n))
        f = 50.0 + rng.choice([0.001, 0.05, 0.3]) * np.cumsum(rng.normal(size=n)) / n**0.5
        if trial % 5 == 0:
            f = np.round(f, 1)  # samples on the band's limits
        if trial % 7 == 0:
            f = np.full(n, 50.0)
        if trial % 11 == 0:
            f = 50.0 - 0.01 * t
        p = 40.0 + np.cumsum(rng.normal(size=n)) / 10.0
        b = (np.zeros(n) if trial % 4 == 0 else -np.zeros(n) if trial % 13 == 0 else
             np.abs(np.cumsum(rng.normal(size=n)) / 10.0))
        kw = {} if trial % 2 else {"band_Hz": (49.95, 50.02), "f0_Hz": 49.99,
                                   "rocof_window_s": 0.2, "ramp_windows_s": (0.5, 5.0, 1e4)}
        fast = m._summary_compiled(t, f, p, b, *(dict(f0_Hz=50.0, band_Hz=(49.9, 50.1),
                                                      rocof_window_s=0.5,
                                                      ramp_windows_s=(1.0, 60.0)) | kw)
                                   .values())
        assert fast is not None
        n_fast += 1
        _same(fast, _numpy_summary(t, f, p, b, **kw))
        _same(m.summary(t, f, p, b, **kw), fast)
    assert n_fast == 120


def test_compiled_pass_pieces_are_numpys() -> None:
    """numpy's pairwise summation (every size up to 600, then large ones), np.std and
    np.interp reproduced to the bit; the RoCoF candidates hold numpy's largest slope."""
    from wtcontrol.analysis import _metrics_kernel as mk
    from wtcontrol.runtime.jit import JIT

    if not JIT:
        pytest.skip("the compiled pass needs numba (WTCONTROL_NO_JIT is set)")
    rng = np.random.default_rng(2)
    for n in [*range(1, 601), *rng.integers(601, 100_000, 40)]:
        a = rng.normal(size=int(n)) * 10.0 ** rng.uniform(-3, 3) + rng.uniform(-60, 60)
        assert mk._np_sum(a) == np.sum(a), n
        assert mk._np_std(a, np.empty(a.size)) == np.std(a), n
    t = np.cumsum(rng.uniform(0.01, 0.2, 3000))
    f = 50.0 + np.cumsum(rng.normal(size=t.size)) * 0.01
    x = np.linspace(t[0] - 1.0, t[-1] + 1.0, 7001)
    x[100] = t[50]  # a point on a sample time
    x.sort()
    assert np.array_equal(mk._np_interp(x, t, f, np.empty(x.size)), np.interp(x, t, f))
    h, kern = m._rocof_weights(0.5)
    y = np.interp(t[0] + h * np.arange(4001), t, f)
    slopes = np.abs(np.correlate(y, kern, mode="valid"))
    cand = mk._slope_candidates(y, kern, float(np.max(np.abs(f))))
    assert 1 <= cand.size <= 3
    assert float(np.max(slopes[cand])) == float(np.max(slopes))


def test_summary_of_other_arrays_takes_the_numpy_path() -> None:
    """Lists, float32 and strided arrays are not the compiled pass's (contiguous float64
    traces): the numpy path, with the same values as the traces' pass."""
    t = np.linspace(0.0, 100.0, 1001)
    f = 50.0 + 0.05 * np.sin(t / 3.0)
    p = 20.0 + np.cos(t / 7.0)
    beta = np.abs(np.sin(t / 11.0))
    ref = m.summary(t, f, p, beta)
    assert m._summary_compiled(list(t), f, p, beta, 50.0, (49.9, 50.1), 0.5, (1.0,)) is None
    two = np.stack([f, f], axis=1)[:, 0]  # a strided view
    assert m._summary_compiled(t, two, p, beta, 50.0, (49.9, 50.1), 0.5, (1.0,)) is None
    _same(m.summary(list(t), list(f), list(p), list(beta)), ref)
    _same(m.summary(t, two, p, beta), ref)
    # bad input: the numpy path's errors, named as before
    bad = f.copy()
    bad[10] = np.inf
    with pytest.raises(ValueError, match="f_Hz is not finite at index 10"):
        m.summary(t, bad, p, beta)
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        m.summary(np.r_[t[:5], t[4:-1]], f, p, beta)
    with pytest.raises(ValueError, match="band needs lo < hi"):
        m.summary(t, f, p, beta, band_Hz=(50.1, 49.9))
    with pytest.raises(ValueError, match="window must be positive"):
        m.summary(t, f, p, beta, ramp_windows_s=(-1.0,))


def test_compiled_pass_waits_for_a_long_sweep(monkeypatch) -> None:
    """Without the pass in the cache, a process makes COMPILE_AFTER summaries by numpy
    before it compiles the pass (a short run never pays the compilation); with it in the
    cache, at once."""
    from wtcontrol.analysis import _metrics_kernel as mk
    from wtcontrol.runtime.jit import JIT

    if not JIT:
        pytest.skip("the compiled pass needs numba (WTCONTROL_NO_JIT is set)")
    t = np.linspace(0.0, 60.0, 601)
    f, p, b = 50.0 + 0.01 * np.sin(t), 30.0 + np.cos(t), np.abs(np.sin(t))
    monkeypatch.setattr(mk, "COMPILE_AFTER", 3)
    monkeypatch.setattr(mk, "_STATE", {"ready": None, "in_cache": False, "calls": 0})
    args = (50.0, (49.9, 50.1), 0.5, (1.0, 60.0))
    got = [m._summary_compiled(t, f, p, b, *args) for _ in range(4)]
    assert got[:3] == [None] * 3 and got[3] is not None
    _same(got[3], m.summary(t, f, p, b))
    monkeypatch.setattr(mk, "_STATE", {"ready": None, "in_cache": True, "calls": 0})
    assert m._summary_compiled(t, f, p, b, *args) is not None
