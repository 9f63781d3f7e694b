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
