"""The individual-turbine farm: ``build_island(farm="individual")``.

Checks, with their tolerances:

* equilibrium, all turbines at one wind: every turbine's state equals the aggregated
  turbine's, and every island state the aggregated island's, within 1e-9 (max(1, |x|)).
  The two differ only in rounding: the aggregated aerodynamics use (omega_n / a)(a R) and
  a^2 A / (a^2 S_n) (Sec. 3.3), the individual ones omega_n R and A / S_n, and each
  equilibrium is solved by brentq to xtol 1e-13;
* dynamics, all turbines fed one wind series: the same trajectory as the aggregated farm.
  Both runs use the compiled DP5 at the default rtol 1e-6 on different state vectors
  (different error norms, so different steps), each within ~0.07 mHz of the exact solution
  (bench_accuracy.py): frequency within 0.2 mHz, P_wind within 1e-3 MW, pitch within
  1e-3 deg (measured: 0.013 mHz, 7e-5 MW, 1e-4 deg on 120 s);
* the three paths (fast, fused nlsys, interconnect) on a short run with a different wind at
  each turbine, with test_fused.py's tolerances (fused vs interconnect 1e-9, fast vs fused
  2e-6 of max(1, |x|)).
"""

from __future__ import annotations

import numpy as np
import pytest

from wtcontrol.core.params import ParameterError
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import CoherentWind, reference_series
from wtcontrol.simulation import SolverPolicy, simulate

N = 3  # turbines in the tests (compile time does not grow with n; run time does)


def _scale(x):
    return max(1.0, float(np.max(np.abs(x))))


@pytest.mark.parametrize("reg", ["mppt", "f-reg", "p-reg", "c-reg"])
@pytest.mark.parametrize("v", [7.0, 11.0, 14.0])  # partial load, speed limit, full load
def test_equilibrium_equals_aggregated(reg, v):
    ind = build_island(regulator=reg, farm="individual", n_turbines=N)
    agg = build_island(regulator=reg)
    x_i, op_i = ind.equilibrium({**{f"t{k}_v": v for k in range(1, N + 1)}, "P_load": 203.0},
                                ind.params)
    x_a, op_a = agg.equilibrium({"v": v, "P_load": 203.0}, agg.params)
    fb = ind.meta["farm_block"]
    for name, xa in zip(agg.state_names, x_a, strict=True):
        if name in fb.turbine_states:
            for k in range(1, N + 1):
                xi = x_i[ind.state_index(fb.state_name(k, name))]
                assert xi == pytest.approx(xa, rel=0, abs=1e-9 * max(1.0, abs(xa))), (name, k)
        else:
            xi = x_i[ind.state_index(name)]
            assert xi == pytest.approx(xa, rel=0, abs=1e-9 * max(1.0, abs(xa))), name
    assert op_i["P_wind"] == pytest.approx(op_a["P_wind"], rel=1e-9)
    # and the right-hand side is zero there: the run starts flat
    u = np.array([v] * N + [203.0])
    p = ind.layout.pack_params(ind.params)
    dx = np.empty(ind.layout.nx)
    ind.eval_rhs(x_i, u, p, np.zeros(ind.layout.nw), dx)
    assert np.max(np.abs(dx)) < 1e-9


#: the farms' power may differ by [MW] (the two systems take different steps, so this is two
#: integration errors: the fast path's worst power error against DOP853 is 0.0016 % of
#: rating, ~1e-3 MW on 60 MW, benchmarks/bench_accuracy.py)
P_WIND_TOL = 2e-3


@pytest.mark.parametrize("reg", ["mppt", "c-reg"])  # c-reg reads f and its own P_set
def test_one_wind_at_every_turbine_is_the_aggregated_farm(reg):
    wind = reference_series("normal", duration=120.0)
    ind = build_island(regulator=reg, farm="individual", n_turbines=N)
    agg = build_island(regulator=reg)
    ri = simulate(ind, island_inputs(ind, wind), 120.0)
    ra = simulate(agg, island_inputs(agg, wind), 120.0)
    assert ri.ok and ra.ok
    assert np.max(np.abs(ri["f_Hz"] - ra["f_Hz"])) < 2e-4
    assert np.max(np.abs(ri["P_wind"] - ra["P_wind"])) < P_WIND_TOL
    for k in range(1, N + 1):
        assert np.max(np.abs(ri[f"t{k}_beta"] - ra["beta"])) < 1e-3
    # and it is not trivially so: the wind moves the frequency by far more than the bound
    assert np.ptp(ra["f_Hz"]) > 0.05


