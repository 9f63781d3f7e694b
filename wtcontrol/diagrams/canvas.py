"""Drawing primitives of the diagrams: a recorded canvas in inches (y downward), rendered at
the end as a matplotlib ``Figure``; text measured with Agg metrics; the shared style.

Nothing here knows about blocks, signals or thesis figures.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, FancyBboxPatch

DPI = 110  #: resolution of the committed pictures

# -- style shared by the block and system renderers -----------------------------------------
_C_PARAM = "0.38"
_C_STATE = "#1f4e9a"
_C_PORT = "#7a2a00"
_C_SIGNAL = "0.1"
_F_BOX, _F_SMALL, _F_PORT = 8.0, 6.5, 7.5
_R_SUM, _R_MUL, _R_DOT = 0.1, 0.11, 0.028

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


def _unit_vec(p, q) -> tuple[float, float]:
    dx, dy = q[0] - p[0], q[1] - p[1]
    n = math.hypot(dx, dy) or 1.0
    return dx / n, dy / n


_BBox = tuple[float, float, float, float]


def _union(a: _BBox | None, b: _BBox) -> _BBox:
    if a is None:
        return b
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))
