"""Progress of long stages: a bar in a terminal, one line per stage when
the output is piped or logged.

* :func:`bar` -- a ``tqdm`` bar on a terminal (``sys.stderr`` is a TTY); disabled when the
  output is piped, where tqdm's carriage-return redraws would fill a log file.
* :class:`stage` -- a context manager around one stage of a long run (a study of
  ``wtcontrol reproduce``); when it ends it writes one line to ``sys.stderr``,
  ``wtcontrol: <stage>: done in 12.3 s`` (or ``failed after 1.2 s: <error>``) -- on a
  terminal through ``tqdm.write`` so that it does not break a bar.

Both take ``enabled``: ``False`` (``--no-progress``) writes nothing at all.
"""

from __future__ import annotations

import sys
import time
from typing import Any

__all__ = ["bar", "stage", "is_tty"]

PREFIX = "wtcontrol"


def is_tty(stream=None) -> bool:
    """Whether a stream is a terminal.

    Parameters
    ----------
    stream : file-like, optional
        The stream; default ``sys.stderr``.

    Returns
    -------
    bool
        True if it is a terminal; False if not, if it has no ``isatty`` or is closed.
    """
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def bar(total: int, desc: str, unit: str = "it", enabled: bool = True, **kw: Any):
    """A ``tqdm`` progress bar, shown only on a terminal (and when ``enabled``).

    Parameters
    ----------
    total : int
        The number of steps.
    desc : str
        The label before the bar.
    unit : str, optional
        The name of a step; default ``"it"``.
    enabled : bool, optional
        False disables the bar (``--no-progress``).
    **kw : Any
        Further arguments of ``tqdm.tqdm``.

    Returns
    -------
    tqdm.tqdm
        The bar (disabled unless ``enabled`` and ``sys.stderr`` is a terminal).
    """
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, disable=not (enabled and is_tty()), **kw)


def _write(line: str) -> None:
    if is_tty():
        from tqdm import tqdm

        tqdm.write(line, file=sys.stderr)
    else:
        print(line, file=sys.stderr, flush=True)


class stage:  # noqa: N801 - used as a context manager, like a function
    """A context manager around one stage of a long run that reports its duration.

    ``with stage("ch6 island") as st: ...`` writes one line to ``sys.stderr`` when the
    block ends: ``wtcontrol: ch6 island: done in 12.3 s`` or ``failed after 1.2 s:
    <error>``; ``st.note`` (set inside, e.g. ``"27 cases"``) is added in parentheses.  The
    duration is in ``st.seconds`` afterwards.

    Parameters
    ----------
    name : str
        The stage's name in the line.
    enabled : bool, optional
        False writes nothing.
    """

    def __init__(self, name: str, enabled: bool = True) -> None:
        self.name = name
        self.enabled = enabled
        self.note = ""
        self.seconds: float | None = None
        #: the stage's own duration when it ran elsewhere (a side process) and this block
        #: only collected it: the line reports this instead of the time spent waiting
        self.ran_for: float | None = None

    def __enter__(self) -> stage:
        self._t0 = time.perf_counter()
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        self.seconds = time.perf_counter() - self._t0
        if self.ran_for is not None:
            self.seconds = self.ran_for
        if self.enabled:
            extra = f" ({self.note})" if self.note else ""
            if exc_type is None:
                _write(f"{PREFIX}: {self.name}: done in {self.seconds:.1f} s{extra}")
            else:
                _write(f"{PREFIX}: {self.name}: failed after {self.seconds:.1f} s: "
                       f"{exc_type.__name__}: {exc}")
        return False
