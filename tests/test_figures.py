"""The study figures an engineer would publish: every axis a quantity and a
unit, legends off the data, distinct colours and line styles, named lines and colour bars."""

import re

import pytest

from wtcontrol.models.plants.motor import MotorParams
from wtcontrol.studies import ch7_black_start as c7
from wtcontrol.studies import stability as st

UNIT = re.compile(r"\[[^\]]+\]$")


def _check_axes(fig):
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        for lab in (ax.get_xlabel(), ax.get_ylabel()):
            if lab:
                assert UNIT.search(lab), f"axis label {lab!r} has no unit"
        assert ax.get_legend() is None, "legend drawn over the data"


def _rows():
    rows = []
    for reg in st.REGULATORS:
        for b0 in st.GRID_BETA0:
            for v in (8.0, 13.0):
                rows.append({"regulator": reg, "v": v, "beta0": b0,
                             "worst": {"zeta": 0.4 + 0.01 * v}, "dP_dbeta": -0.01 * v,
                             "loops": {"pitch": {"pm": 50.0 + v}}})
    return rows


def test_trend_figure_distinguishes_all_sixteen_series():
    fig = st.trend_figure(_rows())
    _check_axes(fig)
    lines = [ln for ln in fig.axes[0].get_lines() if len(ln.get_xdata()) > 1
             and ln.get_marker() not in (None, "None", "")]
    assert len(lines) == 16
    styles = {(ln.get_color(), ln.get_linestyle(), ln.get_marker()) for ln in lines}
    assert len(styles) == 16  # no two series look alike
    assert {ln.get_color() for ln in lines} == set(st.REG_COLOURS.values())
    legend = [t.get_text() for lg in fig.legends for t in lg.get_texts()]
    assert set(st.REGULATORS) <= set(legend) and "β0 = 3.3°" in legend


def test_tradeoff_figure_names_gains_and_lines():
    sweeps = [{"regulator": "f-reg", "key": "reg_k_fp", "value": 250.0 * m, "mult": m,
               "f_std_Hz": 0.2 - 0.01 * m, "zeta_min": 0.45 - 0.05 * m} for m in (0, 1, 2)]
    fig = st.tradeoff_figure({"sweeps": sweeps})
    _check_axes(fig)
    assert fig.axes[0].get_xlabel() == "K_fp, f-reg pitch-side droop [deg/pu]"
    legend = [t.get_text() for lg in fig.legends for t in lg.get_texts()]
    assert "damping target ζ = 0.3" in legend and "chosen gain (the default)" in legend


def test_gain_labels_carry_the_paramset_unit():
    assert st.gain_label("reg_k_fs") == "K_fs, f-reg speed-side droop [pu/pu]"
    assert st.gain_label("pitch_kp").endswith("[deg/pu]")
    for key in st.GAIN_NAMES:
        assert UNIT.search(st.gain_label(key)), key


def test_torque_speed_operating_points_are_distinct_and_zoomed():
    mp = MotorParams()
    fig = c7.fig_torque_speed(mp, [("a", 0.606), ("b", 0.545), ("c", 0.654)])
    _check_axes(fig)
    zoom = fig.axes[1]
    pts = [ln for ln in zoom.get_lines() if len(ln.get_xdata()) == 1]
    assert len({ln.get_marker() for ln in pts}) == 3
    lo, hi = zoom.get_xlim()
    assert hi - lo < 0.02  # the points, a few per mille of speed apart, are told apart
    assert all(lo < ln.get_xdata()[0] < hi for ln in pts)


@pytest.fixture(scope="module")
def freg_point():
    from wtcontrol.analysis import linear as wl

    asms = {"f-reg": st.islands()["f-reg"]}
    asm = asms["f-reg"]
    opp = wl.operating_point(asm, st.operating_inputs(asm, 13.0), {"pitch_beta0": 3.3})
    return asms, {("f-reg", 13.0, 3.3): wl.analyse_point(opp, cross_check=False)}


def test_bode_figure_marks_the_margins(freg_point):
    _, keep = freg_point
    fig = st.bode_figure(keep, "f-reg", [(13.0, 3.3)], "f-reg")
    _check_axes(fig)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    pa = keep[("f-reg", 13.0, 3.3)]
    live = [m for name, m in pa.margins.items() if m is not None and pa.loops[name].active]
    pms = {f"PM {m.pm_signed:.0f}°" for m in live if m.pm == m.pm}
    gms = {f"GM {m.gm:.3g}" for m in live if m.gm != float("inf")}
    assert pms and gms  # this point has both (13 m/s, full load)
    assert pms <= set(texts) and gms <= set(texts)  # every margin is written on the plot
