"""No warning is silenced wholesale: python-control's warnings in the
margin cross-check and in assembling a system reach the user."""

from __future__ import annotations

import warnings

import control as ct
import pytest

from wtcontrol.analysis import linear


def test_margin_cross_check_passes_warnings_on(monkeypatch) -> None:
    def warns(sys):
        warnings.warn("stability_margins: something the user should see", UserWarning,
                      stacklevel=2)
        return (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)

    monkeypatch.setattr(ct, "stability_margins", warns)
    with pytest.warns(UserWarning, match="something the user should see"):
        out = linear.ct_margins(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    assert out["ss"] == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)


def test_assembling_passes_interconnect_warnings_on(monkeypatch) -> None:
    import wtcontrol as wt

    real = ct.interconnect

    def warns(*a, **k):
        warnings.warn("interconnect: something the user should see", UserWarning,
                      stacklevel=2)
        return real(*a, **k)

    monkeypatch.setattr(ct, "interconnect", warns)
    asm = wt.build_turbine()
    with pytest.warns(UserWarning, match="something the user should see"):
        asm.ios  # noqa: B018
