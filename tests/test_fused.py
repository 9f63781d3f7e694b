"""The fused forms of every study system against python-control's interconnected system,
and the solver policy of the fast path.

Systems: the turbine, the 22 % and 36 % islands (each with every regulator) and the black
start (mppt, f-reg).  Chain of checks, with stated tolerances:

* fused ``nlsys`` vs interconnect, the same python-control solver call (default policy):
  the right-hand sides evaluate the same kernels in the same order, so the trajectories
  agree to rounding -- every state within 1e-9 (max(1, |x|));
* compiled fast path (DP5, rtol 1e-10 / atol 1e-12) vs the fused ``nlsys`` (LSODA, rtol
  1e-9 / atol 1e-11): two different integrators, each within ~1e-8 of the exact solution on
  the smooth states and within ~5e-7 on the rate-limited pitch lag (a kink each time the
  rate limit engages; measured against DOP853 at rtol 1e-12) -- every state within 2e-6
  (max(1, |x|));
* ``ct.linearize`` of ``.ios`` and of ``.fused_nlsys`` at the equilibrium: A, B, C, D
  within 1e-9 (max(1, |entry|)).

Runs are short (6-20 s) because the interconnected path is slow (~30 s for a 600-s island).

What these tests check is the paths -- the generated right-hand side, its connection order
and input interpolation, the compiled integrators -- not the model: both sides of every
comparison call the same block kernels, so a wrong sign in a kernel passes here.  The model
is checked against hand-derived physics (``test_physics.py``), the thesis's numbers and the
golden traces; the mutation check (``tests/mutation/``) holds path bugs these tests catch
(``fused-feedthrough-order``, ``bs23-error-scale``, ``input-zero-order-hold``).
"""

from __future__ import annotations

import math
import re

import control as ct
import numpy as np
import pytest

from wtcontrol.core.params import ParameterError
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.turbine import REGULATORS, build_turbine
from wtcontrol.models.wind import reference_series
from wtcontrol.runtime.jit import JIT, inline_kernel
from wtcontrol.simulation import SolverPolicy, simulate

TIGHT = SolverPolicy(rtol=1e-9, atol=1e-11)
TIGHTER = SolverPolicy(rtol=1e-10, atol=1e-12)
T_STEP = 7.37  # [s] a load step between output samples and wind samples


def _turbine(reg):
    asm = build_turbine(regulator=reg)
    t = np.arange(0.0, 21.0)
    inputs = {"v": (t, 9.0 + 2.5 * np.sin(t / 3.0))}  # crosses rated: pitch acts
    if "f" in asm.inputs:
        inputs["f"] = (t, 1.0 - 0.004 * np.sin(t / 2.0))
    return asm, inputs, 20.0


def _island(reg, case):
    asm = build_island(regulator=reg, case=case)
    p0 = asm.meta["p_load_MW"]
    wind = reference_series("extreme", duration=20.0)
    return asm, island_inputs(asm, wind, {"steps": [(0.0, p0), (T_STEP, p0 + 5.0)]}), 20.0


def _black_start(reg):
    from wtcontrol.models.blackstart import (
        black_start_inputs,
        build_black_start,
        matched_load_torque,
    )

    asm = build_black_start(regulator=reg)
    t_load = matched_load_torque(asm)
    return asm, black_start_inputs(9.6, t_load, 8.0, t_trip=2.0, ramp=(3.0, 5.0)), 8.0


SYSTEMS = {
    **{f"turbine {r}": (lambda r=r: _turbine(r)) for r in REGULATORS},
    **{f"island {c} {r}": (lambda r=r, c=c: _island(r, c)) for c in ("22%", "36%")
       for r in REGULATORS},
    **{f"black start {r}": (lambda r=r: _black_start(r)) for r in ("mppt", "f-reg")},
}


@pytest.fixture(scope="module", params=list(SYSTEMS))
def system(request):
    return SYSTEMS[request.param]()


def _scale(x):
    return max(1.0, float(np.max(np.abs(x))))


def test_fused_nlsys_equals_interconnect(system):
    asm, inputs, t_end = system
    ref = simulate(asm, inputs, t_end, path="interconnect")
    fused = simulate(asm, inputs, t_end, path="fused")
    assert ref.ok and fused.ok
    np.testing.assert_array_equal(fused.t, ref.t)
    for name in asm.state_names:
        np.testing.assert_allclose(fused[name], ref[name], rtol=0,
                                   atol=1e-9 * _scale(ref[name]), err_msg=name)


def test_fast_path_equals_fused_nlsys(system):
    asm, inputs, t_end = system
    ref = simulate(asm, inputs, t_end, path="fused", policy=TIGHT)
    fast = simulate(asm, inputs, t_end, path="fast", policy=TIGHTER)
    assert ref.ok and fast.ok
    assert fast.meta["solver"]["method"] == "BS23"
    np.testing.assert_allclose(fast.t, ref.t)
    for name in asm.state_names:
        np.testing.assert_allclose(fast[name], ref[name], rtol=0,
                                   atol=2e-6 * _scale(ref[name]), err_msg=name)


def test_same_linearisation(system):
    asm, inputs, _ = system
    u0 = {}
    for name in asm.inputs:
        spec = inputs[name]
        if isinstance(spec, dict):
            u0[name] = float(spec["steps"][0][1])
        elif np.isscalar(spec):
            u0[name] = float(spec)
        elif hasattr(spec, "v"):
            u0[name] = float(spec.v[0])
        else:
            u0[name] = float(np.asarray(spec[1])[0])
    x0, _ = asm.equilibrium(u0, asm.params)
    u = [u0[n] for n in asm.inputs]
    la = ct.linearize(asm.ios, x0, u, params=asm.params)
    lb = ct.linearize(asm.fused_nlsys, x0, u, params=asm.params)
    for m in "ABCD":
        a, b = getattr(la, m), getattr(lb, m)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9 * max(1.0, np.abs(a).max()),
                                   err_msg=m)


# ------------------------------------------------------------------------------------------
# Solver policy: events, monitors, stiffness hand-over
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def isl():
    return build_island(regulator="f-reg")


