"""Parameter sets: frozen dataclasses whose every field carries a unit and a source.

Each block reads its parameters from python-control's ``params`` dict under a prefix
(``pitch_kp``, ``speed_ki``, ...): python-control merges all blocks' params into one flat
dict, so prefixes keep them apart (docs/model.md, Simulation and numerical choices).  A
:class:`ParamSet` knows its prefix, checks every value against its allowed range on
creation, and converts to and from such dicts and TOML tables, rejecting unknown keys.

Sources: ``"thesis Sec. x.y"`` where the thesis fixes a value, ``"chosen: ..."`` with the
reason where it does not, or a public reference.
"""

from __future__ import annotations

import difflib
import inspect
import math
import re
import textwrap
import tomllib
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .errors import EXIT_INPUT, WtcontrolError

__all__ = [
    "ParameterError",
    "param",
    "ParamSet",
    "TurbineParams",
    "TurbineDatasheet",
    "SpeedParams",
    "PitchParams",
    "ConverterParams",
    "RegulatorParams",
    "SetPointParams",
    "RocofParams",
    "speed_curve_coefficients",
    "check_params",
    "field_of",
    "with_close_names",
]


class ParameterError(WtcontrolError, ValueError):
    """A parameter is unknown, of the wrong type or outside its allowed range."""

    exit_code = EXIT_INPUT


def param(default: Any, unit: str, source: str, lo: float = -math.inf, hi: float = math.inf,
          doc: str = ""):
    """A dataclass field with its unit, source and allowed closed range ``[lo, hi]``.

    Parameters
    ----------
    default : Any
        The default value; ``math.nan`` marks a value that must be given.
    unit : str
        The unit, e.g. ``"pu"``, ``"s"``, ``"deg/pu"``, ``"-"`` for none.
    source : str
        Where the value comes from: ``"thesis Sec. x.y"``, a public reference, or
        ``"chosen: <why>"``.
    lo, hi : float, optional
        The allowed closed range; a value outside it is a :class:`ParameterError`.
    doc : str, optional
        A description of the parameter, shown before its unit in the generated docs.

    Returns
    -------
    dataclasses.Field
        The field, with ``unit``, ``source``, ``range`` and ``doc`` in its metadata.
    """
    return field(default=default,
                 metadata={"unit": unit, "source": source, "range": (lo, hi), "doc": doc})


def _number(x: float) -> str:
    return "inf" if x == math.inf else "-inf" if x == -math.inf else f"{x:.6g}"


def _field_entries(cls: type) -> list[str]:
    """numpydoc ``Parameters`` entries of the fields that ``cls`` declares with
    :func:`param` (its own and its bases'), in the order of the dataclass's ``__init__``."""
    declared: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):
        for name in vars(klass).get("__annotations__", {}):
            value = vars(klass).get(name)
            if hasattr(value, "metadata") and "unit" in value.metadata:
                declared[name] = value
    lines = []
    for name, f in declared.items():
        meta = f.metadata
        lo, hi = meta["range"]
        if isinstance(f.default, float) and math.isnan(f.default):
            head, what = f"{name} : float", "Required. "
        else:
            head, what = f"{name} : float, default {_number(f.default)}", ""
        text = (f"{meta['doc'].rstrip('.')}. " if meta.get("doc") else "") + what + (
            f"Unit [{meta['unit']}], allowed range [{_number(lo)}, {_number(hi)}]. "
            f"Source: {meta['source'].rstrip('.')}.")
        lines += [head, *(f"    {ln}" for ln in textwrap.wrap(text, 84))]
    return lines


def _document_fields(cls: type) -> None:
    """Give ``cls`` (a :class:`ParamSet`) a numpydoc ``Parameters`` section generated from
    its field declarations (unit, default, range, source), before any other section of its
    docstring; a docstring that has one already is left as it is."""
    doc = inspect.cleandoc(cls.__doc__ or "")
    entries = _field_entries(cls)
    if not entries or re.search(r"^Parameters\n-+$", doc, re.M):
        return
    section = ["Parameters", "----------", *entries]
    lines = doc.splitlines()
    at = next((i for i in range(len(lines) - 1)
               if lines[i].strip() and re.fullmatch(r"-{3,}", lines[i + 1].strip())), None)
    if at is None:
        lines += ["", *section]
    else:
        lines[at:at] = [*section, ""]
    cls.__doc__ = "\n".join(lines) + "\n"


#: every ParamSet subclass, in the order of definition (for :func:`field_of`)
_SETS: list[type[ParamSet]] = []
_FIELDS: dict[str, Any] = {"n": -1, "exact": {}, "patterns": [], "found": {}}


