"""simulation.prepare_inputs' sampling (vectorised, the same numbers)."""

from __future__ import annotations

import numpy as np

from wtcontrol.simulation.run import _sample


def _sample_loop(t, v, tu):
    """The per-sample loop that _sample replaced (the reference for this test)."""
    out = np.empty(tu.size)
    first_dup = np.r_[np.diff(tu) == 0, False]
    for k, s in enumerate(tu):
        if first_dup[k]:
            i = int(np.searchsorted(t, s, side="left"))
        else:
            i = int(np.searchsorted(t, s, side="right")) - 1
        if 0 <= i < t.size and t[i] == s:
            out[k] = v[i]
        else:
            out[k] = np.interp(s, t, v)
    return out


def test_vectorised_sampling_equals_the_loop():
    """Random step series and grids with held (duplicated) times at jumps, samples outside
    the series and between its points: bit-identical to the loop."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        t = np.sort(rng.integers(0, 20, size=rng.integers(2, 15)).astype(float))
        v = rng.normal(size=t.size)
        tu = np.sort(np.r_[rng.integers(-2, 23, size=rng.integers(2, 30)).astype(float),
                           rng.uniform(-1.0, 21.0, 5)])
        np.testing.assert_array_equal(_sample(t, v, tu), _sample_loop(t, v, tu))


def test_a_jump_keeps_left_and_right_limits():
    t = np.array([0.0, 5.0, 5.0, 10.0])
    v = np.array([1.0, 1.0, 3.0, 3.0])
    tu = np.array([0.0, 2.5, 5.0, 5.0, 7.5, 10.0])
    np.testing.assert_array_equal(_sample(t, v, tu), [1.0, 1.0, 1.0, 3.0, 3.0, 3.0])


def test_samples_on_the_series_own_times_and_shared_positions():
    """A grid made of the series' own times (every time exact: its sample taken as it is)
    and several series on the same times sharing one search (as the individual farm's
    turbine winds do in ``prepare_inputs``): bit-identical to the loop, a jump included."""
    from wtcontrol.models.island import build_island
    from wtcontrol.simulation.run import prepare_inputs

    rng = np.random.default_rng(11)
    for _ in range(100):
        t = np.unique(rng.uniform(0.0, 20.0, size=rng.integers(2, 15)))
        v = rng.normal(size=t.size)
        tu = np.sort(np.r_[rng.choice(t, size=rng.integers(2, 2 * t.size)), t[:1]])
        np.testing.assert_array_equal(_sample(t, v, tu), _sample_loop(t, v, tu))
    asm = build_island(farm="individual", n_turbines=3)
    t = np.arange(0.0, 11.0)
    winds = {f"t{k}_v": (t.copy(), 8.0 + rng.normal(size=t.size)) for k in (1, 2, 3)}
    steps = {"steps": [(0.0, 10.0), (4.0, 12.0)]}
    tu, U, breaks = prepare_inputs(asm, {**winds, "P_load": steps}, 10.0)
    assert breaks == [4.0] and np.count_nonzero(tu == 4.0) == 2
    for i, name in enumerate(asm.inputs):
        if name in winds:
            np.testing.assert_array_equal(U[i], _sample_loop(*winds[name], tu))
    np.testing.assert_array_equal(U[asm.inputs.index("P_load"), tu == 4.0], [10.0, 12.0])


def test_kept_samplings_are_the_samplings():
    """prepare_inputs keeps the sampling of numbers and read-only series (a sweep's cases
    of one wind): the next call with the same series object, numbers and end time gets
    copies of the same arrays (a caller changing them changes nothing kept); a pair of
    arrays, steps, a writeable series, another series object or another number (-0.0 is
    not 0.0) is sampled for itself; the store stays small."""
    from dataclasses import dataclass

    from wtcontrol.models.island import build_island
    from wtcontrol.models.wind import WindSeries
    from wtcontrol.simulation import run as srun

    asm = build_island()
    t = np.arange(0.0, 31.0)
    w = WindSeries(t, 8.0 + 0.1 * np.sin(t), "w", "test")
    first = srun.prepare_inputs(asm, {"v": w, "P_load": 200.0}, 30.0)
    ref = srun._prepare_inputs(asm, {"v": w, "P_load": 200.0}, 30.0)
    for got in (first, srun.prepare_inputs(asm, {"v": w, "P_load": 200.0}, 30.0)):
        np.testing.assert_array_equal(got[0], ref[0])
        np.testing.assert_array_equal(got[1], ref[1])
        assert got[2] == ref[2]
    first[1][:] = -1.0  # the caller's copy
    again = srun.prepare_inputs(asm, {"v": w, "P_load": 200.0}, 30.0)
    np.testing.assert_array_equal(again[1], ref[1])
    assert srun._prepared_key(asm, {"v": w, "P_load": 200.0}, 30.0) is not None
    assert srun._prepared_key(asm, {"v": w, "P_load": 0.0}, 30.0) != \
        srun._prepared_key(asm, {"v": w, "P_load": -0.0}, 30.0)
    w2 = WindSeries(t, 9.0 + 0.1 * np.sin(t), "w", "test")  # other values, own key
    np.testing.assert_array_equal(srun.prepare_inputs(asm, {"v": w2, "P_load": 200.0},
                                                      30.0)[1][0], w2.v[:31])

    @dataclass
    class Open:  # a series whose arrays may change: never kept
        t: np.ndarray
        v: np.ndarray

    for v in ((t, w.v.copy()), {"steps": [(0.0, 8.0)]}, Open(t, w.v.copy())):
        assert srun._prepared_key(asm, {"v": v, "P_load": 200.0}, 30.0) is None
    opened = Open(t, w.v.copy())
    srun.prepare_inputs(asm, {"v": opened, "P_load": 200.0}, 30.0)
    opened.v[:] = 5.0
    assert np.all(srun.prepare_inputs(asm, {"v": opened, "P_load": 200.0}, 30.0)[1][0] == 5.0)
    for k in range(2 * srun._PREPARED_SIZE):
        srun.prepare_inputs(asm, {"v": w, "P_load": 100.0 + k}, 30.0)
    assert len(srun._PREPARED) <= srun._PREPARED_SIZE
