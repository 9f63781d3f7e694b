"""The grid-code editions as data: every number with its document, version and section.

Documents (the abbreviations used in every ``source`` below):

``FCR-TR v1.1``
    Nordic TSOs (Energinet, Fingrid, Statnett, Svenska kraftnät), *Technical Requirements
    for Frequency Containment Reserve Provision in the Nordic Synchronous Area*, version
    1.1 of 28 March 2025 (the requirements in force from 1 September 2023, kept "in their
    original formulation", with updates).
``FCR-TP 2025``
    The same TSOs, *Test Program for Prequalification of FCR*, 28 March 2025.
``FFR``
    Fingrid, *Fast Frequency Reserve* technical requirements (fingrid.fi FFR pages; the
    Nordic FFR product).
``RfG``
    Commission Regulation (EU) 2016/631 (network code on requirements for grid connection
    of generators), Arts. 13 and 15, Tables 4 and 5; the national parameters are the
    user's (:class:`RfgParams`), the defaults cited.

A number checked against a public copy of the document carries "checked: <where>"; one
that could not be checked carries "as stated in <doc> <section>; not re-verified".  Numbers
the documents do not give are "chosen: <why>".

The editions are parameter sets (:class:`~wtcontrol.core.params.ParamSet`: unit, source and
allowed range on every field, unknown keys rejected), so a later edition, or a national
RfG implementation, is a set of changed fields: ``FcrEdition().replace(t_fme=0.5)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from ..core.params import ParameterError, ParamSet, param

__all__ = [
    "GridcodeError",
    "DOCUMENTS",
    "FcrEdition",
    "FfrEdition",
    "FFR_OPTIONS",
    "RfgParams",
    "GridModel",
    "RampSegment",
    "Product",
    "PRODUCTS",
    "FCR_PRODUCTS",
    "RFG_PRODUCTS",
    "product",
    "grid_models",
    "ramp_segments",
    "SINE_PERIODS_S",
    "SINE_CYCLES",
    "sine_cycles",
]


class GridcodeError(ParameterError):
    """A grid-code test cannot be run as asked.

    An unknown product, a capacity above the headroom, a wind below cut-in, a regulator that
    does not read the frequency, a bad scenario key: the message names what and where.  A
    :class:`~wtcontrol.core.params.ParameterError`, so the command line exits with 2.
    """


DOCUMENTS = {
    "FCR-TR v1.1": "Nordic TSOs, Technical Requirements for Frequency Containment Reserve "
                   "Provision in the Nordic Synchronous Area, v1.1 (2025-03-28)",
    "FCR-TP 2025": "Nordic TSOs, Test Program for Prequalification of FCR (2025-03-28)",
    "FFR": "Fingrid, Fast Frequency Reserve (FFR): technical requirements "
           "(fingrid.fi, Nordic FFR product)",
    "RfG": "Commission Regulation (EU) 2016/631 (RfG), Arts. 13, 15, Tables 4 and 5",
}

_NR = "not re-verified"
#: a public summary of the 2023-05-26 edition of FCR-TR checked for the system numbers
_SUMMARY_2023 = ("checked: public summary of the FCR-TR edition of 2023-05-26, whose "
                 "requirements v1.1 keeps")


def _numbers(table):
    """Declare a parameter set's fields from a table of its numbers, and document them.

    Each row of ``table`` is (name, default, unit, allowed low, allowed high, source), one
    :func:`~wtcontrol.core.params.param` field of the class (in the table's order, so that
    :meth:`~wtcontrol.core.params.ParamSet.to_params` keeps it); the class's docstring gets
    a numpydoc ``Parameters`` section that states, for every number, its default, unit,
    allowed range and source, before its other sections.  Applied below
    ``@dataclass(frozen=True)``, so that the dataclass sees the fields.
    """
    import inspect
    import textwrap

    def unit_of(unit: str) -> str:
        return "" if unit in ("-", "") else f" [{unit}]"

    def declare(cls):
        annotations = cls.__dict__.get("__annotations__")
        if annotations is None:
            annotations = cls.__annotations__ = {}
        section = ["Parameters", "----------"]
        for name, default, unit, lo, hi, source in table:
            annotations[name] = "float"
            setattr(cls, name, param(default, unit, source, lo, hi))
            text = (f"Default {default:g}{unit_of(unit)}, allowed [{lo:g}, {hi:g}]. "
                    f"{source[0].upper()}{source[1:].rstrip('.')}.")
            section += [f"{name} : float",
                        *textwrap.wrap(text, 84, initial_indent="    ", subsequent_indent="    ",
                                       break_on_hyphens=False, break_long_words=False)]
        lines = inspect.cleandoc(cls.__doc__).splitlines()
        at = lines.index("Raises") if "Raises" in lines else len(lines)
        lines[at:at] = [*section, ""]
        cls.__doc__ = "\n".join(lines) + "\n"
        return cls

    return declare


# ------------------------------------------------------------------------------------------
# Nordic FCR (FCR-N, FCR-D up, FCR-D down)
# ------------------------------------------------------------------------------------------
#: the numbers of FCR-TR v1.1 and FCR-TP 2025:
#: (name, default, unit, allowed low, allowed high, source)
_FCR_NUMBERS = (
    ("f0", 50.0, "Hz", 40.0, 70.0,
     "FCR-TR v1.1 §3.2-3.3 (f_0 of the grid model, Table 7)"),
    ("t_fme", 1.0, "s", 0.0, 10.0,
     "as stated in FCR-TR v1.1 §4.4 (frequency-measurement model F_FME(s) = 1/(T_FME s + 1) for a "
     f"test signal injected in software); {_NR}"),
    ("n_band", 0.1, "Hz", 0.01, 1.0,
     f"FCR-N full activation at f0 -/+ 0.1 Hz; {_SUMMARY_2023}"),
    ("d_start", 0.1, "Hz", 0.0, 1.0,
     f"FCR-D activation starts 0.1 Hz from f0 (49.9 / 50.1 Hz); {_SUMMARY_2023}"),
    ("d_full", 0.4, "Hz", 0.05, 2.0,
     f"FCR-D fully activated 0.4 Hz beyond the start (49.5 / 50.5 Hz); {_SUMMARY_2023}"),
    # Req. 1: stationary response
    ("req1_lo", 0.95, "-", 0.0, 1.0,
     f"as stated in FCR-TR v1.1 Req. 1 (steady-state response at least -5 % of the theoretical); {_NR}"),
    ("req1_hi", 1.2, "-", 1.0, 3.0,
     f"as stated in FCR-TR v1.1 Req. 1 (at most +20 %); {_NR}"),
    # FCR-D dynamic performance on ramp 5 of the ramp programme
    ("req2_share", 0.86, "-", 0.0, 1.0,
     f"as stated in FCR-TR v1.1 Req. 2: dP(7.5 s) >= 0.86 dP_ss,theo on ramp 5; {_NR}"),
    ("t_req", 7.5, "s", 0.5, 60.0,
     f"as stated in FCR-TR v1.1 Req. 2-3 (the 7.5-s mark after the start of ramp 5); {_NR}"),
    ("req3_energy", 3.2, "s", 0.0, 7.5,
     f"as stated in FCR-TR v1.1 Req. 3: the energy of the first 7.5 s >= 3.2 s x dP_ss,theo; {_NR}"),
    # Req. 4: deactivation (ramps 1-2)
    ("req4_nadir", 4.4, "s", 0.0, 60.0,
     "as stated in FCR-TR v1.1 Req. 4 (the frequency nadir assumed 4.4 s after the start of ramp "
     f"1); {_NR}"),
    ("req4_window", 40.0, "s", 1.0, 600.0,
     f"as stated in FCR-TR v1.1 Req. 4 (evaluated over the 40 s after the nadir); {_NR}"),
    ("req4_share", 0.5, "-", 0.0, 1.0,
     f"as stated in FCR-TR v1.1 Req. 4 (reference min(|dP_nadir|, 0.5 dP_ss)); {_NR}"),
    ("req4_energy", 2.5, "s", 0.0, 60.0,
     f"as stated in FCR-TR v1.1 Req. 4 (excess energy <= 2.5 s x dP_ss); {_NR}"),
    # frequency domain (Req. 8, 9, 10)
    ("stab_radius", 0.43, "-", 0.0, 1.0,
     "as stated in FCR-TR v1.1 Req. 8 (§3.2-3.3, eqs. 9-11): the Nyquist curve of F G outside the "
     f"circle of radius 0.43 about -1; {_NR}"),
    ("stab_accept", 0.95, "-", 0.5, 1.0,
     "as stated in FCR-TR v1.1 Req. 8: a distance of 0.43 x 0.95 is accepted (measurement "
     f"uncertainty); {_NR}"),
    ("perf_margin", 0.95, "-", 0.1, 1.0,
     f"as stated in FCR-TR v1.1 Req. 9 (§3.2-3.3, eqs. 9-11): 0.95 |G/(1 + F G)| < |1/D(j w)|; {_NR}"),
    ("t_d", 70.0, "s", 1.0, 1000.0,
     f"as stated in FCR-TR v1.1 Req. 9: D(s) = 1/(70 s + 1); {_NR}"),
    ("k_red_min_n", 0.9, "-", 0.0, 1.0,
     f"as stated in FCR-TR v1.1 §3.2-3.3 (FCR-N capacity reduction K_red >= 0.9 when Req. 9 fails); {_NR}"),
    ("k_red_min_d", 0.75, "-", 0.0, 1.0,
     f"as stated in FCR-TR v1.1 §3.2-3.3 (FCR-D: K_red 0.75-1); {_NR}"),
    ("linearity_max", 1.0, "-", 0.0, 10.0,
     "as stated in FCR-TR v1.1 Req. 10 (dynamic linearity: RMS(P - fitted sine) / std(fitted sine) "
     f"< 1 at every period); {_NR}"),
    ("k_f", 0.01, "pu/Hz", 0.0, 1.0,
     f"as stated in FCR-TR v1.1 Table 7 (load frequency dependence K_f); {_NR}"),
    ("sine_amplitude", 0.1, "Hz", 0.001, 1.0,
     f"as stated in FCR-TP 2025 (sine tests of +-100 mHz); {_NR}"),
    ("max_capacity", 70.0, "MW", 0.0, 10000.0,
     f"largest FCR capacity per single point of failure and direction; {_SUMMARY_2023}"),
    # the test programme's holds (FCR-N steps)
    ("n_step_short", 30.0, "s", 1.0, 3600.0,
     "as stated in FCR-TP 2025 (FCR-N step test: 0.5 min at 50.0 Hz and at the 49.95 Hz backlash "
     f"step); {_NR}"),
    ("n_step_long", 300.0, "s", 1.0, 3600.0,
     f"as stated in FCR-TP 2025 (FCR-N step test: 5 min at each further level); {_NR}"),
    ("n_step_endurance", 900.0, "s", 1.0, 7200.0,
     f"as stated in FCR-TP 2025 (the endurance variant holds 50.1 Hz for 15 min); {_NR}"),
    ("n_backlash", 0.05, "Hz", 0.0, 0.1,
     f"as stated in FCR-TP 2025 (the backlash step to 49.95 Hz); {_NR}"),
    ("d_endurance", 900.0, "s", 1.0, 7200.0,
     f"as stated in FCR-TP 2025 (FCR-D endurance variant: ramp 3's hold 900 s instead of 300 s); {_NR}"),
)


@dataclass(frozen=True)
@_numbers(_FCR_NUMBERS)
class FcrEdition(ParamSet):
    """The numbers of FCR-TR v1.1 and FCR-TP 2025 that the tests and requirements use.

    Raises
    ------
    ParameterError
        If a value is not a finite number in its allowed range.
    """

    prefix: ClassVar[str] = "fcr"

    def _check(self) -> None:
        if self.req1_lo >= self.req1_hi:
            raise ParameterError("fcr: need req1_lo < req1_hi")

    def rows(self) -> list[dict]:
        """Every number of the edition with its unit and source, for reports.

        Returns
        -------
        list of dict
            One dict per number: ``name`` (prefixed, ``fcr.f0``), ``value``, ``unit`` and
            ``source``.
        """
        return [{"name": r["name"], "value": getattr(self, r["name"][len(self.prefix) + 1:]),
                 "unit": r["unit"], "source": r["source"]} for r in self.describe()]


@dataclass(frozen=True)
class GridModel:
    """One column of Table 7 of FCR-TR v1.1: the Nordic system seen by one unit.

    G(s) = (dP_X/df_X)(f0/S_n) / (2 H s + K_f f0), with H = E_k / S_n.

    Parameters
    ----------
    name : str
        The column's name (``"N_stab"``, ``"N_perf"``, ``"D_stab"``, ``"D_perf"``).
    dp_x_MW : float
        The dimensioning power step dP_X [MW].
    df_x_Hz : float
        The frequency deviation df_X of full activation [Hz].
    s_n_MW : float
        The system's rating S_n [MW].
    e_k_MWs : float
        The system's kinetic energy E_k [MW s].
    source : str
        Where the numbers come from.
    """

    name: str
    dp_x_MW: float
    df_x_Hz: float
    s_n_MW: float
    e_k_MWs: float
    source: str

    @property
    def h_s(self) -> float:
        """Inertia constant H = E_k / S_n [s]."""
        return self.e_k_MWs / self.s_n_MW

    def coefficients(self, ed: FcrEdition | None = None) -> tuple[float, float, float]:
        """The coefficients (numerator, 2H, K_f f0) of G(s) = num / (2H s + K_f f0).

        Parameters
        ----------
        ed : FcrEdition, optional
            The edition, for f0 and K_f (default ``FcrEdition()``).

        Returns
        -------
        tuple of float
            The numerator [Hz/MW], 2H [s] and K_f f0 [-].
        """
        ed = ed or FcrEdition()
        num = self.dp_x_MW / self.df_x_Hz * ed.f0 / self.s_n_MW
        return num, 2.0 * self.h_s, ed.k_f * ed.f0

    def tf(self, ed: FcrEdition | None = None):
        """G(s) as a python-control transfer function.

        Parameters
        ----------
        ed : FcrEdition, optional
            The edition, for f0 and K_f (default ``FcrEdition()``).

        Returns
        -------
        control.TransferFunction
            G(s) from ``dP`` [MW] to ``df`` [Hz], named ``G_<name>``.
        """
        import control as ct

        num, a, b = self.coefficients(ed)
        return ct.tf([num], [a, b], name=f"G_{self.name}", inputs="dP", outputs="df")

    def __call__(self, s, ed: FcrEdition | None = None):
        num, a, b = self.coefficients(ed)
        return num / (a * s + b)


_T7 = "FCR-TR v1.1 Table 7"
_T7_CHECKED = (f"{_T7}: dP_X, S_n {_SUMMARY_2023}; df_X the full activation (FCR-TR "
               "§3.2); E_k as stated in Table 7, not re-verified")


def grid_models() -> dict[str, GridModel]:
    """The four grid models of FCR-TR v1.1 Table 7: FCR-N and FCR-D, stability and performance.

    Returns
    -------
    dict of str to GridModel
        ``"N stability"``, ``"N performance"``, ``"D stability"`` and ``"D performance"``.
    """
    return {
        "N stability": GridModel("N_stab", 600.0, 0.1, 23000.0, 120000.0, _T7_CHECKED),
        "N performance": GridModel("N_perf", 600.0, 0.1, 42000.0, 190000.0, _T7_CHECKED),
        "D stability": GridModel("D_stab", 1450.0, 0.4, 23000.0, 120000.0, _T7_CHECKED),
        "D performance": GridModel("D_perf", 1450.0, 0.4, 42000.0, 190000.0, _T7_CHECKED),
    }


@dataclass(frozen=True)
class RampSegment:
    """One ramp of the FCR-D test programme (FCR-TP 2025).

    From ``start_s`` the frequency ramps at ``rate_Hz_s`` to ``target_Hz`` and stays there
    until the next segment starts, ``duration_s`` after this one started.  The ramp's end is
    built from rate and target, start + abs(target - previous) / rate, not taken from the
    printed table.

    Parameters
    ----------
    start_s : float
        The segment's start [s].
    target_Hz : float
        The frequency ramped to [Hz].
    rate_Hz_s : float
        The ramp rate [Hz/s] (0 for the starting level).
    duration_s : float
        The time to the next segment's start [s].
    label : str
        The segment's name in the programme (``"ramp 3 (full activation; Req. 1)"``).
    source : str
        Where the numbers come from.
    """

    start_s: float
    target_Hz: float
    rate_Hz_s: float
    duration_s: float
    label: str
    source: str = ("as stated in FCR-TP 2025 (FCR-D ramp test table: start, target, rate, "
                   f"hold); {_NR}")


#: the FCR-D upwards ramp programme (FCR-TP 2025); downwards is mirrored about f0.  The
#: first entry is the starting level (no ramp).  The printed end times of FCR-TP 2025 do
#: not all equal start + |df|/rate: the ramps here are built from rate and target, and the
#: next ramp starts at the printed start time.
_D_UP = (
    (0.0, 49.9, 0.0, 30.0, "start at 49.9 Hz"),
    (30.0, 49.45, 0.14, 4.9, "ramp 1 (activation, then deactivation follows)"),
    (34.9, 49.9, 0.09, 55.1, "ramp 2 (deactivation, Req. 4)"),
    (90.0, 49.5, 0.24, 300.0, "ramp 3 (full activation; Req. 1)"),
    (390.0, 49.9, 0.24, 300.0, "ramp 4 (back to the band edge)"),
    (690.0, 49.0, 0.24, 60.0, "ramp 5 (beyond full activation; Req. 2, 3)"),
    (750.0, 50.0, 0.24, 300.0, "ramp 6 (back to f0)"),
)


def ramp_segments(direction: int = 1, endurance: bool = False,
                  ed: FcrEdition | None = None) -> tuple[RampSegment, ...]:
    """The FCR-D ramp programme of FCR-TP 2025, upwards or mirrored about f0.

    Parameters
    ----------
    direction : int
        +1 for FCR-D up, -1 for FCR-D down (mirrored about f0).
    endurance : bool
        Hold ramp 3's level for :attr:`FcrEdition.d_endurance` instead of 300 s (the later
        ramps move by the difference).
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).

    Returns
    -------
    tuple of RampSegment
        The segments in order, the first the starting level.

    Raises
    ------
    GridcodeError
        If ``direction`` is not +1 or -1.
    """
    ed = ed or FcrEdition()
    if direction not in (1, -1):
        raise GridcodeError(f"ramp programme direction must be +1 or -1, got {direction!r}")
    out = []
    shift = 0.0  # the later ramps move by the endurance hold's extra length
    for start, target, rate, dur, label in _D_UP:
        start_s = start + shift
        if endurance and label.startswith("ramp 3"):
            shift = ed.d_endurance - dur
            dur = ed.d_endurance
        tgt = target if direction == 1 else 2 * ed.f0 - target
        out.append(RampSegment(start_s, tgt, rate, dur, label))
    return tuple(out)


#: the sine-test periods [s] (FCR-TP 2025)
SINE_PERIODS_S = (10.0, 15.0, 25.0, 40.0, 50.0, 60.0, 70.0, 90.0, 150.0, 300.0)
#: stationary cycles to evaluate per period (FCR-TP 2025): 5 up to 90 s, 3 at 150 s, 2 at
#: 300 s
SINE_CYCLES = {10.0: 5, 15.0: 5, 25.0: 5, 40.0: 5, 50.0: 5, 60.0: 5, 70.0: 5, 90.0: 5,
               150.0: 3, 300.0: 2}
SINE_SOURCE = f"as stated in FCR-TP 2025 (sine tests: periods and stationary cycles); {_NR}"


def sine_cycles(period: float) -> int:
    """The number of stationary cycles evaluated in a sine test of a given period (FCR-TP 2025).

    Parameters
    ----------
    period : float
        The sine period [s].

    Returns
    -------
    int
        The table's count for a period in :data:`SINE_CYCLES`; otherwise 5 up to 90 s, 3 up
        to 150 s, else 2.
    """
    if period in SINE_CYCLES:
        return SINE_CYCLES[period]
    return 5 if period <= 90 else 3 if period <= 150 else 2


# ------------------------------------------------------------------------------------------
# FFR
# ------------------------------------------------------------------------------------------
_FFR_CHECKED = "checked: Fingrid FFR pages (activation options; support duration)"


#: the numbers of the Nordic FFR product (Fingrid):
#: (name, default, unit, allowed low, allowed high, source)
_FFR_NUMBERS = (
    ("support_short", 5.0, "s", 0.0, 600.0,
     f"minimum support duration when the deactivation is at most 20 %/s of the capacity; {_FFR_CHECKED}"),
    ("support_long", 30.0, "s", 0.0, 600.0,
     f"minimum support duration otherwise; {_FFR_CHECKED}"),
    ("deact_rate", 0.2, "1/s", 0.0, 10.0,
     f"deactivation at most 20 % of the FFR capacity per second for the short support; {_FFR_CHECKED}"),
    ("ready_again", 900.0, "s", 0.0, 7200.0,
     f"ready to activate again within 15 min; {_FFR_CHECKED}"),
    ("t_fme", 0.1, "s", 0.0, 10.0,
     "chosen: the frequency measurement's lag for the FFR test. FCR-TR's F_FME (T_FME = 1 s) alone would "
     "put the measured crossing of 49.7 Hz 1.39 s after a step to 49.6 Hz, later than the 1.3-s "
     "activation time, whatever the unit; an FFR unit measures faster (no FFR measurement model was found "
     "in the documents read)"),
    ("step_below", 0.1, "Hz", 0.0, 1.0,
     "chosen: the test steps the frequency from f0 to 0.1 Hz below the activation frequency (no FFR test "
     "profile was found in the documents read)"),
    ("deactivation_s", 5.0, "s", 0.0, 600.0,
     "chosen: the unit ramps its FFR power down over at least 5 s after the support (20 %/s of the "
     "request, the largest rate that keeps the 5-s support; longer where it delivers less than it "
     "requests, so that the rate stays within 20 %/s of what it delivers)"),
)


@dataclass(frozen=True)
@_numbers(_FFR_NUMBERS)
class FfrEdition(ParamSet):
    """The Nordic FFR product's numbers (Fingrid's technical requirements).

    Raises
    ------
    ParameterError
        If a value is not a finite number in its allowed range.
    """

    prefix: ClassVar[str] = "ffr"


#: FFR activation options: (activation frequency [Hz], full activation within [s])
FFR_OPTIONS = ((49.7, 1.3), (49.6, 1.0), (49.5, 0.7))
FFR_OPTIONS_SOURCE = _FFR_CHECKED


# ------------------------------------------------------------------------------------------
# RfG (Regulation (EU) 2016/631), national parameters
# ------------------------------------------------------------------------------------------


#: the numbers of RfG's frequency modes, with national choices inside its ranges:
#: (name, default, unit, allowed low, allowed high, source)
_RFG_NUMBERS = (
    ("lfsm_o_threshold", 50.2, "Hz", 50.2, 50.5,
     f"RfG Art. 13(2)(a): LFSM-O threshold between 50.2 and 50.5 Hz; default its lower end; {_NR}"),
    ("lfsm_o_droop", 0.05, "-", 0.02, 0.12,
     f"RfG Art. 13(2)(a): droop 2-12 %; default 5 % (chosen: a common national value); {_NR}"),
    ("lfsm_u_threshold", 49.8, "Hz", 49.5, 49.8,
     f"RfG Art. 15(2)(c): LFSM-U threshold between 49.8 and 49.5 Hz; default its upper end; {_NR}"),
    ("lfsm_u_droop", 0.05, "-", 0.02, 0.12,
     f"RfG Art. 15(2)(c): droop 2-12 %; default 5 % (chosen); {_NR}"),
    ("fsm_droop", 0.05, "-", 0.02, 0.12,
     f"RfG Art. 15(2)(d), Table 4: droop 2-12 %; default 5 % (chosen); {_NR}"),
    ("fsm_deadband", 0.0, "Hz", 0.0, 0.5,
     f"RfG Table 4: frequency response deadband 0-500 mHz; default 0 (chosen); {_NR}"),
    ("fsm_insensitivity", 0.01, "Hz", 0.0, 0.03,
     "RfG Table 4: insensitivity 10-30 mHz; default 10 mHz (chosen); not re-verified; carried as data: "
     "the model measures the frequency without one"),
    ("fsm_range", 0.1, "-", 0.015, 0.1,
     f"RfG Table 4: active power range 1.5-10 % of P_max; default 10 % (chosen: its upper end); {_NR}"),
    ("t1", 2.0, "s", 0.0, 10.0,
     f"RfG Table 5: initial delay t1 at most 2 s (the TSO may set it for modules without inertia); {_NR}"),
    ("t2", 30.0, "s", 1.0, 300.0,
     f"RfG Table 5: full activation t2 at most 30 s; {_NR}"),
    ("test_share", 0.1, "-", 0.01, 1.0,
     f"RfG Arts. 47, 55: compliance tests move at least 10 % of maximum capacity; {_NR}"),
    ("droop_tolerance", 0.1, "-", 0.0, 1.0,
     "chosen: measured droop within 10 % of the set droop (RfG sets no tolerance; a national test "
     "specification does)"),
    ("deadband_tolerance", 0.005, "-", 0.0, 0.1,
     "chosen: no response inside the deadband means |dP| below 0.5 % of P_max (the power accuracy FCR-TR "
     "asks of units >= 10 MW)"),
    ("t1_share", 0.1, "-", 0.0, 1.0,
     "chosen: the initial delay ends when 10 % of the step's steady response is reached"),
    ("t2_share", 0.9, "-", 0.5, 1.0,
     "chosen: full activation is 90 % of the step's steady response"),
    ("ramp_rate", 0.1, "Hz/s", 0.001, 10.0,
     "chosen: rate of the ramp tests"),
    ("hold", 120.0, "s", 10.0, 3600.0,
     "chosen: hold of each test level (beyond t2)"),
)


@dataclass(frozen=True)
@_numbers(_RFG_NUMBERS)
class RfgParams(ParamSet):
    """The RfG frequency modes of a power park module, with national choices inside RfG's ranges.

    The defaults are typical choices inside the ranges (each says so); a TSO's national
    implementation sets them.

    Raises
    ------
    ParameterError
        If a value is not a finite number in its allowed range.
    """

    prefix: ClassVar[str] = "rfg"


# ------------------------------------------------------------------------------------------
# Products
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Product:
    """One product: its activation law, its tests and what its requirements are judged on.

    Parameters
    ----------
    name : str
        The product's name (``"fcr-n"``, ``"fcr-d-up"``, ``"ffr"``, ``"lfsm-o"``, ...).
    family : str
        ``"fcr"``, ``"ffr"`` or ``"rfg"``.
    direction : int
        +1 an upward product (more power at low frequency), -1 downward, 0 both (FCR-N,
        FSM).
    description : str
        One line for reports.
    sine_centre_Hz : float, optional
        The centre frequency of its sine tests [Hz] (FCR products).
    df_x_Hz : float, optional
        Its full-activation deviation [Hz] (FCR products).
    stability : str, optional
        The grid model of its stability requirement (a key of :func:`grid_models`).
    performance : str, optional
        The grid model of its performance requirement.
    performance_required : bool
        Whether the performance requirement (Req. 9) must pass (FCR-N) or only reduces the
        capacity.
    requirements : tuple of str
        The requirements it is judged on (``"Req. 1"``, ...).
    """

    name: str
    family: str
    direction: int
    description: str
    sine_centre_Hz: float | None = None
    df_x_Hz: float | None = None
    stability: str | None = None
    performance: str | None = None
    performance_required: bool = False
    requirements: tuple[str, ...] = field(default_factory=tuple)

    def activation(self, f_Hz, ed: FcrEdition | None = None, rfg: RfgParams | None = None):
        """The requested power as a share at a measured frequency, by the product's static law.

        Parameters
        ----------
        f_Hz : array_like
            The measured frequency [Hz].
        ed : FcrEdition, optional
            The FCR edition, for f0 and the activation bands (default ``FcrEdition()``).
        rfg : RfgParams, optional
            The RfG modes' parameters (default ``RfgParams()``).

        Returns
        -------
        numpy.ndarray
            The request as a share of the capacity (FCR: -1 to 1, positive upwards) or of P_ref
            (RfG: the droop law).

        Raises
        ------
        GridcodeError
            If the product has no static law (FFR activates on a threshold:
            :func:`~wtcontrol.gridcode.signals.ffr_request`).
        """
        import numpy as np

        f = np.asarray(f_Hz, dtype=float)
        ed = ed or FcrEdition()
        rfg = rfg or RfgParams()
        if self.name == "fcr-n":
            return np.clip((ed.f0 - f) / ed.n_band, -1.0, 1.0)
        if self.name == "fcr-d-up":
            return np.clip((ed.f0 - ed.d_start - f) / ed.d_full, 0.0, 1.0)
        if self.name == "fcr-d-down":
            return -np.clip((f - ed.f0 - ed.d_start) / ed.d_full, 0.0, 1.0)
        if self.name == "lfsm-o":
            return -np.maximum(f - rfg.lfsm_o_threshold, 0.0) / ed.f0 / rfg.lfsm_o_droop
        if self.name == "lfsm-u":
            return np.maximum(rfg.lfsm_u_threshold - f, 0.0) / ed.f0 / rfg.lfsm_u_droop
        if self.name == "fsm":
            dev = f - ed.f0
            band = rfg.fsm_deadband
            dead = np.sign(dev) * np.maximum(np.abs(dev) - band, 0.0)
            return np.clip(-dead / ed.f0 / rfg.fsm_droop, -rfg.fsm_range, rfg.fsm_range)
        raise GridcodeError(f"product {self.name!r} has no static activation law (FFR "
                            "activates on a threshold: wtcontrol.gridcode.signals.ffr_request)")


_FCR_REQS = ("Req. 1", "Req. 2", "Req. 3", "no fall after 7.5 s", "Req. 4", "Req. 8",
             "Req. 10")

PRODUCTS: dict[str, Product] = {
    "fcr-n": Product("fcr-n", "fcr", 0, "FCR-N: linear in 49.9-50.1 Hz, both directions",
                     50.0, 0.1, "N stability", "N performance", True,
                     ("Req. 1", "Req. 8", "Req. 9", "Req. 10")),
    "fcr-d-up": Product("fcr-d-up", "fcr", 1, "FCR-D up: linear from 49.9 to 49.5 Hz",
                        49.7, 0.4, "D stability", "D performance", False, _FCR_REQS),
    "fcr-d-down": Product("fcr-d-down", "fcr", -1, "FCR-D down: linear from 50.1 to "
                          "50.5 Hz", 50.3, 0.4, "D stability", "D performance", False,
                          _FCR_REQS),
    "ffr": Product("ffr", "ffr", 1, "FFR: full activation within 0.7-1.3 s of the "
                   "activation frequency, held for the support duration",
                   requirements=("activation", "support", "deactivation")),
    "lfsm-o": Product("lfsm-o", "rfg", -1, "RfG LFSM-O: less power above the threshold "
                      "by the droop", requirements=("threshold", "droop", "t1", "t2")),
    "lfsm-u": Product("lfsm-u", "rfg", 1, "RfG LFSM-U: more power below the threshold by "
                      "the droop", requirements=("threshold", "droop", "t1", "t2")),
    "fsm": Product("fsm", "rfg", 0, "RfG FSM: droop outside the deadband, within the "
                   "power range", requirements=("deadband", "droop", "t1", "t2")),
}
FCR_PRODUCTS = ("fcr-n", "fcr-d-up", "fcr-d-down")
RFG_PRODUCTS = ("lfsm-o", "lfsm-u", "fsm")


def product(name: str) -> Product:
    """The product of :data:`PRODUCTS` with a given name.

    Parameters
    ----------
    name : str
        The product's name (``"fcr-n"``, ``"fcr-d-up"``, ``"fcr-d-down"``, ``"ffr"``,
        ``"lfsm-o"``, ``"lfsm-u"``, ``"fsm"``).

    Returns
    -------
    Product
        The product.

    Raises
    ------
    GridcodeError
        If no product has that name (the message names the products there are).
    """
    try:
        return PRODUCTS[str(name)]
    except KeyError:
        raise GridcodeError(f"unknown product {name!r}; choose one of "
                            f"{', '.join(PRODUCTS)}") from None
