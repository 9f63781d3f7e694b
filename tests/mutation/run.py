"""The mutation check: plant each realistic bug of :mod:`mutants` in a copy of the project and
run the tests that must catch it.

::

    python tests/mutation/run.py                 # every mutant, one after the other
    python tests/mutation/run.py pitch-rate d-load-sign   # the named ones
    python tests/mutation/run.py --sample 3      # 3 chosen by the day of the year (CI)
    python tests/mutation/run.py --list          # the list, with where each one applies

Each mutant is a code snippet and its replacement (not a file and a line: modules move).
The snippet must occur exactly once in exactly one file under ``wtcontrol/`` (sources and
shipped data); anything else is an error.  For each mutant the driver:

1. copies the project (without ``.git`` and caches) to a temporary folder, once per run;
2. replaces the snippet in the copy, runs ``python -m pytest -x -n 0 <the mutant's tests>``
   there with ``PYTHONPATH`` at the copy, and puts the file back;
3. reports *killed* (with the first test that failed) or *survived*.

Before the mutants it runs the same tests on the unmutated copy (``--no-baseline`` skips
that): a test that fails without a bug would "kill" every mutant.

The copy gets a cache folder of its own (``WTCONTROL_CACHE``; every mutant changes the
source fingerprint, so numba compiles afresh for each -- 10-30 s) with the user cache's
wind fields copied in (they are keyed by the text of ``models/wind/field.py`` and
``turbulence.py``, so a mutant of the wind model makes its own).  Exit status 1 if any
mutant survived, 2 for a mutant that does not apply.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import functools
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

from mutants import MUTANTS, Mutant  # noqa: E402

#: files a snippet is looked for in: under wtcontrol/, these suffixes
SEARCHED = (".py", ".json", ".csv", ".toml", ".txt")
#: folders the copy leaves out
IGNORED = (".git", "__pycache__", ".pytest_cache", ".ruff_cache", "results", "mutants",
           "*.egg-info", ".ipynb_checkpoints")
#: [s] one mutant's tests at most (a mutant that hangs counts as killed by the timeout)
TIMEOUT_S = 1800.0


class MutantError(ValueError):
    """A mutant whose snippet is not in exactly one place."""


@dataclass
class Outcome:
    mutant: Mutant
    killed: bool
    by: str  # the first failing test, "timeout", or "" (survived)
    seconds: float
    where: str


_TEXTS: dict[Path, dict[Path, str]] = {}


def _texts(root: Path) -> dict[Path, str]:
    """The searched files under ``root/wtcontrol`` and their text (read once per run)."""
    if root not in _TEXTS:
        _TEXTS[root] = {p: p.read_text(encoding="utf-8")
                        for p in sorted((root / "wtcontrol").rglob("*"))
                        if p.suffix in SEARCHED and p.is_file() and "__pycache__" not in p.parts}
    return _TEXTS[root]


def locate(m: Mutant, root: Path = ROOT) -> tuple[Path, str, str]:
    """(file, snippet, replacement) of the variant of mutant ``m`` that applies under
    ``root/wtcontrol``: its snippet occurs exactly once in exactly one file.  Raises
    :class:`MutantError` otherwise."""
    texts = _texts(root)
    found = []
    for old, new in m.variants:
        hits = [(p, t.count(old)) for p, t in texts.items() if old in t]
        if hits:
            found.append((old, new, hits))
    if not found:
        raise MutantError(f"mutant {m.name!r}: no variant's snippet is in any file under "
                          f"{root / 'wtcontrol'} (the code changed: update tests/mutation/"
                          f"mutants.py); first snippet {m.variants[0][0]!r}")
    if len(found) > 1:
        raise MutantError(f"mutant {m.name!r}: {len(found)} variants apply; exactly one must")
    old, new, hits = found[0]
    if len(hits) != 1 or hits[0][1] != 1:
        raise MutantError(f"mutant {m.name!r}: snippet {old!r} occurs "
                          + ", ".join(f"{n} times in {p.relative_to(root)}" for p, n in hits)
                          + "; it must occur once in one file")
    return hits[0][0], old, new


def copy_project(dest: Path) -> Path:
    """The project's files (tracked or not, without ``.git`` and caches) under ``dest``."""
    shutil.copytree(ROOT, dest, ignore=shutil.ignore_patterns(*IGNORED), symlinks=True)
    return dest


