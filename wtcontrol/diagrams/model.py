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

    Parameters
    ----------
    key : str
        Its name, unique in the figure (wires refer to it).
    kind : str
        ``box`` (transfer function, curve, limiter...), ``sum``, ``mul``, ``dot`` (branch
        point), ``const`` (a constant written next to its arrow), ``in`` / ``out`` (a signal
        of the block's interface; its label is generated from the signal table).
    x : float
        The centre's horizontal position [in].
    y : float
        The centre's vertical position [in], downward.
    block : str
        The block it belongs to.
    text : str
        The text drawn in it.
    params : tuple of str
        The block's parameter keys the element uses (checked).
    states : tuple of str
        The block's state names the element uses (checked).
    signal : str
        The signal of a port.
    note : str
        A remark drawn beside it.
    side : str
        Where a port's or constant's label goes.
    dashed : bool
        Draw its outline dashed.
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
    """An arrow from one element to another.

    Parameters
    ----------
    src : str
        The key of the element it leaves.
    dst : str
        The key of the element it enters.
    route : str
        ``auto`` (straight if aligned, else horizontal then vertical), ``hv``, ``vh`` or
        ``via`` (vertical to ``via``, across, vertical into ``dst``).
    via : float, optional
        The height of a ``via`` route [in].
    sign : str
        The sign at a summing junction.
    text : str
        A name for an internal quantity.
    signal : str
        The signal a wire between two blocks carries (checked against both specs).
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
    """A controller figure: the blocks it draws, its elements and wires.

    Parameters
    ----------
    id : str
        The thesis figure's number (``"3.3"``).
    title : str
        Its title.
    section : str
        The thesis section it belongs to.
    factories : tuple of callable
        The block factories whose blocks it draws.
    elements : tuple of Element
        Its elements.
    wires : tuple of Wire
        Its arrows.
    elsewhere : tuple of tuple of str
        (block, output signal, where it goes) for outputs drawn in another figure.
    not_shown : dict of str to str
        Parameter key to the reason, for keys of the drawn blocks no element uses.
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
        """The python-control systems of the figure's blocks, with default parameters.

        Returns
        -------
        dict
            Block name to the ``control.nlsys`` made by its factory.
        """
        out = {}
        for f in self.factories:
            sys = f()
            out[spec_of(sys).name] = sys
        return out


def element(key, kind, x, y, block, text="", params=(), states=(), **kw) -> Element:
    """An :class:`Element`, its parameter keys and state names given as any sequence.

    Parameters
    ----------
    key : str
        Its name, unique in the figure.
    kind : str
        Its kind (see :class:`Element`).
    x : float
        The centre's horizontal position [in].
    y : float
        The centre's vertical position [in], downward.
    block : str
        The block it belongs to.
    text : str
        The text drawn in it.
    params : sequence of str
        The block's parameter keys it uses.
    states : sequence of str
        The block's state names it uses.
    **kw : Any
        Further fields of :class:`Element`.

    Returns
    -------
    Element
        The element.
    """
    return Element(key, kind, x, y, block=block, text=text, params=tuple(params),
                   states=tuple(states), **kw)


def port(kind, key, signal, x, y, block, side="", note="") -> Element:
    """An interface port of a block carrying one signal.

    The label goes left of an input and right of an output unless ``side`` says otherwise.

    Parameters
    ----------
    kind : str
        ``"in"`` or ``"out"``.
    key : str
        Its name, unique in the figure.
    signal : str
        The signal it carries.
    x : float
        The centre's horizontal position [in].
    y : float
        The centre's vertical position [in], downward.
    block : str
        The block.
    side : str
        Where the label goes (default by ``kind``).
    note : str
        A remark drawn beside it.

    Returns
    -------
    Element
        The port.
    """
    return Element(key, kind, x, y, block=block, signal=signal, note=note,
                   side=side or ("left" if kind == "in" else "right"))