def test_no_input_step_is_stepped_over(isl):
    """A 10-MW load pulse of 50 ms between two output samples: the integration restarts
    at both edges, the pulse is in the result, and fast and fused paths agree on it."""
    p0 = isl.meta["p_load_MW"]
    pulse = {"steps": [(0.0, p0), (10.02, p0 + 10.0), (10.07, p0)]}
    runs = {path: simulate(isl, island_inputs(isl, 8.0, pulse), 14.0, path=path,
                           policy=TIGHTER if path == "fast" else TIGHT)
            for path in ("fast", "fused")}
    flat = simulate(isl, island_inputs(isl, 8.0), 14.0)
    for path, res in runs.items():
        i0, i1 = (int(np.flatnonzero(np.isclose(res.t, s))[0]) for s in (10.02, 10.07))
        assert res["P_load"][i0] == p0 + 10.0 and res["P_load"][i1] == p0, path
        assert res["P_load"][i0 - 1] == p0, path
        # the pulse took 0.5 MJ from the rotating masses: a visible dip, absent without it
        assert flat["f"].min() > 1.0 - 1e-7
        assert 1.0 - res["f"].min() > 2e-5, path
    for name in isl.state_names:
        np.testing.assert_allclose(runs["fast"][name], runs["fused"][name], rtol=0,
                                   atol=2e-6 * _scale(runs["fused"][name]), err_msg=name)


def test_monitor_event_time_agrees_with_scipy(isl):
    p0 = isl.meta["p_load_MW"]
    inputs = island_inputs(isl, 8.0, {"steps": [(0.0, p0), (5.0, p0 + 90.0)]})
    a = simulate(isl, inputs, 60.0, policy=TIGHT)
    b = simulate(isl, inputs, 60.0, policy=SolverPolicy(method="LSODA", rtol=1e-9,
                                                        atol=1e-11))
    assert a.status == b.status == "frequency collapse"
    assert a.events[-1]["t"] == pytest.approx(b.events[-1]["t"], abs=1e-4)
    assert a.t[-1] == pytest.approx(a.events[-1]["t"])
    f_low = isl.meta["island_params"].f_low
    assert a["bus_f"][-1] == pytest.approx(f_low, abs=1e-9)


def test_stiff_segments_go_to_the_implicit_method(isl):
    wind = reference_series("normal", duration=30.0)
    inputs = island_inputs(isl, wind)
    dp5 = simulate(isl, inputs, 30.0)
    assert dp5.meta["integration"]["stiff_from_s"] == []
    # a converter lag of 1 ms (lambda = -1000 /s): the explicit step would be limited to
    # ~3 ms, below the policy's stiff_step, so the segment goes to LSODA from the start
    fast_conv = {"conv_t_conv": 1e-3}
    stiff = simulate(isl, inputs, 30.0, params=fast_conv)
    ref = simulate(isl, inputs, 30.0, params=fast_conv,
                   policy=SolverPolicy(method="DOP853", rtol=1e-10, atol=1e-12))
    assert stiff.ok and stiff.meta["integration"]["stiff_from_s"] == [0.0]
    np.testing.assert_allclose(stiff["f"], ref["f"], rtol=0, atol=1e-6)  # 0.05 mHz
    # DP5's own stiffness test (Hairer), without the step cap: it reports "stiff" and stops
    from wtcontrol.simulation import prepare_inputs

    prm = isl.check_params(fast_conv)
    tu, U, _ = prepare_inputs(isl, inputs, 30.0)
    x0, _ = isl.equilibrium({"v": U[0, 0], "P_load": U[1, 0]}, prm)
    te = np.arange(0.0, 30.0 + 1e-9, 0.1)
    nx = isl.layout.nx
    X, xe, xv = np.empty((nx, te.size)), np.empty(nx), np.empty(nx)
    none_i, none_f = np.zeros(0, dtype=np.int64), np.zeros(0)
    for integrate in (isl.fast.dp5, isl.fast.bs23):
        code, n_out, t_stop, *_ = integrate(
            0.0, 30.0, x0, tu, U, isl.layout.pack_params(prm), np.zeros(isl.layout.nw), te,
            1e-6, 1e-8, 1.0, 5e-3, none_i, none_i, none_f, none_f, X, xe, xv)
        assert code == 2 and 0.0 < t_stop < 1.0 and n_out == np.sum(te <= t_stop)
        np.testing.assert_allclose(X[:, :n_out], np.array([ref.states[n][:n_out] for n in
                                                           isl.state_names]), atol=1e-6)
    # ... and not on steps that are short for accuracy alone (rtol 1e-10, no fast lag)
    tight = simulate(isl, inputs, 30.0, policy=SolverPolicy(rtol=1e-10, atol=1e-12))
    assert tight.meta["solver"]["method"] == "BS23"
    assert tight.meta["integration"]["stiff_from_s"] == []


def test_explicit_stability_boundaries():
    """The step caps come from each method's stability polynomial: DP5 reaches -3.31 on the
    real axis; BS23 (three stages, third order, R(z) = 1 + z + z^2/2 + z^3/6) -2.51 on the
    real axis and sqrt(3) on the imaginary axis (Hairer & Wanner I, Sec. IV.2)."""
    from wtcontrol.simulation.run import _dp5_boundary

    ang, r = _dp5_boundary("DP5")
    assert ang[0] == 0.0 and r[0] == pytest.approx(3.306, abs=2e-3)
    ang, r = _dp5_boundary("BS23")
    assert r[0] == pytest.approx(2.5127, abs=2e-3)
    assert r[-1] == pytest.approx(math.sqrt(3.0), abs=2e-3)