def _cache_root(work: Path) -> Path:
    """A cache folder for the copy, with the user cache's wind fields in it."""
    sys.path.insert(0, str(ROOT))
    try:
        from wtcontrol.runtime.cache import cache_root
        user = cache_root() / "shared"
    finally:
        sys.path.pop(0)
    root = work / "cache"
    if user.is_dir():
        shutil.copytree(user, root / "shared")
    root.mkdir(exist_ok=True)
    return root


def _has_kernels(text: str) -> bool:
    """Whether a source defines compiled code (whose cache a mutant of it makes stale)."""
    return "@kernel" in text or "inline_kernel(" in text or "njit" in text


def _fingerprint_dir(copy: Path, cache: Path) -> Path:
    """The cache folder the copy's code uses under ``cache``: its layout version and source
    fingerprint (:mod:`wtcontrol.runtime.cache`, loaded from the copy's file, not
    imported)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "_wtc_cache_of_copy", copy / "wtcontrol" / "runtime" / "cache.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return cache / f"{mod.LAYOUT_VERSION}-{mod.fingerprint()}"


def run_tests(copy: Path, cache: Path, tests: tuple[str, ...], report: Path,
              timeout: float = TIMEOUT_S) -> tuple[bool, str]:
    """Run ``tests`` in ``copy``; (all passed, the first failing test or "timeout")."""
    env = dict(os.environ, PYTHONPATH=str(copy), WTCONTROL_CACHE=str(cache),
               MPLBACKEND="Agg")
    env.pop("PYTEST_XDIST_WORKER", None)
    env.pop("PYTEST_ADDOPTS", None)
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-n", "0",
           f"--junitxml={report}", *tests]
    try:
        r = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, "timeout"
    if r.returncode == 0:
        return True, ""
    first = _first_failure(report)
    if not first:  # collection error, import error, ...
        tail = (r.stdout + r.stderr).strip().splitlines()[-3:]
        first = "error: " + " / ".join(tail)
    return False, first


def _first_failure(report: Path) -> str:
    try:
        tree = ET.parse(report)
    except (OSError, ET.ParseError):
        return ""
    for case in tree.iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            cls = case.get("classname", "")
            path = cls.replace(".", "/") + ".py"
            return f"{path}::{case.get('name')}"
    return ""


@functools.cache
def test_exists(root: Path, node: str) -> bool:
    """Whether the pytest node id ``node`` (``path`` or ``path::name[params]``) names a test
    file under ``root`` and, if given, a test function defined in it."""
    path, _, name = node.partition("::")
    f = root / path
    if not f.is_file():
        return False
    return not name or f"def {name.split('[', 1)[0]}(" in f.read_text(encoding="utf-8")


def sample(n: int, day: int | None = None) -> list[Mutant]:
    """``n`` mutants chosen by the day of the year, at most one of them in compiled code
    (each such mutant costs a compile of the kernels, 10-40 s): one from the mutants of
    files with kernels and ``n - 1`` from the others, each list walked in turn, so every
    mutant comes round.  Mutants whose tests are not in the tree (``Mutant.pending``) or
    take minutes (``Mutant.daily`` False) are left out.  The pure-Python ones run first, so
    a kernel mutant's compile comes last."""
    day = _dt.date.today().timetuple().tm_yday if day is None else day
    ready = [m for m in MUTANTS if m.daily and all(test_exists(ROOT, t) for t in m.tests)]
    compiled = [m for m in ready if _has_kernels(_texts(ROOT)[locate(m)[0]])]
    plain = [m for m in ready if m not in compiled]
    n_c = min(1, n, len(compiled))
    n_p = min(n - n_c, len(plain))
    out = [plain[(day * n_p + j) % len(plain)] for j in range(n_p)]
    return out + [compiled[(day * n_c + j) % len(compiled)] for j in range(n_c)]


