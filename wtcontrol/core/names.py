"""Names shared by every layer: the regulators and the thesis's deloading labels."""

from __future__ import annotations

__all__ = ["REGULATORS", "REGULATOR_LABELS", "THESIS_OFFSETS"]

#: regulator names accepted everywhere: none = unregulated (MPPT), and the three of Ch. 4
#: (f-reg Sec. 4.1, P-reg Sec. 4.2, c-reg Sec. 4.3); besides these, a python-control system or
#: "module:factory" (:func:`wtcontrol.models.turbine.resolve_regulator`)
REGULATORS = ("mppt", "f-reg", "p-reg", "c-reg")

#: each regulator as the thesis writes it in tables and legends
REGULATOR_LABELS = {"mppt": "MPPT", "f-reg": "f-reg", "p-reg": "P-reg", "c-reg": "c-reg"}

#: the thesis's deloading labels -> pitch offset beta0 [deg] (Sec. 6.3: "0°" is the default
#: controller's -1 deg, which pitches only above rated wind)
THESIS_OFFSETS = {"0°": -1.0, "3.3°": 3.3, "6.0°": 6.0}