def test_bs23_steps_end_on_the_input_samples(isl):
    """BS23 ends its steps on the input samples (the kinks of the linearly interpolated
    inputs), the steps left to the next sample made equal: at rest, where the error
    control asks for nothing, with a 0.06-s cap and samples every second, every interval
    takes ceil(1 / 0.06) = 17 steps (stepping across them: 500 steps in 30 s, not 510)."""
    from wtcontrol.simulation import prepare_inputs

    t = np.arange(0.0, 31.0)
    inputs = island_inputs(isl, (t, np.full(t.size, 8.0)))
    prm = isl.check_params(None)
    tu, U, _ = prepare_inputs(isl, inputs, 30.0)
    x0, _ = isl.equilibrium({"v": U[0, 0], "P_load": U[1, 0]}, prm)
    te = np.array([0.0, 30.0])
    nx = isl.layout.nx
    X, xe, xv = np.empty((nx, te.size)), np.empty(nx), np.empty(nx)
    none_i, none_f = np.zeros(0, dtype=np.int64), np.zeros(0)
    code, n_out, t_stop, _, _, nfev, nacc, nrej = isl.fast.bs23(
        0.0, 30.0, x0, tu, U, isl.layout.pack_params(prm), np.zeros(isl.layout.nw), te,
        1e-5, 1e-7, 0.06, 5e-3, none_i, none_i, none_f, none_f, X, xe, xv)
    assert code == 0 and t_stop == 30.0 and nrej == 0
    # the first steps grow from the initial step (at most 10x each) before the cap holds
    assert 30 * 17 <= nacc <= 30 * 17 + 8


def test_default_tolerances_by_method():
    """rtol None: the method's default (BS23 1e-5, every other 1e-6), atol rtol / 100;
    a given rtol without atol gets rtol / 100 too; the runs record what they used."""
    pol = SolverPolicy()
    assert pol.tolerances("BS23") == (1e-5, 1e-7)
    assert pol.tolerances("DP5") == pol.tolerances("LSODA") == (1e-6, 1e-8)
    assert SolverPolicy(rtol=1e-8).tolerances("BS23") == (1e-8, 1e-10)
    assert SolverPolicy(rtol=1e-4, atol=1e-5).tolerances("DP5") == (1e-4, 1e-5)
    kw = pol.kwargs(1.0, "interconnect")
    assert (kw["method"], kw["rtol"], kw["atol"]) == ("LSODA", 1e-6, 1e-8)
    with pytest.raises(ParameterError, match="atol"):
        SolverPolicy(atol=-1.0)


def test_default_policy_within_the_frequency_bound_in_extreme_wind():
    """The default (BS23 at rtol 1e-5, steps ending on the wind samples) against DOP853 at
    rtol 1e-10 over the first 120 s of the extreme reference wind, c-reg on the 36 %
    island (the scan's worst kind of case): within 0.25 of the 1-mHz bound in frequency
    (0.04 mHz over the whole 600 s) and 0.1 % of the farm rating in
    wind power."""
    asm = build_island(regulator="c-reg", case="36%")
    inputs = island_inputs(asm, reference_series("extreme", duration=120.0))
    prm = {"pitch_beta0": 3.3}
    res = simulate(asm, inputs, 120.0, params=prm)
    ref = simulate(asm, inputs, 120.0, params=prm,
                   policy=SolverPolicy(method="DOP853", rtol=1e-10, atol=1e-12))
    assert res.meta["solver"]["method"] == "BS23" and res.meta["solver"]["rtol"] == 1e-5
    assert np.max(np.abs(res["f_Hz"] - ref["f_Hz"])) < 0.25e-3
    assert np.max(np.abs(res["P_wind"] - ref["P_wind"])) < 1e-3 * asm.meta["base_MVA"]


def test_policy_checks():
    assert SolverPolicy().method_for("fast") == "BS23"
    assert SolverPolicy().method_for("interconnect") == "LSODA"
    assert SolverPolicy(method="BDF").method_for("fast") == "BDF"
    with pytest.raises(ParameterError, match="fast path only"):
        SolverPolicy(method="DP5").method_for("interconnect")
    with pytest.raises(ParameterError, match="rtol"):
        SolverPolicy(rtol=0.0)
    with pytest.raises(ParameterError, match="scipy"):
        SolverPolicy(stiff_method="DP5")


def test_auto_method_for_individual_farms():
    """"auto" runs BS23 on individual farms of any size as on the aggregated farm (with its
    steps ending on the input samples it takes fewer evaluations than DP5 there, nearer the
    reference: benchmarks/README.md); an explicit method is kept."""
    from types import SimpleNamespace

    def farm(n):
        return SimpleNamespace(meta={"farm": "individual", "n_turbines": n})

    aggregated = SimpleNamespace(meta={"farm": "aggregated", "n_turbines": 20})
    for n in (1, 20, 200):
        assert SolverPolicy().method_for("fast", farm(n)) == "BS23"
    assert SolverPolicy().method_for("fast", aggregated) == "BS23"
    assert SolverPolicy().method_for("interconnect", farm(50)) == "LSODA"
    assert SolverPolicy(method="DP5").method_for("fast", farm(50)) == "DP5"


def test_python_jacobian_equals_the_compiled_one(isl):
    """FusedSystem.jacobian (a Python loop over the compiled right-hand side, so that the
    default run compiles no Jacobian kernel) gives jac_fd's numbers."""
    from wtcontrol.engine.jacobian import jac_fd
    from wtcontrol.simulation import prepare_inputs

    inputs = island_inputs(isl, reference_series("normal"))
    prm = isl.check_params(None)
    tu, U, _ = prepare_inputs(isl, inputs, 60.0)
    x0, _ = isl.equilibrium({"v": U[0, 0], "P_load": U[1, 0]}, prm)
    p, w = isl.layout.pack_params(prm), np.zeros(isl.layout.nw)
    x = x0 * (1 + 1e-3 * np.sin(np.arange(x0.size)))  # off the equilibrium
    J = isl.fast.jacobian(12.3, x, tu, U, p, w)
    np.testing.assert_array_equal(J, jac_fd(isl.fast.rhs_c, 12.3, x, tu, U, p, w))
    assert np.count_nonzero(J) > x.size  # a real Jacobian, not zeros


def test_borrowed_views_read_and_write_the_array():
    """wtcontrol.runtime.jit.borrow (the generated right-hand side slices borrowed arrays):
    a view of the same memory, its slices read and write the caller's array."""
    from wtcontrol.runtime.jit import JIT, borrow

    if not JIT:
        pytest.skip("compiled code only")
    import numba

    @numba.njit
    def fill(a):
        b = borrow(a)
        s = b[2:5]
        for i in range(s.size):
            s[i] = 10.0 * i
        return b[1:].sum()

    a = np.ones(8)
    assert fill(a) == 1.0 + 0.0 + 10.0 + 20.0 + 3.0
    assert a.tolist() == [1.0, 1.0, 0.0, 10.0, 20.0, 1.0, 1.0, 1.0]


