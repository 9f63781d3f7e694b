"""The explicit integrators' step cap (``simulation.run._stable_step``) of large systems from
the Jacobian's diagonal blocks.

Checks, with their tolerances:

* the 20-turbine individual farm (214 states, c-reg: every turbine reads the island's
  frequency): the cap from the blocks is used, within 1e-3 (relative) of the cap from all
  eigenvalues and never above it by more.  1e-3 is 50 times inside the 5 % margin of the
  cap's safety factor (``CAP_SAFETY``, 0.95: a cap that far off still starts every step
  inside the stability region); measured ~1e-5;
* the same Jacobian with the turbines' frequency coupling made strong (its column times
  100): the full eigenvalues, the same float as computing them directly;
* a matrix without the block structure (dense): the full eigenvalues, the same float;
* the aggregated island (27 states): the full eigenvalues, the same float, and the block
  search is never entered.
"""

from __future__ import annotations

import numpy as np
import pytest

from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import reference_series
from wtcontrol.simulation import run as srun
from wtcontrol.simulation import simulate


def _jacobians(asm, monkeypatch, t_end=5.0):
    """The Jacobians the run's step cap is computed from (one per segment start)."""
    seen = []
    orig = srun._stable_step

    def grab(J, *a, **k):
        seen.append(np.array(J))
        return orig(J, *a, **k)

    monkeypatch.setattr(srun, "_stable_step", grab)
    wind = reference_series("normal", duration=t_end)
    res = simulate(asm, island_inputs(asm, wind), t_end)
    monkeypatch.setattr(srun, "_stable_step", orig)
    assert res.ok and res.meta["solver"]["method"] == "BS23"
    return seen


def _full_cap(J, method="BS23"):
    """The cap from all eigenvalues, computed as ``_stable_step`` does (one BLAS thread)."""
    with srun._blas_controller().limit(limits=1, user_api="blas"):
        ev = np.linalg.eigvals(J)
    return srun._cap_of(ev, srun.CAP_SAFETY, method)[0]


@pytest.fixture(scope="module")
def farm20():
    return build_island(regulator="c-reg", case="36%", farm="individual", n_turbines=20)


def test_farm_cap_from_the_blocks_is_the_full_cap(farm20, monkeypatch):
    (J,) = _jacobians(farm20, monkeypatch)
    assert J.shape == (214, 214)  # 20 turbines of 10 states (c-reg), the island 14
    lab = srun._diagonal_blocks(J)
    assert lab is not None
    sizes = np.bincount(lab)
    assert sizes.size == 21 and sorted(sizes)[-1] == 14  # 20 turbines and the island
    assert srun._block_eigvals(J, srun.CAP_SAFETY, "BS23") is not None  # the blocks are used
    cap, full = srun._stable_step(J, method="BS23"), _full_cap(J)
    assert abs(cap - full) <= 1e-3 * full
    assert cap <= full * (1 + 1e-3)
    # and the coupling is there: every turbine reads the frequency
    f = farm20.state_index("bus_f")
    assert np.count_nonzero(J[:, f]) > 20


def test_strong_coupling_takes_the_full_eigenvalues(farm20, monkeypatch):
    (J,) = _jacobians(farm20, monkeypatch)
    f = farm20.state_index("bus_f")
    strong = J.copy()
    strong[:, f] *= 100.0
    strong[f, f] = J[f, f]
    assert srun._diagonal_blocks(strong) is not None  # the same structure ...
    assert srun._block_eigvals(strong, srun.CAP_SAFETY, "BS23") is None  # ... but not weakly coupled
    assert srun._stable_step(strong, method="BS23") == _full_cap(strong)


def test_no_block_structure_takes_the_full_eigenvalues():
    rng = np.random.default_rng(7)
    J = rng.standard_normal((80, 80)) - 12.0 * np.eye(80)
    assert srun._diagonal_blocks(J) is None
    assert srun._stable_step(J, method="BS23") == _full_cap(J)
    assert srun._stable_step(J, method="DP5") == _full_cap(J, "DP5")


def test_aggregated_island_cap_is_the_full_one(monkeypatch):
    isl = build_island(regulator="c-reg")
    (J,) = _jacobians(isl, monkeypatch)
    assert J.shape[0] < 64

    def never(*a, **k):
        raise AssertionError("the block search on a small system")

    monkeypatch.setattr(srun, "_block_eigvals", never)
    assert srun._stable_step(J, method="BS23") == srun._cap_of(
        np.linalg.eigvals(J), srun.CAP_SAFETY, "BS23")[0]
