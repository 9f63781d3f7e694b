"""Tests for wtcontrol.models.wind: CSV checking, demo series, Kaimal synthesis, filters, references."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import integrate, signal

import wtcontrol
from wtcontrol.models import wind
from wtcontrol.models.wind import WindBandError, WindDataError, WindSeries, filters, reference


def _write(tmp_path: Path, text: str, name: str = "w.csv") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


# ------------------------------------------------------------------------------- CSV reading


def test_read_csv_with_header_and_comments(tmp_path: Path) -> None:
    p = _write(tmp_path, "# measured\ntime_s,wind_ms\n0,8.0\n\n1,8.5\n# note\n2,9.0\n")
    s = wind.read_wind_csv(p)
    assert_allclose(s.t, [0.0, 1.0, 2.0])
    assert_allclose(s.v, [8.0, 8.5, 9.0])
    assert s.name == "w"
    assert s.source == str(p)
    assert s.dt == pytest.approx(1.0)


def test_read_csv_without_header_any_header_text(tmp_path: Path) -> None:
    s1 = wind.read_wind_csv(_write(tmp_path, "0,5\n0.5,6\n1.0,7\n", "a.csv"), name="x")
    s2 = wind.read_wind_csv(_write(tmp_path, "Time [s], Speed [m/s]\n0,5\n0.5,6\n1.0,7\n", "b.csv"))
    assert_allclose(s1.v, s2.v)
    assert s1.name == "x"


def test_read_csv_more_columns_by_name(tmp_path: Path) -> None:
    p = _write(tmp_path, "dir_deg,wind_ms,time_s\n270,8.0,0\n271,8.2,1\n272,8.4,2\n")
    s = wind.read_wind_csv(p)
    assert_allclose(s.t, [0, 1, 2])
    assert_allclose(s.v, [8.0, 8.2, 8.4])


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("", ["no data rows"]),
        ("# only a comment\ntime_s,wind_ms\n", ["no data rows"]),
        ("time_s,wind_ms\n0,8\n", ["at least 2 samples", "1"]),
        ("time_s,wind_ms\n0,8\n1,nan\n2,8\n", ["line 3", "not finite", "nan"]),
        ("time_s,wind_ms\n0,8\ninf,8\n", ["line 3", "time is not finite", "inf"]),
        ("time_s,wind_ms\n0,8\n2,8\n1,8\n3,8\n", ["line 4", "not strictly increasing", "1.0"]),
        ("time_s,wind_ms\n0,8\n1,8\n1,8\n", ["line 4", "not strictly increasing"]),
        ("0,8\n1,8\n2,8\n3,8\n50,8\n51,8\n", ["line 5", "gap", "47"]),
        ("0,8\n1,8\n2,-0.5\n", ["line 3", "outside 0-60", "-0.5"]),
        ("0,8\n1,75\n2,8\n", ["line 2", "outside 0-60", "75"]),
        ("time_s,wind_ms\n0,8\n1\n", ["line 3", "two numeric columns", "'1'"]),
        ("time_s,wind_ms\n0,8\n1,8,9\n", ["line 3", "two numeric columns"]),
        ("time_s,wind_ms\n0,8\n1,fast\n", ["line 3", "two numeric columns", "1,fast"]),
        ("0,8,1\n1,8,1\n", ["line 1", "two numeric columns"]),
        ("a,b,c\n0,8,1\n1,8,1\n", ["line 1", "'time_s' and 'wind_ms'"]),
    ],
)
def test_read_csv_rejects(tmp_path: Path, text: str, fragments: list[str]) -> None:
    p = _write(tmp_path, text)
    with pytest.raises(WindDataError) as exc:
        wind.read_wind_csv(p)
    msg = str(exc.value)
    assert str(p) in msg
    for frag in fragments:
        assert frag in msg, (frag, msg)


def test_read_csv_missing_file(tmp_path: Path) -> None:
    p = tmp_path / "nope.csv"
    with pytest.raises(WindDataError, match="not found") as exc:
        wind.read_wind_csv(p)
    assert str(p) in str(exc.value)


def test_wind_data_error_is_value_error() -> None:
    assert issubclass(WindDataError, ValueError)
    assert issubclass(WindBandError, WindDataError)


# ------------------------------------------------------------------------------- check_wind


@pytest.mark.parametrize(
    ("t", "v", "fragments"),
    [
        ([0.0], [8.0], ["at least 2"]),
        ([0.0, 1.0, 2.0], [8.0, 8.0], ["3 samples", "2"]),
        ([0.0, 1.0, 2.0], [8.0, np.nan, 8.0], ["sample 1", "nan"]),
        ([0.0, 1.0, 1.0], [8.0, 8.0, 8.0], ["sample 2", "strictly increasing"]),
        ([0.0, 1.0, 2.0, 3.0, 40.0], [8.0] * 5, ["sample 4", "gap"]),
        ([0.0, 1.0, 2.0], [8.0, 61.0, 8.0], ["sample 1", "61"]),
    ],
)
def test_check_wind_rejects(t: list[float], v: list[float], fragments: list[str]) -> None:
    with pytest.raises(WindDataError) as exc:
        wind.check_wind(np.array(t), np.array(v))
    msg = str(exc.value)
    assert "<array>" in msg
    for frag in fragments:
        assert frag in msg, (frag, msg)


def test_gap_threshold_is_ten_median_steps() -> None:
    t = np.array([0.0, 1.0, 2.0, 3.0, 13.0, 14.0])  # step 10 = 10 x median: allowed
    wind.check_wind(t, np.full(6, 8.0))
    t[4:] += 0.01
    with pytest.raises(WindDataError, match="gap"):
        wind.check_wind(t, np.full(6, 8.0))


# ------------------------------------------------------------------------------- WindSeries


def test_windseries_basics(tmp_path: Path) -> None:
    t = np.arange(11.0) + 5.0
    v = 8.0 + np.sin(t)
    s = WindSeries(t, v, "x", "test")
    assert len(s) == 11
    assert s.dt == pytest.approx(1.0)
    assert s.duration == pytest.approx(10.0)
    assert s.mean == pytest.approx(np.mean(v))
    assert s.std == pytest.approx(np.std(v))
    assert s.at(5.5) == pytest.approx(0.5 * (v[0] + v[1]))
    w = s.window(7.0, 9.0)
    assert_allclose(w.t, [7.0, 8.0, 9.0])
    z = s.shifted()
    assert z.t[0] == 0.0
    assert_allclose(z.v, v)
    k = s.scaled(mean=4.0)
    assert k.mean == pytest.approx(4.0)
    assert k.std / k.mean == pytest.approx(s.std / s.mean)
    with pytest.raises(ValueError):
        s.v[0] = 1.0  # read-only
    with pytest.raises(AttributeError):
        s.name = "y"  # type: ignore[misc]
    assert WindSeries(np.array([0.0, 1.0, 3.0]), np.full(3, 8.0), "n", "x").dt is None


def test_windseries_validates() -> None:
    with pytest.raises(WindDataError, match="sample 1"):
        WindSeries(np.array([0.0, 1.0]), np.array([8.0, -1.0]), "bad", "test")


def test_to_csv_roundtrip_and_atomic(tmp_path: Path) -> None:
    s = WindSeries(np.arange(5.0), np.array([8.1234567, 8.2, 8.3, 8.4, 8.5]), "rt", "unit test")
    p = s.to_csv(tmp_path / "rt.csv", comment="two\nlines")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["rt.csv"]  # no temp file left
    text = p.read_text()
    assert text.startswith("# rt: unit test\n# two\n# lines\ntime_s,wind_ms\n")
    r = wind.read_wind_csv(p)
    assert_allclose(r.v, s.v, atol=5e-7)  # 6 decimals
    assert_allclose(r.t, s.t)


def test_constant_series() -> None:
    s = wind.constant_series(9.6, 300.0)
    assert len(s) == 301
    assert np.all(s.v == 9.6)
    assert s.mean == pytest.approx(9.6)


# ------------------------------------------------------------------------------- demo series


def test_demo_series_shape() -> None:
    s = wind.demo_series()
    assert s.dt == pytest.approx(1.0)
    assert s.duration == pytest.approx(1200.0)
    assert np.all(s.window(0.0, 60.0).v >= 12.0)  # starts above rated wind
    assert s.v[-1] < 2.0  # ends below cut-in
    below = s.t[s.v < 2.0]
    assert below[0] < 1200.0
    # through ~9 m/s near 220 s (rated speed at P ~ 0.5 pu) and 11 -> 12 m/s near 370 s
    assert s.at(220.0) == pytest.approx(9.0, abs=0.1)
    assert s.at(360.0) == pytest.approx(11.0)
    assert s.at(380.0) == pytest.approx(12.0)
    # smooth: no step larger than the steepest ramp (1 m/s over 10 s, half-cosine: pi/20 m/s/s)
    assert np.max(np.abs(np.diff(s.v))) <= math.pi / 20.0 + 1e-12
    assert np.all(np.diff(s.window(470.0, 1200.0).v) <= 1e-12)  # monotone descent


# ------------------------------------------------------------------------------- IEC / Kaimal


def test_iec_formulas() -> None:
    assert wind.ntm_sigma(8.5, 0.16) == pytest.approx(0.16 * (0.75 * 8.5 + 5.6))
    assert wind.ntm_sigma(15.0, 0.16) == pytest.approx(2.696)  # IEC class A at 15 m/s
    # 2 * 0.16 * (0.072 * (5 + 3) * (5.125 - 4) + 10)
    assert wind.etm_sigma(10.25, 0.16, 10.0) == pytest.approx(3.40736)
    assert wind.kaimal_length_scale(80.0) == pytest.approx(340.2)
    assert wind.kaimal_length_scale(50.0) == pytest.approx(8.1 * 35.0)


def test_kaimal_psd_integrates_to_variance() -> None:
    val, _ = integrate.quad(lambda f: wind.kaimal_psd(f, 1.7, 9.0, 340.2), 0.0, np.inf, limit=500)
    assert val == pytest.approx(1.7**2, rel=1e-6)


def test_kaimal_series_variance_exact_and_seeded() -> None:
    t, u = wind.kaimal_series(8.5, 1.9, 600.0, 1.0, seed=3)
    assert t[0] == 0.0 and t[-1] == pytest.approx(600.0) and t.size == 601
    # deterministic amplitudes: the full-record variance is sigma^2 by construction
    assert np.std(u) == pytest.approx(1.9, rel=1e-10)
    assert abs(np.mean(u)) < 1e-12
    _, u2 = wind.kaimal_series(8.5, 1.9, 600.0, 1.0, seed=3)
    _, u3 = wind.kaimal_series(8.5, 1.9, 600.0, 1.0, seed=4)
    assert_allclose(u, u2, rtol=0, atol=0)
    assert not np.allclose(u, u3)


def test_kaimal_series_inertial_range_slope() -> None:
    # 2 h at 0.1 s; Welch with 600-s segments (23 segments at 50 % overlap) in 0.2-2 Hz, where
    # 6 f L/V >= 41 and the Kaimal local slope is -5/3 * x/(1+x): between -1.63 and -1.67.
    v, sigma, dt = 10.0, 2.0, 0.1
    _, u = wind.kaimal_series(v, sigma, 7200.0, dt, seed=11)
    f, pxx = signal.welch(u, fs=1.0 / dt, nperseg=6000)
    band = (f >= 0.2) & (f <= 2.0)
    slope = np.polyfit(np.log(f[band]), np.log(pxx[band]), 1)[0]
    # ~1800 bins, each a 23-segment average (~20 % scatter): slope error ~0.01; 0.05 is ample
    assert slope == pytest.approx(-5.0 / 3.0, abs=0.05)
    # level: the band-averaged ratio to the Kaimal formula is 1 within the same scatter
    ratio = pxx[band] / wind.kaimal_psd(f[band], sigma, v, wind.kaimal_length_scale(80.0))
    assert np.mean(ratio) == pytest.approx(1.0, rel=0.05)


# ------------------------------------------------------------------------------- turbulence


def test_turbulence_is_declared_by_class_and_percentile() -> None:
    # IEC 61400-1 ed. 3: sigma_1 = I_ref (0.75 V + b), b = 5.6 (90 %) or 3.8 (expected)
    assert wind.ntm_sigma(8.5, 0.14, "expected") == pytest.approx(0.14 * 10.175)
    assert wind.ntm_sigma(8.5, 0.16, "90%") == pytest.approx(0.16 * 11.975)
    normal = wind.NORMAL_TURBULENCE
    assert (normal.model, normal.turb_class, normal.percentile) == ("NTM", "B", "expected")
    assert normal.sigma(8.5) == pytest.approx(1.4245)  # TI 16.8 % at 8.5 m/s
    assert "16.8 %" in normal.describe(8.5) and "expected" in normal.describe(8.5)
    assert wind.Turbulence("NTM", "A", "90%").sigma(8.5) == pytest.approx(1.916)
    assert wind.Turbulence("TI", ti=0.1).sigma(8.5) == pytest.approx(0.85)
    assert wind.EXTREME_TURBULENCE.sigma(10.25) == pytest.approx(3.40736)
    for bad in (dict(model="XYZ"), dict(turb_class="D"), dict(percentile="50%"),
                dict(model="TI"), dict(ti=0.1)):
        with pytest.raises(ValueError):
            wind.Turbulence(**bad)  # type: ignore[arg-type]


def test_synthesise_takes_the_turbulence_it_is_given() -> None:
    # the cheap path scales its point series exactly: sigma before the filters is the model's
    a = wind.synthesise("normal", 3, method="filter", model="iec", farm=False, band=None)
    b = wind.synthesise("normal", 3, method="filter", model="iec", farm=False, band=None,
                        turb_class="A", percentile="90%")
    assert b.std / a.std == pytest.approx(1.916 / 1.4245, rel=1e-6)
    c = wind.synthesise("normal", 3, method="filter", model="iec", farm=False, band=None, ti=0.1)
    assert c.std / a.std == pytest.approx(0.85 / 1.4245, rel=1e-6)
    assert "class A" in b.source and "90 % quantile" in b.source
    with pytest.raises(ValueError, match="ti gives"):
        wind.synthesise("normal", 3, ti=0.1, turb_class="A")


# ------------------------------------------------------------------------------- geometry


def test_one_source_for_the_rotor_radius() -> None:
    from wtcontrol.core.params import TurbineParams

    assert wind.rotor_radius() == TurbineParams().radius == pytest.approx(46.63, abs=0.01)
    assert not hasattr(wind, "RADIUS_M")
    xy = wind.farm_layout()
    assert xy.shape == (20, 2)
    assert_allclose(np.diff(xy[:, 0]), 5.0 * 2.0 * wind.rotor_radius())  # 5 D across the wind
    d = wind.disc_points()
    r = np.hypot(d[:, 0], d[:, 1])
    assert d.shape == (12, 2) and r.max() < wind.rotor_radius()
    # equal areas: the mean of r^2 over the points is R^2 / 2, as over the disc
    assert np.mean(r**2) == pytest.approx(wind.rotor_radius() ** 2 / 2.0, rel=1e-12)


def test_iec_coherence_formula() -> None:
    # IEC 61400-1 ed. 3 eq. B.4 by hand: d = 50 m, f = 0.02 Hz, V = 8.5 m/s, L_c = 340.2 m
    x = math.sqrt((0.02 * 50 / 8.5) ** 2 + (0.12 * 50 / 340.2) ** 2)
    assert wind.iec_coherence(0.02, 50.0, 8.5, 340.2) == pytest.approx(math.exp(-12 * x))
    assert wind.iec_coherence(0.3, 0.0, 8.5, 340.2) == 1.0
    # rotor admittance: below 1 at f = 0 (the L_c term), 1/sqrt(12) at high frequency
    a = wind.rotor_admittance([0.0, 50.0], 8.5)
    assert 0.85 < a[0] < 1.0 and a[1] == pytest.approx(1 / math.sqrt(12), rel=1e-6)
    fa = wind.farm_admittance([50.0], 8.5)
    assert fa[0] == pytest.approx(1 / math.sqrt(240), rel=1e-6)


# ------------------------------------------------------------------------------- coherent field


def _band_kaimal(f: np.ndarray, sigma: float, v: float, n: int, dt: float) -> np.ndarray:
    """Kaimal spectrum scaled as the synthesis scales it: the Fourier lines k/(n dt),
    k = 1 .. n//2, carry sigma^2 (each point's sample std is sigma)."""
    lu = wind.kaimal_length_scale(80.0)
    df = 1.0 / (n * dt)
    lines = df * np.arange(1, n // 2 + 1)
    frac = float(np.sum(wind.kaimal_psd(lines, 1.0, v, lu)) * df)
    return wind.kaimal_psd(f, sigma, v, lu) / frac


def test_coherent_field_spectrum_and_coherence_against_iec() -> None:
    # three points 15 m and 60 m apart, 4 seeds x 1 h at 1 s; Welch 256-s segments
    v, sig = 8.5, 1.4
    pts = np.array([[0.0, 80.0], [15.0, 80.0], [60.0, 80.0]])
    lc = wind.kaimal_length_scale(80.0)
    psd, coh = [], {1: [], 2: []}
    for seed in range(4):
        t, u = wind.point_field(pts, v, sig, 3600.0, 1.0, seed)
        assert t.size == 3601 and u.shape == (3601, 3)
        assert_allclose(u.mean(axis=0), v, atol=1e-9)
        # the first point's std is sigma exactly; the others' in expectation (1 h: ~3 %)
        assert u[:, 0].std() == pytest.approx(sig, rel=1e-3)
        assert_allclose(u.std(axis=0), sig, rtol=0.1)
        p = [signal.welch(u[:, j], fs=1.0, nperseg=256)[1] for j in range(3)]
        psd += p
        for j in (1, 2):
            f, pxy = signal.csd(u[:, 0], u[:, j], fs=1.0, nperseg=256)
            coh[j].append(pxy.real / np.sqrt(p[0] * p[j]))
    pm = np.mean(psd, axis=0)
    ref = _band_kaimal(f, sig, v, 3601, 1.0)
    # 12 series x 27 segments: ~4 % scatter per bin, ~1-2 % per band of >= 6 bins
    for a, b in [(4, 10), (10, 30), (30, 80), (80, 128)]:
        assert pm[a:b].mean() / ref[a:b].mean() == pytest.approx(1.0, abs=0.08), (f[a], f[b])
    # co-coherence (pyconturb's IEC coherence is real) against eq. B.4, band means;
    # 4 x 27 segments: scatter of a band mean ~0.02-0.03 -> 0.06
    for j, d in ((1, 15.0), (2, 60.0)):
        cm = np.mean(coh[j], axis=0)
        for a, b in [(1, 4), (4, 10), (10, 30), (30, 128)]:
            th = wind.iec_coherence(f[a:b], d, v, lc).mean()
            assert cm[a:b].mean() == pytest.approx(th, abs=0.06), (d, f[a])


@pytest.fixture(scope="module")
def fields():
    v = 8.5
    sig = wind.NORMAL_TURBULENCE.sigma(v)
    return v, sig, [wind.coherent_field(v, sig, 600.0, 1.0, s) for s in range(6)]


def test_coherent_field_is_cached_outside_the_package(fields) -> None:
    from wtcontrol.runtime.cache import shared_dir

    v, sig, flds = fields
    files = list(shared_dir("wind").glob("field-*.npy"))
    assert len(files) >= 6
    pkg = Path(wtcontrol.__file__).resolve().parent
    assert all(pkg not in f.resolve().parents for f in files)
    again = wind.coherent_field(v, sig, 600.0, 1.0, 0)
    assert_allclose(again.rotor, flds[0].rotor, rtol=0, atol=0)
    assert flds[0].rotor.shape == (601, 20)
    assert_allclose(flds[0].farm, flds[0].rotor.mean(axis=1))
    assert not np.allclose(flds[0].rotor, flds[1].rotor)
    s = wind.synthesise("normal", 0, model="iec")
    assert_allclose(s.v, flds[0].farm, atol=1e-12)
    assert_allclose(wind.synthesise("normal", 0, farm=False, band=None, model="iec").v,
                    flds[0].rotor[:, 0])


def test_damaged_cached_field_is_made_again(fields, tmp_path, monkeypatch) -> None:
    """A cached field that cannot be read (a truncated file, or an array of another shape)
    is removed and made again, to the same numbers (in a cache of the test's own)."""
    import wtcontrol.runtime.cache

    monkeypatch.setattr(wtcontrol.runtime.cache, "shared_dir", lambda name: tmp_path)
    v, sig, flds = fields
    first = wind.coherent_field(v, sig, 600.0, 1.0, 0)
    (path,) = tmp_path.glob("field-*.npy")
    assert_allclose(first.rotor, flds[0].rotor, rtol=0, atol=0)
    for damage in (b"\x93NUMPY garbage", None):
        if damage is None:
            np.save(path, np.zeros(7))  # readable, but 1-D
        else:
            path.write_bytes(damage)
        again = wind.coherent_field(v, sig, 600.0, 1.0, 0)
        assert_allclose(again.rotor, flds[0].rotor, rtol=0, atol=0)
        assert np.load(path).shape == (21, 601)


def test_a_turbulence_level_is_a_rescaling_of_the_unit_field(fields) -> None:
    """coherent_field caches one unit-sigma fluctuation per seed and rescales it: the result
    equals pyconturb's field made at that sigma directly (to the 1e-9 m/s rounding of the
    cached series), at the nominal level and at another one."""
    v, sig, flds = fields
    pts = wind.field_points(wind.N_TURBINES, None, None, wind.DISC_POINTS, wind.HUB_HEIGHT)
    for s, fld in ((sig, flds[0]), (0.7 * sig, wind.coherent_field(v, 0.7 * sig, 600.0, 1.0, 0))):
        _, direct = wind.point_field(pts, v, s, 600.0, 1.0, 0)
        rotor = direct.reshape(direct.shape[0], wind.N_TURBINES, wind.DISC_POINTS).mean(axis=2)
        assert_allclose(fld.rotor, rotor, rtol=0, atol=2e-9)
    assert_allclose(flds[0].rotor.std(axis=0).mean() * 0.7,
                    wind.coherent_field(v, 0.7 * sig, 600.0, 1.0, 0).rotor.std(axis=0).mean(),
                    rtol=1e-9)


def test_fast_filters_fit_the_coherent_admittances() -> None:
    f = filters._fit_grid()
    _, hr = signal.freqs(*wind.rotor_filter_tf(8.5), 2 * np.pi * f)
    assert_allclose(np.abs(hr), wind.rotor_admittance(f, 8.5), rtol=0.08)  # fit: max 7.8 %
    _, hf = signal.freqs(*wind.farm_filter_tf(8.5), 2 * np.pi * f)
    ratio = wind.farm_admittance(f, 8.5) / wind.rotor_admittance(f, 8.5)
    assert_allclose(np.abs(hf), ratio, rtol=0.01)  # fit: max 0.7 %
    assert wind.farm_filter_tf(8.5, n_turbines=1)[0].tolist() == [1.0]


def test_fast_filters_against_the_coherent_field(fields) -> None:
    # spectra of the coherent field's rotor and farm winds (6 seeds) against the fitted
    # filters on the band-scaled Kaimal spectrum; Welch 128-s segments
    v, sig, flds = fields
    rot = [signal.welch(fl.rotor[:, i], fs=1.0, nperseg=128)[1] for fl in flds for i in range(20)]
    farm = [signal.welch(fl.farm, fs=1.0, nperseg=128)[1] for fl in flds]
    f = signal.welch(flds[0].farm, fs=1.0, nperseg=128)[0]
    s = _band_kaimal(f, sig, v, 601, 1.0)
    _, hr = signal.freqs(*wind.rotor_filter_tf(v), 2 * np.pi * f)
    _, hf = signal.freqs(*wind.farm_filter_tf(v), 2 * np.pi * f)
    pr, pf = np.mean(rot, axis=0), np.mean(farm, axis=0)
    # rotor: 120 series x 8 segments -> ~3 % per band; farm: 6 x 8 -> ~15 % per bin, ~8 % per
    # band of >= 5 bins (lowest band: 2 bins, ~25 %).  Welch leakage from the steep low end
    # adds ~10 % in the lowest bands.
    for (a, b), tol_r, tol_f in [((1, 3), 0.2, 0.45), ((3, 8), 0.15, 0.3), ((8, 20), 0.15, 0.25),
                                 ((20, 64), 0.15, 0.25)]:
        assert pr[a:b].mean() / (np.abs(hr[a:b]) ** 2 * s[a:b]).mean() == pytest.approx(
            1.0, abs=tol_r), ("rotor", f[a])
        assert pf[a:b].mean() / (np.abs(hr[a:b] * hf[a:b]) ** 2 * s[a:b]).mean() == pytest.approx(
            1.0, abs=tol_f), ("farm", f[a])
    # and the cheap path's std against the coherent field's (20 seeds of the cheap path)
    cheap = [wind.synthesise("normal", k, method="filter", model="iec", band=None).std for k in range(20)]
    coher = [fl.farm.std() for fl in flds]
    assert np.mean(cheap) == pytest.approx(np.mean(coher), rel=0.2)


def test_rotor_and_farm_average_keep_the_mean() -> None:
    const = wind.constant_series(8.5, 200.0)
    assert_allclose(wind.rotor_average(const).v, 8.5, rtol=1e-12)
    t, u = wind.kaimal_series(8.5, 1.4, 3600.0, 1.0, seed=5)
    point = WindSeries(t, 8.5 + u, "p", "test")
    rot = wind.rotor_average(point)
    farm = wind.farm_average(rot)
    assert rot.mean == pytest.approx(point.mean, abs=0.05)
    assert farm.mean == pytest.approx(point.mean, abs=0.05)
    # the rotor keeps ~50 % of the point variance, the farm ~7 % of the rotor's (admittances)
    assert 0.6 < rot.std / point.std < 0.8
    assert 0.2 < farm.std / rot.std < 0.35
    nonuniform = WindSeries(np.array([0.0, 1.0, 3.0]), np.full(3, 8.0), "n", "x")
    with pytest.raises(WindDataError, match="uniformly"):
        wind.farm_average(nonuniform)


# ------------------------------------------------------------------------------- represents


def test_read_wind_csv_represents(tmp_path: Path) -> None:
    # a point series with a 3-s, 3 m/s dip of one anemometer
    t = np.arange(601.0)
    v = np.full(601, 8.0)
    v[300:303] = 5.0
    p = WindSeries(t, v, "mast", "test").to_csv(tmp_path / "mast.csv")
    raw = wind.read_wind_csv(p)  # default: the file is the farm average, read as is
    assert_allclose(raw.v, v)
    farm = wind.read_wind_csv(p, represents="point")
    rotor = wind.read_wind_csv(p, represents="point", target="rotor")
    # one anemometer's dip is not the farm's: a rotor sees a fraction, the farm less
    dip = 8.0 - v.mean() + 3.0
    assert 0.0 < v.mean() - rotor.v.min() < 0.6 * dip
    assert v.mean() - farm.v.min() < 0.5 * (v.mean() - rotor.v.min())
    assert farm.mean == pytest.approx(v.mean(), abs=0.01)
    assert "read as 'point' for the farm" in farm.source
    from_rotor = wind.read_wind_csv(p, represents="rotor")
    assert_allclose(from_rotor.v, wind.farm_average(raw).v)
    assert_allclose(wind.read_wind_csv(p, represents="rotor", target="rotor").v, v)
    with pytest.raises(WindDataError, match="cannot drive one turbine"):
        wind.read_wind_csv(p, represents="farm", target="rotor")
    with pytest.raises(WindDataError, match="represents"):
        wind.read_wind_csv(p, represents="mast")


# ------------------------------------------------------------------------------- synthesise


def test_synthesise_output_grid_and_source() -> None:
    s = wind.synthesise("normal", 40, model="iec")
    assert s.t[0] == 0.0 and s.duration == pytest.approx(600.0) and s.dt == pytest.approx(1.0)
    assert "seed=40" in s.source and "kind='normal'" in s.source and "pyconturb" in s.source
    tb = wind.synthesise("normal", 40, farm=False, band=None, model="iec")
    assert tb.std > 2 * s.std  # 20 rotors average out
    fs = wind.synthesise("normal", 40, method="filter", model="iec")
    assert "fitted rotor and farm filters" in fs.source


def test_synthesise_band_is_enforced_not_clipped() -> None:
    with pytest.raises(WindBandError) as exc:
        wind.synthesise("normal", 1, i_ref=0.5, method="filter", model="iec", farm=False)
    msg = str(exc.value)
    assert "seed 1" in msg and "4-12 m/s" in msg
    s = wind.synthesise("normal", 1, i_ref=0.5, band=None, method="filter", model="iec", farm=False)
    assert s.v.max() > 12.0 or s.v.min() < 4.0


def test_synthesise_rejects_bad_arguments() -> None:
    with pytest.raises(ValueError, match="unknown wind kind"):
        wind.synthesise("gusty", 0)
    with pytest.raises(ValueError, match="unknown wind method"):
        wind.synthesise("normal", 0, method="magic")
    with pytest.raises(ValueError, match="extreme"):
        wind.synthesise("normal", 0, v_ave=10.0)
    with pytest.raises(TypeError):
        wind.synthesise("normal", 0, i_rf=0.1)  # type: ignore[call-arg]


def test_synthesised_std_over_seeds(fields) -> None:
    # coherent farm wind, normal kind: 600-s std 0.2-0.35 m/s (20 nearly independent rotors,
    # rotor std ~1.0 m/s); extreme (ETM, sigma 3.4 m/s) more than twice as much
    _, _, flds = fields
    stds = np.array([fl.farm.std() for fl in flds])
    assert 0.2 < stds.mean() < 0.35
    rot = np.array([fl.rotor.std(axis=0).mean() for fl in flds])
    assert 0.85 < rot.mean() < 1.1
    ext = np.array([wind.synthesise("extreme", s, model="iec").std for s in (100, 101)])
    assert ext.mean() > 2.0 * stds.mean()


# ------------------------------------------------------------------------------- references


@pytest.mark.parametrize("name", sorted(wind.REFERENCE))
def test_reference_regenerates_from_seed(name: str) -> None:
    shipped = wind.reference_series(name)
    fresh = wind.regenerate_reference(name)
    assert_allclose(shipped.t, fresh.t, atol=1e-9)
    assert_allclose(shipped.v, fresh.v, rtol=0, atol=1e-6)  # written with 6 decimals
    assert shipped.duration == pytest.approx(600.0)
    assert shipped.dt == pytest.approx(1.0)


def test_reference_statistics() -> None:
    normal = wind.reference_series("normal")
    turbine = wind.reference_series("normal_turbine")
    extreme = wind.reference_series("extreme")
    for s in (normal, turbine):  # below rated wind (no pitching under MPPT, Sec. 6.4.1)
        assert s.v.min() >= 4.0 and s.v.max() <= 12.0
    # coherent farm field: the farm average keeps a fraction of a rotor's std
    # (test_synthesised_std_over_seeds); the seed is the median-nadir one, so its std is
    # typical: inside the 5-95 % range of the 50 candidate seeds' std (farm 0.19-0.58 m/s,
    # turbine 0's rotor 0.71-1.43 m/s)
    assert 0.18 <= normal.std <= 0.58
    assert 0.7 <= turbine.std <= 1.43
    assert normal.mean == pytest.approx(8.5, abs=1e-6) and extreme.mean == pytest.approx(10.25)
    assert extreme.std > 1.5 * normal.std
    # the farm average of the extreme kind stays below rated (12 m/s); the turbines do not
    assert extreme.v.max() < 12.0


def test_reference_seeds_are_the_median_seeds() -> None:
    assert wind.median_seed({0: 49.5, 1: 49.7, 2: 49.61, 3: 49.9, 4: 49.58}) == 2
    # even count: the upper of the two middle seeds (both equally near the median)
    assert wind.median_seed({7: 1.0, 3: 4.0, 5: 2.0, 9: 3.0}) == 9
    assert wind.median_seed({1: 2.0, 0: 2.0, 2: 1.0}) == 0  # ties: smaller seed first
    with pytest.raises(ValueError):
        wind.median_seed({})
    assert wind.REFERENCE["normal"]["seed"] in wind.SEED_CANDIDATES["normal"]
    assert wind.REFERENCE["extreme"]["seed"] in wind.SEED_CANDIDATES["extreme"]
    assert wind.REFERENCE["normal_turbine"]["seed"] == wind.REFERENCE["normal"]["seed"]


def test_reference_series_duration_and_errors() -> None:
    s = wind.reference_series("normal", duration=300.0)
    assert len(s) == 301 and s.duration == pytest.approx(300.0)
    with pytest.raises(ValueError, match="600"):
        wind.reference_series("normal", duration=900.0)
    with pytest.raises(ValueError, match="unknown reference"):
        wind.reference_series("calm")


def test_regenerate_writes_readable_file(tmp_path: Path) -> None:
    p = reference._write_reference("extreme", tmp_path)
    text = p.read_text()
    assert f"seed={wind.REFERENCE_SEEDS['extreme']}" in text.splitlines()[0]
    assert_allclose(wind.read_wind_csv(p).v, wind.reference_series("extreme").v, atol=1e-12)
    assert reference._main([]) == 2
    assert reference._main(["regenerate", "calm"]) == 2


def test_wind_model_study_quick(tmp_path: Path, fields) -> None:
    from wtcontrol.studies import wind_model

    s = wind_model.main(quick=True, out=tmp_path)
    assert (tmp_path / "wind_model" / "spectra.png").stat().st_size > 10_000
    std = s["std_ms"]
    assert std["farm_coherent"] < std["rotor_coherent"] < std["point"]
    # the cheap path keeps the coherent field's std to within 25 % (3 seeds each)
    assert std["rotor_filter"] == pytest.approx(std["rotor_coherent"], rel=0.25)
    assert std["farm_filter"] == pytest.approx(std["farm_coherent"], rel=0.25)
    assert "16.8 %" in s["turbulence"]


def test_coherence_root_does_not_depend_on_the_eigenvector_basis(monkeypatch) -> None:
    # the coherence matrix has clusters of nearly equal eigenvalues, whose eigenvectors
    # LAPACK may return in any basis (it differs between BLAS builds and CPUs); the farm's
    # field from one seed must not: every eigenvector's sign flipped gives the same series
    from wtcontrol.models.wind import farm_scale

    def field():
        farm_scale._SQRT_CACHE.clear()
        return farm_scale.farm_field(8.5, 1.0, 600.0, 1.0, 37).rotor

    a = field()
    eigh = np.linalg.eigh

    def flipped(g):
        w, v = eigh(g)
        return w, v * np.where(np.arange(v.shape[-1]) % 2, -1.0, 1.0)

    monkeypatch.setattr(farm_scale.np.linalg, "eigh", flipped)
    b = field()
    farm_scale._SQRT_CACHE.clear()
    assert_allclose(a, b, rtol=0, atol=1e-9)
    lines = np.array([0.001, 0.05, 0.5])
    xy = farm_scale.layout_xy("compact", 20, None, None)
    root = farm_scale._coherence_sqrt(lines, xy, 8.5, 1.0, 1.0)
    farm_scale._SQRT_CACHE.clear()
    assert_allclose(root, np.swapaxes(root, 1, 2), atol=1e-12)  # the principal root