def test_compiled_kernels_write_every_scratch_signal_before_reading_it(system):
    """The fast path reuses one scratch vector ``w`` (every block's output signals) for all
    the evaluations of a run.  The generated right-hand side and output function must
    write each signal before any block reads it, or a result would depend on what the
    previous evaluation left there: the same derivative and the same signals, bit for
    bit, whether ``w`` starts as zeros, NaN or 1e6 (at the equilibrium and off it).  The
    blocks' private scratch (after the signals) is theirs to use as they like."""
    from wtcontrol.simulation import prepare_inputs

    asm, inputs, t_end = system
    prm = asm.check_params(None)
    tu, U, _ = prepare_inputs(asm, inputs, t_end)
    x0, _, prm = asm.start({n: float(U[i, 0]) for i, n in enumerate(asm.inputs)}, prm)
    p = asm.layout.pack_params(prm)
    fast, nw = asm.fast, asm.layout.nw
    sig = np.array(sorted(asm.layout.sig_index.values()))
    rng = np.random.default_rng(7)
    for x in (np.ascontiguousarray(x0), x0 * (1.0 + 0.01 * rng.standard_normal(x0.size))):
        u = np.ascontiguousarray(U[:, 0])
        dxs, ws = [], []
        for fill in (0.0, np.nan, 1e6):
            w, dx = np.full(nw, fill), np.empty(x.size)
            fast.rhs(x, u, p, w, dx)
            dxs.append(dx)
            w = np.full(nw, fill)
            fast.outputs(x, u, p, w)
            ws.append(w)
        assert np.array_equal(dxs[0], dxs[1]) and np.array_equal(dxs[0], dxs[2])
        np.testing.assert_array_equal(ws[1][sig], ws[0][sig])  # an unwritten one: NaN
        np.testing.assert_array_equal(ws[2][sig], ws[0][sig])


def test_interpolation_from_a_hint_finds_the_same_interval():
    """bs23 interpolates its inputs starting the search at the previous stage's interval
    (:func:`wtcontrol.engine.interp.interp_rows_from`); whatever the hint -- steps forward,
    rejected steps going back, held break times (a sample twice), times outside the
    record -- the values are :func:`interp_rows`'s, bit for bit."""
    from wtcontrol.engine.interp import interp_rows, interp_rows_from

    tu = np.array([0.0, 1.0, 2.0, 2.0, 3.0, 4.5, 6.0, 6.0, 7.0])
    U = np.vstack([np.sin(tu * 1.3) + 0.1 * np.arange(tu.size), np.cos(tu)])
    rng = np.random.default_rng(3)
    ts = np.r_[-1.0, 0.0, 2.0, 6.0, 7.0, 9.0, rng.uniform(-0.5, 7.5, 300),
               np.sort(rng.uniform(0.0, 7.0, 300))]
    a, b = np.empty(2), np.empty(2)
    for hint in (0, 4, 8, 20):
        lo = hint
        for t in ts:
            interp_rows(t, tu, U, a)
            lo = interp_rows_from(lo, t, tu, U, b)
            assert np.array_equal(a, b), (hint, t)
            assert 0 <= lo <= tu.size - 2 or t >= tu[-1]


def test_bs23_step_cap_shortcut_never_changes_the_step():
    # BS23 skips the PI factor's two pow calls when the next step is capped at max_step
    # whatever the factor: wherever _capped_next says so, the factor's step is >= max_step
    # (so the step sizes are the same bit for bit), over err, err_old and hh
    from wtcontrol.engine.integrators.bs23 import _capped_next
    from wtcontrol.engine.integrators.common import PI_BETA

    rng = np.random.default_rng(11)
    max_step = 0.0833
    errs = np.r_[rng.uniform(0.0, 1.0, 4000), 10.0 ** rng.uniform(-12, 0, 4000), 0.0,
                 np.nextafter(1.0, 0.0)]
    hits = 0
    for err in errs:
        hh = max_step * 10.0 ** rng.uniform(-1.5, 0.0)
        if not _capped_next.py_func(err, hh, max_step):
            continue
        hits += 1
        for err_old in (1e-4, 0.01, 0.5, np.nextafter(1.0, 0.0)):
            factor = 0.9 * err ** (-1.0 / 3.0 + 0.75 * PI_BETA) * err_old ** PI_BETA
            factor = min(10.0, max(0.2, factor))
            assert min(hh * factor, max_step) == max_step, (err, hh, err_old)
    assert hits > 1000  # the shortcut is taken (at rest and in normal wind, most steps)


def test_reused_work_arrays_leave_earlier_results_alone():
    """Each run's state samples and output grid are arrays of its own: a second run with
    other inputs on the same time grid changes nothing in the first, and a third run with
    the first's inputs gives it again bit for bit."""
    import threading

    asm = build_turbine()
    first = simulate(asm, {"v": 8.0}, 20.0)
    keep = {n: first[n].copy() for n in ("P_g", "omega", "beta")}
    x_keep = first.x.copy()
    second = simulate(asm, {"v": 11.0}, 20.0)
    assert not np.array_equal(second["P_g"], keep["P_g"])
    for n, v in keep.items():
        np.testing.assert_array_equal(first[n], v)
    np.testing.assert_array_equal(first.x, x_keep)
    np.testing.assert_array_equal(simulate(asm, {"v": 8.0}, 20.0)["P_g"], keep["P_g"])
    # another thread: the same result beside this thread's runs
    out = {}
    th = threading.Thread(target=lambda: out.update(r=simulate(asm, {"v": 8.0}, 20.0)))
    th.start()
    simulate(asm, {"v": 11.0}, 20.0)
    th.join()
    np.testing.assert_array_equal(out["r"]["P_g"], keep["P_g"])


