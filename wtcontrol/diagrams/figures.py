"""The thesis figures, described declaratively: what each picture shows.

* Controller figures (Figs. 3.3, 3.6, 4.1-4.5, 4.7, 4.8): the chain of elements (boxes,
  junctions, ports with their positions [in]) and the wires between them, per block.  Change a
  figure here; :func:`wtcontrol.diagrams.check_block_figure` checks the description against the
  block's ``BlockSpec`` (every input, output, state and parameter must appear) and
  :func:`wtcontrol.diagrams.block_overlaps` checks that nothing overlaps.  The drawing
  (:mod:`.blockdraw`) needs no change for a new element or wire.
* System figures (Figs. 3.1, 6.1, 7.1): which assembly, which blocks collapsed into one box,
  which signals drawn as feedback; the layout engine (:mod:`.layout`) places and routes them.
* :data:`FIGURES`: the registry of every thesis figure (id, title, file name, factory).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from ..engine.spec import spec_of
from ..models.blocks import (
    c_regulator,
    f_regulator,
    p_regulator,
    pitch_controller,
    set_point,
    speed_controller,
)
from .model import BlockFigure, Element, FigureUnavailable, Wire
from .model import element as _e
from .model import port as _port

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
    """The declarative description of a controller figure.

    Parameters
    ----------
    figure_id : str
        The thesis figure (``"3.3"``, ``"4.7"``, ...; ``"Fig. 3.3"`` also).

    Returns
    -------
    BlockFigure
        Its description.

    Raises
    ------
    KeyError
        If there is no controller figure of that id.
    """
    fid = _norm_id(figure_id)
    try:
        return _BLOCK_FIGURES[fid]()
    except KeyError:
        raise KeyError(f"no block-level figure {figure_id!r}; have {sorted(_BLOCK_FIGURES)}") \
            from None


# ==========================================================================================
# The figure registry
# ==========================================================================================
@dataclass(frozen=True)
class FigureInfo:
    """One thesis figure: its id, title, picture file and the factory that makes it.

    Parameters
    ----------
    id : str
        The thesis figure's number (``"3.1"``).
    title : str
        Its title.
    slug : str
        The short name in its file name.
    kind : str
        ``"block"`` (a controller figure) or ``"system"`` (an assembled system).
    factory : str
        The function that builds what it draws, ``module.function``.
    """

    id: str
    title: str
    slug: str
    kind: str  # "block" or "system"
    factory: str  # module.function

    @property
    def filename(self) -> str:
        """The picture's file name, ``fig_<id>_<slug>.png``."""
        return f"fig_{self.id.replace('.', '_')}_{self.slug}.png"


def _turbine_group(asm) -> list[str]:
    from ..models.turbine import turbine_blocks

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
    from ..models.turbine import build_turbine

    asm = build_turbine(regulator="mppt")
    return asm, {}, (), "wtcontrol.models.turbine.build_turbine(regulator='mppt')"


def _sys_6_1():
    build_island = _optional("wtcontrol.models.island", "build_island")
    asm = build_island()
    farm = _turbine_group(asm)
    return (asm, {"wind farm": farm}, ("f",),
            "wtcontrol.models.island.build_island() -- the wind farm's blocks collapsed into one box "
            "(Fig. 3.1 shows them)")


def _sys_7_1():
    build_black_start = _optional("wtcontrol.models.blackstart", "build_black_start")
    asm = build_black_start()
    turbine = _turbine_group(asm)
    return (asm, {"wind turbine": turbine}, ("f",),
            "wtcontrol.models.blackstart.build_black_start() -- the turbine's blocks collapsed into one "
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
                      "wtcontrol.models.turbine.build_turbine"),
    "3.3": FigureInfo("3.3", "Speed controller", "speed_controller", "block",
                      "wtcontrol.models.blocks.speed.speed_controller"),
    "3.6": FigureInfo("3.6", "Pitch controller", "pitch_controller", "block",
                      "wtcontrol.models.blocks.pitch.pitch_controller"),
    "4.1": FigureInfo("4.1", "Speed controller with f-reg", "speed_freg", "block",
                      "wtcontrol.models.blocks.speed.speed_controller"
                      " + wtcontrol.models.blocks.freq.f_regulator"),
    "4.2": FigureInfo("4.2", "Pitch controller with f-reg", "pitch_freg", "block",
                      "wtcontrol.models.blocks.pitch.pitch_controller"
                      " + wtcontrol.models.blocks.freq.f_regulator"),
    "4.3": FigureInfo("4.3", "Speed controller with P-reg", "speed_preg", "block",
                      "wtcontrol.models.blocks.speed.speed_controller"
                      " + wtcontrol.models.blocks.power.p_regulator"),
    "4.4": FigureInfo("4.4", "Pitch controller with P-reg", "pitch_preg", "block",
                      "wtcontrol.models.blocks.pitch.pitch_controller"
                      " + wtcontrol.models.blocks.power.p_regulator"),
    "4.5": FigureInfo("4.5", "Variable power set point", "set_point", "block",
                      "wtcontrol.models.blocks.power.set_point"),
    "4.7": FigureInfo("4.7", "Speed controller with c-reg", "speed_creg", "block",
                      "wtcontrol.models.blocks.speed.speed_controller"
                      " + wtcontrol.models.blocks.power.c_regulator"),
    "4.8": FigureInfo("4.8", "Pitch controller with c-reg", "pitch_creg", "block",
                      "wtcontrol.models.blocks.pitch.pitch_controller"
                      " + wtcontrol.models.blocks.power.c_regulator"),
    "6.1": FigureInfo("6.1", _SYSTEM_FIGURES["6.1"][0], "island", "system",
                      "wtcontrol.models.island.build_island"),
    "7.1": FigureInfo("7.1", _SYSTEM_FIGURES["7.1"][0], "black_start", "system",
                      "wtcontrol.models.blackstart.build_black_start"),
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
    """Every thesis figure this package can draw, available now or not.

    Returns
    -------
    list of str
        The figure ids, in the thesis's order.
    """
    return list(FIGURES)
