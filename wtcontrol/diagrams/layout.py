"""System-level diagrams (Figs. 3.1, 6.1, 7.1) from an :class:`~wtcontrol.models.turbine.Assembly`:
the graph (one node per block or collapsed group, one edge per signal resolved by name), a
layered layout (longest-path layers after the feedback edges are removed), channel and lane
routing of forward, long and feedback edges, and the drawing.

Which assembly each thesis figure shows, and how it is grouped, is in :mod:`.figures`.
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from matplotlib.figure import Figure

from ..core.signals import unit
from ..engine.spec import spec_of
from .canvas import _C_PORT, _C_SIGNAL, _C_STATE, _R_DOT, _Canvas, _lh, _measure
from .check import _sig
from .model import DiagramError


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
    """What a system diagram shows: blocks, groups, inputs, outputs and connections.

    Parameters
    ----------
    asm : Assembly
        The system.
    groups : dict of str to sequence of str, optional
        Named sets of blocks drawn as one box.
    feedback : iterable of str
        Signals drawn as feedback.

    Returns
    -------
    dict
        ``kind`` (``"system"``), ``assembly``, ``blocks`` (per block its inputs and outputs
        with units, states and parameter keys), ``groups``, ``inputs``, ``outputs`` and
        ``connections`` (signal, unit, from, to, external).
    """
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
    """Draw an assembled system as a block diagram.

    Parameters
    ----------
    asm : Assembly
        The system (:class:`~wtcontrol.models.turbine.Assembly`).
    title : str
        The title.
    subtitle : str
        A line below the title.
    groups : dict of str to sequence of str, optional
        Named sets of blocks, each collapsed into one box (its interface: the signals that
        cross the group's boundary).
    feedback : iterable of str
        Signals to draw as feedback (below), whatever the depth-first order says.

    Returns
    -------
    matplotlib.figure.Figure
        The picture.
    """
    cv, _ = _layout_and_draw(asm, title or asm.name,
                             subtitle or f"Generated by wtcontrol.diagrams from Assembly "
                             f"{asm.name!r}", groups, tuple(feedback))
    return cv.render()