def test_run_arrays_reused_only_when_nothing_holds_them():
    """A run's sample arrays come from the thread's earlier runs' (``_run_array``) only
    once nothing refers to them: not while their result lives, nor while a view of one of
    its rows does; a dropped result's arrays are taken again, at most two of a size kept."""
    import gc

    from wtcontrol.simulation import run as _run

    asm = build_turbine()

    def arrays(res):
        return [a for a in (res.x, res.y, res.u) if a is not None]

    first = simulate(asm, {"v": 8.0}, 20.0)
    row, keep = first["P_g"], first["P_g"].copy()
    x_first = first.x.copy()
    second = simulate(asm, {"v": 11.0}, 20.0)
    assert not any(np.shares_memory(a, b) for a in arrays(first) for b in arrays(second))
    base = first.x.base
    assert base is not None and any(a is base for a in _run._SPARE.arrays)
    del first, base
    gc.collect()
    third = simulate(asm, {"v": 9.0}, 20.0)  # the first's states are free, P_g's row not
    np.testing.assert_array_equal(row, keep)
    assert not any(np.shares_memory(row, a) for a in arrays(third))
    assert not any(np.shares_memory(a, b) for a in arrays(second) for b in arrays(third))
    del third
    gc.collect()
    # more runs held than arrays kept of a size, of two lengths: each its own arrays
    held = [simulate(asm, {"v": v}, t_end) for v in (8.5, 9.5, 10.5) for t_end in (20.0, 7.0)]
    assert not any(np.shares_memory(a, b) for i, r in enumerate(held) for q in held[:i]
                   for a in arrays(r) for b in arrays(q))
    sizes = [a.size for a in _run._SPARE.arrays]
    assert all(sizes.count(n) <= _run._SPARE_PER_SIZE for n in sizes)
    del held
    np.testing.assert_array_equal(simulate(asm, {"v": 8.0}, 20.0).x, x_first)


def test_segments_written_in_place_as_joined(monkeypatch):
    """A run of several segments (a load step) writes each segment's samples in place
    into the run's array (``_run_columns``): the same times and states bit for bit as
    each segment's own array joined, and a second run leaves the first's alone."""
    from wtcontrol.simulation import run as _run

    asm = build_island(regulator="f-reg")
    p0 = asm.meta["p_load_MW"]
    inputs = island_inputs(asm, 8.5, {"steps": [(0.0, p0), (7.0, p0 + 1.0),
                                                (13.5, p0 - 0.5)]})
    placed = simulate(asm, inputs, 20.0)
    assert placed.x.base is not None and placed.x.flags.c_contiguous  # the run's array
    x_keep = placed.x.copy()
    simulate(asm, island_inputs(asm, 9.0, {"steps": [(0.0, p0), (7.0, p0 + 2.0)]}), 20.0)
    np.testing.assert_array_equal(placed.x, x_keep)
    monkeypatch.setattr(_run, "_run_columns", lambda nx, n, direct: (None, None))
    joined = simulate(asm, inputs, 20.0)
    assert joined.x.base is None
    np.testing.assert_array_equal(placed.t, joined.t)
    np.testing.assert_array_equal(placed.x, joined.x)
    for n in ("f", "P_wind"):
        np.testing.assert_array_equal(placed[n], joined[n])


