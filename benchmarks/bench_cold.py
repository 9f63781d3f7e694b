"""Cold and warm start of a new user's first commands (issue 13, item 4).

Each command runs in a fresh Python process: *cold* with an empty ``WTCONTROL_CACHE`` (a
new user, or the first run after any source edit: every numba kernel compiles), *warm*
right after in the same cache (the kernels load from numba's on-disk cache).

Commands timed (wall clock of the whole process, imports included):

* ``island``: the first 600-s island run (f-reg, 22 %, reference normal wind) on the fast
  path -- ``build_island`` + ``simulate``;
* ``demo``: ``wtcontrol demo --quick`` (Sec. 5.2, one turbine; ``--full`` for the
  1200-s demonstration).

    python benchmarks/bench_cold.py [--full] [--only island|demo]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

ISLAND = """
from wtcontrol.island import build_island, island_inputs
from wtcontrol.simulation import simulate
from wtcontrol.wind import reference_series
asm = build_island(regulator="f-reg", case="22%")
res = simulate(asm, island_inputs(asm, reference_series("normal")), 600.0)
assert res.ok, res.status
"""


def _run(argv: list[str], cache: str, cwd: str) -> tuple[float, float]:
    """(wall [s], CPU [s]) of one fresh process (the CPU time is steadier on a shared
    machine)."""
    env = {**os.environ, "WTCONTROL_CACHE": cache}
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main(full: bool = False, only: str | None = None) -> dict[str, dict[str, float]]:
    cmds = {"island": [sys.executable, "-c", ISLAND],
            "demo": [os.path.join(os.path.dirname(sys.executable), "wtcontrol"), "demo", "--out", "demo_out",
                     *([] if full else ["--quick"])]}
    rows = {}
    for name, argv in cmds.items():
        if only and name != only:
            continue
        with tempfile.TemporaryDirectory(prefix="wtcontrol_cold_") as tmp:
            cache = os.path.join(tmp, "cache")
            cold, cold_cpu = _run(argv, cache, tmp)
            warm, warm_cpu = _run(argv, cache, tmp)
        rows[name] = {"cold_s": cold, "warm_s": warm, "cold_cpu_s": cold_cpu,
                      "warm_cpu_s": warm_cpu}
        print(f"{name:8s} cold (empty WTCONTROL_CACHE) {cold:5.1f} s wall, {cold_cpu:5.1f} s "
              f"CPU; warm {warm:4.1f} s wall, {warm_cpu:4.1f} s CPU")
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="the full 1200-s demo")
    ap.add_argument("--only", choices=["island", "demo"], default=None)
    a = ap.parse_args()
    main(a.full, a.only)
