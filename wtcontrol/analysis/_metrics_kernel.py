"""One compiled pass over a run's traces for :func:`wtcontrol.analysis.metrics.summary`.

The same floats as the numpy functions of :mod:`wtcontrol.analysis.metrics`, bit for bit:
every element-wise expression is written in numpy's order of operations (``0.5 * (b + a) *
dt`` as ``(0.5 * (b + a)) * dt``), every sum is numpy's pairwise summation (:func:`_pairwise`,
the algorithm of ``np.add.reduce`` on a contiguous float64 array: eight accumulators over
blocks of at most 128 values, halves above, added to the reduction's initial 0.0), the
standard deviation is ``np.std``'s two passes, the RoCoF grid's resampling is ``np.interp``'s
formula.  Only the RoCoF's sliding-window slopes are left to numpy where it matters: their
largest magnitude is found here, and the few windows that can hold numpy's largest one
(within a bound on the rounding of any order of summation, :func:`summary_pass`) are given
back to be computed by ``np.correlate`` itself -- whose dot products may be BLAS's.

:func:`agrees` checks the pass against numpy once per process on test arrays (numpy could
change its summation); :func:`wtcontrol.analysis.metrics.summary` uses the pass only when
it does, and only once it is compiled (:func:`ready`: at once when the cache holds it, else
after the summaries of a long sweep -- a short run does not pay the compilation).
Imported only when a summary is made: the analysis layer's other functions do not load
numba.
"""

from __future__ import annotations

import math

import numpy as np

from ..runtime.jit import JIT, kernel

#: numpy's block size of the pairwise summation (``PW_BLOCKSIZE`` in numpy's loops)
_PW_BLOCK = 128