def _unrolled(source: str) -> list[str]:
    """The statements of a generated module with every ``for r_ in range(n):`` loop written
    out (its body once per r_, each index expression evaluated)."""
    import re

    out, lines, i = [], source.splitlines(), 0
    while i < len(lines):
        m = re.fullmatch(r"(\s*)for r_ in range\((\d+)\):", lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        ind = len(m.group(1)) + 4
        body = []
        i += 1
        while i < len(lines) and lines[i].startswith(" " * ind):
            body.append(lines[i][4:])
            i += 1
        for r in range(int(m.group(2))):
            out += [re.sub(r"\d+ \+ \d+ \* r_",
                           lambda e, r=r: str(eval(e.group(0), {"r_": r})), ln)
                    for ln in body]
    return out


@pytest.mark.parametrize("case,units", [("22%", 6), ("36%", 4)])
def test_hydro_units_are_one_loop_with_the_same_statements(case, units, monkeypatch):
    # each of the island's hydro units is one iteration of a loop (numba compiles a block's
    # statements once per run of like blocks, not once per unit), and the loop written out
    # is the module without loops statement for statement
    from wtcontrol.engine import layout as lay_mod

    lay = build_island(regulator="c-reg", case=case).layout
    looped = lay.source()
    # outputs, rhs_c (2), updates, the output grid
    assert looped.count(f"for r_ in range({units}):") == 5
    monkeypatch.setattr(lay_mod, "_LOOP_MIN", 10**9)
    flat = lay.source()
    assert "for r_" not in flat
    assert _unrolled(looped) == flat.splitlines()


def test_loops_only_for_evenly_spaced_runs():
    from wtcontrol.engine.layout import _loops

    def item(a, b):
        return [f"    w[{a}] = w[{b}]", f"    k(x[{a}:{a + 1}], w[{b}:{b + 2}])"]

    even = [item(3 + 2 * r, 10) for r in range(3)]
    assert _loops(even) == ["    for r_ in range(3):", "        w[3 + 2 * r_] = w[10]",
                            "        k(x[3 + 2 * r_:4 + 2 * r_], w[10:12])"]
    uneven = [item(3, 10), item(5, 10), item(8, 10)]
    assert _loops(uneven) == [ln for it in uneven for ln in it]
    assert _loops(even[:2]) == [ln for it in even[:2] for ln in it]  # two: written out


def _kernel_a(x, u, p, y):
    """A docstring, left out."""
    g, lim = p[0], p[1]
    s = 0.0
    for i in range(u.size):
        s += g * u[i]
    if s > lim:
        s = lim
    y[0] = clip_for_test(s, -lim, lim) + x[0]
    y[1] = math.exp(-abs(s)) if x.size > 1 else 1.0


def clip_for_test(v, lo, hi):
    return min(max(v, lo), hi)


def _kernel_return(x, u, p, y):
    if x[0] > 0.0:
        y[0] = 1.0
        return
    y[0] = 0.0
    a = _half_inline(x[0] - 1.0)
    b = _half_inline(p[0])
    y[1] = a + b


def _half_or_zero(v):
    if v > 0.0:
        return 0.5 * v
    return -0.0


_half_inline = inline_kernel(_half_or_zero)


def _kernel_return_in_loop(x, u, p, y):
    for i in range(x.size):
        if x[i] > 0.0:
            return
    y[0] = 1.0


def _kernel_unknown_name(x, u, p, y):
    y[0] = not_defined_anywhere  # noqa: F821


def _run_text(body, arrays):
    namespace = {}
    for mod, name, alias in body.imports:
        exec(f"from {mod} import {name} as {alias}", namespace)
    namespace.update(zip(body.args, arrays, strict=True))
    exec("\n".join(body.lines), namespace)


def test_kernel_statements_renamed_give_the_kernel_results():
    """A kernel's statements taken from its source (engine.kernel_text.kernel_body), its
    arguments and locals renamed with the suffix and its globals by the aliases it names,
    run on the same arrays give the values of the kernel called (exactly: the same
    operations); an early return becomes the branches of its ``if``, and a helper numba
    inlines, called in a statement of its own, is written out too; a kernel whose text
    cannot stand in for a call -- a return in a loop, a closure, a name it cannot
    resolve -- gives None (the generated module then calls it inlined)."""
    from wtcontrol.engine.kernel_text import kernel_body

    body = kernel_body(_kernel_a, "k7")
    assert body.args == ("x__k7", "u__k7", "p__k7", "y__k7")
    assert not any("A docstring" in ln for ln in body.lines)
    assert all(not re.search(r"\b(g|lim|s|i)\b", ln) for ln in body.lines)  # all renamed
    assert {name for _, name, _ in body.imports} == {"clip_for_test", "math"}
    ret = kernel_body(_kernel_return, "k2")
    assert not any("return" in ln for ln in ret.lines)
    if JIT:  # the helper numba inlines (without JIT a plain function, called)
        assert not any("_half_inline" in ln for ln in ret.lines)
        assert {name for _, name, _ in ret.imports} == set()
    for x, u, p in [([0.5, 2.0], [1.0, -3.0, 0.25], [1.5, 2.0]),
                    ([-1.0], [4.0], [3.0, 0.5]), ([0.0, 0.0], [], [1.0, 1.0]),
                    ([-2.0, 1.0], [0.0], [-1.0, 1.0])]:
        x, u, p = np.array(x), np.array(u), np.array(p)
        for kern, text in ((_kernel_a, body), (_kernel_return, ret)):
            want, got = np.full(2, np.nan), np.full(2, np.nan)
            kern(x, u, p, want)
            _run_text(text, (x, u, p, got))
            np.testing.assert_array_equal(got, want)
            assert np.signbit(got).tolist() == np.signbit(want).tolist()
    assert kernel_body(_kernel_return_in_loop, "k0") is None

    def closure(x, u, p, y):
        y[0] = body.args  # a free variable
    assert kernel_body(closure, "k0") is None
    assert kernel_body(_kernel_unknown_name, "k0") is None


def _kernel_views(x, u, p, y):
    y[0] = p[0] * x[-1] + u[1]
    y[1] = u[0] if u.size > 1 else p[1]
    y[-1] += helper_for_test(p[1:]) + x[0]
    for i in range(u.size):
        y[1] += u[i]


def helper_for_test(v):
    return v[0] - v[-1]


def _kernel_rebinds(x, u, p, y):
    y[0] = x[0] + u[0]
    x = p
    y[1] = x[0]


def test_views_of_constant_bounds_read_through_the_array():
    """A kernel's arguments bound to views of constant bounds (engine.kernel_text.bound_lines):
    their constant-index elements and sizes read and written through the viewed array, a view
    bound only where the statements still use it (a sub-view, a loop index), and the
    statements give the values of the views bound (exactly: the same elements, the same
    operations); an argument bound to anything else, or assigned to, is bound as before."""
    from wtcontrol.engine.kernel_text import bound_lines, kernel_body

    body = kernel_body(_kernel_views, "k3")
    args = ["x[2:5]", "w[0:3]", "p[4:7]", "w[5:8]"]
    lines = bound_lines(body, args)
    text = "\n".join(lines)
    assert "x__k3 = x[2:5]" not in text and "y__k3 = w[5:8]" not in text
    assert "p__k3 = p[4:7]" in text and "u__k3 = w[0:3]" in text  # a sub-view, a loop
    assert "w[5] = p[4] * x[4] + w[1]" in text and "3 > 1" in text
    rng = np.random.default_rng(3)
    for _ in range(4):
        x0, p0, w0 = rng.normal(size=6), rng.normal(size=8), rng.normal(size=9)
        got, want = {}, {}
        for ns, src in ((got, lines), (want, [f"{a} = {v}" for a, v in zip(body.args, args,
                                                                            strict=True)]
                                             + list(body.lines))):
            for mod, name, alias in body.imports:
                exec(f"from {mod} import {name} as {alias}", ns)
            ns.update(x=x0.copy(), p=p0.copy(), w=w0.copy())
            exec("\n".join(src), ns)
        for k in ("x", "p", "w"):
            np.testing.assert_array_equal(got[k], want[k])
    other = bound_lines(body, ["x[2:5]", "w[0:3]", "p", "y_buf"])
    assert "p__k3 = p" in other and "y__k3 = y_buf" in other and "x__k3 = x[2:5]" not in other
    # an argument the statements assign to keeps its view: its elements after the
    # assignment are the new object's, not the viewed array's
    body = kernel_body(_kernel_rebinds, "k4")
    args = ["x[2:5]", "w[0:3]", "p[4:7]", "w[5:8]"]
    lines = bound_lines(body, args)
    assert "x__k4 = x[2:5]" in lines and "u__k4" not in "\n".join(lines)
    got, want = {}, {}
    for ns, src in ((got, lines), (want, [f"{a} = {v}" for a, v in zip(body.args, args,
                                                                        strict=True)]
                                         + list(body.lines))):
        ns.update(x=np.arange(6.0), p=np.arange(8.0) + 10.0, w=np.arange(9.0) + 20.0)
        exec("\n".join(src), ns)
    np.testing.assert_array_equal(got["w"], want["w"])


def _same_along(a, b, lay, X, U, p, outputs=False):
    """Two generated modules' derivatives and signals (and, with ``outputs``, their
    ``outputs``) bit for bit at every sample of a run's states ``X`` (inputs ``U``)."""
    for k in range(X.shape[1]):
        u = np.ascontiguousarray(U[:, min(k, U.shape[1] - 1)])
        wa, wb = np.full(lay.nw, np.nan), np.full(lay.nw, np.nan)
        da, db = np.full(lay.nx, np.nan), np.full(lay.nx, np.nan)
        a.rhs_c(X[:, k].copy(), u, p, wa, da)
        b.rhs_c(X[:, k].copy(), u, p, wb, db)
        np.testing.assert_array_equal(da, db)
        np.testing.assert_array_equal(wa, wb)
        if outputs:
            a.outputs(X[:, k].copy(), u, p, wa)
            b.outputs(X[:, k].copy(), u, p, wb)
            np.testing.assert_array_equal(wa, wb)


@pytest.mark.parametrize("reg", ["c-reg", "f-reg"])
def test_views_folded_equal_the_views_bound(reg, monkeypatch):
    """The generated modules with each kernel's views read through the viewed arrays
    (bound_lines) give every derivative and signal bit for bit as the same modules with every
    view bound, along a 20-s turbine run through its limits."""
    from wtcontrol.engine import layout as lay_mod
    from wtcontrol.engine.fused import load_generated
    from wtcontrol.simulation.run import prepare_inputs

    asm, inputs, t_end = _turbine(reg)
    res = simulate(asm, inputs, t_end)
    lay = asm.layout
    folded = lay.source()
    monkeypatch.setattr(lay_mod, "bound_lines", lambda body, values: [
        *(f"{a} = {v}" for a, v in zip(body.args, values, strict=True)), *body.lines])
    bound = lay.source()
    assert len(bound.splitlines()) > len(folded.splitlines())
    a, b = load_generated(folded), load_generated(bound)
    tu, U, _ = prepare_inputs(asm, inputs, t_end)
    p = lay.pack_params(res.params)
    X = np.ascontiguousarray(res.x)
    _same_along(a, b, lay, X, U, p)
    sig = np.arange(lay.nsig, dtype=np.int64)
    w = np.zeros(lay.nw)
    np.testing.assert_array_equal(a.outputs_grid(res.t, X, tu, U, p, w, sig),
                                  b.outputs_grid(res.t, X, tu, U, p, w, sig))


@pytest.mark.parametrize("reg", ["c-reg", "f-reg"])
def test_kernels_written_out_equal_the_inlined_calls(reg, monkeypatch):
    """The generated modules with each block kernel written out as its statements give
    every derivative and every signal bit for bit as the same modules calling the kernels
    inlined by numba (the fallback: every kernel_body None), along a 20-s turbine run
    through its limits (rated wind crossed, the pitch acting); no block kernel is called."""
    from wtcontrol.engine import layout as lay_mod
    from wtcontrol.engine.fused import load_generated
    from wtcontrol.simulation.run import prepare_inputs

    asm, inputs, t_end = _turbine(reg)
    res = simulate(asm, inputs, t_end)
    lay = asm.layout
    some = [lay.sig_index[n] for n in lay.signal_names[-3:]]
    text, text_grid = lay.source(), lay.grid_source(some)
    assert "inline_kernel(_k" not in text + text_grid
    monkeypatch.setattr(lay_mod, "kernel_body", lambda fn, suffix: None)
    calls, calls_grid = lay.source(), lay.grid_source(some)
    assert calls.count("inline_kernel(_k") >= len(lay.slots)
    a, b = load_generated(text), load_generated(calls)
    ga, gb = load_generated(text_grid), load_generated(calls_grid)
    tu, U, _ = prepare_inputs(asm, inputs, t_end)
    p = lay.pack_params(res.params)
    X = np.ascontiguousarray(res.x)
    assert X.shape[1] > 20
    _same_along(a, b, lay, X, U, p, outputs=True)
    sig = np.arange(lay.nsig, dtype=np.int64)
    w = np.zeros(lay.nw)
    np.testing.assert_array_equal(a.outputs_grid(res.t, X, tu, U, p, w, sig),
                                  b.outputs_grid(res.t, X, tu, U, p, w, sig))
    si = np.array(some, dtype=np.int64)
    np.testing.assert_array_equal(ga.outputs_grid(res.t, X, tu, U, p, w, si),
                                  gb.outputs_grid(res.t, X, tu, U, p, w, si))


def test_right_hand_side_addresses_looked_up_once(isl, monkeypatch):
    """The generated right-hand side, passed to a compiled kernel as a first-class
    function, gives numba the addresses numba's own lookups give (its C wrapper's, its
    compiled function's), looked up once: a run afterwards asks numba for neither (no
    compile result), with the same result; any other function is looked up by numba."""
    import numba
    from numba.core.dispatcher import Dispatcher
    from numba.experimental import function_type as ft

    from wtcontrol.engine import signatures
    from wtcontrol.engine.signatures import RHS_SIG

    if not signatures._PATCH:
        pytest.skip("this numba has no _get_wrapper_address / _get_jit_address to answer for")
    f = isl.fast.rhs_c
    cres = f.get_compile_result(RHS_SIG)
    lib = cres.library
    assert ft._get_wrapper_address(f, RHS_SIG) == \
        lib.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name) > 0
    assert ft._get_jit_address(f, RHS_SIG) == \
        lib.get_pointer_to_function(cres.fndesc.llvm_func_name) > 0
    inputs = island_inputs(isl, reference_series("normal", duration=20.0))
    before = simulate(isl, inputs, 20.0)

    @numba.njit(RHS_SIG)
    def zero(x, u, p, w, dx):
        dx[:] = 0.0
        return 0

    def no_lookup(self, sig):
        raise AssertionError(f"compile result of {self} looked up")

    monkeypatch.setattr(Dispatcher, "get_compile_result", no_lookup)
    again = simulate(isl, inputs, 20.0)
    np.testing.assert_array_equal(again.x, before.x)
    assert again.meta["integration"] == before.meta["integration"]
    with pytest.raises(AssertionError, match="looked up"):
        ft._get_jit_address(zero, RHS_SIG)
    with pytest.raises(AssertionError, match="looked up"):
        ft._get_wrapper_address(zero, RHS_SIG)


