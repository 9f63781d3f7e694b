"""Results as python-control results (issue 15, item 2): a lossless conversion to
``control.TimeResponseData``."""

from __future__ import annotations

import control as ct
import numpy as np

import wtcontrol as wt


def test_result_converts_to_time_response_data() -> None:
    res = wt.simulate(wt.build_turbine(regulator="f-reg"),
                      {"v": {"steps": [(0.0, 8.0), (2.0, 9.0)]}, "f": 1.0}, 6.0)
    d = res.to_control()
    assert isinstance(d, ct.TimeResponseData)
    np.testing.assert_array_equal(d.time, res.t)
    assert d.input_labels == ["v", "f"]
    # every signal and state, unchanged and by name
    for name in res.signals:
        if name in d.input_labels:
            np.testing.assert_array_equal(d.inputs[d.input_labels.index(name)], res[name])
        else:
            np.testing.assert_array_equal(d.outputs[d.output_labels.index(name)], res[name])
    for name, x in res.states.items():
        np.testing.assert_array_equal(d.states[d.state_labels.index(name)], x)
    assert d.params["wt_status"] == "ok" and d.params["pitch_kp"] == res.params["pitch_kp"]
    frame = d.to_pandas()
    np.testing.assert_array_equal(frame["omega"].to_numpy(), res["omega"])
    np.testing.assert_array_equal(frame["time"].to_numpy(), res.t)
    assert ct.time_response_plot(d) is not None  # python-control's own plotting works