def test_large_farm_with_the_block_step_cap_is_the_aggregated_farm(monkeypatch):
    """As above with 10 turbines (90 states): the step cap from the Jacobian's diagonal
    blocks (``simulation.run._stable_step``, systems of 64 states or more) is used, and the
    run stays within the same bounds of the aggregated farm."""
    from wtcontrol.simulation import run as srun

    used = []
    orig = srun._block_eigvals

    def spy(*a, **k):
        ev = orig(*a, **k)
        used.append(ev is not None)
        return ev

    monkeypatch.setattr(srun, "_block_eigvals", spy)
    n = 10
    wind = reference_series("normal", duration=120.0)
    ind = build_island(regulator="c-reg", farm="individual", n_turbines=n)
    agg = build_island(regulator="c-reg")
    ri = simulate(ind, island_inputs(ind, wind), 120.0)
    ra = simulate(agg, island_inputs(agg, wind), 120.0)
    assert ri.ok and ra.ok and used and all(used)
    assert np.max(np.abs(ri["f_Hz"] - ra["f_Hz"])) < 2e-4
    assert np.max(np.abs(ri["P_wind"] - ra["P_wind"])) < P_WIND_TOL
    for k in range(1, n + 1):
        assert np.max(np.abs(ri[f"t{k}_beta"] - ra["beta"])) < 1e-3


def _diverse_wind(t_end: float) -> CoherentWind:
    t = np.arange(0.0, t_end + 1.0)
    rot = np.column_stack([9.0 + 2.5 * np.sin(t / (2.0 + k)) + 0.5 * k for k in range(N)])
    return CoherentWind(t, rot, "test: three different sine winds, one crossing rated")


def test_three_paths_agree():
    asm = build_island(regulator="c-reg", farm="individual", n_turbines=N)
    inputs = island_inputs(asm, _diverse_wind(8.0))
    ref = simulate(asm, inputs, 8.0, path="interconnect")
    fused = simulate(asm, inputs, 8.0, path="fused")
    fast = simulate(asm, inputs, 8.0, path="fast", policy=SolverPolicy(rtol=1e-10, atol=1e-12))
    fused_t = simulate(asm, inputs, 8.0, path="fused", policy=SolverPolicy(rtol=1e-9,
                                                                            atol=1e-11))
    assert ref.ok and fused.ok and fast.ok and fused_t.ok
    for name in asm.state_names:
        np.testing.assert_allclose(fused[name], ref[name], rtol=0,
                                   atol=1e-9 * _scale(ref[name]), err_msg=name)
        np.testing.assert_allclose(fast[name], fused_t[name], rtol=0,
                                   atol=2e-6 * _scale(fused_t[name]), err_msg=name)
    # the turbines did see different winds
    assert np.ptp(fast["t1_P_g"] - fast["t3_P_g"]) > 0.01


def test_inputs_and_outputs():
    asm = build_island(regulator="f-reg", farm="individual", n_turbines=N)
    assert asm.inputs[:N] == [f"t{k}_v" for k in range(1, N + 1)]
    assert "f" not in asm.inputs  # the island's own frequency, from the bus
    cw = _diverse_wind(4.0)
    inp = island_inputs(asm, cw)
    for k in range(N):
        np.testing.assert_array_equal(inp[f"t{k + 1}_v"][1], cw.rotor[:, k])
    with pytest.raises(ParameterError, match="2 wind inputs for 3"):
        island_inputs(asm, [8.0, 9.0])
    bad = CoherentWind(cw.t, cw.rotor[:, :2], "two")
    with pytest.raises(ParameterError, match="2 turbines, the farm 3"):
        island_inputs(asm, bad)
    # the aggregated farm takes a coherent field's mean
    agg = build_island()
    np.testing.assert_allclose(island_inputs(agg, cw)["v"][1], cw.farm)


def test_monitor_names_the_turbine():
    asm = build_island(farm="individual", n_turbines=N)
    t = np.array([0.0, 2.0, 4.0])
    wind = [8.0, (t, np.array([8.0, 8.0, 1.0])), 8.0]  # turbine 2 falls below cut-in
    res = simulate(asm, island_inputs(asm, wind), 4.0)
    assert res.status == "shutdown"
    assert "turbine 2" in res.events[0]["message"]
    assert res.events[0]["t"] == pytest.approx(2.0 + 2.0 * 6.0 / 7.0, abs=1e-6)


@pytest.mark.parametrize("kw, match", [
    (dict(farm="single"), "farm = 'single'"),
    (dict(farm="individual", n_turbines=0), "n_turbines = 0"),
    (dict(farm="individual", n_turbines=2.5), "n_turbines = 2.5"),
    (dict(n_turbines=5), "n_turbines belongs to farm='individual'"),
])
def test_bad_arguments(kw, match):
    with pytest.raises(ParameterError, match=match):
        build_island(**kw)