@pytest.mark.parametrize("make", [
    lambda: build_island(regulator="c-reg", case="36%"),
    lambda: build_turbine(),
    lambda: build_island(regulator="f-reg", farm="individual", n_turbines=3),
], ids=["island", "turbine", "individual farm"])
def test_point_outputs_are_the_output_grid_s(make):
    """``FusedSystem.outputs`` (one point: operating points, python-control's path) reads
    the signals where the compiled right-hand side's output statements leave them -- for
    the farm through ``GRID_SRC`` -- instead of compiling the output grid: every signal bit
    for bit the output grid's at the same point, at the equilibrium and off it."""
    asm = make()
    prm = asm.check_params(None)
    # the winds 8.5 m/s, the island's load its own
    u0 = {n: asm.meta["p_load_MW"] if n == "P_load" else 8.5 for n in asm.inputs}
    x0, _, prm = asm.start(u0, prm)
    p = asm.layout.pack_params(prm)
    fast, nw, nsig = asm.fast, asm.layout.nw, asm.layout.nsig
    assert fast._rhs_src is not None  # none of these compiles a grid for a point
    u = np.array([u0[n] for n in asm.inputs])
    rng = np.random.default_rng(11)
    for x in (x0, x0 * (1.0 + 0.01 * rng.standard_normal(x0.size))):
        w = np.full(nw, np.nan)
        fast.outputs(x, u, p, w)
        t0 = np.zeros(1)
        # the generated module's own output grid (the simulations' grid runs rhs_c too)
        y = fast.module.outputs_grid(t0, np.ascontiguousarray(x).reshape(-1, 1), t0,
                                     u.reshape(-1, 1), p, np.zeros(nw),
                                     np.arange(nsig, dtype=np.int64), np.empty((nsig, 1)))
        assert not np.isnan(w[:nsig]).any()
        np.testing.assert_array_equal(w[:nsig], y[:, 0])


