"""Rendering of controller figures (Figs. 3.3-4.8): element geometry, wire routing between
element edges, signs and labels, block outlines, the overlap check, and the generated
interface / parameter panel.  The figures themselves are described in :mod:`.figures`."""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from typing import Any

from matplotlib.figure import Figure

from ..core.signals import unit
from ..engine.spec import spec_of
from .canvas import (
    _C_PARAM,
    _C_PORT,
    _C_SIGNAL,
    _C_STATE,
    _F_BOX,
    _F_PORT,
    _F_SMALL,
    _R_DOT,
    _R_MUL,
    _R_SUM,
    _BBox,
    _Canvas,
    _lh,
    _measure,
    _union,
    _unit_vec,
    _wrap_names,
)
from .check import _block_signature, _param_info, _qualname, _sig
from .figures import block_figure
from .model import BlockFigure, DiagramError, Element, Wire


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
    """The overlaps in a drawn controller figure; empty when the picture is clean.

    Pairs of drawn items (boxes, junctions, labels, signs) that overlap, wires that cross
    an item, interface ports inside a block outline, and block outlines that cut through an
    element.

    Parameters
    ----------
    figure : str or BlockFigure
        A controller figure's id (``"3.3"``) or its description.

    Returns
    -------
    list of str
        One line per overlap, naming the items.
    """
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
            "wtcontrol.core.params)", size=8, ha="left", va="top", weight="bold")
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
    """Render a controller figure: its chain, block outlines, interface and parameter table.

    Parameters
    ----------
    bf : BlockFigure
        The figure's description (:func:`~wtcontrol.diagrams.figures.block_figure`).

    Returns
    -------
    matplotlib.figure.Figure
        The picture (no pyplot state).
    """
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
