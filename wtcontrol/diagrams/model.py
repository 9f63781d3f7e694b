"""The vocabulary of a controller figure's declarative description: elements, wires, the
figure itself, and the errors the diagrams raise.  Pure data; no drawing."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..core.errors import WtcontrolError
from ..engine.spec import spec_of


class DiagramError(WtcontrolError, ValueError):
    """A figure description no longer matches the block it draws (drift)."""


class FigureUnavailable(WtcontrolError, LookupError):
    """The figure's system builder does not exist (yet) or cannot be imported."""


@dataclass(frozen=True)
class Element:
    """One thing in a block diagram.

    ``kind``: ``box`` (transfer function, curve, limiter...), ``sum``, ``mul``, ``dot`` (branch
    point), ``const`` (a constant written next to its arrow), ``in`` / ``out`` (a signal of the
    block's interface; its label is generated from the signal table).  ``x``, ``y``: centre
    [in], y downward.  ``params`` / ``states``: the block's parameter keys and state names the
    element uses (checked).  ``side``: where a port's or constant's label goes.
    """

    key: str
    kind: str
    x: float
    y: float
    block: str = ""
    text: str = ""
    params: tuple[str, ...] = ()
    states: tuple[str, ...] = ()
    signal: str = ""
    note: str = ""
    side: str = ""
    dashed: bool = False


@dataclass(frozen=True)
class Wire:
    """An arrow ``src`` -> ``dst`` (element keys).

    ``route``: ``auto`` (straight if aligned, else horizontal then vertical), ``hv``, ``vh``,
    ``via`` (vertical to ``via`` [in], across, vertical into ``dst``).  ``sign``: sign at a
    summing junction.  ``signal``: the signal a wire between two blocks carries (checked
    against both specs).  ``text``: a name for an internal quantity.
    """

    src: str
    dst: str
    route: str = "auto"
    via: float | None = None
    sign: str = ""
    text: str = ""
    signal: str = ""


@dataclass(frozen=True)
class BlockFigure:
    """A controller figure: the blocks it draws (factories), elements and wires.

    ``elsewhere``: (block, output signal, where it goes) for outputs drawn in another figure.
    ``not_shown``: parameter key -> reason, for keys of the drawn blocks no element uses.
    """

    id: str
    title: str
    section: str
    factories: tuple[Callable, ...]
    elements: tuple[Element, ...]
    wires: tuple[Wire, ...]
    elsewhere: tuple[tuple[str, str, str], ...] = ()
    not_shown: dict[str, str] = field(default_factory=dict)

    def systems(self) -> dict[str, Any]:
        """Block name -> the ``control.nlsys`` made by its factory (default parameters)."""
        out = {}
        for f in self.factories:
            sys = f()
            out[spec_of(sys).name] = sys
        return out


def element(key, kind, x, y, block, text="", params=(), states=(), **kw) -> Element:
    """An :class:`Element` (``params`` / ``states`` as any sequence)."""
    return Element(key, kind, x, y, block=block, text=text, params=tuple(params),
                   states=tuple(states), **kw)


def port(kind, key, signal, x, y, block, side="", note="") -> Element:
    """An interface port (``kind`` ``"in"`` / ``"out"``) of ``block`` carrying ``signal``;
    the label goes left of an input and right of an output unless ``side`` says otherwise."""
    return Element(key, kind, x, y, block=block, signal=signal, note=note,
                   side=side or ("left" if kind == "in" else "right"))
