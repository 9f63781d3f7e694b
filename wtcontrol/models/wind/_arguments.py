"""Arguments that several functions of the wind model share, documented once."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping

__all__ = ["documented"]


def documented(entries: Mapping[str, tuple[str, str]]) -> Callable[[Callable], Callable]:
    """A decorator that documents a function's arguments from a shared table.

    It replaces the ``{parameters}`` of the function's docstring with the numpydoc entries
    of its arguments, in the order of its signature.

    Parameters
    ----------
    entries : mapping of str to (str, str)
        An argument's name to its type and its description (one line each); every argument
        of a decorated function must be in it.

    Returns
    -------
    callable
        The decorator; it returns the function itself, its docstring filled in.
    """

    def fill(func: Callable) -> Callable:
        lines = []
        for name in inspect.signature(func).parameters:
            kind, text = entries[name]
            lines += [f"{name} : {kind}", f"    {text}"]
        func.__doc__ = func.__doc__.replace("{parameters}", "\n    ".join(lines))
        return func

    return fill
