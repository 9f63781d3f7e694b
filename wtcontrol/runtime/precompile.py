"""Compile the shared integrator in a second process on a cold cache.

A new user's first simulation compiles two large kernels one after the other: the system's
generated right-hand side (``rhs_c``, :mod:`wtcontrol.engine.fused`) and the integrator that runs it
(BS23, :mod:`wtcontrol.engine.integrators.bs23`, shared by every system).  Neither needs the other to compile
(the integrator takes the right-hand side as a first-class function), so on a cold cache
the first :class:`~wtcontrol.engine.fused.FusedSystem` of a process starts this module as a helper
process (``python -m wtcontrol.runtime.precompile bs23``) that compiles BS23 into numba's on-disk
cache while this process compiles the right-hand side; this process waits for the helper
before its first call of BS23 and then loads it from the cache, and compiles the output
evaluation while the helper is still at work (before the run rather than after it).
``benchmarks/bench_cold.py`` times it against the one-process cold start
(``WTCONTROL_PRECOMPILE=0``; the figures are in ``benchmarks/README.md``): it shortens the first
600-s island run, less so ``wtcontrol demo --quick`` (its turbine compiles quickly and the
helper's own start is then on the critical path), for ~2-3 s more CPU (the helper imports
wtcontrol).  A process that will run
only DP5 (an individual farm of 10 or more turbines) has BS23 compiled for nothing, once.

* Once per cache: a marker ``<cache>/compiled/bs23`` (the cache folder is per source
  fingerprint, :mod:`wtcontrol.runtime.cache`) says that BS23 is in this cache; it is written by
  the helper, or by this process after its first call.  Only one helper runs per cache: the
  process that starts it holds ``bs23.lock`` (created exclusively, with its process id)
  until the helper ends; another process that finds the lock waits for that helper instead
  of starting its own (at most :data:`WAIT_S`; a lock whose owner is gone is ignored).
* Never started by a worker process (the sweeps' and studies' local workers, Dask's): they
  run in parallel already, and a helper would only share their cores; a worker that needs
  BS23 while another process's helper compiles it waits for that helper.
* Whatever the helper does -- fails, is killed, takes too long -- this process loads or
  compiles the kernel itself as it would without it: the helper only saves time.  Helpers
  still running when this process exits are stopped.
* ``WTCONTROL_PRECOMPILE=0`` turns it off (``WTCONTROL_NO_JIT=1`` does too).
"""

from __future__ import annotations

import atexit
import multiprocessing as mp
import os
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

__all__ = ["start", "wait", "running", "mark", "enabled", "may_start", "once", "TARGETS",
           "WAIT_S"]

#: what a helper can compile: name -> (module, attribute with a ``dispatcher`` to compile:
#: a ``fused._Lazy`` kernel)
TARGETS = {"bs23": ("wtcontrol.engine.integrators.bs23", "bs23")}
#: longest wait for a helper [s] (chosen: many times a cold compile of BS23)
WAIT_S = 180.0

_HELPERS: dict[str, subprocess.Popen] = {}


def enabled() -> bool:
    """Whether helpers are in use.

    Returns
    -------
    bool
        True with the JIT on and ``WTCONTROL_PRECOMPILE`` not ``0``, ``false`` or ``no``.
    """
    from .jit import JIT
    from .settings import settings

    return JIT and settings().precompile


def may_start() -> bool:
    """Whether this process may start a helper.

    Returns
    -------
    bool
        True if helpers are in use (:func:`enabled`) and this is not a worker process (a
        worker waits for a helper another process started, but starts none).
    """
    return enabled() and mp.parent_process() is None


def _dir() -> Path:
    from .cache import cache_dir

    return cache_dir("compiled")


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    if os.name == "nt":  # os.kill(pid, 0) would terminate it there: trust the lock's age
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):  # exists (another user's) or unknown: assume alive
        return True
    try:  # Linux: an exited process not yet reaped by its parent (a zombie) is gone
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _lock_pid(lock: Path) -> int:
    try:
        return int(lock.read_text().strip() or 0)
    except (OSError, ValueError):
        return 0


def mark(name: str) -> None:
    """Record that kernel ``name`` is in this cache (no helper will start for it).

    Parameters
    ----------
    name : str
        A key of :data:`TARGETS`.
    """
    from .files import write_text_atomic

    try:
        path = _dir() / name
        if not path.exists():
            write_text_atomic(path, "compiled\n")
    except OSError:  # pragma: no cover - a read-only cache: a helper may start again
        pass


def start(name: str) -> None:
    """Start the helper for ``name`` unless it is cached, running, or not wanted here.

    Parameters
    ----------
    name : str
        A key of :data:`TARGETS`.
    """
    if name in _HELPERS or not may_start():
        return
    try:
        d = _dir()
    except OSError:  # pragma: no cover - no cache folder to coordinate in: compile here
        return
    if (d / name).exists():
        return
    lock = d / f"{name}.lock"
    # the lock is made whole (this process's id in it) and then linked into place, which
    # fails if it exists: no other process ever reads a lock without its owner
    tmp = d / f"{name}.lock.{os.getpid()}"
    try:
        tmp.write_text(str(os.getpid()))
        for _ in range(2):
            try:
                os.link(tmp, lock)
                break
            except FileExistsError:
                if _alive(_lock_pid(lock)) and time.time() - _mtime(lock) < WAIT_S:
                    return  # another process's helper is at work: wait() waits for it
                lock.unlink(missing_ok=True)  # its owner is gone: take its place
        else:
            return
    except OSError:  # a read-only cache, or no hard links there: compile here
        return
    finally:
        tmp.unlink(missing_ok=True)
    try:
        module, attr = TARGETS[name]
        proc = subprocess.Popen([sys.executable, "-m", "wtcontrol.runtime.precompile", name,
                                 f"{module}:{attr}", str(os.getpid())],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, env=os.environ.copy())
    except OSError:  # pragma: no cover - no process could be started: compile here
        _unlock(name, os.getpid())
        return
    _HELPERS[name] = proc