def check(selected: list[Mutant], baseline: bool = True, out=sys.stdout) -> list[Outcome]:
    """Apply each of ``selected`` in one copy of the project, in turn; the outcomes."""
    where = {m.name: locate(m) for m in selected}  # every mutant applies, or nothing runs
    with tempfile.TemporaryDirectory(prefix="wtcontrol-mutation-") as tmp:
        work = Path(tmp)
        copy = copy_project(work / "project")
        cache = _cache_root(work)
        if baseline:
            tests = tuple(dict.fromkeys(t for m in selected for t in m.tests
                                        if test_exists(copy, t)))
            t0 = time.perf_counter()
            ok, first = run_tests(copy, cache, tests, work / "baseline.xml",
                                  timeout=2 * TIMEOUT_S)
            print(f"baseline: {len(tests)} tests on the unmutated copy "
                  f"{'pass' if ok else 'FAIL: ' + first} ({time.perf_counter() - t0:.0f} s)",
                  file=out, flush=True)
            if not ok:
                raise SystemExit(f"the tests fail without a mutant ({first}): fix them first")
        # compiled code made without a mutant of a file with kernels: a mutant elsewhere
        # (tables, metrics, claims, data, ...) changes the fingerprint but none of it, so
        # its cache folder starts as a copy of this one instead of compiling everything
        warm = work / "warm"
        base_dir = _fingerprint_dir(copy, cache)
        if baseline and base_dir.is_dir():
            shutil.copytree(base_dir, warm)
        outcomes = []
        for m in selected:
            path, old, new = where[m.name]
            target = copy / path.relative_to(ROOT)
            text = target.read_text(encoding="utf-8")
            t0 = time.perf_counter()
            missing = [t for t in m.tests if not test_exists(copy, t)]
            if missing:  # nothing can catch it: a survivor, not an error that "kills" it
                ok, first = True, ""
            else:
                stat = target.stat()
                compiled = _has_kernels(text)
                try:
                    target.write_text(text.replace(old, new, 1), encoding="utf-8")
                    mdir = _fingerprint_dir(copy, cache)
                    if not compiled and warm.is_dir() and not mdir.exists():
                        shutil.copytree(warm, mdir)
                    ok, first = run_tests(copy, cache, m.tests, work / f"{m.name}.xml")
                finally:
                    target.write_text(text, encoding="utf-8")
                    # the same stamp as before: numba's index of the file's kernels holds
                    os.utime(target, ns=(stat.st_atime_ns, stat.st_mtime_ns))
                if not compiled and not warm.is_dir() and mdir.is_dir():
                    shutil.copytree(mdir, warm)  # kernels untouched: a warm cache
            o = Outcome(m, not ok, first or ("missing test " + ", ".join(missing)
                                             if missing else ""),
                        time.perf_counter() - t0, path.relative_to(ROOT).as_posix())
            outcomes.append(o)
            print(f"{'killed  ' if o.killed else 'SURVIVED'} {m.name:28s} {o.where:40s} "
                  f"{o.seconds:5.0f} s  {o.by}", file=out, flush=True)
    return outcomes


def table(outcomes: list[Outcome]) -> str:
    """The kill table as Markdown."""
    lines = ["| mutant | file | what | result | caught by | s |", "|---|---|---|---|---|---|"]
    for o in outcomes:
        lines.append(f"| {o.mutant.name} | {o.where} | {o.mutant.what} | "
                     f"{'killed' if o.killed else '**survived**'} | {o.by or '–'} | "
                     f"{o.seconds:.0f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="mutants to run (default: all)")
    ap.add_argument("--sample", type=int, default=None,
                    help="run this many, chosen by the day of the year")
    ap.add_argument("--day", type=int, default=None, help="the day of the year for --sample")
    ap.add_argument("--no-baseline", action="store_true",
                    help="skip the run of the tests on the unmutated copy")
    ap.add_argument("--list", action="store_true", help="list the mutants and where they apply")
    ap.add_argument("--markdown", default=None, help="also write the kill table to this file")
    ap.add_argument("--tests", nargs="+", default=None,
                    help="run these tests instead of each mutant's own (to see whether a "
                         "given test catches a given bug)")
    a = ap.parse_args(argv)
    byname = {m.name: m for m in MUTANTS}
    unknown = [n for n in a.names if n not in byname]
    if unknown:
        ap.error(f"unknown mutant(s) {unknown}; see --list")
    try:
        if a.list:
            for m in MUTANTS:
                path, _, _ = locate(m)
                print(f"{m.name:28s} {path.relative_to(ROOT).as_posix():40s} {m.what}")
            return 0
        selected = ([byname[n] for n in a.names] if a.names
                    else sample(a.sample, a.day) if a.sample else list(MUTANTS))
        if a.tests:
            from dataclasses import replace

            selected = [replace(m, tests=tuple(a.tests)) for m in selected]
        outcomes = check(selected, baseline=not a.no_baseline)
    except MutantError as exc:
        print(f"mutation: {exc}", file=sys.stderr)
        return 2
    killed = sum(o.killed for o in outcomes)
    print(f"\n{killed} of {len(outcomes)} mutants killed")
    print(table(outcomes))
    if a.markdown:
        Path(a.markdown).write_text(table(outcomes) + "\n", encoding="utf-8")
    return 0 if killed == len(outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
