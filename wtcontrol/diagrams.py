"""The thesis's block diagrams, drawn from the blocks and assembled systems themselves.

The thesis's figures are missing from its text; these pictures are generated from the model so
that they cannot drift from it:

* **System diagrams** (Figs. 3.1, 6.1, 7.1) come from an :class:`~wtcontrol.systems.Assembly`:
  one box per block (name, states, parameter count), one arrow per connection resolved by
  signal name and labelled ``name [unit]`` (:func:`wtcontrol.signals.unit`), the external
  inputs on the left, the exposed outputs on the right.  Layout: longest-path layers from the
  inputs after the feedback edges are removed (depth-first from the inputs, or named
  feedback signals); feedback edges are routed below the boxes, long forward edges above.
* **Block diagrams** of the controller figures (Figs. 3.3, 3.6, 4.1-4.5, 4.7, 4.8) draw the
  internal chain of each block (curve, PI, x omega, low-pass, limiter ...) from a small
  declarative description kept here, next to the block it draws.  The interface -- input and
  output signals with units, states, parameter names with values, units and sources -- is
  generated from the :class:`~wtcontrol.blocks.BlockSpec` and the
  :class:`~wtcontrol.params.ParamSet` dataclasses; the description is checked against them
  (:func:`check_block_figure`): every element's parameters and states must exist in its
  block, every input, output, state and parameter of the block must appear (or be declared
  as shown elsewhere), so a renamed signal or parameter fails loudly instead of leaving a
  stale picture.

:func:`signature` gives, for each figure, what its picture shows (signals, connections,
parameter names, units) as plain data; :func:`write_all` writes every picture, their
signatures (``signatures.json``) and an index (``README.md``) atomically.
``tests/test_diagrams.py`` compares the committed ``diagrams/signatures.json`` with the code.

Pure matplotlib (``matplotlib.figure.Figure``, no pyplot state, Agg-safe); no graphviz.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import tempfile
import textwrap
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, FancyBboxPatch

from .blocks import (
    c_regulator,
    f_regulator,
    p_regulator,
    pitch_controller,
    set_point,
    speed_controller,
)
from .blocks._base import spec_of
from .params import ParamSet
from .signals import unit

__all__ = [
    "DiagramError",
    "FigureUnavailable",
    "FigureInfo",
    "Element",
    "Wire",
    "BlockFigure",
    "FIGURES",
    "figure_ids",
    "available_figures",
    "block_figure",
    "check_block_figure",
    "block_overlaps",
    "draw",
    "draw_block_figure",
    "assembly_diagram",
    "assembly_signature",
    "signature",
    "signatures",
    "write_all",
]

DPI = 110  #: resolution of the committed pictures


class DiagramError(ValueError):
    """A figure description no longer matches the block it draws (drift)."""


class FigureUnavailable(LookupError):
    """The figure's system builder does not exist (yet) or cannot be imported."""


# ==========================================================================================
# Drawing primitives: a recorded canvas in inches (y downward), rendered at the end
# ==========================================================================================
_RENDERER: RendererAgg | None = None
_LINE = 1.28  # line height in units of the font size


def _measure(s: str, size: float, weight: str = "normal", style: str = "normal",
             family: str = "sans-serif") -> float:
    """Width [in] of a one-line string in the given font (Agg metrics, 72 dpi = points)."""
    global _RENDERER
    if _RENDERER is None:
        _RENDERER = RendererAgg(10, 10, DPI)  # at the output resolution: hinting widens text
    if not s:
        return 0.0
    fp = FontProperties(size=size, weight=weight, style=style, family=family)
    w, _, _ = _RENDERER.get_text_width_height_descent(s, fp, ismath=False)
    return w / DPI


def _lh(size: float) -> float:
    """Line height [in] of a font size [pt]."""
    return size * _LINE / 72.0


def _wrap_names(names: Sequence[str], width: float, size: float) -> list[str]:
    """Comma-separated names in lines no wider than ``width`` [in]."""
    lines: list[str] = []
    cur = ""
    for i, n in enumerate(names):
        piece = n + ("," if i < len(names) - 1 else "")
        trial = f"{cur} {piece}".strip()
        if cur and _measure(trial, size) > width:
            lines.append(cur)
            cur = piece
        else:
            cur = trial
    if cur:
        lines.append(cur)
    return lines