def running(name: str) -> bool:
    """Whether this process's helper for ``name`` is still at work.

    Parameters
    ----------
    name : str
        A key of :data:`TARGETS`.

    Returns
    -------
    bool
        True while the helper this process started runs.
    """
    proc = _HELPERS.get(name)
    return proc is not None and proc.poll() is None


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:
        return 0.0


def wait(name: str) -> None:
    """Wait (at most :data:`WAIT_S`) for a helper compiling ``name``.

    The helper is this process's own, or another process's that holds the lock; a helper
    of this process that takes longer is killed.  Returns at once when there is none.

    Parameters
    ----------
    name : str
        A key of :data:`TARGETS`.
    """
    proc = _HELPERS.pop(name, None)
    if proc is not None:
        try:
            proc.wait(WAIT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        _unlock(name, os.getpid())
        return
    if not enabled():
        return
    try:
        d = _dir()
    except OSError:  # pragma: no cover
        return
    lock = d / f"{name}.lock"
    t_end = time.monotonic() + WAIT_S
    while lock.exists() and not (d / name).exists() and time.monotonic() < t_end:
        if not _alive(_lock_pid(lock)):
            break
        time.sleep(0.05)


def _unlock(name: str, pid: int) -> None:
    try:
        lock = _dir() / f"{name}.lock"
        if _lock_pid(lock) == pid:
            lock.unlink(missing_ok=True)
    except OSError:  # pragma: no cover - the cache went away: nothing to unlock
        pass


def _take(lock: Path) -> bool:
    """Create ``lock`` with this process's id in it; False if another live process holds it
    (a lock whose owner is gone, or older than :data:`WAIT_S`, is taken over)."""
    tmp = lock.with_name(f"{lock.name}.{os.getpid()}")
    try:
        tmp.write_text(str(os.getpid()))
        for _ in range(2):
            try:
                os.link(tmp, lock)
                return True
            except FileExistsError:
                if _alive(_lock_pid(lock)) and time.time() - _mtime(lock) < WAIT_S:
                    return False
                lock.unlink(missing_ok=True)  # its owner is gone: take its place
        return False
    finally:
        tmp.unlink(missing_ok=True)


@contextmanager
def once(name: str):
    """Compile ``name`` in one process at a time: the others wait and then load its work.

    On a cold cache the shared workers of ``wtcontrol reproduce`` (and a sweep's) often
    reach the same system at the same moment -- two studies' first cases, two seeds of one
    regulator -- and each would compile it in full, side by side.  Inside this block the first
    process holds ``<cache>/compiled/<name>.lock`` while it compiles into numba's on-disk
    cache and then writes the marker ``<cache>/compiled/<name>``; a process that finds the
    lock waits (at most :data:`WAIT_S`) for the marker and then runs the same block, which
    loads the kernels from the cache instead of compiling them again.  With the marker
    present, or helpers off (:func:`enabled`), or no cache folder to coordinate in, the
    block simply runs.  Whatever happens to the holder (an error, killed), the waiter
    compiles as it would without this: the lock only saves work.

    Parameters
    ----------
    name : str
        A plain file name for what is compiled (a generated module's name and a role).

    Yields
    ------
    None
        Inside the block this process compiles, or loads what another process compiled.
    """
    held = False
    try:
        d = _dir() if enabled() else None
    except OSError:  # pragma: no cover - no cache folder: compile here
        d = None
    if d is not None and not (d / name).exists():
        lock = d / f"{name}.lock"
        try:
            held = _take(lock)
        except OSError:  # pragma: no cover - a read-only cache, or no hard links there
            d = None
        if d is not None and not held:  # another process compiles it: wait for its work
            t_end = time.monotonic() + WAIT_S
            while (lock.exists() and not (d / name).exists() and time.monotonic() < t_end
                   and _alive(_lock_pid(lock))):
                time.sleep(0.05)
    try:
        yield
        if held:
            mark(name)
    finally:
        if held:
            _unlock_file(d / f"{name}.lock", os.getpid())


def _unlock_file(lock: Path, pid: int) -> None:
    try:
        if _lock_pid(lock) == pid:
            lock.unlink(missing_ok=True)
    except OSError:  # pragma: no cover - the cache went away: nothing to unlock
        pass


@atexit.register
def _stop_helpers() -> None:
    for name, proc in list(_HELPERS.items()):
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        _unlock(name, os.getpid())
    _HELPERS.clear()


def _compile(name: str, target: str) -> None:
    from importlib import import_module

    module, attr = target.split(":")
    _ = getattr(import_module(module), attr).dispatcher  # compiles, or loads, into the cache
    mark(name)


if __name__ == "__main__":  # the helper process
    # the kernel's own first call waits for helpers: not in the helper itself
    os.environ["WTCONTROL_PRECOMPILE"] = "0"
    try:
        _compile(sys.argv[1], sys.argv[2])
    finally:
        _unlock(sys.argv[1], int(sys.argv[3]))
