"""Results as python-control results with unit-named columns (item 6):
:class:`wtcontrol.simulation.Result` is a ``control.TimeResponseData``."""

from __future__ import annotations

import pickle

import control as ct
import matplotlib
import numpy as np
import pytest

import wtcontrol as wt
from wtcontrol.core.errors import WtcontrolError
from wtcontrol.core.signals import SIGNALS
from wtcontrol.simulation import Result
from wtcontrol.simulation.run import column_name

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def res():
    return wt.simulate(wt.build_turbine(regulator="f-reg"),
                       {"v": {"steps": [(0.0, 8.0), (2.0, 9.0)]}, "f": 1.0}, 6.0)


def test_result_is_time_response_data(res) -> None:
    assert isinstance(res, ct.TimeResponseData)
    assert res.to_control() is res  # the old conversion is the identity
    np.testing.assert_array_equal(res.time, res.t)
    assert res.input_labels == ["v", "f"]
    assert res.success and res.message is None and res.sysname == res.meta["system"]
    # every signal and state, unchanged and by name, on both sides
    for name in res.signals:
        if name in res.input_labels:
            np.testing.assert_array_equal(res.inputs[res.input_labels.index(name)], res[name])
        else:
            np.testing.assert_array_equal(res.outputs[res.output_labels.index(name)],
                                          res[name])
    assert set(res.state_labels) == {"rotor_omega", "conv_P_g", "speed_x_int",
                                     "speed_p_f", "pitch_x_int", "pitch_beta_f", "freg_f_m"}
    for i, name in enumerate(res.state_labels):
        np.testing.assert_array_equal(res.states[i], res[name])
        np.testing.assert_array_equal(res.states[name], res[name])  # NamedSignal by label
    assert res.params["pitch_kp"] == wt.build_turbine(regulator="f-reg").params["pitch_kp"]
    t, y = res  # python-control's legacy tuple interface
    assert t is res.t and y.shape == (len(res.output_labels), res.t.size)


def test_to_pandas_equals_to_dataframe(res) -> None:
    """python-control's frame (bare labels) and ours (unit-named columns, derived signals
    added) hold the same numbers."""
    pc, ours = res.to_pandas(), res.to_dataframe()
    np.testing.assert_array_equal(pc["time"].to_numpy(), ours.index.to_numpy())
    assert len(pc.columns) - 1 == len(res.signals) + len(res.state_labels)
    for name in pc.columns.drop("time"):
        np.testing.assert_array_equal(pc[name].to_numpy(), ours[column_name(name)].to_numpy())
    np.testing.assert_array_equal(ours["f_Hz"].to_numpy(), res["f"] * 50.0)


def test_columns_carry_units(res) -> None:
    cols = set(res.to_dataframe().columns)
    assert {"omega_pu", "beta_deg", "v_m_per_s", "P_g_pu", "f_pu", "f_Hz", "c_p", "lam",
            "rotor_omega_pu", "conv_P_g_pu", "P_g_MW"} <= cols
    for name in res.signals:  # every published signal with a unit names it
        unit = SIGNALS[name].unit
        assert (column_name(name) == name) == (unit == "-"), name
    assert column_name("P_wind") == "P_wind_MW" and column_name("dfdt") == "dfdt_pu_per_s"
    assert column_name("P_sg_pu") == "P_sg_pu" and column_name("P_sg") == "P_sg_MW"
    # by the bare signal name and by the column name alike
    np.testing.assert_array_equal(res["beta_deg"], res["beta"])
    assert "omega_pu" in res and "omega" in res and "nope" not in res
    with pytest.raises(KeyError, match="no signal 'nope'"):
        res["nope"]


def test_python_control_plot(res) -> None:
    """python-control's own time-response plot, under filterwarnings = error."""
    import matplotlib.pyplot as plt

    cplt = res.plot()
    assert isinstance(cplt, ct.ControlPlot)
    assert cplt.lines.shape[0] == res.noutputs + res.ninputs  # one axis per signal
    labels = [ax.get_ylabel() for ax in cplt.axes[:, 0]]
    assert "v" in labels and "omega" in labels  # named by wtcontrol's signal names
    plt.close("all")
    cplt = ct.time_response_plot(res, plot_inputs=False)
    assert cplt.lines.shape[0] == res.noutputs
    plt.close("all")


def test_pickles(res) -> None:
    """Results travel between processes (``run_many(traces=True)``)."""
    blob = pickle.dumps(res)
    # the by-name views are not pickled as copies of the arrays: the state saves them
    naive = len(pickle.dumps(dict(res.__dict__)))
    assert len(blob) < naive - 0.9 * (res.y.nbytes + res.u.nbytes + res.x.nbytes)
    back = pickle.loads(blob)
    assert isinstance(back, Result) and back.status == res.status
    assert back.signals["omega"].base is back.y  # views again, not copies
    for name in res.names():
        np.testing.assert_array_equal(back[name], res[name])
    assert back.to_pandas().equals(res.to_pandas())