def _individual_farm():
    asm = build_island(regulator="c-reg", farm="individual", n_turbines=5)
    t = np.arange(0.0, 21.0)
    winds = [(t, 8.5 + 0.3 * k + 1.5 * np.sin(t / (2.0 + k))) for k in range(5)]
    return asm, island_inputs(asm, winds), 20.0


@pytest.mark.parametrize("make", [*SYSTEMS.values(), _individual_farm],
                         ids=[*SYSTEMS, "individual farm"])
def test_output_grid_through_rhs_c_is_the_module_s(make):
    """The output grid of a simulation runs the compiled right-hand side at each time
    (wtcontrol.engine.grid, one kernel for every assembly) instead of the generated
    module's own grid: every signal at every time of a run bit for bit the module's grid,
    for all signals and for some in another order -- the individual farm reading its
    turbines' signals in its scratch (GRID_SRC); and rhs_c handed no derivative returns
    after its output statements, leaving the signals of a full call."""
    from wtcontrol.engine.fused import _RhsGrid
    from wtcontrol.simulation.run import prepare_inputs

    asm, inputs, t_end = make()
    res = simulate(asm, inputs, t_end)
    assert res.ok
    fast, lay = asm.fast, asm.layout
    assert isinstance(fast.outputs_grid, _RhsGrid)
    # every signal has a place in w: its own index, or where the farm's scratch keeps it
    assert fast._rhs_src.size == lay.nsig
    assert hasattr(fast.module, "GRID_SRC") or np.array_equal(fast._rhs_src,
                                                               np.arange(lay.nsig))
    tu, U, _ = prepare_inputs(asm, inputs, t_end)
    p = lay.pack_params(res.params)
    X = np.ascontiguousarray(res.x)
    rng = np.random.default_rng(3)
    grids = []
    for sig in (np.arange(lay.nsig, dtype=np.int64),
                rng.permutation(lay.nsig)[:max(1, lay.nsig // 3)].astype(np.int64)):
        by_rhs = fast.outputs_grid(res.t, X, tu, U, p, np.zeros(lay.nw), sig)
        own = fast.module.outputs_grid(res.t, X, tu, U, p, np.zeros(lay.nw), sig)
        np.testing.assert_array_equal(by_rhs.view(np.int64), own.view(np.int64))
        grids.append(by_rhs)
    # the Result's signals are those of the module's grid
    for i, name in enumerate(lay.signal_names):
        np.testing.assert_array_equal(res[name], grids[0][i])
    x = X[:, X.shape[1] // 2].copy()
    u = np.array([res[n][X.shape[1] // 2] for n in asm.inputs], dtype=float)
    w_full, w_sig = np.zeros(lay.nw), np.zeros(lay.nw)
    dx = np.empty(lay.nx)
    assert fast.rhs_c(x, u, p, w_full, dx) == 0
    assert fast.rhs_c(x, u, p, w_sig, np.empty(0)) == 0
    src = fast._rhs_src
    np.testing.assert_array_equal(w_sig[src], w_full[src])


def test_a_run_does_not_use_the_module_s_own_grid(monkeypatch):
    """A fast-path run evaluates its signals without the generated module's output grid
    (so a new assembly's first run compiles none): with it made to fail, the run's signals
    are those of a run with it."""
    asm = build_island(regulator="p-reg", case="36%")
    inputs = island_inputs(asm, reference_series("normal", duration=30.0))
    before = simulate(asm, inputs, 30.0)

    def boom(*args):
        raise AssertionError("the module's own output grid was called")

    monkeypatch.setattr(asm.fast.module, "outputs_grid", boom)
    monkeypatch.setattr(asm.fast.module, "outputs_grid_into", boom)
    again = simulate(asm, inputs, 30.0)
    np.testing.assert_array_equal(again.y, before.y)
    assert again["f"].size == before["f"].size > 100