class _Canvas:
    """Drawing operations in inches with y pointing down; the extent grows as one draws."""

    def __init__(self) -> None:
        self.ops: list[tuple[str, dict[str, Any]]] = []
        self.x0 = self.y0 = math.inf
        self.x1 = self.y1 = -math.inf
        self.last_bbox = (0.0, 0.0, 0.0, 0.0)

    def grow(self, x0: float, y0: float, x1: float, y1: float) -> None:
        self.x0, self.y0 = min(self.x0, x0), min(self.y0, y0)
        self.x1, self.y1 = max(self.x1, x1), max(self.y1, y1)

    def text(self, x: float, y: float, s: str, size: float = 8.0, ha: str = "center",
             va: str = "center", color: str = "black", weight: str = "normal",
             style: str = "normal", family: str = "sans-serif", z: float = 5,
             bg: str | None = None) -> tuple[float, float]:
        w = _measure(s, size, weight, style, family)
        h = _lh(size)
        xa = {"left": x, "center": x - w / 2, "right": x - w}[ha]
        ya = {"top": y, "center": y - h / 2, "bottom": y - h, "baseline": y - 0.8 * h}[va]
        self.grow(xa, ya, xa + w, ya + h)
        self.ops.append(("text", dict(x=x, y=y, s=s, size=size, ha=ha, va=va, color=color,
                                      weight=weight, style=style, family=family, z=z, bg=bg)))
        self.last_bbox = (xa, ya, xa + w, ya + h)
        return w, h

    def lines(self, x: float, y: float, rows: Sequence[tuple[str, dict[str, Any]]],
              ha: str = "center") -> float:
        """Stacked one-line texts from the top ``y``; returns the total height."""
        yy = y
        for s, kw in rows:
            size = kw.get("size", 8.0)
            self.text(x, yy + _lh(size) / 2, s, ha=ha, va="center", **kw)
            yy += _lh(size)
        return yy - y

    def polyline(self, pts: Sequence[tuple[float, float]], color: str = "0.15", lw: float = 1.0,
                 ls: str = "-", arrow: bool = False, z: float = 3) -> None:
        xs = [p[0] for p in pts]
        ys = [p[1] for p in pts]
        self.grow(min(xs), min(ys), max(xs), max(ys))
        self.ops.append(("line", dict(pts=list(pts), color=color, lw=lw, ls=ls, arrow=arrow,
                                      z=z)))

    def box(self, cx: float, cy: float, w: float, h: float, fc: str = "white",
            ec: str = "0.1", lw: float = 1.0, ls: str = "-", round_: float = 0.04,
            z: float = 2) -> None:
        self.grow(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        self.ops.append(("box", dict(cx=cx, cy=cy, w=w, h=h, fc=fc, ec=ec, lw=lw, ls=ls,
                                     round_=round_, z=z)))

    def circle(self, cx: float, cy: float, r: float, fc: str = "white", ec: str = "0.1",
               lw: float = 1.0, z: float = 4) -> None:
        self.grow(cx - r, cy - r, cx + r, cy + r)
        self.ops.append(("circle", dict(cx=cx, cy=cy, r=r, fc=fc, ec=ec, lw=lw, z=z)))

    def render(self, margin: float = 0.2) -> Figure:
        x0, y0 = self.x0 - margin, self.y0 - margin
        w, h = self.x1 - self.x0 + 2 * margin, self.y1 - self.y0 + 2 * margin
        fig = Figure(figsize=(w, h))
        fig.patch.set_facecolor("white")
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_xlim(x0, x0 + w)
        ax.set_ylim(y0 + h, y0)
        ax.set_axis_off()
        for kind, o in self.ops:
            if kind == "text":
                bbox = (dict(boxstyle="square,pad=0.05", fc=o["bg"], ec="none")
                        if o["bg"] else None)
                ax.text(o["x"], o["y"], o["s"], fontsize=o["size"], ha=o["ha"],
                        va=o["va"] if o["va"] != "baseline" else "baseline", color=o["color"],
                        fontweight=o["weight"], fontstyle=o["style"], family=o["family"],
                        zorder=o["z"], bbox=bbox)
            elif kind == "line":
                pts = o["pts"]
                if o["arrow"]:
                    if len(pts) > 2:
                        ax.add_line(Line2D([p[0] for p in pts[:-1]], [p[1] for p in pts[:-1]],
                                           color=o["color"], lw=o["lw"], ls=o["ls"],
                                           zorder=o["z"], solid_capstyle="butt"))
                    ax.add_patch(FancyArrowPatch(pts[-2], pts[-1], arrowstyle="-|>",
                                                 mutation_scale=8, color=o["color"],
                                                 lw=o["lw"], ls=o["ls"], shrinkA=0, shrinkB=0,
                                                 zorder=o["z"]))
                else:
                    ax.add_line(Line2D([p[0] for p in pts], [p[1] for p in pts],
                                       color=o["color"], lw=o["lw"], ls=o["ls"], zorder=o["z"]))
            elif kind == "box":
                r = o["round_"]
                ax.add_patch(FancyBboxPatch((o["cx"] - o["w"] / 2 + r, o["cy"] - o["h"] / 2 + r),
                                            o["w"] - 2 * r, o["h"] - 2 * r,
                                            boxstyle=f"round,pad={r}", fc=o["fc"], ec=o["ec"],
                                            lw=o["lw"], ls=o["ls"], zorder=o["z"]))
            elif kind == "circle":
                ax.add_patch(Circle((o["cx"], o["cy"]), o["r"], fc=o["fc"], ec=o["ec"],
                                    lw=o["lw"], zorder=o["z"]))
        return fig


# ==========================================================================================
# Parameters: unit, source and value of every prefixed key
# ==========================================================================================
#: keys that are computed from a ParamSet rather than being one of its fields
_DERIVED: dict[str, tuple[str, str]] = {
    "speed_a0": ("pu", "eq. 3.10 from speed_k1, speed_k2, speed_v1..v3 (SpeedParams)"),
    "speed_a1": ("pu/pu", "eq. 3.10 from speed_k1, speed_k2, speed_v1..v3 (SpeedParams)"),
    "speed_a2": ("pu/pu^2", "eq. 3.10 from speed_k1, speed_k2, speed_v1..v3 (SpeedParams)"),
    "speed_p_vertex": ("pu", "vertex -A1/(2 A2) of the speed curve (Sec. 5.1, speed.py)"),
    "turb_h_inertia": ("s", "TurbineParams.h_inertia"),
    "aero_tip_speed": ("m/s", "omega_n R from TurbineParams (eq. 2.5, Sec. 3.3)"),
    "aero_k_power": ("pu/(m/s)^3", "0.5 rho A / S_n from TurbineParams (eq. 2.4)"),
    "aero_cp": ("-", "packed c_p surface (wtcontrol.aero)"),
}


def _paramset_classes() -> list[type[ParamSet]]:
    out: list[type[ParamSet]] = []
    stack = list(ParamSet.__subclasses__())
    while stack:
        c = stack.pop()
        out.append(c)
        stack.extend(c.__subclasses__())
    return out


def _param_info(key: str) -> dict[str, Any]:
    """``{"unit", "source"}`` of a prefixed parameter key (``KeyError`` if unknown)."""
    for cls in _paramset_classes():
        for f in fields(cls):
            if f"{cls.prefix}_{f.name}" == key:
                return {"unit": f.metadata["unit"], "source": f.metadata["source"],
                        "set": cls.__name__}
    if key in _DERIVED:
        u, src = _DERIVED[key]
        return {"unit": u, "source": src, "set": "derived"}
    raise KeyError(f"parameter {key!r}: no ParamSet field and no derived-unit entry in "
                   "wtcontrol.diagrams._DERIVED")


def _fmt_value(v: Any) -> str:
    a = np.asarray(v)
    if a.ndim:
        return f"array[{a.size}]"
    return f"{float(a):.4g}"


def _sig(name: str) -> str:
    return f"{name} [{unit(name)}]"


def _qualname(fn: Callable) -> str:
    return f"{fn.__module__}.{fn.__qualname__}"


# ==========================================================================================
# Block-level figures: declarative element chains checked against the BlockSpec
# ==========================================================================================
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


def _e(key, kind, x, y, block, text="", params=(), states=(), **kw) -> Element:
    return Element(key, kind, x, y, block=block, text=text, params=tuple(params),
                   states=tuple(states), **kw)


def _port(kind, key, signal, x, y, block, side="", note="") -> Element:
    return Element(key, kind, x, y, block=block, signal=signal, note=note,
                   side=side or ("left" if kind == "in" else "right"))


# -- the speed controller chain (Fig. 3.3) and its regulated variants (Figs. 4.1, 4.3, 4.7)
_X_AUX = 4.6  # x of the summing junction where P_aux enters the power order


def _speed_chain(regulated: bool) -> tuple[list[Element], list[Wire]]:
    b = "speed"
    k = "speed_"
    els = [
        _port("in", "in_w", "omega", -0.75, 0.0, b, note="rotor"),
        _e("s_dw", "sum", 1.1, 0.0, b),
        _port("in", "in_pg", "P_g", -0.75, 1.6, b, note="converter"),
        _e("curve", "box", 1.1, 1.6, b,
           "speed curve, eq. 3.4\nω_ref = A0 + A1·Pc + A2·Pc²\nPc = min(P_g, P_vertex)"
           "\nclip to [ω_min, ω_max]",
           params=[k + n for n in ("a0", "a1", "a2", "p_vertex", "omega_min", "omega_max")]),
        _port("out", "out_wref", "omega_ref", 1.1, 2.75, b, side="bottom"),
        _e("d_dw", "dot", 1.65, 0.0, b),
        _port("out", "out_dw", "domega", 1.65, -0.95, b, side="top",
              note="to the pitch controller"),
        _e("pi", "box", 2.55, 0.0, b, "PI\nK_p + K_i / s", params=[k + "kp", k + "ki"],
           states=["x_int"]),
        _e("mul", "mul", 3.6, 0.0, b),
        _port("in", "in_w2", "omega", 3.6, -0.95, b, side="top"),
        _e("s_aux", "sum", _X_AUX, 0.0, b),
        _e("lp", "box", 5.6, 0.0, b, "low-pass\n1 / (1 + s·T_f)", params=[k + "t_filter"],
           states=["p_f"]),
        _e("lim", "box", 7.2, 0.0, b, "limiter\n[P_min, P_max]",
           params=[k + "p_min", k + "p_max"]),
        _e("d_out", "dot", 8.15, 0.0, b),
        _port("out", "out_pref", "P_ref", 8.55, 0.0, b, note="to the converter"),
        _e("aw", "box", 5.35, 1.15, b, "anti-windup (back-calculation)\n(P_ref − p_f) / (T_aw·ω)",
           params=[k + "t_aw"]),
        _e("d_pf", "dot", 6.45, 0.0, b),
        _port("out", "out_head", "P_head", 6.45, -0.95, b, side="top",
              note="P_max − p_f, to the pitch"),
    ]
    wires = [
        Wire("in_w", "s_dw", sign="+"),
        Wire("in_pg", "curve"),
        Wire("curve", "s_dw", sign="−", text="ω_ref"),
        Wire("curve", "out_wref"),
        Wire("s_dw", "d_dw"),
        Wire("d_dw", "out_dw"),
        Wire("d_dw", "pi", text="Δω"),
        Wire("pi", "mul", text="τ"),
        Wire("in_w2", "mul"),
        Wire("mul", "s_aux", sign="+"),
        Wire("s_aux", "lp"),
        Wire("lp", "d_pf", text="p_f"),
        Wire("d_pf", "lim"),
        Wire("lim", "d_out"),
        Wire("d_out", "out_pref"),
        Wire("d_out", "aw", route="vh"),
        Wire("aw", "pi", route="hv", sign="+"),
        Wire("d_pf", "out_head"),
    ]
    if not regulated:
        els.append(_port("in", "in_aux", "P_aux", _X_AUX, -0.95, b, side="top",
                         note="0 in MPPT"))
        wires.append(Wire("in_aux", "s_aux", sign="+"))
    return els, wires


# -- the pitch controller chain (Fig. 3.6) and its regulated variants (Figs. 4.2, 4.4, 4.8)
_X_BAUX = 3.6  # x of the summing junction where beta_aux enters the pitch command


def _pitch_chain(regulated: bool) -> tuple[list[Element], list[Wire]]:
    b = "pitch"
    k = "pitch_"
    els = [
        _port("in", "in_dw", "domega", -1.45, 0.0, b, note="speed controller"),
        _e("pi", "box", 0.55, 0.0, b,
           "PI with integrator limits\nK_p + K_i / s,  x_int in [int_min, int_max]"
           "\nback-calculation T_int",
           params=[k + n for n in ("kp", "ki", "int_min", "int_max", "t_int")],
           states=["x_int"]),
        _port("in", "in_head", "P_head", -1.45, -1.25, b, note="speed controller"),
        _e("leak", "box", 0.55, -1.25, b,
           "hand-over leak (not in the thesis)\n−x_int / T_leak · clip(P_head / band, 0, 1)",
           params=[k + "t_leak", k + "leak_band"], dashed=True),
        _e("s1", "sum", 2.55, 0.0, b),
        _e("b0", "box", 2.55, -0.95, b, "offset β0", params=[k + "beta0"]),
        _e("s2", "sum", _X_BAUX, 0.0, b),
        _e("lag", "box", 5.3, 0.0, b, "lag + rate limit\n1 / (1 + s·T_f),  |dβ_f/dt| ≤ rate_max",
           params=[k + "t_filter", k + "rate_max"], states=["beta_f"]),
        _e("lim", "box", 7.25, 0.0, b, "limiter\n[β_min, β_max]",
           params=[k + "beta_min", k + "beta_max"]),
        _e("d_out", "dot", 8.1, 0.0, b),
        _port("out", "out_b", "beta", 8.5, 0.0, b, note="to the aerodynamics"),
        _e("aw", "box", 5.2, 1.2, b,
           "tracking anti-windup (optional, not in the thesis)\n"
           "antiwindup · (clip(cmd) − cmd) / T_aw",
           params=[k + "antiwindup", k + "t_aw"], dashed=True),
    ]
    wires = [
        Wire("in_dw", "pi", text=""),
        Wire("pi", "s1", sign="+"),
        Wire("b0", "s1", sign="+"),
        Wire("s1", "s2", sign="+"),
        Wire("s2", "lag", text="cmd"),
        Wire("lag", "lim", text="β_f"),
        Wire("lim", "d_out"),
        Wire("d_out", "out_b"),
        Wire("d_out", "aw", route="vh"),
        Wire("aw", "pi", route="hv", sign="+"),
        Wire("in_head", "leak"),
        Wire("leak", "pi", sign="−"),
    ]
    if not regulated:
        els.append(_port("in", "in_baux", "beta_aux", _X_BAUX, -2.5, b, side="top",
                         note="0 in MPPT"))
        wires.append(Wire("in_baux", "s2", sign="+"))
    return els, wires


# -- regulator pieces drawn above the chains ------------------------------------------
def _f_meas(b: str, x0: float, y: float) -> tuple[list[Element], list[Wire], str]:
    """f -> measurement lag -> (f_m - 1): returns elements, wires and the key of the sum."""
    els = [
        _port("in", "in_f", "f", x0, y, b, note="grid frequency"),
        _e("fm", "box", x0 + 1.45, y, b, "frequency measurement\n1 / (1 + s·T_fm)",
           params=["reg_t_fm"], states=["f_m"]),
        _e("s_df", "sum", x0 + 3.0, y, b),
        _e("one", "const", x0 + 3.0, y - 0.62, b, "1 pu (50 Hz)", side="top"),
    ]
    wires = [Wire("in_f", "fm"), Wire("fm", "s_df", sign="+", text="f_m"),
             Wire("one", "s_df", sign="−")]
    return els, wires, "s_df"


def _p_err(b: str, x: float, y: float, pg_x: float) -> tuple[list[Element], list[Wire], str]:
    """P_g - P_set: returns elements, wires and the key of the sum."""
    els = [
        _port("in", "in_pg2", "P_g", pg_x, y, b),
        _e("s_e", "sum", x, y, b),
        _port("in", "in_pset", "P_set", x, y - 0.8, b, side="top",
              note="variable set point, Fig. 4.5"),
    ]
    wires = [Wire("in_pg2", "s_e", sign="+"), Wire("in_pset", "s_e", sign="−")]
    return els, wires, "s_e"


_REG_UNUSED = {
    "f": {"reg_k_ps": "P-reg gain, not used by f-reg", "reg_k_pp": "P-reg gain, not used by f-reg"},
    "p": {"reg_k_fs": "f-reg gain, not used by P-reg", "reg_k_fp": "f-reg gain, not used by P-reg",
          "reg_t_fm": "f-reg measurement, not used by P-reg"},
    "c": {},
}


def _fig_3_3() -> BlockFigure:
    els, wires = _speed_chain(regulated=False)
    return BlockFigure("3.3", "Speed controller (unregulated)", "Sec. 3.6, eq. 3.4, Sec. 5.1",
                       (speed_controller,), tuple(els), tuple(wires))


def _fig_3_6() -> BlockFigure:
    els, wires = _pitch_chain(regulated=False)
    return BlockFigure("3.6", "Pitch controller (unregulated)", "Sec. 3.7, Sec. 6.3.1",
                       (pitch_controller,), tuple(els), tuple(wires))


def _speed_reg(fid: str, title: str, section: str, reg: str) -> BlockFigure:
    els, wires = _speed_chain(regulated=True)
    y1, y2 = -2.1, -3.35
    if reg == "f":
        b, factory = "freg", f_regulator
        e2, w2, s = _f_meas(b, 0.05, y1)
        e2.append(_e("kfs", "box", 3.85, y1, b, "droop\n−K_fs", params=["reg_k_fs"]))
        w2 += [Wire(s, "kfs", text="Δf"),
               Wire("kfs", "s_aux", route="hv", sign="+", signal="P_aux")]
        side_out, pitch_keys = "Fig. 4.2", ("reg_k_fp", "reg_pitch_on")
    elif reg == "p":
        b, factory = "preg", p_regulator
        e2, w2, s = _p_err(b, 2.75, y1, pg_x=1.55)
        e2.append(_e("kps", "box", 3.85, y1, b, "gain\n−K_ps", params=["reg_k_ps"]))
        w2 += [Wire(s, "kps", text="P_g − P_set"),
               Wire("kps", "s_aux", route="hv", sign="+", signal="P_aux")]
        side_out, pitch_keys = "Fig. 4.4", ("reg_k_pp", "reg_pitch_on")
    else:
        b, factory = "creg", c_regulator
        e2, w2, s = _f_meas(b, 0.05, y1)
        ep, wp, sp = _p_err(b, 2.8, y2, pg_x=0.05)
        e2 += ep
        w2 += wp
        e2 += [_e("kfs", "box", 3.85, y1, b, "−K_fs", params=["reg_k_fs"]),
               _e("kps", "box", 3.85, y2, b, "−K_ps", params=["reg_k_ps"]),
               _e("s_c", "sum", _X_AUX, y1, b)]
        w2 += [Wire(s, "kfs", text="Δf"), Wire(sp, "kps", text="P_g − P_set"),
               Wire("kfs", "s_c", sign="+"), Wire("kps", "s_c", route="hv", sign="+"),
               Wire("s_c", "s_aux", sign="+", signal="P_aux")]
        side_out, pitch_keys = "Fig. 4.8", ("reg_k_fp", "reg_k_pp", "reg_pitch_on")
    not_shown = {k_: f"pitch side, {side_out}" for k_ in pitch_keys}
    not_shown.update(_REG_UNUSED[reg])
    return BlockFigure(fid, title, section, (speed_controller, factory), tuple(els + e2),
                       tuple(wires + w2),
                       elsewhere=((b, "beta_aux", f"to the pitch controller ({side_out})"),),
                       not_shown=not_shown)


def _pitch_reg(fid: str, title: str, section: str, reg: str) -> BlockFigure:
    els, wires = _pitch_chain(regulated=True)
    y1, y2 = (-3.5, -4.75) if reg == "c" else (-3.05, -4.3)
    x0 = -1.6
    if reg == "f":
        b, factory = "freg", f_regulator
        e2, w2, s = _f_meas(b, x0, y1)
        e2.append(_e("kfp", "box", 2.65, y1, b, "droop\npitch_on · K_fp",
                     params=["reg_k_fp", "reg_pitch_on"]))
        w2 += [Wire(s, "kfp", text="Δf"),
               Wire("kfp", "s2", route="hv", sign="+", signal="beta_aux")]
        speed_out, speed_keys = "Fig. 4.1", ("reg_k_fs",)
    elif reg == "p":
        b, factory = "preg", p_regulator
        e2, w2, s = _p_err(b, 1.15, y1, pg_x=0.2)
        e2.append(_e("kpp", "box", 2.65, y1, b, "gain\npitch_on · K_pp",
                     params=["reg_k_pp", "reg_pitch_on"]))
        w2 += [Wire(s, "kpp", text="P_g − P_set"),
               Wire("kpp", "s2", route="hv", sign="+", signal="beta_aux")]
        speed_out, speed_keys = "Fig. 4.3", ("reg_k_ps",)
    else:
        b, factory = "creg", c_regulator
        e2, w2, s = _f_meas(b, x0, y1)
        ep, wp, sp = _p_err(b, 1.4, y2, pg_x=x0)
        e2 += ep
        w2 += wp
        e2 += [_e("kfp", "box", 2.45, y1, b, "K_fp", params=["reg_k_fp"]),
               _e("kpp", "box", 2.45, y2, b, "K_pp", params=["reg_k_pp"]),
               _e("s_p", "sum", _X_BAUX, y1, b),
               _e("pon", "box", _X_BAUX, -2.75, b, "× pitch_on", params=["reg_pitch_on"])]
        w2 += [Wire(s, "kfp", text="Δf"), Wire(sp, "kpp", text="P_g − P_set"),
               Wire("kfp", "s_p", sign="+"), Wire("kpp", "s_p", route="hv", sign="+"),
               Wire("s_p", "pon"), Wire("pon", "s2", sign="+", signal="beta_aux")]
        speed_out, speed_keys = "Fig. 4.7", ("reg_k_fs", "reg_k_ps")
    not_shown = {k_: f"speed side, {speed_out}" for k_ in speed_keys}
    not_shown.update(_REG_UNUSED[reg])
    return BlockFigure(fid, title, section, (pitch_controller, factory), tuple(els + e2),
                       tuple(wires + w2),
                       elsewhere=((b, "P_aux", f"to the speed controller ({speed_out})"),),
                       not_shown=not_shown)


def _fig_4_5() -> BlockFigure:
    b = "pset"
    k = "pset_"
    els = [
        _port("in", "in_pg", "P_g", -1.0, 0.0, b, note="converter"),
        _e("d_in", "dot", -0.35, 0.0, b),
        _e("wo", "box", 0.75, 0.0, b, "derivative (washout)\ns / (1 + s·T_d)",
           params=[k + "t_d"], states=["x_w"]),
        _e("lp", "box", 2.5, 0.0, b, "low-pass\n1 / (1 + s·T_lp)", params=[k + "t_lp"],
           states=["d_f"]),
        _e("lim", "box", 4.05, 0.0, b, "limiter\n[D_min, D_max]", params=[k + "d_min", k + "d_max"]),
        _e("law", "box", 6.65, 0.0, b,
           "set-point rate (Sec. 4.2.1)\ndP_set/dt = k(|D|)·D while P_g moves\naway from P_set, "
           "else 0;  k = k_slow (|D| < d_1),\nk_mid (|D| < d_2), k_fast;  falling side k_fall_*;"
           "\nsmooth gates",
           params=[k + n for n in ("d_1", "d_2", "k_slow", "k_mid", "k_fast", "k_fall_slow",
                                   "k_fall_mid", "k_fall_fast", "eps_p", "eps_d")]),
        _e("integ", "box", 9.45, 0.0, b, "integrator 1 / s\nP_set(0) = P_g(0)",
           states=["P_set"]),
        _e("d_o", "dot", 10.3, 0.0, b),
        _port("out", "out_pset", "P_set", 10.7, 0.0, b, note="to P-reg / c-reg"),
    ]
    wires = [
        Wire("in_pg", "d_in"),
        Wire("d_in", "wo"),
        Wire("wo", "lp", text="dP_g/dt"),
        Wire("lp", "lim"),
        Wire("lim", "law", text="D"),
        Wire("d_in", "law", route="via", via=-1.0, text="P_g"),
        Wire("law", "integ", text="dP_set/dt"),
        Wire("integ", "d_o"),
        Wire("d_o", "out_pset"),
        Wire("d_o", "law", route="via", via=1.05, text="P_set"),
    ]
    return BlockFigure("4.5", "Variable power set point", "Sec. 4.2.1", (set_point,), tuple(els),
                       tuple(wires))


_BLOCK_FIGURES: dict[str, Callable[[], BlockFigure]] = {
    "3.3": _fig_3_3,
    "3.6": _fig_3_6,
    "4.1": lambda: _speed_reg("4.1", "Speed controller with frequency control (f-reg)",
                              "Sec. 4.1", "f"),
    "4.2": lambda: _pitch_reg("4.2", "Pitch controller with frequency control (f-reg)",
                              "Sec. 4.1", "f"),
    "4.3": lambda: _speed_reg("4.3", "Speed controller with active power feedback (P-reg)",
                              "Sec. 4.2", "p"),
    "4.4": lambda: _pitch_reg("4.4", "Pitch controller with active power feedback (P-reg)",
                              "Sec. 4.2", "p"),
    "4.5": _fig_4_5,
    "4.7": lambda: _speed_reg("4.7", "Speed controller with frequency control and active power "
                              "feedback (c-reg)", "Sec. 4.3", "c"),
    "4.8": lambda: _pitch_reg("4.8", "Pitch controller with frequency control and active power "
                              "feedback (c-reg)", "Sec. 4.3", "c"),
}


def block_figure(figure_id: str) -> BlockFigure:
    """The declarative description of a controller figure (``"3.3"``, ``"4.7"``, ...)."""
    fid = _norm_id(figure_id)
    try:
        return _BLOCK_FIGURES[fid]()
    except KeyError:
        raise KeyError(f"no block-level figure {figure_id!r}; have {sorted(_BLOCK_FIGURES)}") \
            from None


def check_block_figure(bf: BlockFigure) -> dict[str, Any]:
    """Check ``bf`` against its blocks' specs; returns the specs and systems by block name.

    Raises :class:`DiagramError` naming every mismatch: an element using a parameter or state
    its block does not have, a port or wire naming a signal the block does not have, an input,
    output, state or parameter of a drawn block that appears nowhere in the figure.
    """
    systems = bf.systems()
    specs = {n: spec_of(s) for n, s in systems.items()}
    errors: list[str] = []
    keys = [e.key for e in bf.elements]
    if len(set(keys)) != len(keys):
        errors.append(f"duplicate element keys {sorted(k for k in keys if keys.count(k) > 1)}")
    el = {e.key: e for e in bf.elements}
    used_params: dict[str, set[str]] = {n: set() for n in specs}
    used_states: dict[str, list[str]] = {n: [] for n in specs}
    ins: dict[str, set[str]] = {n: set() for n in specs}
    outs: dict[str, set[str]] = {n: set() for n in specs}
    for e in bf.elements:
        if e.block not in specs:
            errors.append(f"element {e.key!r}: block {e.block!r} is not drawn ({sorted(specs)})")
            continue
        sp = specs[e.block]
        for p in e.params:
            if p not in sp.param_keys:
                errors.append(f"element {e.key!r}: parameter {p!r} is not in block "
                              f"{e.block!r}'s param_keys")
            used_params[e.block].add(p)
        for st in e.states:
            if st not in sp.states:
                errors.append(f"element {e.key!r}: state {st!r} is not a state of block "
                              f"{e.block!r} {sp.states}")
            used_states[e.block].append(st)
        if e.kind == "in":
            if e.signal not in sp.inputs:
                errors.append(f"input port {e.key!r}: {e.signal!r} is not an input of block "
                              f"{e.block!r} {sp.inputs}")
            ins[e.block].add(e.signal)
        elif e.kind == "out":
            if e.signal not in sp.outputs:
                errors.append(f"output port {e.key!r}: {e.signal!r} is not an output of block "
                              f"{e.block!r} {sp.outputs}")
            outs[e.block].add(e.signal)
    for w in bf.wires:
        if w.src not in el or w.dst not in el:
            errors.append(f"wire {w.src!r} -> {w.dst!r}: unknown element")
            continue
        a, z = el[w.src], el[w.dst]
        if w.signal:
            if a.block in specs and w.signal not in specs[a.block].outputs:
                errors.append(f"wire {w.src!r} -> {w.dst!r}: {w.signal!r} is not an output of "
                              f"block {a.block!r}")
            if z.block in specs and w.signal not in specs[z.block].inputs:
                errors.append(f"wire {w.src!r} -> {w.dst!r}: {w.signal!r} is not an input of "
                              f"block {z.block!r}")
            outs.setdefault(a.block, set()).add(w.signal)
            ins.setdefault(z.block, set()).add(w.signal)
        elif a.block != z.block:
            errors.append(f"wire {w.src!r} -> {w.dst!r} joins blocks {a.block!r} and "
                          f"{z.block!r} without naming the signal")
    for blk, sig, _ in bf.elsewhere:
        if blk not in specs or sig not in specs[blk].outputs:
            errors.append(f"elsewhere: {sig!r} is not an output of block {blk!r}")
        outs.setdefault(blk, set()).add(sig)
    for n, sp in specs.items():
        for s in sp.inputs:
            if s not in ins[n]:
                errors.append(f"block {n!r}: input {s!r} appears nowhere in Fig. {bf.id}")
        for s in sp.outputs:
            if s not in outs[n]:
                errors.append(f"block {n!r}: output {s!r} appears nowhere in Fig. {bf.id}")
        for st in sp.states:
            c = used_states[n].count(st)
            if c != 1:
                errors.append(f"block {n!r}: state {st!r} is held by {c} elements (need 1)")
        for p in sp.param_keys:
            if p not in used_params[n] and p not in bf.not_shown:
                errors.append(f"block {n!r}: parameter {p!r} is used by no element of Fig. "
                              f"{bf.id} and not declared in not_shown")
    all_keys = {p for sp in specs.values() for p in sp.param_keys}
    for p in bf.not_shown:
        if p not in all_keys:
            errors.append(f"not_shown: {p!r} is not a parameter of {sorted(specs)}")
        elif any(p in used_params[n] for n in specs):
            errors.append(f"not_shown: {p!r} is used by an element")
    for n in specs:
        for p in used_params[n]:
            try:
                _param_info(p)
            except KeyError as exc:
                errors.append(str(exc))
    if errors:
        raise DiagramError(f"Fig. {bf.id} ({bf.title}) no longer matches the code:\n  "
                           + "\n  ".join(errors))
    return {"specs": specs, "systems": systems}


def _block_signature(bf: BlockFigure) -> dict[str, Any]:
    chk = check_block_figure(bf)
    specs, systems = chk["specs"], chk["systems"]
    el = {e.key: e for e in bf.elements}
    inputs: list[str] = []
    outputs: list[str] = []
    for e in bf.elements:
        if e.kind == "in" and e.signal not in inputs:
            inputs.append(e.signal)
        if e.kind == "out" and e.signal not in outputs:
            outputs.append(e.signal)
    conns = [{"signal": w.signal, "unit": unit(w.signal), "from": el[w.src].block,
              "to": el[w.dst].block} for w in bf.wires if w.signal]
    shown = [p for n, sp in specs.items() for p in sp.param_keys if p not in bf.not_shown]
    return {
        "figure": f"Fig. {bf.id}",
        "title": bf.title,
        "kind": "block",
        "factories": [_qualname(f) for f in bf.factories],
        "blocks": {n: {"inputs": [_sig(s) for s in sp.inputs],
                       "outputs": [_sig(s) for s in sp.outputs],
                       "states": [f"{n}_{s}" for s in sp.states],
                       "param_keys": list(sp.param_keys)} for n, sp in specs.items()},
        "inputs": [_sig(s) for s in inputs],
        "outputs": [_sig(s) for s in outputs],
        "elsewhere": [f"{b}.{_sig(s)} goes {where}" for b, s, where in bf.elsewhere],
        "connections": conns,
        "parameters": [f"{p} [{_param_info(p)['unit']}]" for p in shown],
        "not_shown": sorted(bf.not_shown),
        "elements": [{"key": e.key, "block": e.block, "params": list(e.params),
                      "states": list(e.states)} for e in bf.elements if e.params or e.states],
        "_values": {p: _fmt_value(systems[n].params[p]) for n, sp in specs.items()
                    for p in sp.param_keys if p not in bf.not_shown},
    }


# -- rendering of block figures ----------------------------------------------------------
_C_PARAM = "0.38"
_C_STATE = "#1f4e9a"
_C_PORT = "#7a2a00"
_C_SIGNAL = "0.1"
_F_BOX, _F_SMALL, _F_PORT = 8.0, 6.5, 7.5
_R_SUM, _R_MUL, _R_DOT = 0.1, 0.11, 0.028


@dataclass
class _Geo:
    w: float = 0.0
    h: float = 0.0
    r: float = 0.0


def _box_rows(e: Element) -> list[tuple[str, dict[str, Any]]]:
    rows: list[tuple[str, dict[str, Any]]] = [(ln, {"size": _F_BOX}) for ln in e.text.split("\n")]
    widest = max(_measure(s, kw["size"]) for s, kw in rows)
    if e.params:
        for ln in _wrap_names(list(e.params), max(widest, 1.3), _F_SMALL):
            rows.append((ln, {"size": _F_SMALL, "color": _C_PARAM, "family": "monospace"}))
    if e.states:
        rows.append(("state: " + ", ".join(e.states),
                     {"size": _F_SMALL, "color": _C_STATE, "style": "italic"}))
    return rows


def _geometry(e: Element) -> _Geo:
    if e.kind == "box":
        rows = _box_rows(e)
        w = max(_measure(s, kw.get("size", 8), style=kw.get("style", "normal"),
                         family=kw.get("family", "sans-serif")) for s, kw in rows) + 0.16
        h = sum(_lh(kw.get("size", 8)) for _, kw in rows) + 0.12
        return _Geo(w=max(w, 0.45), h=max(h, 0.34))
    if e.kind == "sum":
        return _Geo(r=_R_SUM)
    if e.kind == "mul":
        return _Geo(r=_R_MUL)
    return _Geo()


def _offset(e: Element, g: _Geo, dx: float, dy: float) -> float:
    """Distance from the centre to the element's edge in direction (dx, dy) (axis-aligned)."""
    if e.kind == "box":
        return g.w / 2 if abs(dx) > abs(dy) else g.h / 2
    return g.r


def _route(w: Wire, a: Element, z: Element) -> list[tuple[float, float]]:
    s, d = (a.x, a.y), (z.x, z.y)
    r = w.route
    if r == "auto":
        if abs(a.y - z.y) < 1e-9 or abs(a.x - z.x) < 1e-9:
            return [s, d]
        r = "hv"
    if r == "hv":
        return [s, (z.x, a.y), d]
    if r == "vh":
        return [s, (a.x, z.y), d]
    if r == "via":
        if w.via is None:
            raise DiagramError(f"wire {w.src}->{w.dst}: route 'via' needs via")
        return [s, (a.x, w.via), (z.x, w.via), d]
    raise DiagramError(f"wire {w.src}->{w.dst}: unknown route {w.route!r}")


def _unit_vec(p, q) -> tuple[float, float]:
    dx, dy = q[0] - p[0], q[1] - p[1]
    n = math.hypot(dx, dy) or 1.0
    return dx / n, dy / n


_BBox = tuple[float, float, float, float]


def _union(a: _BBox | None, b: _BBox) -> _BBox:
    if a is None:
        return b
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def _draw_port(cv: _Canvas, e: Element) -> _BBox:
    """A port's or constant's label (and note); returns the label's bounding box."""
    label = _sig(e.signal) if e.kind in ("in", "out") else e.text
    color = _C_PORT if e.kind in ("in", "out") else "0.2"
    weight = "bold" if e.kind != "const" else "normal"
    note = f"({e.note})" if e.note else ""
    side = e.side or "left"
    gap = 0.06
    bb: _BBox | None = None
    small = dict(size=_F_SMALL, color="0.4", style="italic")
    if side in ("left", "right"):
        ha = "right" if side == "left" else "left"
        x = e.x - gap if side == "left" else e.x + gap
        cv.text(x, e.y, label, size=_F_PORT, ha=ha, va="center", color=color, weight=weight)
        bb = _union(bb, cv.last_bbox)
        if note:
            cv.text(x, e.y + _lh(_F_PORT) * 0.95, note, ha=ha, va="center", **small)
            bb = _union(bb, cv.last_bbox)
    elif side == "top":
        y = e.y - gap
        if note:
            cv.text(e.x, y, note, ha="center", va="bottom", **small)
            bb = _union(bb, cv.last_bbox)
            y -= _lh(_F_SMALL)
        cv.text(e.x, y, label, size=_F_PORT, ha="center", va="bottom", color=color,
                weight=weight)
        bb = _union(bb, cv.last_bbox)
    else:  # bottom
        cv.text(e.x, e.y + gap, label, size=_F_PORT, ha="center", va="top", color=color,
                weight=weight)
        bb = _union(bb, cv.last_bbox)
        if note:
            cv.text(e.x, e.y + gap + _lh(_F_PORT), note, ha="center", va="top", **small)
            bb = _union(bb, cv.last_bbox)
    assert bb is not None
    return bb


def _draw_block_elements(cv: _Canvas, bf: BlockFigure) -> list[tuple[str, _BBox, set[str]]]:
    """Draw the chain; returns the drawn items (name, bounding box, related element keys)
    for the overlap check."""
    geo = {e.key: _geometry(e) for e in bf.elements}
    el = {e.key: e for e in bf.elements}
    items: list[tuple[str, _BBox, set[str]]] = []
    # block outlines (dashed) around each block's own elements
    for f in bf.factories:
        name = spec_of(f()).name
        members = [e for e in bf.elements
                   if e.block == name and e.kind not in ("in", "out", "const")]
        if not members:
            continue
        x0 = min(e.x - max(geo[e.key].w / 2, geo[e.key].r) for e in members) - 0.16
        x1 = max(e.x + max(geo[e.key].w / 2, geo[e.key].r) for e in members) + 0.16
        y0 = min(e.y - max(geo[e.key].h / 2, geo[e.key].r) for e in members) - 0.34
        y1 = max(e.y + max(geo[e.key].h / 2, geo[e.key].r) for e in members) + 0.16
        cv.box((x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0, fc="#f7f9fc", ec="#8aa0c0",
               lw=0.8, ls="--", round_=0.06, z=0.5)
        cv.text(x0 + 0.08, y0 + 0.06, f"block '{name}' = {f.__name__}()", size=_F_SMALL,
                ha="left", va="top", color="#4a6a9a", style="italic", z=6, bg="#f7f9fc")
        items.append((f"outline label of {name!r}", cv.last_bbox, set()))
        items.append((f"outline of {name!r}", (x0, y0, x1, y1), {"outline"}))
    for e in bf.elements:
        g = geo[e.key]
        if e.kind == "box":
            cv.box(e.x, e.y, g.w, g.h, ls="--" if e.dashed else "-",
                   fc="#fffdf5" if e.params or e.states else "white")
            rows = _box_rows(e)
            h = sum(_lh(kw.get("size", 8)) for _, kw in rows)
            cv.lines(e.x, e.y - h / 2, rows)
            items.append((e.key, (e.x - g.w / 2, e.y - g.h / 2, e.x + g.w / 2, e.y + g.h / 2),
                          {e.key}))
        elif e.kind in ("sum", "mul"):
            cv.circle(e.x, e.y, g.r)
            if e.kind == "mul":
                cv.text(e.x, e.y, "×", size=8, z=6)
            items.append((e.key, (e.x - g.r, e.y - g.r, e.x + g.r, e.y + g.r), {e.key}))
        elif e.kind == "dot":
            cv.circle(e.x, e.y, _R_DOT, fc="0.1", ec="0.1", z=6)
        elif e.kind in ("in", "out", "const"):
            items.append((f"label of {e.key}", _draw_port(cv, e), {e.key}))
    for w in bf.wires:
        a, z = el[w.src], el[w.dst]
        pts = _route(w, a, z)
        u0 = _unit_vec(pts[0], pts[1])
        u1 = _unit_vec(pts[-1], pts[-2])
        p0 = pts[0]
        pts[0] = (p0[0] + u0[0] * _offset(a, geo[a.key], *u0),
                  p0[1] + u0[1] * _offset(a, geo[a.key], *u0))
        p1 = pts[-1]
        pts[-1] = (p1[0] + u1[0] * _offset(z, geo[z.key], *u1),
                   p1[1] + u1[1] * _offset(z, geo[z.key], *u1))
        color = "#0b5d1e" if w.signal else _C_SIGNAL
        cv.polyline(pts, color=color, lw=1.5 if w.signal else 1.0, arrow=z.kind != "dot")
        if w.sign:
            ux, uy = -u1[0], -u1[1]  # direction of travel into dst
            nx, ny = (0.0, -1.0) if abs(ux) > abs(uy) else (-1.0, 0.0)
            cv.text(pts[-1][0] - 0.1 * ux + 0.085 * nx, pts[-1][1] - 0.1 * uy + 0.085 * ny,
                    w.sign, size=8.5, weight="bold", z=7)
            items.append((f"sign {w.src}->{w.dst}", cv.last_bbox, {w.dst}))
        label = f"{w.signal} [{unit(w.signal)}]" if w.signal else w.text
        if label:
            segs = list(zip(pts[:-1], pts[1:], strict=True))
            p, q = max(segs, key=lambda pq: math.hypot(pq[1][0] - pq[0][0], pq[1][1] - pq[0][1]))
            mx, my = (p[0] + q[0]) / 2, (p[1] + q[1]) / 2
            kw = dict(size=_F_SMALL + (0.5 if w.signal else 0), color=color,
                      weight="bold" if w.signal else "normal", bg="white", z=6)
            if abs(q[1] - p[1]) < 1e-9:
                cv.text(mx, my - 0.03, label, ha="center", va="bottom", **kw)
                room = abs(q[0] - p[0]) - 0.12  # keep clear of the arrow head and signs
                lb = cv.last_bbox
                if lb[2] - lb[0] > room:
                    items.append((f"label {w.src}->{w.dst} (longer than its segment)",
                                  lb, {"too long"}))
            else:
                cv.text(mx + 0.05, my, label, ha="left", va="center", **kw)
            items.append((f"label {w.src}->{w.dst}", cv.last_bbox, set()))
    return items


def _overlap(a: _BBox, b: _BBox, tol: float = 0.01) -> bool:
    return a[0] < b[2] - tol and b[0] < a[2] - tol and a[1] < b[3] - tol and b[1] < a[3] - tol


def _inside(a: _BBox, b: _BBox) -> bool:
    return b[0] <= a[0] and a[2] <= b[2] and b[1] <= a[1] and a[3] <= b[3]


def _wire_segments(bf: BlockFigure):
    """(segment, {src, dst}) of every wire, clipped to the element edges."""
    geo = {e.key: _geometry(e) for e in bf.elements}
    el = {e.key: e for e in bf.elements}
    for w in bf.wires:
        a, z = el[w.src], el[w.dst]
        pts = _route(w, a, z)
        u0 = _unit_vec(pts[0], pts[1])
        u1 = _unit_vec(pts[-1], pts[-2])
        d0, d1 = _offset(a, geo[a.key], *u0), _offset(z, geo[z.key], *u1)
        pts[0] = (pts[0][0] + u0[0] * d0, pts[0][1] + u0[1] * d0)
        pts[-1] = (pts[-1][0] + u1[0] * d1, pts[-1][1] + u1[1] * d1)
        for p, q in zip(pts[:-1], pts[1:], strict=True):
            yield (p, q), {w.src, w.dst}


def _seg_hits(seg, b: _BBox, tol: float = 0.02) -> bool:
    """Does an axis-parallel segment pass through the box ``b``?"""
    (x0, y0), (x1, y1) = seg
    if abs(y0 - y1) < 1e-12:
        return (b[1] + tol < y0 < b[3] - tol and min(x0, x1) < b[2] - tol
                and max(x0, x1) > b[0] + tol)
    if abs(x0 - x1) < 1e-12:
        return (b[0] + tol < x0 < b[2] - tol and min(y0, y1) < b[3] - tol
                and max(y0, y1) > b[1] + tol)
    return _overlap((min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)), b)


def block_overlaps(figure: str | BlockFigure) -> list[str]:
    """Pairs of drawn items (boxes, junctions, labels, signs) that overlap in a controller
    figure, and block outlines that cut through an element; empty when the picture is clean."""
    bf = figure if isinstance(figure, BlockFigure) else block_figure(figure)
    items = _draw_block_elements(_Canvas(), bf)
    out = []
    plain = [it for it in items if not it[2] & {"outline", "too long"}]
    for i, (na, ba, ka) in enumerate(plain):
        for nb, bb, kb in plain[i + 1:]:
            if ka & kb:
                continue
            if _overlap(ba, bb):
                out.append(f"{na} overlaps {nb}")
    for seg, ends in _wire_segments(bf):
        for na, ba, ka in plain:
            if ka & ends or not ka:
                continue
            if _seg_hits(seg, ba):
                out.append(f"wire {'->'.join(sorted(ends))} crosses {na}")
    out += [name for name, _, keys in items if "too long" in keys]
    ports = {e.key for e in bf.elements if e.kind in ("in", "out")}
    for no, bo, _ in (it for it in items if "outline" in it[2]):
        for na, ba, ka in plain:
            if ka & ports and _overlap(ba, bo):
                out.append(f"{na} (an interface port) lies inside the {no}")
            elif _overlap(ba, bo) and not _inside(ba, bo):
                out.append(f"{na} is cut by the {no}")
    return out


def _draw_param_panel(cv: _Canvas, bf: BlockFigure, sig: dict[str, Any], x: float,
                      y: float) -> None:
    """Interface (from the BlockSpecs) and parameter table (ParamSet units and sources)."""
    cv.text(x, y, "Interface (generated from the BlockSpecs)", size=8, ha="left", va="top",
            weight="bold")
    y += _lh(8) + 0.04
    for name, b in sig["blocks"].items():
        f = next(f for f in bf.factories if spec_of(f()).name == name)
        ins = ", ".join(b["inputs"]) or "-"
        outs = ", ".join(b["outputs"]) or "-"
        sts = ", ".join(b["states"]) or "-"
        cv.text(x, y, f"{name}  =  {_qualname(f)}()", size=7, ha="left", va="top",
                family="monospace", weight="bold")
        y += _lh(7)
        for lab, txt in (("inputs ", ins), ("outputs", outs), ("states ", sts)):
            cv.text(x + 0.15, y, f"{lab}  {txt}", size=7, ha="left", va="top",
                    family="monospace")
            y += _lh(7)
        y += 0.04
    if bf.elsewhere:
        for b, s, where in bf.elsewhere:
            cv.text(x + 0.15, y, f"{b}.{_sig(s)} goes {where}", size=7, ha="left",
                    va="top", style="italic", color="0.3")
            y += _lh(7)
    y += 0.1
    cv.text(x, y, "Parameters (defaults of the factories; units and sources from "
            "wtcontrol.params)", size=8, ha="left", va="top", weight="bold")
    y += _lh(8) + 0.04
    rows = [(p, v, _param_info(p)) for p, v in sig["_values"].items()]
    wn = max(_measure(p, 7, family="monospace") for p, _, _ in rows) + 0.15
    wv = max(_measure(v, 7, family="monospace") for _, v, _ in rows) + 0.15
    wu = max(_measure(i["unit"], 7) for _, _, i in rows) + 0.15
    cols = [x, x + wn, x + wn + wv, x + wn + wv + wu]
    for c, h in zip(cols, ("name", "value", "unit", "source"), strict=True):
        cv.text(c, y, h, size=7, ha="left", va="top", color="0.35", style="italic")
    y += _lh(7)
    for p, v, info in rows:
        src = textwrap.shorten(info["source"], width=78, placeholder=" …")
        cv.text(cols[0], y, p, size=7, ha="left", va="top", family="monospace")
        cv.text(cols[1], y, v, size=7, ha="left", va="top", family="monospace")
        cv.text(cols[2], y, info["unit"], size=7, ha="left", va="top")
        cv.text(cols[3], y, src, size=6.5, ha="left", va="top", color="0.3")
        y += _lh(7)
    if bf.not_shown:
        y += 0.06
        txt = "; ".join(f"{p} ({why})" for p, why in bf.not_shown.items())
        for ln in textwrap.wrap("Not used in this figure: " + txt, width=150):
            cv.text(x, y, ln, size=6.5, ha="left", va="top", color="0.4", style="italic")
            y += _lh(6.5)


def draw_block_figure(bf: BlockFigure) -> Figure:
    """Render a controller figure (chain, block outlines, interface, parameter table)."""
    sig = _block_signature(bf)
    cv = _Canvas()
    _draw_block_elements(cv, bf)
    top, bottom, left = cv.y0, cv.y1, cv.x0
    title = f"Fig. {bf.id} — {bf.title}  ({bf.section})"
    cv.text(left, top - 0.5, title, size=11, ha="left", va="bottom", weight="bold")
    cv.text(left, top - 0.22, "Generated by wtcontrol.diagrams from "
            + ", ".join(f"{_qualname(f)}()" for f in bf.factories)
            + "; green arrows are signals between blocks.", size=7, ha="left", va="bottom",
            color="0.35")
    _draw_param_panel(cv, bf, sig, left, bottom + 0.35)
    return cv.render()


# ==========================================================================================
# System-level diagrams from an Assembly
# ==========================================================================================
@dataclass
class _Node:
    name: str
    title: str
    sub: list[str]
    inputs: list[str]
    outputs: list[str]
    members: list[str]
    layer: int = 0
    x: float = 0.0
    y: float = 0.0
    w: float = 0.0
    h: float = 0.0
    is_input: bool = False

    def port_y(self, sig: str, side: str) -> float:
        ports = self.inputs if side == "in" else self.outputs
        if self.is_input:
            return self.y
        n = max(len(self.inputs), len(self.outputs), 1)
        top = self.y - self.h / 2 + self._header
        span = n * _PITCH
        k = ports.index(sig)
        return top + (k + 0.5) * span / len(ports)

    _header: float = 0.0


_PITCH = 0.2
_CH = 0.13  # channel spacing [in]
_LANE = 0.17  # lane spacing [in]
_C_FWD = "0.15"
_C_BACK = "#1f4e9a"
_C_LONG = "#6b3d00"
_C_OUT = "#c0392b"


def _graph(asm, groups: dict[str, Sequence[str]] | None):
    """Nodes (blocks or collapsed groups), edges (signal, src, dst) and the producers."""
    specs = [spec_of(b) for b in asm.blocks]
    groups = dict(groups or {})
    group_of: dict[str, str] = {}
    for g, members in groups.items():
        for m in members:
            group_of[m] = g
    producer: dict[str, str] = {s: f"in:{s}" for s in asm.inputs}
    for sp in specs:
        for s in sp.outputs:
            producer[s] = group_of.get(sp.name, sp.name)
    consumers: dict[str, list[str]] = {}
    for sp in specs:
        for s in sp.inputs:
            consumers.setdefault(s, []).append(group_of.get(sp.name, sp.name))
    nodes: dict[str, _Node] = {}
    for s in asm.inputs:
        nodes[f"in:{s}"] = _Node(f"in:{s}", s, [], [], [s], [], is_input=True)
    for sp in specs:
        nname = group_of.get(sp.name, sp.name)
        if nname in groups:
            if nname not in nodes:
                mem = [m for m in groups[nname]]
                nodes[nname] = _Node(nname, nname, [], [], [], mem)
            continue
        n_par = len(sp.param_keys)
        sub = (["states: " + ", ".join(sp.states)] if sp.states else ["static (no states)"])
        pre = sorted({k.split("_")[0] for k in sp.param_keys})
        sub.append(f"{n_par} param{'s' if n_par != 1 else ''}"
                   + (f": {', '.join(p + '_*' for p in pre)}" if n_par else ""))
        nodes[nname] = _Node(nname, nname, sub, list(sp.inputs), list(sp.outputs), [sp.name])
    # group interfaces: signals crossing the group boundary (or exposed)
    spec_by = {sp.name: sp for sp in specs}
    for g in groups:
        if g not in nodes:
            raise DiagramError(f"group {g!r}: none of its blocks {list(groups[g])} is in "
                               f"{asm.name}")
        node = nodes[g]
        mem = [m for m in node.members if m in spec_by]
        node.members = mem
        produced = [s for m in mem for s in spec_by[m].outputs]
        for m in mem:
            for s in spec_by[m].inputs:
                if producer.get(s) != g and s not in node.inputs:
                    node.inputs.append(s)
        for s in produced:
            outside = any(c != g for c in consumers.get(s, []))
            if outside and s not in node.outputs:
                node.outputs.append(s)
        nst = sum(len(spec_by[m].states) for m in mem)
        npar = sum(len(spec_by[m].param_keys) for m in mem)
        node.sub = [f"blocks: {', '.join(mem)}", f"{nst} states, {npar} params"]
    edges: list[tuple[str, str, str]] = []
    for nname, node in nodes.items():
        for s in node.inputs:
            src = producer.get(s)
            if src is None:
                raise DiagramError(f"{asm.name}: input {s!r} of {nname!r} has no producer")
            e = (s, src, nname)
            if e not in edges:
                edges.append(e)
    return nodes, edges, producer, specs


def _layers(nodes: dict[str, _Node], edges, feedback: set[str]) -> set[tuple[str, str, str]]:
    """Assign ``node.layer`` (inputs 0); returns the set of feedback edges."""
    succ: dict[str, list[tuple[str, str, str]]] = {n: [] for n in nodes}
    for e in edges:
        succ[e[1]].append(e)
    back: set[tuple[str, str, str]] = {e for e in edges if e[0] in feedback}
    state: dict[str, int] = {}

    def dfs(n: str) -> None:
        state[n] = 1
        for e in succ[n]:
            if e in back:
                continue
            m = e[2]
            if state.get(m) == 1:
                back.add(e)
            elif m not in state:
                dfs(m)
        state[n] = 2

    roots = [n for n in nodes if nodes[n].is_input]
    for r in roots:
        if r not in state:
            dfs(r)
    for n in nodes:
        if n not in state:
            dfs(n)
    # a named feedback signal is drawn as feedback only where it closes a cycle
    fwd_succ: dict[str, set[str]] = {n: set() for n in nodes}
    for e in edges:
        if e not in back:
            fwd_succ[e[1]].add(e[2])

    def reaches(a: str, b: str) -> bool:
        seen, stack = {a}, [a]
        while stack:
            m = stack.pop()
            if m == b:
                return True
            for k in fwd_succ[m] - seen:
                seen.add(k)
                stack.append(k)
        return False

    for e in [e for e in edges if e[0] in feedback]:
        if not reaches(e[2], e[1]):
            back.discard(e)
            fwd_succ[e[1]].add(e[2])
    fwd = [e for e in edges if e not in back]
    pred: dict[str, list[str]] = {n: [] for n in nodes}
    for e in fwd:
        pred[e[2]].append(e[1])
    layer: dict[str, int] = {}

    def lay(n: str) -> int:
        if n in layer:
            return layer[n]
        if nodes[n].is_input:
            layer[n] = 0
            return 0
        layer[n] = 1  # guard (the forward graph is acyclic)
        layer[n] = 1 + max((lay(p) for p in pred[n]), default=0)
        return layer[n]

    for n in nodes:
        lay(n)
    # sources without inputs: as close to their consumers as possible
    for n in nodes:
        if not nodes[n].is_input and not pred[n]:
            succ_l = [layer[e[2]] for e in fwd if e[1] == n]
            if succ_l:
                layer[n] = max(1, min(succ_l) - 1)
    for n, node in nodes.items():
        node.layer = layer[n]
    return back


def _node_size(node: _Node) -> None:
    if node.is_input:
        node.w, node.h = 0.0, 0.3
        return
    wt = _measure(node.title, 9, weight="bold")
    subs = []
    for s in node.sub:
        subs += textwrap.wrap(s, 34) or [s]
    node.sub = subs
    ws = max((_measure(s, 6.5, style="italic") for s in subs), default=0)
    wi = max((_measure(s, 6.5) for s in node.inputs), default=0)
    node._header = _lh(9) + len(subs) * _lh(6.5) + 0.1
    n = max(len(node.inputs), len(node.outputs), 1)
    node.w = max(wt, ws, wi + 0.35, 0.9) + 0.2
    node.h = node._header + n * _PITCH + 0.06


def _pair_crossings(a: dict[str, Any], b: dict[str, Any]) -> int:
    """Crossings between channels ``a`` (left) and ``b`` (right) in one gap: ``a``'s stubs
    to the right cross ``b``'s vertical, ``b``'s stub from the left crosses ``a``'s."""
    alo, ahi = a["span"]
    blo, bhi = b["span"]
    return (sum(1 for y in a["right"] if blo < y < bhi)
            + sum(1 for y in b["left"] if alo < y < ahi))


def _order_channels(chans: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Left-to-right order of the channels in a gap with few crossings.

    Start: channels going up (targets above their source) by source, top first, then those
    going down by source, bottom first (each family is then crossing-free); then move single
    channels while that removes crossings.
    """
    if len(chans) < 2:
        return list(chans)

    def up(c: dict[str, Any]) -> bool:
        return bool(c["right"]) and sum(c["right"]) / len(c["right"]) < c["left"][0]

    order = (sorted([c for c in chans if up(c)], key=lambda c: c["left"][0])
             + sorted([c for c in chans if not up(c)], key=lambda c: -c["left"][0]))
    n = len(order)
    cm = [[_pair_crossings(order[i], order[j]) for j in range(n)] for i in range(n)]

    def cost(idx: list[int]) -> int:
        return sum(cm[idx[i]][idx[j]] for i in range(n) for j in range(i + 1, n))

    best = list(range(n))
    bc = cost(best)
    improved = True
    while improved and bc:
        improved = False
        for i in range(n):
            for j in range(n):
                if i == j:
                    continue
                trial = best[:i] + best[i + 1:]
                trial.insert(j, best[i])
                tc = cost(trial)
                if tc < bc:
                    best, bc, improved = trial, tc, True
    return [order[i] for i in best]


def _layout_and_draw(asm, title: str, subtitle: str, groups, feedback) -> tuple[_Canvas,
                                                                                   dict]:
    nodes, edges, producer, specs = _graph(asm, groups)
    back = _layers(nodes, edges, set(feedback or ()))
    for node in nodes.values():
        _node_size(node)
    nl = max(n.layer for n in nodes.values())
    cols: list[list[str]] = [[] for _ in range(nl + 1)]
    for name, node in nodes.items():
        cols[node.layer].append(name)

    def place_y() -> None:
        for c, names in enumerate(cols):
            gap = 0.45 if c == 0 else 0.32
            tot = sum(nodes[n].h for n in names) + gap * (len(names) - 1)
            y = -tot / 2
            for n in names:
                nodes[n].y = y + nodes[n].h / 2
                y += nodes[n].h + gap

    place_y()
    fwd = [e for e in edges if e not in back]
    for _ in range(3):  # barycentre sweeps
        for c in range(1, nl + 1):
            def key(n: str, c: int = c) -> float:
                ys = [nodes[e[1]].port_y(e[0], "out") for e in fwd
                      if e[2] == n and nodes[e[1]].layer < c]
                return sum(ys) / len(ys) if ys else nodes[n].y
            cols[c].sort(key=key)
            place_y()
    # exposed outputs and stubs
    exposed = set(asm.outputs)
    out_of = {n: [s for s in nodes[n].outputs] for n in nodes}
    # edges by source port
    by_src: dict[tuple[str, str], list[tuple[str, str, str]]] = {}
    for e in edges:
        by_src.setdefault((e[1], e[0]), []).append(e)
    # label zones and column x
    labw = []
    for names in cols:
        w = 0.0
        for n in names:
            if nodes[n].is_input:
                continue
            for s in out_of[n]:
                w = max(w, _measure(_sig(s), 7) + 0.12 + nodes[n].w / 2)
        labw.append(w)
    colw = [max((nodes[n].w for n in names), default=0.0) for names in cols]
    # channels per gap g (after column g): trunks of sources in column g, entries into g+1
    gaps: list[list[dict[str, Any]]] = [[] for _ in range(nl + 1)]
    trunks: dict[tuple[str, str], dict[str, Any]] = {}
    entries: dict[tuple[str, int, str], dict[str, Any]] = {}
    lanes: list[dict[str, Any]] = []
    for (src, s), es in by_src.items():
        c = nodes[src].layer
        ys = nodes[src].port_y(s, "out")
        tr = {"kind": "trunk", "src": src, "sig": s, "left": [ys], "right": [], "ys": [ys],
              "targets": [], "lanes": []}
        top_t = [e for e in es if e not in back and nodes[e[2]].layer > c + 1]
        bot_t = [e for e in es if e in back or nodes[e[2]].layer <= c]
        for e in es:
            if e in top_t or e in bot_t:
                continue
            yt = nodes[e[2]].port_y(s, "in")
            tr["right"].append(yt)
            tr["ys"].append(yt)
            tr["targets"].append(e)
        for kind, group in (("top", top_t), ("bottom", bot_t)):
            if not group:
                continue
            lane = {"kind": kind, "sig": s, "src": src, "entries": [], "from_gap": c}
            for e in group:
                d = nodes[e[2]].layer
                key = (s, d - 1, kind)
                if key not in entries:
                    en = {"kind": "entry", "sig": s, "lane": lane, "left": [], "right": [],
                          "ys": [], "targets": [], "gap": d - 1}
                    entries[key] = en
                    gaps[d - 1].append(en)
                    lane["entries"].append(en)
                en = entries[key]
                yt = nodes[e[2]].port_y(s, "in")
                en["right"].append(yt)
                en["ys"].append(yt)
                en["targets"].append(e)
            tr["lanes"].append(lane)
            lanes.append(lane)
        trunks[(src, s)] = tr
        gaps[c].append(tr)
    # lane y positions: shorter lanes nearer the boxes
    ytop = min(n.y - n.h / 2 for n in nodes.values()) - 0.3
    ybot = max(n.y + n.h / 2 for n in nodes.values()) + 0.3
    for kind, y0, step in (("top", ytop, -_LANE), ("bottom", ybot, _LANE)):
        ls = [ln for ln in lanes if ln["kind"] == kind]
        ls.sort(key=lambda ln: max(abs(en["gap"] - ln["from_gap"]) for en in ln["entries"]))
        for i, ln in enumerate(ls):
            ln["y"] = y0 + i * step
    for tr in trunks.values():
        for ln in tr["lanes"]:
            tr["ys"].append(ln["y"])
    for en in entries.values():
        en["ys"].append(en["lane"]["y"])
        en["left"].append(en["lane"]["y"])
    for ch in [*trunks.values(), *entries.values()]:
        ch["span"] = (min(ch["ys"]), max(ch["ys"]))
    for g in range(nl + 1):
        tr = sorted([c for c in gaps[g] if c["kind"] == "trunk"], key=lambda c: c["left"][0])
        en = sorted([c for c in gaps[g] if c["kind"] == "entry"], key=lambda c: c["span"][0])
        gaps[g] = _order_channels(tr + en)
    # x positions
    x = 0.0
    colx = []
    stub_end = []
    for c in range(nl + 1):
        colx.append(x + colw[c] / 2)
        x += colw[c]
        zone = max(labw[c] - colw[c] / 2, 0.1)
        stub_end.append(x + zone + 0.04)
        start = x + zone + 0.12
        for i, ch in enumerate(gaps[c]):
            ch["x"] = start + i * _CH
        x = start + max(len(gaps[c]) - 1, 0) * _CH + 0.3
    for node in nodes.values():
        node.x = colx[node.layer]
    right_edge = x
    cv = _Canvas()

    def port_xy(n: str, s: str, side: str) -> tuple[float, float]:
        node = nodes[n]
        return (node.x + (node.w / 2 if side == "out" else -node.w / 2), node.port_y(s, side))

    # boxes
    for name, node in nodes.items():
        if node.is_input:
            cv.text(node.x - 0.08, node.y, _sig(node.outputs[0]), size=8, ha="right",
                    weight="bold", color=_C_PORT)
            continue
        grp = bool(groups and name in groups)
        cv.box(node.x, node.y, node.w, node.h, fc="#eef3fb" if grp else "#fffdf5",
               lw=1.3 if grp else 1.0)
        y = node.y - node.h / 2 + 0.05
        cv.text(node.x, y, node.title, size=9, weight="bold", va="top")
        y += _lh(9)
        for s in node.sub:
            cv.text(node.x, y, s, size=6.5, va="top", style="italic", color=_C_STATE)
            y += _lh(6.5)
        for s in node.inputs:
            px, py = port_xy(name, s, "in")
            cv.text(px + 0.07, py, s, size=6.5, ha="left", color="0.35")
    # output stubs with labels; exposed markers
    for name, node in nodes.items():
        for s in node.outputs:
            px, py = port_xy(name, s, "out")
            tr = trunks.get((name, s))
            xend = tr["x"] if tr else stub_end[node.layer]
            if not node.is_input:
                cv.text(px + 0.05, py - 0.025, _sig(s), size=7, ha="left", va="bottom",
                        color=_C_SIGNAL, bg="white", z=6)
            cv.polyline([(px, py), (xend, py)], color=_C_FWD, lw=1.0,
                        arrow=False if tr else False)
            if s in exposed and not node.is_input:
                cv.circle(px + 0.025, py, 0.03, fc=_C_OUT, ec=_C_OUT, z=7)
    # trunks, lanes and entries
    for tr in trunks.values():
        lo, hi = tr["span"]
        is_back = any(ln["kind"] == "bottom" for ln in tr["lanes"]) and not tr["targets"]
        color = _C_BACK if is_back else _C_FWD
        cv.polyline([(tr["x"], lo), (tr["x"], hi)], color=color, lw=1.0)
        ys_src = tr["left"][0]
        if lo < ys_src < hi:
            cv.circle(tr["x"], ys_src, _R_DOT, fc="0.1", ec="0.1", z=6)
        for e in tr["targets"]:
            tx, ty = port_xy(e[2], e[0], "in")
            cv.polyline([(tr["x"], ty), (tx, ty)], color=_C_FWD, lw=1.0, arrow=True)
            if lo < ty < hi:
                cv.circle(tr["x"], ty, _R_DOT, fc="0.1", ec="0.1", z=6)
    for ln in lanes:
        tr = trunks[(ln["src"], ln["sig"])]
        xs = [tr["x"]] + [en["x"] for en in ln["entries"]]
        color = _C_BACK if ln["kind"] == "bottom" else _C_LONG
        cv.polyline([(min(xs), ln["y"]), (max(xs), ln["y"])], color=color, lw=1.0)
        # lane label next to the source trunk
        lx = (min(xs) + max(xs)) / 2
        cv.text(lx, ln["y"] - 0.02, ln["sig"], size=6.5, va="bottom", color=color, bg="white",
                z=6)
        for en in ln["entries"]:
            lo, hi = en["span"]
            cv.polyline([(en["x"], lo), (en["x"], hi)], color=color, lw=1.0)
            if min(xs) < en["x"] < max(xs):
                cv.circle(en["x"], ln["y"], _R_DOT, fc=color, ec=color, z=6)
            for e in en["targets"]:
                tx, ty = port_xy(e[2], e[0], "in")
                cv.polyline([(en["x"], ty), (tx, ty)], color=color, lw=1.0, arrow=True)
                if lo < ty < hi:
                    cv.circle(en["x"], ty, _R_DOT, fc=color, ec=color, z=6)
    # exposed outputs panel
    top = min(n.y - n.h / 2 for n in nodes.values() if not n.is_input)
    px = right_edge + 0.1
    cv.text(px, top, "Exposed outputs", size=8, ha="left", va="top", weight="bold")
    y = top + _lh(8) + 0.03
    for s in asm.outputs:
        src = producer[s]
        cv.circle(px + 0.04, y + _lh(7) / 2, 0.03, fc=_C_OUT, ec=_C_OUT)
        cv.text(px + 0.12, y, f"{_sig(s)}  ← {src}", size=7, ha="left", va="top")
        y += _lh(7)
    # title and legend
    x0, y0 = cv.x0, cv.y0
    cv.text(x0, y0 - 0.42, title, size=11, ha="left", va="bottom", weight="bold")
    cv.text(x0, y0 - 0.18, subtitle, size=7, ha="left", va="bottom", color="0.35")
    yb = cv.y1 + 0.15
    legend = ("black: forward connections;  brown, above: forward connections skipping a layer;  "
              "blue, below: feedback (cycles broken depth-first from the inputs"
              + (f"; {', '.join(sorted(feedback))} drawn as feedback where it closes a loop"
                 if feedback else "")
              + ");  red dot: exposed output")
    cv.text(x0, yb, legend, size=6.5, ha="left", va="top", color="0.35", style="italic")
    info = {"nodes": nodes, "edges": edges, "back": back, "specs": specs, "producer": producer}
    return cv, info


def assembly_signature(asm, groups: dict[str, Sequence[str]] | None = None,
                       feedback: Iterable[str] = ()) -> dict[str, Any]:
    """What a system diagram of ``asm`` shows: blocks, inputs, outputs, connections."""
    nodes, edges, producer, specs = _graph(asm, groups)
    return {
        "kind": "system",
        "assembly": asm.name,
        "blocks": {sp.name: {"inputs": [_sig(s) for s in sp.inputs],
                             "outputs": [_sig(s) for s in sp.outputs],
                             "states": [f"{sp.name}_{s}" for s in sp.states],
                             "param_keys": list(sp.param_keys)} for sp in specs},
        "groups": {g: list(nodes[g].members) for g in (groups or {})},
        "inputs": [_sig(s) for s in asm.inputs],
        "outputs": [f"{_sig(s)} <- {producer[s]}" for s in asm.outputs],
        "connections": [{"signal": s, "unit": unit(s),
                         "from": src[3:] if src.startswith("in:") else src,
                         "to": dst, "external": src.startswith("in:")}
                        for s, src, dst in edges],
        "feedback_signals": sorted(feedback),
    }


def assembly_diagram(asm, title: str = "", subtitle: str = "",
                     groups: dict[str, Sequence[str]] | None = None,
                     feedback: Iterable[str] = ()) -> Figure:
    """Draw ``asm`` (an :class:`~wtcontrol.systems.Assembly`) as a block diagram.

    ``groups`` collapses named sets of blocks into one box (its interface: the signals that
    cross the group's boundary).  ``feedback`` names signals to draw as feedback (below)
    whatever the depth-first order says.
    """
    cv, _ = _layout_and_draw(asm, title or asm.name,
                             subtitle or f"Generated by wtcontrol.diagrams from Assembly "
                             f"{asm.name!r}", groups, tuple(feedback))
    return cv.render()


# ==========================================================================================
# The figure registry
# ==========================================================================================
@dataclass(frozen=True)
class FigureInfo:
    """One thesis figure: its id, title, picture file and the factory that makes it."""

    id: str
    title: str
    slug: str
    kind: str  # "block" or "system"
    factory: str  # module.function

    @property
    def filename(self) -> str:
        return f"fig_{self.id.replace('.', '_')}_{self.slug}.png"


def _turbine_group(asm) -> list[str]:
    from .systems import turbine_blocks

    cfg = asm.meta["config"]
    reg = asm.meta.get("user_regulator") or asm.meta["regulator"]
    names = [spec_of(b).name for b in turbine_blocks(cfg, reg)]
    present = {spec_of(b).name for b in asm.blocks}
    return [n for n in names if n in present]


def _optional(module: str, name: str) -> Callable:
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise FigureUnavailable(f"{module}.{name} cannot be imported ({exc})") from exc
    try:
        return getattr(mod, name)
    except AttributeError:
        raise FigureUnavailable(f"{module} has no {name} (yet)") from None


def _sys_3_1():
    from .systems import build_turbine

    asm = build_turbine(regulator="mppt")
    return asm, {}, (), "wtcontrol.systems.build_turbine(regulator='mppt')"


def _sys_6_1():
    build_island = _optional("wtcontrol.island", "build_island")
    asm = build_island()
    farm = _turbine_group(asm)
    return (asm, {"wind farm": farm}, ("f",),
            "wtcontrol.island.build_island() -- the wind farm's blocks collapsed into one box "
            "(Fig. 3.1 shows them)")


def _sys_7_1():
    build_black_start = _optional("wtcontrol.blackstart", "build_black_start")
    asm = build_black_start()
    turbine = _turbine_group(asm)
    return (asm, {"wind turbine": turbine}, ("f",),
            "wtcontrol.blackstart.build_black_start() -- the turbine's blocks collapsed into one "
            "box (Fig. 3.1 shows them)")


_SYSTEM_FIGURES: dict[str, tuple[str, Callable]] = {
    "3.1": ("Turbine model: aerodynamics, rotor, converter, speed and pitch control", _sys_3_1),
    "6.1": ("Island as a lumped system: six hydro units, bus with lumped inertia, load, "
            "wind farm", _sys_6_1),
    "7.1": ("Black start: wind turbine, synchronous generator with breaker, induction motor",
            _sys_7_1),
}

FIGURES: dict[str, FigureInfo] = {
    "3.1": FigureInfo("3.1", _SYSTEM_FIGURES["3.1"][0], "turbine", "system",
                      "wtcontrol.systems.build_turbine"),
    "3.3": FigureInfo("3.3", "Speed controller", "speed_controller", "block",
                      "wtcontrol.blocks.speed.speed_controller"),
    "3.6": FigureInfo("3.6", "Pitch controller", "pitch_controller", "block",
                      "wtcontrol.blocks.pitch.pitch_controller"),
    "4.1": FigureInfo("4.1", "Speed controller with f-reg", "speed_freg", "block",
                      "wtcontrol.blocks.speed.speed_controller + wtcontrol.blocks.freq.f_regulator"),
    "4.2": FigureInfo("4.2", "Pitch controller with f-reg", "pitch_freg", "block",
                      "wtcontrol.blocks.pitch.pitch_controller + wtcontrol.blocks.freq.f_regulator"),
    "4.3": FigureInfo("4.3", "Speed controller with P-reg", "speed_preg", "block",
                      "wtcontrol.blocks.speed.speed_controller + wtcontrol.blocks.power.p_regulator"),
    "4.4": FigureInfo("4.4", "Pitch controller with P-reg", "pitch_preg", "block",
                      "wtcontrol.blocks.pitch.pitch_controller + wtcontrol.blocks.power.p_regulator"),
    "4.5": FigureInfo("4.5", "Variable power set point", "set_point", "block",
                      "wtcontrol.blocks.power.set_point"),
    "4.7": FigureInfo("4.7", "Speed controller with c-reg", "speed_creg", "block",
                      "wtcontrol.blocks.speed.speed_controller + wtcontrol.blocks.power.c_regulator"),
    "4.8": FigureInfo("4.8", "Pitch controller with c-reg", "pitch_creg", "block",
                      "wtcontrol.blocks.pitch.pitch_controller + wtcontrol.blocks.power.c_regulator"),
    "6.1": FigureInfo("6.1", _SYSTEM_FIGURES["6.1"][0], "island", "system",
                      "wtcontrol.island.build_island"),
    "7.1": FigureInfo("7.1", _SYSTEM_FIGURES["7.1"][0], "black_start", "system",
                      "wtcontrol.blackstart.build_black_start"),
}


def _norm_id(figure_id: str) -> str:
    s = str(figure_id).strip().lower()
    for pre in ("fig.", "fig", "figure"):
        if s.startswith(pre):
            s = s[len(pre):].strip()
    s = s.lstrip("_ ").replace("_", ".")
    parts = s.split(".")
    return ".".join(parts[:2]) if len(parts) >= 2 else s


def figure_ids() -> list[str]:
    """Every thesis figure this module can draw, available or not."""
    return list(FIGURES)


def available_figures() -> dict[str, str | None]:
    """Figure id -> ``None`` if it can be drawn now, else why not (missing builder)."""
    out: dict[str, str | None] = {}
    for fid in FIGURES:
        if fid in _SYSTEM_FIGURES:
            try:
                _SYSTEM_FIGURES[fid][1]()
            except FigureUnavailable as exc:
                out[fid] = str(exc)
                continue
        out[fid] = None
    return out


def _system(fid: str):
    return _SYSTEM_FIGURES[fid][1]()


def signature(figure_id: str) -> dict[str, Any]:
    """What the picture of ``figure_id`` shows, as JSON-ready data.

    Signals (inputs, outputs with units), connections (signal, unit, from, to), the blocks'
    states and parameter names (with units for controller figures).  Parameter *values*
    are drawn but not part of the signature.  Raises :class:`FigureUnavailable` for a system
    figure whose builder does not exist yet.
    """
    fid = _norm_id(figure_id)
    if fid not in FIGURES:
        raise KeyError(f"no figure {figure_id!r}; have {list(FIGURES)}")
    info = FIGURES[fid]
    if fid in _BLOCK_FIGURES:
        sig = _block_signature(block_figure(fid))
        sig.pop("_values")
    else:
        asm, groups, feedback, call = _system(fid)
        sig = {"figure": f"Fig. {fid}", "title": info.title, "factories": [info.factory],
               "call": call.split(" -- ")[0], **assembly_signature(asm, groups, feedback)}
    sig["file"] = info.filename
    return json.loads(json.dumps(sig))


def signatures() -> dict[str, dict[str, Any]]:
    """The signatures of every figure that can be drawn now."""
    return {fid: signature(fid) for fid, why in available_figures().items() if why is None}


def draw(figure_id: str) -> Figure:
    """The picture of a thesis figure (``"3.1"``, ``"3.3"``, ..., ``"7.1"``)."""
    fid = _norm_id(figure_id)
    if fid not in FIGURES:
        raise KeyError(f"no figure {figure_id!r}; have {list(FIGURES)}")
    if fid in _BLOCK_FIGURES:
        return draw_block_figure(block_figure(fid))
    asm, groups, feedback, call = _system(fid)
    info = FIGURES[fid]
    cv, _ = _layout_and_draw(asm, f"Fig. {fid} — {info.title}",
                             f"Generated by wtcontrol.diagrams from {call}: one box per block, "
                             "connections resolved by signal name", groups, feedback)
    return cv.render()


# ==========================================================================================
# Writing
# ==========================================================================================
def _atomic_write(path: Path, write: Callable[[Any], None], binary: bool) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w", **({} if binary else {"encoding": "utf-8"})) \
                as fh:
            write(fh)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _dump_json(obj: Any, indent: int = 0, width: int = 96) -> str:
    """JSON with short lists and dicts on one line (readable diffs of signatures.json)."""
    flat = json.dumps(obj, ensure_ascii=False)
    if not isinstance(obj, (dict, list)) or len(flat) + indent <= width and (
            isinstance(obj, list) or indent > 0):
        return flat
    pad = " " * (indent + 1)
    if isinstance(obj, dict):
        items = [f"{pad}{json.dumps(k, ensure_ascii=False)}: {_dump_json(v, indent + 1, width)}"
                 for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}" if items else "{}"
    items = [pad + _dump_json(v, indent + 1, width) for v in obj]
    return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]" if items else "[]"


def _save_png(fig: Figure, fh, dpi: int) -> None:
    """Write ``fig`` as a PNG with a 256-colour palette (a quarter of the RGB size; the
    pictures are line art).  Without Pillow (a matplotlib dependency) plain ``savefig``."""
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover
        fig.savefig(fh, format="png", dpi=dpi, metadata={"Software": None})
        return
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    rgb = np.asarray(canvas.buffer_rgba())[..., :3]
    img = Image.fromarray(np.ascontiguousarray(rgb)).quantize(
        colors=256, method=Image.Quantize.FASTOCTREE)
    img.save(fh, format="png", optimize=True)


def _readme(avail: dict[str, str | None]) -> str:
    lines = [
        "# Thesis block diagrams, generated from the code",
        "",
        "The thesis's block-diagram figures are missing from its text; these pictures are drawn",
        "by `wtcontrol.diagrams` from the blocks and assembled systems themselves (their named",
        "inputs, outputs, states and parameters, connections resolved by signal name), so they",
        "cannot drift from the model.  Regenerate with `wtcontrol diagrams --out diagrams` (or",
        '`python -c "from wtcontrol.diagrams import write_all; write_all(\'diagrams\')"`);',
        "`tests/test_diagrams.py` fails when `signatures.json` (the signals, connections and",
        "parameter names each picture shows) no longer matches the code.",
        "",
        "| Thesis figure | Content | Factory | Picture |",
        "|---|---|---|---|",
    ]
    for fid, info in FIGURES.items():
        pic = f"[{info.filename}]({info.filename})" if avail[fid] is None else "not yet"
        fac = " + ".join(f"`{f.strip()}`" for f in info.factory.split("+"))
        lines.append(f"| Fig. {fid} | {info.title} | {fac} | {pic} |")
    waiting = {fid: why for fid, why in avail.items() if why is not None}
    if waiting:
        lines += ["", "## Waiting", ""]
        for fid, why in waiting.items():
            lines.append(f"- Fig. {fid}: {why}")
    lines += [
        "",
        "Controller figures (3.3-4.8): the chain of elements is a declarative description in",
        "`wtcontrol/diagrams.py` checked against the block's `BlockSpec` (every input, output,",
        "state and parameter must appear); the interface panel and parameter table are generated",
        "from the spec and the `ParamSet` dataclasses (values: the factories' defaults).",
        "System figures (3.1, 6.1, 7.1): one box per block, longest-path layers from the inputs,",
        "feedback routed below; in 6.1 and 7.1 the turbine's blocks are collapsed into one box.",
        "",
    ]
    return "\n".join(lines)


def write_all(out_dir: str | os.PathLike, dpi: int = DPI,
              figures: Iterable[str] | None = None) -> list[Path]:
    """Write the PNG of every available figure (or of ``figures``), ``signatures.json`` and
    ``README.md`` to ``out_dir``, each atomically (temp file + ``os.replace``).

    A system figure whose builder does not exist yet is listed as waiting in the README.
    Returns the paths written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    avail = available_figures()
    if figures is not None:
        wanted = {_norm_id(f) for f in figures}
        unknown = sorted(wanted - set(FIGURES))
        if unknown:
            raise KeyError(f"no figure(s) {unknown}; have {list(FIGURES)}")
        avail = {fid: (why if fid in wanted else why or "not requested in this run")
                 for fid, why in avail.items()}
    written: list[Path] = []
    sigs: dict[str, Any] = {}
    for fid, why in avail.items():
        if why is not None:
            continue
        fig = draw(fid)
        path = out / FIGURES[fid].filename
        _atomic_write(path, lambda fh, fig=fig: _save_png(fig, fh, dpi), binary=True)
        written.append(path)
        sigs[fid] = signature(fid)
    path = out / "signatures.json"
    _atomic_write(path, lambda fh: fh.write(_dump_json(sigs) + "\n"), binary=False)
    written.append(path)
    path = out / "README.md"
    _atomic_write(path, lambda fh: fh.write(_readme(avail)), binary=False)
    written.append(path)
    return written
