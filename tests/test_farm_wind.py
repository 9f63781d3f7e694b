"""The farm-scale wind model (wtcontrol.models.wind.farm_scale): coherence, spectra, the field against
the model, the direct farm-average series against the field, the compact layout, bad
settings."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from wtcontrol.core.params import ParameterError
from wtcontrol.models import wind
from wtcontrol.models.wind import farm_scale as fw

V = 8.5
SIG = wind.NORMAL_TURBULENCE.sigma(V)
D = 2.0 * wind.rotor_radius()


def test_coherence_tends_to_one_and_decays_faster_across_the_wind():
    f = np.array([1e-6, 1e-3, 1e-2])
    along = fw.coherence(f, 7 * D, 0.0, V, SIG)
    across = fw.coherence(f, 0.0, 7 * D, V, SIG)
    assert abs(along[0]) > 0.995 and abs(across[0]) > 0.995  # f d / V ~ 1e-4
    assert np.all(np.diff(np.abs(along)) < 0) and np.all(np.diff(np.abs(across)) < 0)
    assert np.all(np.abs(across[1:]) < np.abs(along[1:]))
    # the modulus is exp(-A f d / V) with Schlez & Infield's factors
    a_long, a_lat = fw.decay_factors(V, SIG)
    assert_allclose(a_long, 15 * SIG / V)
    assert_allclose(a_lat, 17.5 * SIG)
    assert_allclose(np.abs(along), np.exp(-a_long * f * 7 * D / V))
    # the phase is the advection delay of the turbine behind: -2 pi f dx / V
    assert_allclose(np.angle(along[1]), np.angle(np.exp(-2j * np.pi * 1e-3 * 7 * D / V)))
    assert_allclose(np.angle(across), 0.0, atol=1e-12)


def test_iec_coherence_does_not_tend_to_one_over_the_farm():
    """The rotor-scale IEC model keeps 466 m apart at ~0.14 as f -> 0 (why the model)."""
    assert float(wind.iec_coherence(1e-6, 466.0, V, wind.kaimal_length_scale(80.0))) < 0.15
    assert float(np.abs(fw.coherence(1e-6, 0.0, 466.0, V, SIG))) > 0.99


def test_compact_layout_rows_of_five_seven_diameters():
    xy = fw.layout_xy("compact")
    assert xy.shape == (20, 2)
    assert sorted(set(np.round(xy[:, 0] / D, 9))) == [0.0, 7.0, 14.0, 21.0]  # 4 rows deep
    assert sorted(set(np.round(xy[:, 1] / D, 9))) == [0.0, 7.0, 14.0, 21.0, 28.0]  # 5 across
    row = fw.layout_xy("row")
    assert_allclose(row[:, 0], 0.0)
    assert_allclose(np.diff(row[:, 1]), 5 * D)
    assert_allclose(row[:, 1], wind.farm_layout()[:, 0])  # the IEC field's row


def _periodogram(u: np.ndarray, dt: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    u = u - u.mean(axis=0)
    n = u.shape[0]
    x = np.fft.rfft(u, axis=0)
    return np.fft.rfftfreq(n, dt), x


def test_field_low_frequency_coherence_matches_the_model():
    """The synthesised field's coherence between two turbines one behind the other (7 D)
    and side by side (7 D), estimated per Fourier line of the whole one-hour record over 100
    seeds (cross-spectrum averaged over the seeds, then its modulus) at 1/3600-1/150 Hz: on
    average over the lines where it exceeds 0.15 within 0.06 of the model's |gamma| (the
    estimator's noise at 100 seeds is ~0.05 a line; where the coherence is ~0 the estimate
    is its noise floor, ~0.09); its phase the
    advection delay 2 pi f dx / V.  Along the wind the hour's slow lines stay coherent (the
    model 0.95 at 1/3600 Hz), across it less (0.59)."""
    xy = fw.layout_xy("compact")
    i, j_along, j_across = 0, 5, 1  # turbine 5 is behind turbine 0, turbine 1 beside it
    assert_allclose(xy[j_along] - xy[i], [7 * D, 0.0])
    assert_allclose(xy[j_across] - xy[i], [0.0, 7 * D])
    n = int(fw.RECORD_S)
    acc = 0.0
    for s in range(100):
        fld = fw.farm_field(V, SIG, fw.RECORD_S - 1.0, 1.0, s)  # the record, no window
        assert fld.rotor.shape[0] == n
        f, x = _periodogram(fld.rotor[:, [i, j_along, j_across]])
        band = (f >= 1 / fw.RECORD_S - 1e-12) & (f <= 1 / 150 + 1e-12)
        xb = x[band]
        acc = acc + np.stack([xb[:, 0] * np.conj(xb[:, 1]), xb[:, 0] * np.conj(xb[:, 2]),
                              np.abs(xb[:, 0]) ** 2, np.abs(xb[:, 1]) ** 2,
                              np.abs(xb[:, 2]) ** 2])
    fb = f[band]
    est_a = np.abs(acc[0]) / np.sqrt(acc[2].real * acc[3].real)
    est_c = np.abs(acc[1]) / np.sqrt(acc[2].real * acc[4].real)
    model_a = np.abs(fw.coherence(fb, 7 * D, 0.0, V, SIG))
    model_c = np.abs(fw.coherence(fb, 0.0, 7 * D, V, SIG))
    for est, model in ((est_a, model_a), (est_c, model_c)):
        big = model > 0.15  # below, the estimate is its noise floor (~0.09 at 100 seeds)
        assert np.mean(np.abs(est[big] - model[big])) < 0.06
        assert np.all(est[~big] < 0.3)
    assert model_a[0] > 0.9 and est_a[0] > 0.9 and 0.5 < est_c[0] < 0.7
    # phase of x_i x_j^*: the turbine behind lags by dx / V
    assert_allclose(np.angle(acc[0][:3]), 2 * np.pi * fb[:3] * 7 * D / V, atol=0.1)


def test_farm_spectrum_slope_in_the_published_range():
    """Bossuyt, Meneveau & Meyers (JFM 823, 2017): a farm's power spectrum falls with a
    slope between -5/3 and -2 where the farm averages.  Ours over 1e-3-1e-2 Hz (between the
    advection frequencies of the farm's extent, V / 2.6 km, and of its spacing, V / 653 m):
    the compact farm-scale farm within [-2, -5/3]; one rotor, and IEC's farm, much flatter."""
    f = np.logspace(-4, np.log10(0.5), 400)
    band = (1e-3, 1e-2)
    farm = fw.spectral_slope(f, fw.farm_average_psd(f, V, SIG), band)
    rotor = fw.spectral_slope(f, fw.rotor_psd(f, V, SIG), band)
    iec = fw.spectral_slope(f, wind.farm_admittance(f, V) ** 2
                            * wind.kaimal_psd(f, SIG, V, wind.kaimal_length_scale(80.0)), band)
    assert -2.0 <= farm <= -5.0 / 3.0
    assert rotor > -1.4 and iec > -1.4


def test_direct_farm_average_agrees_in_distribution_with_the_field():
    """One series per seed (issue's aggregated-farm path) against the field's farm mean on
    the same layout: the mean 10-min variance over 600 seeds and the averaged periodogram in
    three bands agree within 15 % (each a mean over 600 seeds of values whose relative spread
    is ~0.9: a standard error of the difference ~5 %), and both match the model's 10-min variance."""
    n_s = 600
    var_f, var_d = [], []
    pf = pd = 0.0
    for s in range(n_s):
        vf = fw.farm_field(V, SIG, 600.0, 1.0, s).farm
        _, vd = fw.farm_average_direct(V, SIG, 600.0, 1.0, 10_000 + s)
        var_f.append(vf.var())
        var_d.append(vd.var())
        f, xf = _periodogram(vf)
        _, xd = _periodogram(vd)
        pf = pf + np.abs(xf) ** 2
        pd = pd + np.abs(xd) ** 2
    assert np.mean(var_d) == pytest.approx(np.mean(var_f), rel=0.15)
    n_out, n_rec, k, df = fw._record(600.0, 1.0)
    lines = k * df
    ks = fw._kaimal_scale(V, 80.0, lines, df)
    s = fw.farm_average_psd(lines, V, SIG, kaimal_scale=ks)
    theory = float(np.sum(s * (1.0 - np.sinc(lines * 600.0) ** 2)) * df)
    assert np.mean(var_f) == pytest.approx(theory, rel=0.15)
    for lo, hi in ((1 / 600, 1 / 60), (1 / 60, 1 / 10), (1 / 10, 0.5)):
        m = (f >= lo) & (f < hi)
        assert pd[m].sum() == pytest.approx(pf[m].sum(), rel=0.15)


def test_farm_average_keeps_more_of_a_rotor_on_the_compact_layout():
    """The 10-min std of the farm average over one rotor's (50 seeds): the compact
    farm-scale farm keeps ~0.35, the row ~0.28; the IEC row (from its admittances, the
    Kaimal spectrum over the 600-s record) 1/sqrt(20) = 0.22 (the issue's measurement on the
    reference field: 0.21)."""
    def ratio(layout):
        fa, ro = [], []
        for s in range(50):
            fld = fw.farm_field(V, SIG, 600.0, 1.0, s, layout=layout)
            fa.append(fld.farm.var())
            ro.append(fld.rotor.var(axis=0).mean())
        return np.sqrt(np.mean(fa) / np.mean(ro))

    compact, row = ratio("compact"), ratio("row")
    assert 0.30 < compact < 0.42 and 0.24 < row < 0.33 and row < compact
    f = np.arange(1, 301) / 601.0
    s = wind.kaimal_psd(f, SIG, V, wind.kaimal_length_scale(80.0))
    iec = np.sqrt(np.sum(wind.farm_admittance(f, V) ** 2 * s)
                  / np.sum(wind.rotor_admittance(f, V) ** 2 * s))
    assert iec == pytest.approx(1 / np.sqrt(20), abs=0.02)


def _fresh_field(v_mean, sigma, seed, **kw):
    """farm_field with the in-process per-geometry caches emptied first."""
    fw._LINES_CACHE.clear()
    fw._SQRT_CACHE.clear()
    return fw.farm_field(v_mean, sigma, 600.0, 1.0, seed, **kw).rotor


def test_kept_line_factors_give_the_fresh_field_and_follow_every_setting():
    # the seed-independent amplitudes and delays kept per geometry (_line_factors): a seed
    # made from them is the field made with empty caches, bit for bit
    kw = dict(spacing_m=373.0, decay_scale=0.86, lf_level=0.8)
    first = _fresh_field(V, SIG, 1000, **kw)
    kept = len(fw._LINES_CACHE)
    warm = fw.farm_field(V, SIG, 600.0, 1.0, 1001, **kw).rotor  # from the caches
    assert len(fw._LINES_CACHE) == kept == 1
    np.testing.assert_array_equal(warm, _fresh_field(V, SIG, 1001, **kw))
    amp, delay = next(iter(fw._LINES_CACHE.values()))
    assert not amp.flags.writeable and not delay.flags.writeable
    # a changed setting is a new entry: the same as made afresh, not the old geometry's
    for v, sig, change in ((V, 1.1 * SIG, {}), (9.0, SIG, {}), (V, SIG, {"lf_level": 0.5}),
                           (V, SIG, {"spacing_m": 420.0}), (V, SIG, {"radius_m": 45.0})):
        fw.farm_field(V, SIG, 600.0, 1.0, 1000, **kw)  # the old geometry kept
        got = fw.farm_field(v, sig, 600.0, 1.0, 1000, **{**kw, **change}).rotor
        np.testing.assert_array_equal(got, _fresh_field(v, sig, 1000, **{**kw, **change}))
        assert not np.allclose(got, first)
    assert len(fw._LINES_CACHE) <= 8


def test_field_statistics_and_window():
    fld = fw.farm_field(V, SIG, 600.0, 1.0, 7)
    assert fld.rotor.shape == (601, 20)
    assert_allclose(fld.t, np.arange(601.0))
    assert fld.farm.mean() == pytest.approx(V, abs=1e-8)
    again = fw.farm_field(V, SIG, 600.0, 1.0, 7)
    assert_allclose(again.rotor, fld.rotor)  # deterministic per seed
    other = fw.farm_field(V, SIG, 600.0, 1.0, 8)
    assert not np.allclose(other.rotor, fld.rotor)
    # synthesise / turbine_winds dispatch to it
    ser = wind.synthesise("normal", 7, model="farm-scale", band=None)
    assert_allclose(ser.v, fld.farm, atol=1e-8)
    tw = wind.turbine_winds("normal", 7, model="farm-scale")
    assert_allclose(tw.rotor, fld.rotor)
    one = wind.synthesise("normal", 7, model="farm-scale", farm=False, turbine=3, band=None)
    assert_allclose(one.v, fld.rotor[:, 3] - fld.rotor[:, 3].mean() + V, atol=1e-8)
    assert one.mean == pytest.approx(V, abs=1e-8)  # one rotor: the kind's mean
    assert "model='farm-scale'" in ser.source


@pytest.mark.parametrize("kw, text", [
    (dict(model="sorensen"), "unknown wind model 'sorensen'"),
    (dict(model="farm-scale", decay_scale=0.0), "decay_scale = 0.0"),
    (dict(model="farm-scale", decay_scale=-1.0), "must be > 0"),
    (dict(model="farm-scale", lf_level=-0.5), "lf_level = -0.5"),
    (dict(model="farm-scale", layout="square"), "unknown layout 'square'"),
    (dict(model="iec", layout="compact"), "layout 'row' only"),
    (dict(model="iec", decay_scale=1.0), "belongs to the farm-scale model"),
    (dict(model="farm-scale", method="filter"), "method 'filter'"),
    (dict(model="iec", method="direct"), "method 'direct'"),
])
def test_bad_settings_are_parameter_errors(kw, text):
    with pytest.raises(ParameterError, match=text.replace("(", r"\(").replace(")", r"\)")):
        wind.synthesise("normal", 1, band=None, **kw)


def test_bad_settings_in_a_scenario_and_a_sweep(tmp_path):
    from wtcontrol.runs.scenario import Scenario, scenario_from_mapping, wind_for
    from wtcontrol.runs.sweep import sweep_from_mapping

    sc = scenario_from_mapping({"wind": {"kind": "normal", "seed": 1, "model": "nope"}})
    with pytest.raises(ParameterError, match="unknown wind model 'nope'"):
        wind_for(sc)
    sc = Scenario(wind={"kind": "normal", "seed": 1, "model": "farm-scale",
                        "decay_scale": 0.0})
    with pytest.raises(ParameterError, match="decay_scale"):
        wind_for(sc)
    with pytest.raises(ParameterError, match="model = 'nope'"):
        sweep_from_mapping({"factors": {"model": ["nope"]}})
    with pytest.raises(ParameterError, match="decay_scale = 0"):
        sweep_from_mapping({"factors": {"decay_scale": [0]}})
    spec = sweep_from_mapping({"factors": {"model": ["iec", "farm-scale"], "seed": [1]}})
    assert {c.scenario.wind["model"] for c in spec.cases} == {"iec", "farm-scale"}
    spec = sweep_from_mapping({"factors": {"seed": [1]}})
    assert spec.cases[0].scenario.wind["model"] == fw.DEFAULT_MODEL  # resolved into the id