def test_user_regulator_refused():
    import control as ct

    with pytest.raises(ParameterError, match="not a user's regulator"):
        build_island(regulator=ct.tf([1.0], [1.0, 1.0], inputs="f", outputs="P_aux"),
                     farm="individual", n_turbines=2)


def test_scratch_kernels_equal_the_plain_python_layout():
    """The farm's update reads the turbines' work vectors its output kernel left in the
    block's scratch (BlockSpec.scratch), so each turbine's outputs are evaluated once per
    right-hand side: the generated module (rhs_c, outputs) and the plain-Python layout
    (rhs_into, outputs_into, as the linearisation and the no-JIT path use them) give the
    same dx/dt and signals, bit for bit up to rounding (1e-12 of max(1, |dx|)), at a state
    away from equilibrium with a different wind at each turbine."""
    asm = build_island(regulator="c-reg", farm="individual", n_turbines=N)
    inputs = island_inputs(asm, _diverse_wind(8.0))
    res = simulate(asm, inputs, 8.0)
    assert res.ok
    lay = asm.layout
    x = np.array([res.states[n][-1] for n in asm.state_names])
    x = x * (1.0 + 1e-3 * np.sin(np.arange(x.size)))  # off the trajectory
    u = np.array([res[n][-1] for n in asm.inputs], dtype=float)
    p = lay.pack_params(res.params)
    dx_c, dx_py = np.empty(lay.nx), np.empty(lay.nx)
    w_c, w_py = np.zeros(lay.nw), np.zeros(lay.nw)
    asm.fast.rhs_c(x, u, p, w_c, dx_c)
    lay.rhs_into(x, u, p, w_py, dx_py)
    np.testing.assert_allclose(dx_c, dx_py, rtol=0, atol=1e-12 * _scale(dx_py))
    # the right-hand side fills the signals some block reads (the farm's rhs_output: the
    # turbines' signals stay in its scratch, P_wind is copied out); the output kernel
    # fills every signal
    read = sorted({src for sl in lay.slots for src in sl.srcs})
    assert lay.sig_index["P_wind"] in read and lay.sig_index["t1_omega"] not in read
    np.testing.assert_allclose(w_c[read], w_py[read], rtol=0, atol=1e-12 * _scale(w_py[read]))
    w_o = np.zeros(lay.nw)
    asm.fast.outputs(x, u, p, w_o)
    np.testing.assert_allclose(w_o[:lay.nsig], w_py[:lay.nsig], rtol=0,
                               atol=1e-12 * _scale(w_py[:lay.nsig]))
    # and the farm's update did not evaluate stale scratch: a second evaluation at another
    # state from a cleared work vector gives that state's derivative
    x2 = x * (1.0 + 1e-3 * np.cos(np.arange(x.size)))
    dx_a, dx_b = np.empty(lay.nx), np.empty(lay.nx)
    asm.fast.rhs_c(x2, u, p, w_c, dx_a)
    asm.fast.rhs_c(x2, u, p, np.zeros(lay.nw), dx_b)
    np.testing.assert_array_equal(dx_a, dx_b)
    assert np.max(np.abs(dx_a - dx_c)) > 1e-6  # the states differ enough to matter


def test_rhs_output_only_where_no_block_reads_the_other_outputs():
    """The farm's right-hand side calls its ``rhs_output`` (the turbines' work vectors and
    ``P_wind``, not the copies of their signals), its output kernel the full one; a spec
    that names an output it cannot write, or an rhs_output without scratch, is refused."""
    from dataclasses import replace

    from wtcontrol.engine.spec import spec_of

    asm = build_island(regulator="f-reg", farm="individual", n_turbines=N)
    src = asm.layout.source()
    rhs = src[src.index("def rhs_c"):src.index("def updates")]
    out = src[src.index("def outputs("):src.index("def rhs_c")]
    # each kernel's statements follow a comment naming it (engine.layout._Kernels)
    assert ".farm_output_rhs\n" in rhs and ".farm_output\n" not in rhs
    assert ".farm_output\n" in out and ".farm_output_rhs\n" not in out
    spec = spec_of(next(b for b in asm.blocks if spec_of(b).name == "farm"))
    assert spec.outputs[spec.rhs_outputs[0]] == "P_wind"
    with pytest.raises(ValueError, match="not indices"):
        replace(spec, rhs_outputs=(len(spec.outputs),))
    with pytest.raises(ValueError, match="rhs_output is for a block with scratch"):
        replace(spec, scratch=0)


