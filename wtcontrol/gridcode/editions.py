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
RfG implementation, is a set of changed fields: ``FcrEdition().replace(t_fme=0.5)``.  Their
numbers are one table per edition, ``wtcontrol/data/gridcode_editions.toml`` (default, unit,
allowed range and source of each), from which the fields and the classes' ``Parameters``
sections are made.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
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

#: the editions' numbers: ``wtcontrol/data/gridcode_editions.toml`` (one table per edition,
#: per number its default, unit, allowed range and source) and the notes their sources end in
_TABLES = tomllib.loads(resources.files("wtcontrol").joinpath("data", "gridcode_editions.toml")
                        .read_text(encoding="utf-8"))
_NOTES = _TABLES["notes"]
_NR = _NOTES["not_re_verified"]
#: a public summary of the 2023-05-26 edition of FCR-TR checked for the system numbers
_SUMMARY_2023 = _NOTES["summary_2023"]


def _numbers(edition: str):
    """Declare a parameter set's fields from its edition's table, and document them.

    Each number of ``_TABLES[edition]`` (default, unit, range, source; its notes filled in)
    is one :func:`~wtcontrol.core.params.param` field of the class, in the table's order
    (which :meth:`~wtcontrol.core.params.ParamSet.to_params` keeps); the class's docstring gets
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
        for name, row in _TABLES[edition].items():
            default, unit, (lo, hi) = row["default"], row["unit"], row["range"]
            source = row["source"].format_map(_NOTES)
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
@dataclass(frozen=True)
@_numbers("fcr")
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
_FFR_CHECKED = _NOTES["ffr_checked"]


@dataclass(frozen=True)
@_numbers("ffr")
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
@dataclass(frozen=True)
@_numbers("rfg")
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