def test_pickles_without_input_signals() -> None:
    """A Result with outputs and states but no input signal travels between processes."""
    t = np.linspace(0.0, 1.0, 5)
    r = Result(t, {"omega": np.linspace(1.0, 1.1, 5)}, {"rotor_omega": np.ones(5)}, "ok", [],
               {}, {})
    back = pickle.loads(pickle.dumps(r))
    assert back.input_labels is None or not back.input_labels
    np.testing.assert_array_equal(back["omega"], r["omega"])
    np.testing.assert_array_equal(back.x, r.x)


def test_failed_run_is_unsuccessful() -> None:
    t = np.linspace(0, 1, 11)
    r = Result(t, {"omega": np.ones(11)}, {}, "stall", [{"t": 0.7, "message": "rotor stalled"}],
               {}, {})
    assert not r.success and r.message == "stall at t = 0.70 s: rotor stalled"
    assert r.nstates == 0 and r.ninputs == 0 and r.to_dataframe().shape == (11, 1)


def test_some_signals_at_once_the_others_on_first_use() -> None:
    """``simulate(signals=...)`` evaluates only the blocks the signals asked for depend on
    (the island's P_wind, f, beta and omega need no aerodynamics); the Result gives every
    other signal on its first use, by whichever way it is asked for first: each value, row,
    label and the pickled result as a run that evaluates every signal at once."""
    asm = wt.build_island(regulator="c-reg")
    inputs = wt.island_inputs(asm, wt.reference_series("normal", duration=60.0))
    full = wt.simulate(asm, inputs, 60.0)
    ask = ("P_wind", "f", "beta", "omega")
    src = asm.layout.grid_source([asm.layout.sig_index[n] for n in ask])
    assert src is not None and "aero_output" not in src and "setpoint_output" not in src
    firsts = [lambda r: r["P_g"], lambda r: r.y, lambda r: r.u, lambda r: r.signals,
              lambda r: r.outputs, lambda r: r.to_dataframe(),
              lambda r: pickle.loads(pickle.dumps(r))]
    for first in firsts:
        r = wt.simulate(asm, inputs, 60.0, signals=ask)
        for n in ask:
            np.testing.assert_array_equal(r[n], full[n])
        assert r._fill is not None  # the others not evaluated yet
        assert r.names() == full.names() and "P_g" in r and "P_g_MW" in r
        got = first(r)
        assert r._fill is None
        back = got if isinstance(got, Result) else r
        for n in full.names():
            np.testing.assert_array_equal(back[n], full[n])
        for a, b in ((back.y, full.y), (back.u, full.u), (back.x, full.x), (back.t, full.t)):
            np.testing.assert_array_equal(a, b)
        assert (back.output_labels, back.input_labels, back.state_labels) == \
            (full.output_labels, full.input_labels, full.state_labels)
        assert back.to_pandas().equals(full.to_pandas())
    # a farm of individual turbines (blocks with scratch outputs): the full grid instead
    farm = wt.build_island(farm="individual", n_turbines=3)
    assert farm.layout.grid_source([farm.layout.sig_index["f"]]) is not None
    assert farm.layout.grid_source([farm.layout.sig_index["P_wind"]]) is None


def test_signals_unknown_names_are_an_error() -> None:
    """``simulate(signals=...)`` with a name the system has not -- as signal, state or
    derived signal -- raises before the run, naming each unknown name (with the closest
    known one) and the known signals, on every path; a state, a derived name (the signal
    it is made from) and a single name as a string are accepted, the same values."""
    asm = wt.build_island(regulator="f-reg")
    inputs = wt.island_inputs(asm, 8.5)
    for path in ("fast", "fused"):
        with pytest.raises(WtcontrolError) as err:
            wt.simulate(asm, inputs, 1.0, path=path, signals=("P_wind", "P_wnd", "nope"))
        msg = str(err.value)
        assert isinstance(err.value, ValueError)
        assert "'P_wnd' (did you mean 'P_wind'" in msg and "'nope'" in msg
        assert "'P_wind'," not in msg.split("signals=")[0]  # the known name not flagged
        assert f"{len(asm.layout.signal_names)} signals" in msg and "f_Hz" in msg
    full = wt.simulate(asm, inputs, 5.0)
    state = asm.state_names[0]
    for ask, read in ((("f_Hz", state), "f"), ("beta", "beta"), (("P_g_MW",), "P_g")):
        r = wt.simulate(asm, inputs, 5.0, signals=ask)
        assert r._fill is not None and read in r._signals  # evaluated at once
        np.testing.assert_array_equal(r[read], full[read])
    np.testing.assert_array_equal(r["f_Hz"], full["f_Hz"])