@kernel
def _block_sum(a, lo, n):  # pragma: no cover - compiled (the Python function runs without JIT)
    """numpy's ``pairwise_sum`` of ``a[lo:lo + n]`` for ``n`` <= 128: in order below 8,
    else eight accumulators, combined as a tree, then the rest in order."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    m = n - n % 8
    i = 8
    while i < m:
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@kernel
def _pairwise(a, lo, n):  # pragma: no cover - compiled
    """Sum of ``a[lo:lo + n]`` by numpy's pairwise summation (``pairwise_sum`` of numpy's
    float loops: above 128 values the sum of the two halves, the first half's length cut
    down to a multiple of 8), without the reduction's initial 0.0 (:func:`_np_sum` adds
    it).  The recursion walked with a stack of its own (numba's disk cache does not load a
    recursive function)."""
    if n <= _PW_BLOCK:
        return _block_sum(a, lo, n)
    # the calls still open: their start, length and how many halves are summed (0-2)
    los = np.empty(64, dtype=np.int64)
    ns = np.empty(64, dtype=np.int64)
    stage = np.zeros(64, dtype=np.int64)
    sums = np.empty(64)  # the halves' sums waiting for their sibling
    top, nsum = 0, 0
    los[0], ns[0], stage[0] = lo, n, 0
    while top >= 0:
        m = ns[top]
        if m <= _PW_BLOCK:
            sums[nsum] = _block_sum(a, los[top], m)
            nsum += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if stage[top] == 0:  # the first half
            stage[top] = 1
            los[top + 1], ns[top + 1], stage[top + 1] = los[top], half, 0
            top += 1
        elif stage[top] == 1:  # the second half
            stage[top] = 2
            los[top + 1], ns[top + 1], stage[top + 1] = los[top] + half, m - half, 0
            top += 1
        else:  # both: their sum is this call's
            nsum -= 1
            sums[nsum - 1] = sums[nsum - 1] + sums[nsum]
            top -= 1
    return sums[0]


@kernel
def _np_sum(a):  # pragma: no cover - compiled
    """``np.sum(a)`` of a contiguous 1-D float64 array: the reduction's initial 0.0 plus
    the pairwise sum (``0.0 + s`` is ``s``, except that it turns -0.0 into 0.0)."""
    return 0.0 + _pairwise(a, 0, a.size)


@kernel
def _np_std(a, work):  # pragma: no cover - compiled
    """``np.std(a)`` (ddof 0): the pairwise mean, the squared deviations, their pairwise
    mean, its square root; ``work`` holds the squares."""
    n = a.size
    mean = _np_sum(a) / n
    for i in range(n):
        d = a[i] - mean
        work[i] = d * d
    return np.sqrt(_np_sum(work[:n]) / n)


@kernel
def _np_interp(x, xp, fp, out):  # pragma: no cover - compiled
    """``np.interp(x, xp, fp)`` for a finite increasing ``x`` and a strictly increasing ``xp`` (numpy's
    formula: the sample itself at a sample time, else ``slope * (x - xp[j]) + fp[j]`` with
    ``slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])``, the slopes made first as numpy
    makes them for as many samples as points or fewer; the end values outside)."""
    n = xp.size
    slopes = np.empty(n - 1)
    for j in range(n - 1):
        slopes[j] = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    j = 0
    for i in range(x.size):
        xv = x[i]
        if xv < xp[0]:
            out[i] = fp[0]
            continue
        if xv >= xp[n - 1]:
            out[i] = fp[n - 1]
            continue
        while xp[j + 1] <= xv:
            j += 1
        r = slopes[j] * (xv - xp[j]) + fp[j]
        if r != r:  # numpy's retry from the other end (an infinite slope)
            r = slopes[j] * (xv - xp[j + 1]) + fp[j + 1]
            if r != r and fp[j] == fp[j + 1]:
                r = fp[j]
        # at a sample time the sample itself (a select, not a branch: the grid's points
        # fall on sample times in no pattern the branch predictor learns)
        out[i] = fp[j] if xp[j] == xv else r
    return out


@kernel
def _frac_out(a, b, lo, hi):  # pragma: no cover - compiled
    """``_frac_above(a, b, hi) + _frac_below(a, b, lo)`` of :mod:`wtcontrol.analysis.metrics`
    for one segment a -> b."""
    above_a, above_b = a > hi, b > hi
    if above_a and above_b:
        up = 1.0
    elif above_a != above_b:
        x = (hi - a) / (b - a)
        x = x if x > 0.0 else 0.0  # np.clip(x, 0.0, 1.0): numpy's max, then min
        x = x if x < 1.0 else 1.0
        up = 1.0 - x if b > a else x
    else:
        up = 0.0
    below_a, below_b = a < lo, b < lo
    if below_a and below_b:
        down = 1.0
    elif below_a != below_b:
        ac, bc = -a, -b
        x = (-lo - ac) / (bc - ac)
        x = x if x > 0.0 else 0.0
        x = x if x < 1.0 else 1.0
        down = 1.0 - x if bc > ac else x
    else:
        down = 0.0
    return up + down


@kernel
def _abs_slopes(y, kern, out):  # pragma: no cover - compiled
    """``|sum_q y[i + q] kern[q]|`` of every window i into ``out``, the products summed from
    the first (a loop of its own, written out for rocof_max's 11 weights: the compiler
    keeps it simple)."""
    m = kern.size
    if m == 11:
        k0, k1, k2, k3, k4, k5 = kern[0], kern[1], kern[2], kern[3], kern[4], kern[5]
        k6, k7, k8, k9, k10 = kern[6], kern[7], kern[8], kern[9], kern[10]
        for i in range(out.size):
            s = 0.0 + y[i] * k0
            s += y[i + 1] * k1
            s += y[i + 2] * k2
            s += y[i + 3] * k3
            s += y[i + 4] * k4
            s += y[i + 5] * k5
            s += y[i + 6] * k6
            s += y[i + 7] * k7
            s += y[i + 8] * k8
            s += y[i + 9] * k9
            s += y[i + 10] * k10
            out[i] = abs(s)
    else:
        for i in range(out.size):
            s = 0.0
            for q in range(m):
                s += y[i + q] * kern[q]
            out[i] = abs(s)
    return out


@kernel
def _slope_candidates(y, kern, fabs):  # pragma: no cover - compiled
    """The windows of the regression ``kern`` over ``y`` whose |slope| may be numpy's
    largest (``np.max(np.abs(np.correlate(y, kern, "valid")))``), ``fabs`` bounding |y|
    to rounding (the largest |f| that ``y`` interpolates)."""
    m = kern.size
    slopes = _abs_slopes(y, kern, np.empty(y.size - m + 1))
    smax = 0.0
    for i in range(slopes.size):
        if slopes[i] > smax:
            smax = slopes[i]
    kabs = 0.0
    for q in range(m):
        kabs += abs(kern[q])
    # a sum of m rounded products in any order (numpy's, BLAS's, the loop above's) is
    # within gamma_m sum|y k| < m eps/2 sum|y k| (1 + 1e-15) of the exact sum (Higham,
    # Accuracy and Stability of Numerical Algorithms, 2nd ed., Sec. 3.1); B below is over
    # four times that (|y| <= 2 fabs, m + 1 for m, eps for eps/2): in every window the
    # slope here and numpy's differ by less than B / 2, so numpy's largest |slope| is in a
    # window where the one here is at least the largest here minus B (kept: within 4 B)
    bound = (m + 1) * 2.220446049250313e-16 * (2.0 * fabs) * kabs
    low = smax - 4.0 * bound
    count = 0
    for i in range(slopes.size):
        if slopes[i] >= low:
            count += 1
    cand = np.empty(count, dtype=np.int64)
    count = 0
    for i in range(slopes.size):
        if slopes[i] >= low:
            cand[count] = i
            count += 1
    return cand


@kernel
def summary_pass(t, f, p, b, lo, hi, n_grid, h, kern, ks):  # pragma: no cover - compiled
    """The metrics of :func:`wtcontrol.analysis.metrics._summary` in one pass.

    ``t``, ``f``, ``p``, ``b``: contiguous float64 arrays of one length (>= 2); ``lo``,
    ``hi``: the band; ``n_grid``, ``h``, ``kern``: the RoCoF grid's length and step and the
    regression's weights (``n_grid`` 0: no RoCoF); ``ks``: the ramps' windows in samples
    (0: none here).  Returns ``status`` (0; 1 for a non-finite value or a time that does
    not increase: the caller's numpy path raises its error), the first arg-min and arg-max
    of ``f``, the sums of the time outside the band, of the energy (MW s) and of the pitch
    travel, the standard deviations of ``f`` and ``p``, the largest pitch, the spread of
    the time steps (``np.ptp(np.diff(t))``), the RoCoF grid's samples ``y``, the windows
    whose slope may be numpy's largest in magnitude, and the largest ``|p[i + k] - p[i]|``
    of each ``k`` of ``ks``."""
    n = t.size
    y = np.empty(n_grid)
    cand = np.empty(0, dtype=np.int64)
    ramps = np.zeros(ks.size)
    out_terms = np.empty(n - 1)
    e_terms = np.empty(n - 1)
    travel = np.empty(n - 1)
    # one loop: the checks (a flag, no branch), the extremes, the time steps' spread and
    # the terms of the sums
    finite = (math.isfinite(t[0]) and math.isfinite(f[0]) and math.isfinite(p[0])
              and math.isfinite(b[0]))
    imin, imax = 0, 0
    fmin, fmax = f[0], f[0]
    bmax = b[0]
    dt0 = t[1] - t[0]
    dtmin, dtmax = dt0, dt0
    for i in range(n - 1):
        t1, f0, f1, p1, b1 = t[i + 1], f[i], f[i + 1], p[i + 1], b[i + 1]
        dt = t1 - t[i]
        finite &= (math.isfinite(t1) & math.isfinite(f1) & math.isfinite(p1)
                   & math.isfinite(b1) & (dt > 0.0))
        if f1 < fmin:
            fmin, imin = f1, i + 1
        if f1 > fmax:
            fmax, imax = f1, i + 1
        if b1 > bmax:
            bmax = b1
        dtmin = min(dtmin, dt)
        dtmax = max(dtmax, dt)
        out_terms[i] = _frac_out(f0, f1, lo, hi) * dt
        e_terms[i] = 0.5 * (p1 + p[i]) * dt
        travel[i] = abs(b1 - b[i])
    status = 0 if finite else 1
    if status:
        return (status, 0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, y, cand, ramps)
    outside = _np_sum(out_terms)
    energy = _np_sum(e_terms)
    pitch_travel = _np_sum(travel)
    work = np.empty(n)
    f_std = _np_std(f, work)
    p_std = _np_std(p, work)
    if n_grid > 0:
        grid = np.empty(n_grid)
        for i in range(n_grid):
            grid[i] = t[0] + h * float(i)
        _np_interp(grid, t, f, y)
        cand = _slope_candidates(y, kern, max(abs(fmin), abs(fmax)))
    for r in range(ks.size):
        k = ks[r]
        if k <= 0 or k >= n:
            continue
        best = 0.0
        for i in range(n - k):
            d = abs(p[i + k] - p[i])
            if d > best:
                best = d
        ramps[r] = best
    return (status, imin, imax, outside, energy, pitch_travel, f_std, p_std, bmax,
            dtmax - dtmin, y, cand, ramps)


_AGREES: list[bool] = []
#: summaries a process makes by numpy before it compiles the pass, while the cache does not
#: hold it (chosen: compiling it takes ~4 s of CPU on a cold cache and saves ~0.2 ms a
#: summary, so a process that has made this many is a long sweep -- the full robustness
#: map's workers make ~100 000 each -- that pays it back; a short run, a first reproduce's
#: few thousand runs, never compiles it)
COMPILE_AFTER = 10_000
#: the marker in ``<cache>/compiled`` (:mod:`wtcontrol.runtime.precompile`) that says this
#: cache holds the pass
MARKER = "metrics_pass"
_STATE: dict[str, object] = {"ready": None, "in_cache": None, "calls": 0}


def ready(compile_now: bool = False) -> bool:
    """Whether :func:`wtcontrol.analysis.metrics.summary` uses the compiled pass now.

    With the pass in the cache (its marker, written where it was first compiled) at once;
    else after :data:`COMPILE_AFTER` summaries in this process (or at once with
    ``compile_now``): then it compiles (one process at a time,
    :func:`wtcontrol.runtime.precompile.once`), is checked against numpy (:func:`agrees`)
    and marked.  The numpy path until then gives the same floats.

    Parameters
    ----------
    compile_now : bool
        Compile (or load) the pass now, whatever the count.

    Returns
    -------
    bool
        True when the pass is compiled and agrees with numpy here.
    """
    got = _STATE["ready"]
    if got is not None:
        return bool(got)
    if not JIT:
        _STATE["ready"] = False
        return False
    if not compile_now:
        if _STATE["in_cache"] is None:
            _STATE["in_cache"] = _in_cache()
        if not _STATE["in_cache"]:
            _STATE["calls"] = int(_STATE["calls"]) + 1
            if _STATE["calls"] <= COMPILE_AFTER:
                return False
    from ..runtime import precompile

    with precompile.once(MARKER):
        ok = agrees()
        if ok:  # the pass itself, on a short record with every part (RoCoF, ramps)
            t = np.arange(0.0, 4.0, 0.1)
            summary_pass(t, 50.0 + 0.01 * t, t, t, 49.9, 50.1, 21, 0.05, np.ones(11),
                         np.array([1, 5], dtype=np.int64))
    if ok:
        precompile.mark(MARKER)
    _STATE["ready"] = ok
    return ok


def _in_cache() -> bool:
    try:
        from ..runtime.cache import cache_dir

        return (cache_dir("compiled") / MARKER).exists()
    except OSError:  # pragma: no cover - no cache folder
        return False


def agrees() -> bool:
    """Whether the compiled pass gives numpy's floats here (checked once per process).

    The pairwise sum, the standard deviation and the resampling against ``np.sum``,
    ``np.std`` and ``np.interp`` on test arrays of the sizes that exercise every branch of
    numpy's summation (below 8, one block, several, a 600-s record's 6 001 samples):
    False without the JIT (the numpy path runs) or if any differs.

    Returns
    -------
    bool
        True when :func:`summary_pass` may replace the numpy functions.
    """
    if not _AGREES:
        ok = JIT
        if ok:
            rng = np.random.default_rng(12345)
            for n in (1, 5, 8, 13, 128, 129, 1000, 6001, 12001):
                a = 50.0 + rng.standard_normal(n) * 0.1
                if _np_sum(a) != np.sum(a) or _np_std(a, np.empty(n)) != np.std(a):
                    ok = False
            xp = np.sort(rng.uniform(0.0, 10.0, 200))
            fp = rng.standard_normal(200)
            x = np.linspace(-1.0, 11.0, 997)
            if not np.array_equal(_np_interp(x, xp, fp, np.empty(x.size)),
                                  np.interp(x, xp, fp)):
                ok = False
        _AGREES.append(bool(ok))
    return _AGREES[0]