@dataclass(frozen=True)
class ParamSet:
    """Base of all parameter sets: range checks, prefixed dicts, TOML tables.

    A subclass is a frozen dataclass whose fields are declared with :func:`param`; its
    docstring's ``Parameters`` section is generated from those declarations.
    """

    prefix: ClassVar[str] = ""
    #: a regular expression for the prefixes of this set's keys in a system's flat
    #: parameter dict when one system holds several copies (``h1`` ... ``h6``); empty:
    #: the keys are ``<prefix>_<field>``
    key_prefix: ClassVar[str] = ""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        _document_fields(cls)
        _SETS.append(cls)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            _check_field(f, value, f"{self.prefix}.{f.name}", (int, float), str)
            object.__setattr__(self, f.name, float(value))
        self._check()

    def _check(self) -> None:
        """Cross-field checks (override)."""

    # -- conversions ---------------------------------------------------------------------
    def to_params(self) -> dict[str, float]:
        """The prefixed python-control parameter dict.

        Returns
        -------
        dict of str to float
            ``{f"{prefix}_{field}": value}`` for every field, e.g. ``{"pitch_kp": 130.0, ...}``.
        """
        return {f"{self.prefix}_{f.name}": getattr(self, f.name) for f in fields(self)}

    @classmethod
    def keys(cls) -> list[str]:
        """Prefixed parameter names in field order (the kernel's parameter vector order)."""
        return [f"{cls.prefix}_{f.name}" for f in fields(cls)]

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any], where: str = "") -> ParamSet:
        """Build from a plain mapping of field names; unknown keys are an error.

        Parameters
        ----------
        mapping : dict of str to Any
            Field names (without the prefix) and their values, e.g. a TOML table.
        where : str, optional
            Where the mapping comes from, for the error messages; default ``[<prefix>]``.

        Returns
        -------
        ParamSet
            The parameter set of this class.

        Raises
        ------
        ParameterError
            For an unknown key, a value of the wrong type or outside its range.
        """
        where = where or f"[{cls.prefix}]"
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(mapping) - names)
        if unknown:
            raise ParameterError(
                f"{where}: unknown key(s) {', '.join(map(repr, unknown))}; "
                f"allowed: {', '.join(sorted(names))}")
        try:
            return cls(**mapping)
        except ParameterError as exc:
            raise ParameterError(f"{where}: {exc}") from None

    def replace(self, **changes: Any) -> ParamSet:
        """A copy with some fields changed (checked again); unknown names are an error.

        Parameters
        ----------
        **changes : float
            New values by field name (without the prefix).

        Returns
        -------
        ParamSet
            The new parameter set, of the same class.

        Raises
        ------
        ParameterError
            For an unknown name or a value outside its range.

        Examples
        --------
        >>> PitchParams().replace(beta0=3.3).beta0
        3.3
        >>> PitchParams().replace(beta0=99.0)
        Traceback (most recent call last):
        ...
        wtcontrol.core.params.ParameterError: [pitch]: pitch.beta0 = 99.0 deg is out of range ...
        """
        return type(self).from_mapping({**self.as_dict(), **changes}, where=f"[{self.prefix}]")

    def as_dict(self) -> dict[str, float]:
        """The fields by name, without the prefix.

        Returns
        -------
        dict of str to float
            ``{field: value}`` in field order.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def describe(cls) -> list[dict[str, Any]]:
        """Rows of (name, default, unit, range, source) for documentation and reports."""
        rows = []
        for f in fields(cls):
            default = f.default if f.default is not MISSING else None
            rows.append({"name": f"{cls.prefix}_{f.name}", "default": default,
                         "unit": f.metadata["unit"], "range": f.metadata["range"],
                         "source": f.metadata["source"]})
        return rows


# ------------------------------------------------------------------------------------------
# Turbine and farm (Sec. 2.2, 3.2, 3.3, 5.1, 6.2)
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TurbineParams(ParamSet):
    """One turbine and the aggregated farm; radius and rated speed are derived.

    Rated mechanical power is 1 pu of the per-unit base ``s_base_MVA``: the thesis's
    1.83 MW at 9.6 m/s (Sec. 7.2) is 0.595 pu of 3.075 MVA, so the base of one turbine is
    61.5/20 MVA (docs/model.md, Units and bases).  The radius follows from rated power at rated wind with
    c_p,n (eq. 2.4); rated speed from the tip-speed limit (Sec. 5.1).
    """

    prefix: ClassVar[str] = "turb"

    s_base_MVA: float = param(3.075, "MVA", "thesis Sec. 6.1/7.2: 61.5 MVA farm / 20 turbines",
                              0.01, 50.0)
    n_turbines: float = param(20, "-", "thesis Sec. 6.2: 20 x 3 MW", 1, 10000)
    v_rated: float = param(12.0, "m/s", "thesis Sec. 3.6.1", 3.0, 30.0)
    v_cut_in: float = param(2.0, "m/s", "thesis Sec. 5.2", 0.0, 10.0)
    v_cut_out: float = param(25.0, "m/s", "chosen: usual IEC class value; the thesis names none",
                             10.0, 60.0)
    v_tip_max: float = param(80.0, "m/s", "thesis Sec. 5.1 (mechanical limit, ref. [3])",
                             20.0, 150.0)
    cp_rated: float = param(0.4254, "-", "thesis Sec. 5.1: c_p,n at lambda_n = 6.67", 0.05, 0.593)
    rho: float = param(1.225, "kg/m^3", "chosen: ISA sea-level air density", 0.8, 1.5)
    h_inertia: float = param(
        5.0, "s", "chosen: rotor+generator inertia constant on the turbine rating; NREL 5-MW "
        "reference turbine has ~5.6 s, multi-MW machines 4-6 s", 0.5, 20.0)
    omega_stall: float = param(0.2, "pu", "chosen: rotor speed below which the run is reported "
                               "as a stall (well below omega_min)", 0.0, 0.9)
    generator_efficiency: float = param(
        1.0, "-", "thesis Sec. 3.5: generator and converter lossless but for the no-load "
        "loss P_L; a datasheet turbine gives its own (IEA-15: 0.95756). P_g is the power "
        "the generator takes from the shaft, its electrical output generator_efficiency "
        "P_g", 0.5, 1.0)

    def _check(self) -> None:
        if not self.v_cut_in < self.v_rated < self.v_cut_out:
            raise ParameterError(
                f"turb: need v_cut_in < v_rated < v_cut_out, got {self.v_cut_in}, "
                f"{self.v_rated}, {self.v_cut_out} m/s")

    @property
    def rated_power_W(self) -> float:
        """Rated mechanical power of one turbine [W] (= 1 pu)."""
        return self.s_base_MVA * 1e6

    @property
    def radius(self) -> float:
        """Rotor radius of one turbine [m], from eq. 2.4 at rated wind and c_p,n."""
        area = self.rated_power_W / (0.5 * self.rho * self.cp_rated * self.v_rated**3)
        return math.sqrt(area / math.pi)

    @property
    def omega_n(self) -> float:
        """Rated rotor speed of one turbine [rad/s]: tip-speed limit / radius (Sec. 5.1)."""
        return self.v_tip_max / self.radius

    @property
    def lambda_rated(self) -> float:
        """Tip-speed ratio at rated wind and rated speed [-] (thesis: 80/12 = 6.67)."""
        return self.v_tip_max / self.v_rated

    @property
    def aggregation_factor(self) -> float:
        """Aggregation factor a = sqrt(S_farm / S_turb) [-] (Sec. 3.3)."""
        return math.sqrt(self.n_turbines)

    @property
    def farm_radius(self) -> float:
        """R_farm = a R_turb [m] (Sec. 3.3)."""
        return self.radius * self.aggregation_factor

    @property
    def farm_omega_n(self) -> float:
        """Rated speed of the aggregated rotor omega_n,farm = omega_n,turb / a [rad/s] (Sec. 3.3)."""
        return self.omega_n / self.aggregation_factor

    @property
    def farm_MVA(self) -> float:
        """Farm base [MVA]."""
        return self.s_base_MVA * self.n_turbines

    def k_power(self) -> float:
        """The factor k_power of P_aero [pu] = k_power c_p v^3, v in [m/s] (eq. 3.8).

        Returns
        -------
        float
            0.5 rho A / S_n [pu/(m/s)^3], A the rotor area of one turbine and S_n its rated
            power.
        """
        return 0.5 * self.rho * math.pi * self.radius**2 / self.rated_power_W


#: the per-unit description of :class:`TurbineParams`; a datasheet file may not mix it in
PU_KEYS = ("s_base_MVA", "v_cut_in", "v_cut_out", "v_tip_max", "cp_rated", "h_inertia")
_REQUIRED = ("rated_power", "rated_rotor_speed", "rotor_radius", "v_rated", "rotor_inertia")
_NOT_GIVEN = 0.0  # optional datasheet values: 0 = not given (the controller's default)


@dataclass(frozen=True)
class TurbineDatasheet(ParamSet):
    """A turbine as its datasheet describes it, in physical units.

    The names are those of ROSCO's ``turbine_params`` where they exist
    (``rated_rotor_speed``, ``rated_power``, ``v_rated``, ``v_min``, ``v_max``,
    ``rotor_inertia``, ``max_pitch_rate``; units as in ROSCO's ``toolbox_schema.yaml``:
    rad/s, W, m/s, kg m^2, rad/s) plus rotor radius, gearbox ratio and generator efficiency
    (ROSCO reads these from OpenFAST's ElastoDyn ``TipRad``, ``GBRatio``, ``GenIner`` and
    ServoDyn ``GenEff``, the last in %: here a fraction). In a turbine TOML file
    ``rated_rotor_speed_rpm`` and ``min_rotor_speed_rpm`` may stand for the rad/s values.

    The per-unit bases follow (:meth:`turbine_params`): 1 pu of power is the rated
    *mechanical* power ``rated_power / generator_efficiency`` (the shaft power at which the
    generator delivers rated electrical power), 1 pu of speed ``rated_rotor_speed``; the
    inertia constant is H = J omega_n^2 / (2 P_mech) with J = rotor_inertia +
    gearbox_ratio^2 generator_inertia (as ROSCO's ``turbine.py``).
    """

    prefix: ClassVar[str] = "turbine"

    rated_power: float = param(math.nan, "W", "datasheet: rated electrical power (ROSCO "
                               "turbine_params.rated_power)", 1e3, 1e8)
    rated_rotor_speed: float = param(math.nan, "rad/s", "datasheet (ROSCO turbine_params."
                                     "rated_rotor_speed)", 0.05, 50.0)
    rotor_radius: float = param(math.nan, "m", "datasheet: blade-tip radius (ElastoDyn TipRad)",
                                1.0, 300.0)
    v_rated: float = param(math.nan, "m/s", "datasheet (ROSCO turbine_params.v_rated)",
                           3.0, 30.0)
    rotor_inertia: float = param(math.nan, "kg m^2", "datasheet: rotor inertia about the "
                                 "shaft (ROSCO turbine_params.rotor_inertia)", 1.0, 1e11)
    v_min: float = param(3.0, "m/s", "datasheet: cut-in (ROSCO turbine_params.v_min); chosen "
                         "3 m/s, usual, if not given", 0.0, 10.0)
    v_max: float = param(25.0, "m/s", "datasheet: cut-out (ROSCO turbine_params.v_max); chosen "
                         "25 m/s, the usual IEC value, if not given", 10.0, 60.0)
    generator_inertia: float = param(0.0, "kg m^2", "datasheet: generator inertia on the "
                                     "high-speed shaft (ElastoDyn GenIner); 0 if not given",
                                     0.0, 1e10)
    gearbox_ratio: float = param(1.0, "-", "datasheet (ElastoDyn GBRatio); 1 = direct drive",
                                 1.0, 1000.0)
    generator_efficiency: float = param(1.0, "-", "datasheet (ServoDyn GenEff / 100); 1 if "
                                        "not given", 0.5, 1.0)
    max_pitch_rate: float = param(_NOT_GIVEN, "rad/s", "datasheet (ROSCO turbine_params."
                                  "max_pitch_rate); 0 = not given: PitchParams.rate_max",
                                  0.0, 1.0)
    min_rotor_speed: float = param(_NOT_GIVEN, "rad/s", "datasheet (ROSCO controller_params."
                                   "vs_minspd); 0 = not given: SpeedParams.omega_min", 0.0, 50.0)
    rho: float = param(1.225, "kg/m^3", "chosen: ISA sea-level air density (OpenFAST "
                       "AeroDyn AirDens of the reference turbines)", 0.8, 1.5)
    n_turbines: float = param(1, "-", "chosen: one turbine unless the file says how many "
                              "are aggregated (Sec. 3.3)", 1, 10000)
    omega_stall: float = param(0.2, "pu", "as TurbineParams.omega_stall", 0.0, 0.9)

    def _check(self) -> None:
        if not self.v_min < self.v_rated < self.v_max:
            raise ParameterError(
                f"turbine: need v_min < v_rated < v_max, got {self.v_min}, {self.v_rated}, "
                f"{self.v_max} m/s")
        cp = self.cp_rated
        if cp > 16 / 27:
            raise ParameterError(
                f"turbine: rated_power {self.rated_power:g} W / generator_efficiency "
                f"{self.generator_efficiency:g} at v_rated {self.v_rated:g} m/s needs "
                f"c_p = {cp:.3f} from a rotor of radius {self.rotor_radius:g} m, above the "
                "Betz limit 0.593: check rated_power [W], rotor_radius [m] and v_rated [m/s]")
        if self.min_rotor_speed >= self.rated_rotor_speed:
            raise ParameterError(
                f"turbine: min_rotor_speed {self.min_rotor_speed:g} rad/s must be below "
                f"rated_rotor_speed {self.rated_rotor_speed:g} rad/s")

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any], where: str = "") -> TurbineDatasheet:
        """Build from a datasheet table, converting the ``*_rpm`` variants to rad/s.

        Parameters
        ----------
        mapping : dict of str to Any
            The table: the required keys (``rated_power``, ``rated_rotor_speed``,
            ``rotor_radius``, ``v_rated``, ``rotor_inertia``), optional fields, and
            ``rated_rotor_speed_rpm`` / ``min_rotor_speed_rpm`` [rpm] in place of the rad/s
            values.
        where : str, optional
            Where the table comes from, for the error messages; default ``[turbine]``.

        Returns
        -------
        TurbineDatasheet
            The datasheet.

        Raises
        ------
        ParameterError
            For a missing required key, a per-unit key (:data:`PU_KEYS`) mixed in, a value
            given both in rad/s and rpm, a generator efficiency in % or any value out of
            range; the message names ``where`` and the key.
        """
        where = where or "[turbine]"
        m = dict(mapping)
        mixed = sorted(set(m) & set(PU_KEYS))
        if mixed:
            raise ParameterError(
                f"{where}: {', '.join(map(repr, mixed))} (the per-unit description) mixed "
                "with the datasheet description (rated_power, rotor_radius, ...): give one; "
                "the datasheet derives the bases from the physical quantities")
        for name in ("rated_rotor_speed", "min_rotor_speed"):
            rpm = f"{name}_rpm"
            if rpm in m:
                if name in m:
                    raise ParameterError(f"{where}: both {name!r} [rad/s] and {rpm!r} given")
                val = m.pop(rpm)
                if isinstance(val, bool) or not isinstance(val, (int, float)):
                    raise ParameterError(f"{where}: {rpm} must be a number [rpm], got {val!r}")
                m[name] = val * math.pi / 30.0
        missing = [k for k in _REQUIRED if k not in m]
        if missing:
            raise ParameterError(f"{where}: datasheet description needs {', '.join(missing)} "
                                 f"(required: {', '.join(_REQUIRED)})")
        if "generator_efficiency" in m and isinstance(m["generator_efficiency"], (int, float)) \
                and 1.0 < m["generator_efficiency"] <= 100.0:
            raise ParameterError(
                f"{where}: generator_efficiency = {m['generator_efficiency']!r} is a "
                "fraction in [0.5, 1] (OpenFAST's GenEff is in %: divide by 100)")
        return super().from_mapping(m, where=where)  # type: ignore[return-value]

    # -- derived ------------------------------------------------------------------------
    @property
    def rated_mech_power(self) -> float:
        """Rated mechanical (shaft) power [W] = rated_power / generator_efficiency: 1 pu."""
        return self.rated_power / self.generator_efficiency

    @property
    def cp_rated(self) -> float:
        """The power coefficient c_p that gives the rated mechanical power at v_rated [-] (eq. 2.4)."""
        area = math.pi * self.rotor_radius**2
        return self.rated_mech_power / (0.5 * self.rho * area * self.v_rated**3)

    @property
    def inertia(self) -> float:
        """Inertia on the rotor shaft [kg m^2]: rotor + gearbox_ratio^2 generator."""
        return self.rotor_inertia + self.gearbox_ratio**2 * self.generator_inertia

    @property
    def h_inertia(self) -> float:
        """Inertia constant H = J omega_n^2 / (2 P_mech) [s] on the mechanical base."""
        return 0.5 * self.inertia * self.rated_rotor_speed**2 / self.rated_mech_power

    @property
    def rated_generator_speed_rpm(self) -> float:
        """Rated generator speed [rpm] = gearbox_ratio x rated rotor speed."""
        return self.gearbox_ratio * self.rated_rotor_speed * 30.0 / math.pi

    def turbine_params(self) -> TurbineParams:
        """The per-unit :class:`TurbineParams` on this datasheet's bases.

        Returns
        -------
        TurbineParams
            Base ``rated_mech_power``, tip-speed limit rated speed x radius, c_p,n
            :attr:`cp_rated` and inertia constant :attr:`h_inertia`: its derived radius and
            rated speed reproduce ``rotor_radius`` and ``rated_rotor_speed``.
        """
        return TurbineParams(
            s_base_MVA=self.rated_mech_power / 1e6, n_turbines=self.n_turbines,
            v_rated=self.v_rated, v_cut_in=self.v_min, v_cut_out=self.v_max,
            v_tip_max=self.rated_rotor_speed * self.rotor_radius, cp_rated=self.cp_rated,
            rho=self.rho, h_inertia=self.h_inertia, omega_stall=self.omega_stall,
            generator_efficiency=self.generator_efficiency)

    def summary(self) -> dict[str, float]:
        """The datasheet values and what is derived from them, for result files.

        Returns
        -------
        dict of str to float
            The fields, ``rated_mech_power_W`` [W], ``cp_rated`` [-], ``h_inertia_s`` [s],
            ``tip_speed_m_s`` [m/s] and ``rated_generator_speed_rpm`` [rpm].
        """
        return {**self.as_dict(), "rated_mech_power_W": self.rated_mech_power,
                "cp_rated": self.cp_rated, "h_inertia_s": self.h_inertia,
                "tip_speed_m_s": self.rated_rotor_speed * self.rotor_radius,
                "rated_generator_speed_rpm": self.rated_generator_speed_rpm}


# ------------------------------------------------------------------------------------------
# Speed controller (Sec. 3.6, Fig. 3.3; Sec. 5.1, Fig. 5.1)
# ------------------------------------------------------------------------------------------
def speed_curve_coefficients(k1: float, k2: float, v: tuple[float, float, float]) -> np.ndarray:
    """Solve eq. 3.10 for (A0, A1, A2) of omega_ref = A0 + A1 P_g + A2 P_g^2.

    Parameters
    ----------
    k1 : float
        The ratio omega_pu / v in optimal operation [1/(m/s)] (eq. 3.7).
    k2 : float
        The ratio P_pu / v^3 in optimal operation [1/(m/s)^3] (eq. 3.9).
    v : tuple of float
        Three distinct wind speeds in the medium range [m/s].

    Returns
    -------
    numpy.ndarray
        (A0, A1, A2): the speed curve through the three points (k1 v, k2 v^3).

    Raises
    ------
    ParameterError
        If ``v`` is not three distinct speeds.

    Examples
    --------
    SIMPOW's default curve (Sec. 3.6.1) passes through omega = v / 12 at P = (v / 12)^3:

    >>> a0, a1, a2 = speed_curve_coefficients(1 / 12, 1 / 12**3, (6.0, 9.0, 12.0))
    >>> p = (9.0 / 12) ** 3
    >>> round(float(a0 + a1 * p + a2 * p**2), 9)
    0.75
    """
    vv = np.asarray(v, dtype=float)
    if vv.shape != (3,) or len(set(vv.tolist())) != 3:
        raise ParameterError(f"speed curve needs three distinct wind speeds, got {v!r}")
    m = np.column_stack([np.ones(3), k2 * vv**3, k2**2 * vv**6])
    return np.linalg.solve(m, k1 * vv)


@dataclass(frozen=True)
class SpeedParams(ParamSet):
    """Speed controller of Fig. 3.3 with the modified speed curve of Sec. 5.1.

    The curve is given by K1, K2 and three wind speeds (eq. 3.10); the coefficients are
    computed by :func:`speed_curve_coefficients`.  Defaults: the thesis's modified curve,
    K1 = 1/8.89, K2 = 0.478/8.89^3 (the thesis rounds P at 8.89 m/s to 0.478 pu), v = 5.5,
    7.0, 8.89 m/s.  :meth:`default_curve` gives the SIMPOW default of Sec. 3.6.1.
    """

    prefix: ClassVar[str] = "speed"

    k1: float = param(1 / 8.89, "1/(m/s)", "thesis Sec. 5.1: 1/8.89", 1e-3, 10.0)
    k2: float = param(0.478 / 8.89**3, "1/(m/s)^3", "thesis Sec. 5.1: 0.478/8.89^3", 1e-7, 1.0)
    v1: float = param(5.5, "m/s", "thesis Sec. 5.1", 0.5, 40.0)
    v2: float = param(7.0, "m/s", "thesis Sec. 5.1", 0.5, 40.0)
    v3: float = param(8.89, "m/s", "thesis Sec. 5.1", 0.5, 40.0)
    omega_min: float = param(
        0.6, "pu", "chosen: minimum speed; eq. 3.4 gives 0.42 pu at zero power, the thesis's "
        "Fig. 5.2 shows a constant minimum reference at low wind (Sec. 5.2)", 0.1, 1.0)
    omega_max: float = param(1.0, "pu", "thesis Sec. 3.6: reference limited to 1.0 pu", 0.5, 1.5)
    kp: float = param(8.0, "pu/pu", "chosen (wtcontrol.studies.stability): torque PI on the speed "
                      "error; P_g -> omega_ref -> kp also closes a fast power-curve loop "
                      "(~30 rad/s) whose phase margin was 38-43 deg with kp = 10, t_filter = "
                      "0.1; kp = 8 with t_filter = 0.2 gives >= 47 deg and damping >= 0.40 "
                      "over 6-16 m/s, beta0 0-6 deg (2H s^2 + kp s + ki: omega_n 0.63 rad/s, "
                      "zeta 0.63)", 0.0, 1000.0)
    ki: float = param(4.0, "pu/(pu s)", "chosen: keeps the overspeed in the normal wind "
                      "below 0.3 %, so the MPPT pitch stays at 0 as in Fig. 6.9 (ki = 1 "
                      "let the pitch reach 2 deg)", 0.0, 1000.0)
    t_filter: float = param(0.2, "s", "chosen (wtcontrol.studies.stability): power-order low-pass "
                            "of Fig. 3.3; 0.2 s lifts the power-curve loop's phase margin "
                            "above 45 deg (see kp); overspeed in the normal wind 0.30 %, MPPT "
                            "pitch still 0", 1e-3, 10.0)
    p_min: float = param(0.0, "pu", "chosen: no motoring", -1.0, 1.0)
    p_max: float = param(
        60.0 / 61.5, "pu", "thesis Sec. 6.1/6.2: the farm is 'rated at 61.5 MVA or 60 MW' "
        "(20 x 3 MW) and 'the wind power production level is set to 60 MW, assuming at "
        "least nominal wind conditions': the power order is limited to 60 MW = 60/61.5 pu "
        "of the 61.5 MVA base (3 MW of 3.075 MVA per turbine); the rotor would give 1 pu "
        "at rated wind", 0.1, 2.0)
    t_aw: float = param(0.5, "s", "chosen: back-calculation anti-windup of the torque "
                        "integrator from the power limiter", 1e-3, 100.0)

    def _check(self) -> None:
        if not self.omega_min < self.omega_max:
            raise ParameterError("speed: need omega_min < omega_max")
        if not self.p_min < self.p_max:
            raise ParameterError("speed: need p_min < p_max")

    @property
    def coefficients(self) -> np.ndarray:
        """(A0, A1, A2) of eq. 3.4 from eq. 3.10."""
        return speed_curve_coefficients(self.k1, self.k2, (self.v1, self.v2, self.v3))

    @classmethod
    def default_curve(cls, **changes: Any) -> SpeedParams:
        """SIMPOW's default curve (Sec. 3.6.1): K1 = 1/12, K2 = 1/12^3, v = 6, 9, 12 m/s.

        Parameters
        ----------
        **changes : float
            Other fields to set (or the curve's own, to override it).

        Returns
        -------
        SpeedParams
            The parameter set.
        """
        base = {"k1": 1 / 12, "k2": 1 / 12**3, "v1": 6.0, "v2": 9.0, "v3": 12.0}
        return cls.from_mapping({**base, **changes})


# ------------------------------------------------------------------------------------------
# Pitch controller (Sec. 3.7, Fig. 3.6; Sec. 6.3.1)
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PitchParams(ParamSet):
    """Pitch controller of Fig. 3.6: PI on domega, + beta0, low-pass, limits, rate limit.

    The integrator has limits of its own (Sec. 6.3.1 explains the benefit of beta0 > 0 by
    the PI output going negative while beta sits at 0), realised by back-calculation with
    time constant ``t_int``.  ``antiwindup = 1`` adds tracking anti-windup from the output
    limiter (not in the thesis; to show what it changes).  The hand-over to the speed
    controller below rated is the gated leak ``t_leak``/``leak_band`` (see
    :mod:`wtcontrol.models.blocks.pitch`).
    """

    prefix: ClassVar[str] = "pitch"

    kp: float = param(130.0, "deg/pu", "chosen (wtcontrol.studies.stability): 1.3 deg per 1 % "
                      "overspeed; stiffer than 100 so that the pitch-side f-reg keeps damping "
                      ">= 0.3 at the speed limit with beta0 = 6 deg; full-load pitch-loop phase "
                      "margin >= 50 deg at 13-16 m/s; MPPT pitch still 0 in the normal wind "
                      "(Fig. 6.9; 140 lifts it to 0.05 deg)", 0.0, 1e4)
    ki: float = param(16.0, "deg/(pu s)", "chosen (wtcontrol.studies.stability): integral time "
                      "Kp/Ki = 8 s; less integral phase lag at the ~1 rad/s island mode than "
                      "5 s (ki 20)", 0.0, 1e4)
    beta0: float = param(-1.0, "deg", "thesis Sec. 3.7: default offset -1 deg; deloading "
                         "3.3 or 6.0 deg (Sec. 6.3)", -10.0, 45.0)
    t_filter: float = param(0.3, "s", "chosen: pitch actuator/command low-pass of Fig. 3.6",
                            1e-3, 10.0)
    beta_min: float = param(0.0, "deg", "thesis Sec. 3.7", -5.0, 10.0)
    beta_max: float = param(30.0, "deg", "chosen: usual upper limit in power production",
                            5.0, 90.0)
    rate_max: float = param(8.0, "deg/s", "chosen: typical pitch-rate limit of multi-MW "
                            "turbines (NREL 5-MW: 8 deg/s)", 0.1, 50.0)
    int_min: float = param(-5.0, "deg", "chosen: lower integrator limit; lets the PI output go "
                           "negative while beta sits at 0 (Sec. 6.3.1)", -90.0, 0.0)
    int_max: float = param(30.0, "deg", "chosen: upper integrator limit = beta_max", 0.0, 90.0)
    t_int: float = param(0.2, "s", "chosen: back-calculation time of the integrator limits "
                         "(a clamp wrecks the solvers: docs/model.md, Simulation and "
                         "numerical choices)", 1e-3, 10.0)
    antiwindup: float = param(0.0, "-", "chosen: 0 = thesis (integrator limits only), "
                              "1 = tracking anti-windup from the output limiter", 0.0, 1.0)
    t_aw: float = param(1.0, "s", "chosen: tracking time of the optional anti-windup",
                        1e-3, 100.0)
    t_leak: float = param(
        60.0, "s", "chosen: leak of the pitch integral towards 0 while the power order has "
        "headroom (0 = pure PI as in Fig. 3.6). The speed and pitch PIs integrate the same "
        "domega, so with a pure PI every pitch between beta0 and the limits is an "
        "equilibrium below rated power and the blades stay pitched after a gust above rated "
        "wind (with a pure PI: 4.8 deg and 92 % power at 12 m/s after a gust to 13 m/s). "
        "The leak acts only "
        "while P_head > 0 (partial load), so beta returns to beta0 there, and is off at full "
        "load, so omega = omega_max and P = p_max exactly (an always-on leak left 0.8-1.3 % "
        "overspeed and up to 0.13 deg pitch error)", 0.0, 1e5)
    leak_band: float = param(
        0.02, "pu", "chosen: power-order headroom P_head over which the leak fades in "
        "(clip(P_head / leak_band, 0, 1)); 2 % of the base: full leak in the speed-limit "
        "branch up to 0.02 pu below p_max, and a continuous hand-over at the limit", 1e-4, 1.0)

    def _check(self) -> None:
        if not self.beta_min < self.beta_max:
            raise ParameterError("pitch: need beta_min < beta_max")
        if not self.int_min < self.int_max:
            raise ParameterError("pitch: need int_min < int_max")


@dataclass(frozen=True)
class ConverterParams(ParamSet):
    """Generator and full converter (Sec. 3.5): power-order tracking as a first-order lag."""

    prefix: ClassVar[str] = "conv"

    t_conv: float = param(0.05, "s", "chosen: closed current loop of the machine-side "
                          "converter, much faster than the mechanics (Sec. 3.5 models it as an "
                          "internal PI giving P_AC = P_ref)", 1e-3, 5.0)
    p_loss: float = param(0.0, "pu", "thesis Sec. 3.5: no-load losses P_L; chosen 0", 0.0, 0.1)


# ------------------------------------------------------------------------------------------
# Regulators (Ch. 4) -- one place for the gains the thesis leaves open
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RegulatorParams(ParamSet):
    """Gains of f-reg (Figs. 4.1, 4.2), P-reg (Figs. 4.3, 4.4) and c-reg (Figs. 4.7, 4.8).

    All gains positive (Sec. 4.1); speed-side and pitch-side gains differ.  ``pitch_on = 0``
    is the Sec. 6.6 switch: regulator on the speed controller only.
    """

    prefix: ClassVar[str] = "reg"

    k_fs: float = param(4.0, "pu/pu", "chosen (wtcontrol.studies.stability): speed-side droop, 4 % "
                        "of rating per 1 % frequency deviation (cf. eq. 2.3); the speed PI "
                        "cancels it at low frequency, so it acts as synthetic inertia and "
                        "lowers the damping of the island governor mode at the speed limit "
                        "(worst damping over the 22 % grid 0.22 with 8, 0.31 with 4); below "
                        "~3 the pitch-side mode at 11 m/s, beta0 = 6 deg loses damping (0.27 "
                        "with 2)", 0.0, 1e3)
    k_fp: float = param(250.0, "deg/pu", "chosen (wtcontrol.studies.stability): pitch-side droop, "
                        "2.5 deg per 1 % frequency; with pitch PI 130/16 and t_fm 0.05 the "
                        "worst damping over the 22 % island grid (6-16 m/s x beta0 -1/0/3.3/6 "
                        "deg) is 0.31 and the phase margins >= 45 deg (500 gave 0.11: 11 m/s, "
                        "beta0 6 deg, large dP/dbeta); std f in the normal wind at 3.3 deg "
                        "188 mHz (176 mHz at 500); Ch. 7 black start: f rise 1.0 Hz (5.6 "
                        "without f-reg)", 0.0, 1e5)
    k_ps: float = param(0.3, "pu/pu", "chosen (wtcontrol.studies.stability): speed-side P-reg gain; "
                        "larger, it fights the speed PI at the speed limit with the pitch on "
                        "its limit (P-reg worst damping 0.38 at 0.3, 0.18 at 2.4, 0.25 at 0; "
                        "c-reg 0.30 at 0.3, 0.29 at 0.5). Checked on the nonlinear island ("
                        "reference series, beta0 3.3/6 deg, new falling-side set point): "
                        "0.15-1.2 change std f by < 3 % with k_pp = 45", 0.0, 1e3)
    k_pp: float = param(45.0, "deg/pu", "chosen (wtcontrol.studies.stability): pitch-side P-reg "
                        "gain, 4.5 deg per 0.1 pu excess power; worst damping 0.38 and phase "
                        "margins >= 48 deg at 45 (0.30 / 41 deg at 60, 0.19 at 90); std f in "
                        "the normal wind 185 mHz (190 at 22.5, 209 without). Kept after a check on the "
                        "nonlinear island (22 % island, reference series, beta0 3.3/"
                        "6 deg, falling-side set point): k_pp 90 with k_ps 1.2 lowers std f "
                        "5-11 % (normal 3.3 deg 161 -> 153 mHz, extreme 318 -> 292 mHz) but "
                        "deepens the nadir by 0.05-0.14 Hz (extreme 48.25 -> 48.13 Hz) and costs "
                        "up to 3.4 % energy; with k_pp 90 at k_ps <= 0.3, or 135 at k_ps <= 0.6, the "
                        "pitch hunts in "
                        "the extreme series (travel 480-1590 deg per 600 s against 76-107 at "
                        "45) exactly where the linearisations (surface, track, hold alike) give "
                        "a worst damping below 0.2 (0.04-0.19; >= 0.28 where it does not hunt)",
                        0.0, 1e5)
    t_fm: float = param(0.05, "s", "chosen: frequency-measurement lag (wtcontrol.studies.stability:"
                        " 0.1 s costs 0.02 of damping and 3 deg of phase margin on the pitch-"
                        "side f-reg loop)", 1e-3, 5.0)
    pitch_on: float = param(1.0, "-", "Sec. 6.6 switch: 1 regulated pitch controller, 0 not",
                            0.0, 1.0)


@dataclass(frozen=True)
class RocofParams(ParamSet):
    """The rate-of-change-of-frequency measurement ``dfdt`` offered to a user's regulator.

    A filtered derivative s / (1 + s t_f) of the frequency.
    """

    prefix: ClassVar[str] = "rocof"

    t_f: float = param(0.1, "s", "chosen: filter time constant of the derivative, twice the "
                       "frequency-measurement lag t_fm = 0.05 s so that it is the slower of "
                       "the two (a derivative amplifies measurement noise); its pole at "
                       "-10 /s is slower than the island's fastest mode (~ -15 /s)",
                       1e-3, 5.0)


@dataclass(frozen=True)
class SetPointParams(ParamSet):
    """Variable power set point of Fig. 4.5 (Sec. 4.2.1).

    D = dP_g/dt through a washout (``t_d``) and a low-pass (``t_lp``), limited to
    [d_min, d_max].  dP_set/dt = k(|D|) D while P_g moves away from P_set; k takes three
    levels (the thesis gives none): ``k_slow`` for |D| < ``d_1``, ``k_mid`` up to ``d_2``,
    ``k_fast`` beyond -- P_set follows slow changes and ignores fast peaks (Fig. 4.6).
    On the falling side (P_g below P_set and falling) the levels are ``k_fall_slow``,
    ``k_fall_mid``, ``k_fall_fast``: Sec. 4.2.1 warns that with decreasing wind "P_set also
    has to follow P_g adequately fast", or the regulator demands power the wind does not
    give.
    The thesis's conditions are switches; here they are smooth gates of widths ``eps_p``
    and ``eps_d`` so that the solver and the linearisation see continuous derivatives.
    """

    prefix: ClassVar[str] = "pset"

    t_d: float = param(1.0, "s", "chosen: derivative washout time", 1e-2, 60.0)
    t_lp: float = param(5.0, "s", "chosen: low-pass of dP/dt; averages gusts shorter than "
                        "~10 s (Fig. 4.6: fast peaks ignored)", 1e-2, 120.0)
    d_min: float = param(-0.02, "pu/s", "chosen: limit of dP/dt (2 %/s)", -1.0, 0.0)
    d_max: float = param(0.02, "pu/s", "chosen: limit of dP/dt (2 %/s)", 0.0, 1.0)
    d_1: float = param(0.002, "pu/s", "chosen: slow-change threshold (0.2 %/s)", 0.0, 1.0)
    d_2: float = param(0.006, "pu/s", "chosen: fast-change threshold (0.6 %/s)", 0.0, 1.0)
    k_slow: float = param(1.0, "-", "chosen: follow slow changes fully", 0.0, 10.0)
    k_mid: float = param(0.6, "-", "chosen", 0.0, 10.0)
    k_fast: float = param(0.3, "-", "chosen: mostly ignore fast peaks", 0.0, 10.0)
    k_fall_slow: float = param(
        1.0, "-", "chosen: falling side (P_g below P_set and falling), every |D| level: "
        "follow drops fully (Sec. 4.2.1: 'P_set also has to follow P_g adequately fast'). "
        "Measured on the reference series, 22 % island, beta0 3.3/6 deg, P-reg and c-reg: "
        "with the rising side's levels (1, 0.6, 0.3) P_set stayed > 0.02 pu "
        "above P_g for 240-400 s of 600 s (max 0.09-0.39 pu), the regulator spending the "
        "reserve (P-reg normal 3.3 deg: 4.04 MWh instead of 3.87); with 1 at every level "
        "23-60 s (max 0.04-0.21 pu), std f 185 -> 161 mHz (normal, P-reg 3.3 deg) and "
        "424 -> 318 mHz (extreme); 1.5 cut the excess further but lowered omega_min "
        "(0.86 vs 0.89 pu, extreme, 6 deg) without a consistent gain in std f", 0.0, 10.0)
    k_fall_mid: float = param(1.0, "-", "chosen: falling side, medium changes (see "
                              "k_fall_slow; was k_mid = 0.6)", 0.0, 10.0)
    k_fall_fast: float = param(1.0, "-", "chosen: falling side, fast changes (see "
                               "k_fall_slow; was k_fast = 0.3)", 0.0, 10.0)
    eps_p: float = param(0.002, "pu", "chosen: width of the P_g > P_set gate", 1e-6, 0.1)
    eps_d: float = param(5e-5, "pu/s", "chosen: width of the sign(D) gate and of the gain "
                         "levels, 1/40 of d_1", 1e-8, 0.1)

    def _check(self) -> None:
        if not self.d_1 < self.d_2:
            raise ParameterError("pset: need d_1 < d_2")


def field_of(key: str):
    """The declared field behind a key of a system's flat parameter dict.

    Parameters
    ----------
    key : str
        A flat key such as ``conv_t_conv`` or ``h3_t_w``.

    Returns
    -------
    tuple of (type, dataclasses.Field) or None
        The parameter set and its field, or None for a key no :class:`ParamSet` declares
        (an aerodynamic table, a farm base, a user regulator's matrix).
    """
    if _FIELDS["n"] != len(_SETS):  # a set defined since: index again
        exact, patterns = {}, []
        for cls in _SETS:
            if cls.key_prefix:
                patterns.append((re.compile(f"(?:{cls.key_prefix})_(.+)"),
                                 cls, {f.name: f for f in fields(cls)}))
            elif cls.prefix:
                exact.update({f"{cls.prefix}_{f.name}": (cls, f) for f in fields(cls)})
        _FIELDS.update(n=len(_SETS), exact=exact, patterns=patterns, found={})
    found = _FIELDS["found"]  # the keys looked up since the last index (a few hundred)
    if key in found:
        return found[key]
    hit = _FIELDS["exact"].get(key)
    if hit is None:
        for rx, cls, by_name in _FIELDS["patterns"]:
            m = rx.fullmatch(key)
            if m and m.group(1) in by_name:
                hit = cls, by_name[m.group(1)]
                break
    if len(found) < _FOUND_MAX:
        found[key] = hit
    return hit


#: how many keys' fields :func:`field_of` keeps (chosen: every key of the largest system,
#: the 50-turbine farm's ~2 000, with room)
_FOUND_MAX = 8192


def _check_field(f, value: Any, name: str, types: tuple, number) -> None:
    # a value of the declared field f: a number of ``types`` (not a bool), finite, within
    # the field's range (its bounds written by ``number``)
    lo, hi = f.metadata.get("range", (-math.inf, math.inf))
    unit = f.metadata.get("unit", "")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, types):
        raise ParameterError(f"{name} must be a number [{unit}], got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"{name} = {value!r} is not finite")
    if not lo <= value <= hi:
        raise ParameterError(
            f"{name} = {value!r} {unit} is out of range [{number(lo)}, {number(hi)}] "
            f"({f.metadata.get('source', '')})")


def check_params(given: dict[str, Any], known: dict[str, Any], where: str) -> None:
    """Reject unknown keys and declared parameters' values outside their range.

    python-control ignores unknown keys silently; here a key of ``given`` that ``known``
    lacks is an error, and so is the value of a declared field that is not a finite number
    within its range.

    Parameters
    ----------
    given : dict of str to Any
        The parameters a caller passes.
    known : dict of str to Any
        The parameters the system has.
    where : str
        What the parameters are for, for the error message.

    Raises
    ------
    ParameterError
        Naming every unknown key with the closest known keys; or naming a key of a
        :class:`ParamSet` field (``conv_t_conv``, ``h3_t_w``, ...) whose value is not a
        finite number within the field's declared range (a time constant of zero, say,
        which the model divides by).
    """
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise ParameterError(
            f"{where}: unknown parameter(s) {with_close_names(unknown, known)}; the system "
            f"has {len(known)} parameters, e.g. {', '.join(sorted(known)[:6])}, ...")
    for key, value in given.items():
        hit = field_of(key)  # a declared field's override: checked as the field
        if hit is not None:
            if type(value) is float and math.isfinite(value):  # what _check_field passes
                lo, hi = hit[1].metadata.get("range", (-math.inf, math.inf))
                if lo <= value <= hi:
                    continue
            _check_field(hit[1], value, f"{where}: {key}", (int, float, np.number), _number)


def with_close_names(names, known) -> str:
    """Names not found, each with the closest of the known names, for an error message.

    Parameters
    ----------
    names : iterable
        The names not found (a name that is not a string gets no suggestion).
    known : iterable of str
        The names there are.

    Returns
    -------
    str
        ``'kpp' (did you mean 'kp'?), 'x'``: each name's repr, with up to three close
        known names.

    Examples
    --------
    >>> with_close_names(["pitch_kpp", "zz"], ["pitch_kp", "pitch_ki"])
    "'pitch_kpp' (did you mean 'pitch_kp' or 'pitch_ki'?), 'zz'"
    """
    known = list(known)
    parts = []
    for n in names:
        close = difflib.get_close_matches(n, known, n=3, cutoff=0.6) \
            if isinstance(n, str) else []
        parts.append(f"{n!r}" + (f" (did you mean {' or '.join(map(repr, close))}?)"
                                 if close else ""))
    return ", ".join(parts)


# ------------------------------------------------------------------------------------------
# TOML files
# ------------------------------------------------------------------------------------------
def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file with an error that names the file.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    dict of str to Any
        The file's tables.

    Raises
    ------
    ParameterError
        If the file does not exist or is not valid TOML.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"{p}: no such file")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{p}: not valid TOML: {exc}") from None
