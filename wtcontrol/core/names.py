"""Names shared by every layer: the thesis's deloading labels."""

from __future__ import annotations

__all__ = ["THESIS_OFFSETS"]

#: the thesis's deloading labels -> pitch offset beta0 [deg] (Sec. 6.3: "0°" is the default
#: controller's -1 deg, which pitches only above rated wind)
THESIS_OFFSETS = {"0°": -1.0, "3.3°": 3.3, "6.0°": 6.0}