def test_output_grid_reads_the_turbines_signals_where_the_rhs_leaves_them():
    """The output grid runs the right-hand side's output statements (the farm's
    ``farm_output_rhs``) and reads each turbine's signals in its work vector
    (``BlockSpec.rhs_output_at``): every signal at every time equal, bit for bit, to the
    generated full output kernel's (``outputs``, which copies them into the farm's
    outputs) at the same state and inputs; a spec whose rhs_output_at is not one index per
    output is refused."""
    from dataclasses import replace

    from wtcontrol.engine.interp import interp_rows
    from wtcontrol.engine.spec import spec_of
    from wtcontrol.simulation.run import prepare_inputs

    asm = build_island(regulator="c-reg", farm="individual", n_turbines=N)
    inputs = island_inputs(asm, _diverse_wind(8.0))
    res = simulate(asm, inputs, 8.0)
    src = asm.layout.source()
    grid = src[src.index("def outputs_grid_into"):]
    assert ".farm_output_rhs\n" in grid and ".farm_output\n" not in grid
    lay = asm.layout
    tu, U, _ = prepare_inputs(asm, inputs, 8.0)
    p = lay.pack_params(res.params)
    X = np.ascontiguousarray(res.x)
    sig = np.arange(lay.nsig, dtype=np.int64)
    Y = asm.outputs_grid(res.t, X, tu, U, p, sig)
    w, u = np.zeros(lay.nw), np.empty(U.shape[0])
    for k in range(0, res.t.size, 7):
        interp_rows(float(res.t[k]), tu, U, u)
        asm.fast.module.outputs(X[:, k].copy(), u, p, w)  # the generated output kernel
        np.testing.assert_array_equal(Y[:, k], w[:lay.nsig])
    # the result's signals are the grid's
    np.testing.assert_array_equal(res["t2_omega"], Y[lay.sig_index["t2_omega"]])
    spec = spec_of(next(b for b in asm.blocks if spec_of(b).name == "farm"))
    assert len(spec.rhs_output_at) == len(spec.outputs)
    with pytest.raises(ValueError, match="rhs_output_at needs"):
        replace(spec, rhs_output_at=spec.rhs_output_at[:-1])
    with pytest.raises(ValueError, match="rhs_output_at needs"):
        replace(spec, rhs_output_at=(len(spec.outputs) + spec.scratch,) * len(spec.outputs))


def test_farm_kernels_on_strided_arrays_and_the_wrong_sizes():
    """The farm's kernels take their arrays as views of the layout's sizes
    (``wtcontrol.models.farm._window``): a strided state (a column of a matrix, as
    python-control's and scipy's callers may hand in) gives every signal and derivative
    bit for bit as its contiguous copy, and an array of another size than the layout's is
    an AssemblyError naming the farm's kernel, not a read past its end."""
    from wtcontrol.engine.interp import interp_rows
    from wtcontrol.engine.layout import AssemblyError
    from wtcontrol.engine.spec import spec_of
    from wtcontrol.simulation.run import prepare_inputs

    asm = build_island(regulator="c-reg", farm="individual", n_turbines=N)
    inputs = island_inputs(asm, _diverse_wind(8.0))
    res = simulate(asm, inputs, 8.0)
    lay = asm.layout
    tu, U, _ = prepare_inputs(asm, inputs, 8.0)
    p = lay.pack_params(res.params)
    u = np.empty(U.shape[0])
    interp_rows(float(res.t[-1]), tu, U, u)
    M = np.zeros((lay.nx, 3))
    M[:, 1] = res.x[:, -1] * (1.0 + 1e-3 * np.sin(np.arange(lay.nx)))  # off the trajectory
    x_strided = M[:, 1]  # every third value of M's memory
    assert not x_strided.flags.c_contiguous
    w_s, w_c = np.zeros(lay.nw), np.zeros(lay.nw)
    asm.fast.outputs(x_strided, u, p, w_s)
    asm.fast.outputs(np.ascontiguousarray(x_strided), u, p, w_c)
    np.testing.assert_array_equal(w_s, w_c)
    assert np.ptp(w_c[[lay.sig_index[f"t{k}_omega"] for k in range(1, N + 1)]]) > 0
    spec = spec_of(next(b for b in asm.blocks if spec_of(b).name == "farm"))
    nx, nu = len(spec.states), len(spec.inputs)
    pf = np.zeros(1)  # any parameters: the sizes are checked first
    y = np.zeros(len(spec.outputs) + spec.scratch)
    with pytest.raises(AssemblyError, match="farm's kernel"):
        spec.output(np.zeros(nx + 1), np.zeros(nu), pf, y)
    with pytest.raises(AssemblyError, match="farm's kernel"):
        spec.update(np.zeros(nx), np.zeros(spec.scratch - 1), pf, np.zeros(nx))
