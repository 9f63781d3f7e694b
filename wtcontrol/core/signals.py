"""The one table of signal names, units and bases.

Blocks name their inputs and outputs from this table, once; systems are connected by
matching names.  Per-unit turbine quantities are on the turbine (or aggregated farm)
base: power on S_n (3.075 MVA per turbine, 61.5 MVA for the farm; docs/model.md, Units and
bases), speed on the rated rotor speed omega_n.  Island powers are in MW.  Frequency is
per unit of 50 Hz inside the model, Hz at the edges.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["Signal", "SIGNALS", "unit", "F_NOMINAL_HZ", "check_names", "lookup",
           "turbine_signal"]

F_NOMINAL_HZ = 50.0  #: nominal grid frequency [Hz] (thesis Sec. 6.1, Nordic system)


@dataclass(frozen=True)
class Signal:
    """One row of the signal table.

    Parameters
    ----------
    name : str
        The signal's name, as systems name their inputs and outputs (``"omega"``).
    unit : str
        Its unit (``"pu"``, ``"MW"``, ``"deg"``, ``"-"`` for none).
    description : str
        What it is, with its per-unit base where it has one.
    """

    name: str
    unit: str
    description: str


_TABLE = [
    # wind turbine (Ch. 3, 5)
    Signal("v", "m/s", "rotor-effective wind speed"),
    Signal("omega", "pu", "rotor speed, base omega_n"),
    Signal("beta", "deg", "pitch angle"),
    Signal("T_m", "pu", "aerodynamic torque, base S_n/omega_n"),
    Signal("P_aero", "pu", "aerodynamic power, base S_n"),
    Signal("c_p", "-", "power coefficient"),
    Signal("lam", "-", "tip-speed ratio omega R / v"),
    Signal("omega_ref", "pu", "speed reference from the speed curve (eq. 3.4)"),
    Signal("domega", "pu", "speed deviation omega - omega_ref"),
    Signal("P_ref", "pu", "power order to the converter, base S_n"),
    Signal("P_head", "pu", "headroom of the power order, P_max - p_f (<= 0 at full load), "
           "base S_n"),
    Signal("P_g", "pu", "generated (converter output) power, base S_n"),
    Signal("P_aux", "pu", "regulator contribution to the power order, base S_n"),
    Signal("beta_aux", "deg", "regulator contribution to the pitch command"),
    Signal("P_set", "pu", "variable power set point (Fig. 4.5), base S_n"),
    Signal("f", "pu", "grid frequency, base 50 Hz"),
    Signal("dfdt", "pu/s", "measured rate of change of frequency, s/(1 + s rocof_t_f) f, "
           "base 50 Hz/s (offered to a user's regulator)"),
    # island (Ch. 6)
    Signal("P_wind", "MW", "wind-farm power delivered to the island"),
    Signal("P_load", "MW", "island load"),
    Signal("z_gov", "pu", "shared governor integral (load-sharing rule), base unit rating"),
    *[Signal(f"P_h{i}", "MW", f"mechanical power of hydro unit G{i}") for i in range(1, 7)],
    *[Signal(f"on_h{i}", "-", f"hydro unit G{i} connected (1) or tripped (0)") for i in range(1, 7)],
    # black start (Ch. 7)
    Signal("omega_m", "pu", "induction-motor rotor speed, base synchronous speed at 50 Hz"),
    Signal("T_load", "pu", "motor load torque, motor base"),
    Signal("P_motor", "MW", "active power drawn by the induction motor"),
    Signal("P_sg", "MW", "synchronous generator power"),
    Signal("breaker", "-", "synchronous generator breaker closed (1) or open (0)"),
    Signal("P_inj", "pu", "wind-turbine power injected into the black-start bus, motor base"),
    Signal("P_motor_pu", "pu", "active power drawn by the induction motor, motor base"),
    Signal("T_motor", "pu", "induction-motor electrical (air-gap) torque, motor base"),
    Signal("P_sg_m", "pu", "synchronous generator electrical power, motor (bus) base"),
    Signal("P_sg_pu", "pu", "synchronous generator electrical power, base SG rating"),
    Signal("omega_sg", "pu", "synchronous generator rotor speed, base synchronous speed"),
    Signal("P_m_sg", "pu", "synchronous generator mechanical power, base SG rating"),
    Signal("f_relay", "pu", "bus frequency seen by the under-frequency relay, base 50 Hz"),
    # island (Ch. 6), continued
    *[Signal(f"E_h{i}", "MWs", f"rotating energy H S of hydro unit G{i} on the island "
             "(0 when tripped)") for i in range(1, 7)],
]

SIGNALS: dict[str, Signal] = {s.name: s for s in _TABLE}


_TURBINE_PREFIX = re.compile(r"^t([1-9][0-9]*)_(.+)$")


def turbine_signal(name: str, k: int) -> str:
    """The name of signal ``name`` of turbine ``k`` of an individual-turbine farm.

    Parameters
    ----------
    name : str
        A signal of the table (``"omega"``).
    k : int
        The turbine's number, from 1.

    Returns
    -------
    str
        ``t{k}_{name}`` (e.g. ``t3_omega``); it has the unit and base of ``name`` (the
        turbine's own base).
    """
    return f"t{int(k)}_{name}"


def lookup(name: str) -> Signal | None:
    """The table's row for a signal name.

    Parameters
    ----------
    name : str
        A signal of the table or a turbine's prefixed copy ``t{k}_<name>``
        (:func:`turbine_signal`).

    Returns
    -------
    Signal or None
        The row (for a prefixed copy, the row of ``<name>`` renamed); None if unknown.
    """
    if name in SIGNALS:
        return SIGNALS[name]
    m = _TURBINE_PREFIX.match(name)
    if m and m.group(2) in SIGNALS:
        base = SIGNALS[m.group(2)]
        return Signal(name, base.unit, f"turbine {m.group(1)}: {base.description}")
    return None


def unit(name: str) -> str:
    """Unit of a signal in the table.

    Parameters
    ----------
    name : str
        A signal of the table or a turbine's prefixed copy of one.

    Returns
    -------
    str
        Its unit.

    Raises
    ------
    KeyError
        Naming the signal, if it is not in the table.

    Examples
    --------
    >>> unit("P_wind"), unit("t3_omega")
    ('MW', 'pu')
    """
    sig = lookup(name)
    if sig is None:
        raise KeyError(f"signal {name!r} is not in wtcontrol.core.signals.SIGNALS")
    return sig.unit


def check_names(names, where: str) -> None:
    """Check that every name is in the signal table.

    Parameters
    ----------
    names : iterable of str
        Signal names; a turbine's prefixed copy ``t{k}_<name>`` of a signal in the table
        counts as in it.
    where : str
        What the names belong to, for the error message.

    Raises
    ------
    KeyError
        Naming ``where`` and the first name not in the table.
    """
    for n in names:
        if lookup(n) is None:
            raise KeyError(f"{where}: signal {n!r} is not in wtcontrol.core.signals.SIGNALS")
