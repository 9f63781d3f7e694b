"""Cold and warm start of a new user's first commands.

Each command runs in a fresh Python process: *cold* with an empty ``WTCONTROL_CACHE`` (a
new user, or the first run after any source edit: every numba kernel compiles), *warm*
right after in the same cache (the kernels load from numba's on-disk cache).

Commands timed (wall clock of the whole process, imports included):

* ``island``: the first 600-s island run (f-reg, 22 %, reference normal wind) on the fast
  path -- ``build_island`` + ``simulate``;
* ``demo``: ``wtcontrol demo --quick`` (Sec. 5.2, one turbine; ``--full`` for the
  1200-s demonstration);
* ``reproduce`` (only with ``--only reproduce``: minutes): ``wtcontrol reproduce --out DIR``
  (``--quick`` unless ``--full``) with the user cache of finished results off
  (``WTCONTROL_RESULT_CACHE=0``), so that every case runs; its CPU time is that of the
  whole process tree (the command, the shared workers, their forkserver and the helper,
  polled with ``psutil``: the workers are not the command's reaped children).

Each cold run is made twice: as a new user's (BS23 compiling in a helper process beside
the system's right-hand side, and each generated module compiled by one process at a time
while the others wait for it, :mod:`wtcontrol.runtime.precompile`) and, as the baseline,
without either (``WTCONTROL_PRECOMPILE=0``: every process compiles what it needs itself).

    python benchmarks/bench_cold.py [--full] [--only island|demo|reproduce] [--repeat N]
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
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.simulation import simulate
from wtcontrol.models.wind import reference_series
asm = build_island(regulator="f-reg", case="22%")
res = simulate(asm, island_inputs(asm, reference_series("normal")), 600.0)
assert res.ok, res.status
"""


def _run(argv: list[str], cache: str, cwd: str, env: dict | None = None
         ) -> tuple[float, float]:
    """(wall [s], CPU [s]) of one fresh process and its children (the CPU time is steadier
    on a shared machine)."""
    env = {**os.environ, **(env or {}), "WTCONTROL_CACHE": cache}
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def _run_tree(argv: list[str], cache: str, cwd: str, env: dict | None = None
              ) -> tuple[float, float]:
    """(wall [s], CPU [s]) of one fresh process and every descendant, polled every 0.2 s
    with ``psutil`` (a worker started through a forkserver is not reaped by the command,
    so its CPU time is not in ``RUSAGE_CHILDREN``)."""
    import psutil

    env = {**os.environ, **(env or {}), "WTCONTROL_CACHE": cache}
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, env=env, cwd=cwd, stdout=subprocess.DEVNULL)
    root = psutil.Process(proc.pid)
    cpu: dict[tuple[int, float], float] = {}
    while proc.poll() is None:
        try:
            procs = [root, *root.children(recursive=True)]
        except psutil.NoSuchProcess:
            break
        for p in procs:
            try:
                t = p.cpu_times()
                cpu[(p.pid, p.create_time())] = t.user + t.system
            except psutil.Error:
                pass
        time.sleep(0.2)
    wall = time.perf_counter() - t0
    if proc.wait() != 0:
        raise subprocess.CalledProcessError(proc.returncode, argv)
    return wall, sum(cpu.values())


def _cold(argv: list[str], env: dict | None = None, tree: bool = False
          ) -> tuple[float, float, float, float]:
    run = _run_tree if tree else _run
    with tempfile.TemporaryDirectory(prefix="wtcontrol_cold_") as tmp:
        cache = os.path.join(tmp, "cache")
        cold, cold_cpu = run(argv, cache, tmp, env)
        warm, warm_cpu = run(argv, cache, tmp, env)
    return cold, cold_cpu, warm, warm_cpu


def main(full: bool = False, only: str | None = None, repeat: int = 1
         ) -> dict[str, dict[str, float]]:
    cli = os.path.join(os.path.dirname(sys.executable), "wtcontrol")
    cmds = {"island": [sys.executable, "-c", ISLAND],
            "demo": [cli, "demo", "--out", "demo_out", *([] if full else ["--quick"])],
            "reproduce": [cli, "reproduce", "--out", "out", "--no-progress",
                          *([] if full else ["--quick"])]}
    rows = {}
    for name, argv in cmds.items():
        if (only and name != only) or (name == "reproduce" and only != name):
            continue
        extra = {"WTCONTROL_RESULT_CACHE": "0"} if name == "reproduce" else {}
        runs: dict[str, list] = {"helper": [], "one process": []}
        for k in range(repeat):
            # alternate the order: the machine's speed drifts within minutes
            order = ["helper", "one process"] if k % 2 == 0 else ["one process", "helper"]
            for how in order:
                env = {**extra, **({"WTCONTROL_PRECOMPILE": "0"} if how == "one process"
                                   else {})}
                runs[how].append(_cold(argv, env, tree=name == "reproduce"))
        best = {how: min(r, key=lambda v: v[0]) for how, r in runs.items()}
        cold, cold_cpu, warm, warm_cpu = best["helper"]
        base = best["one process"]
        rows[name] = {"cold_s": cold, "warm_s": warm, "cold_cpu_s": cold_cpu,
                      "warm_cpu_s": warm_cpu, "cold_one_process_s": base[0],
                      "cold_one_process_cpu_s": base[1]}
        print(f"{name:8s} cold (empty WTCONTROL_CACHE) {cold:5.1f} s wall, {cold_cpu:5.1f} s "
              f"CPU; warm {warm:4.1f} s wall, {warm_cpu:4.1f} s CPU")
        print(f"{'':8s} baseline, each process compiling for itself (WTCONTROL_PRECOMPILE=0):"
              f" cold {base[0]:5.1f} s wall, {base[1]:5.1f} s CPU -> {cold / base[0]:.2f}x"
              + (f"  (best of {repeat} each; all cold walls: helper "
                 + ", ".join(f"{r[0]:.1f}" for r in runs["helper"]) + "; one process "
                 + ", ".join(f"{r[0]:.1f}" for r in runs["one process"]) + ")"
                 if repeat > 1 else ""))
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true",
                    help="the full 1200-s demo; the full reproduction")
    ap.add_argument("--only", choices=["island", "demo", "reproduce"], default=None)
    ap.add_argument("--repeat", type=int, default=1,
                    help="cold runs of each kind, alternating (default 1)")
    a = ap.parse_args()
    if a.repeat < 1:
        ap.error(f"--repeat must be at least 1, got {a.repeat}")
    main(a.full, a.only, a.repeat)
