"""How the report, its figures and the study scripts write a percentage: :func:`percent`."""

from __future__ import annotations

import math

__all__ = ["percent", "PERCENT_CAP"]

#: Percentages beyond this are written as the bound (``> 10000 %``): an error a hundred times the
#: quantity says all there is to say, and ``8.3e+10 %`` reads as a number only to a few.
PERCENT_CAP = 1e4


def percent(v: float | None, digits: int = 3) -> str:
    """``v`` [%] with ``digits`` significant digits and its unit, never in powers of ten above 1:
    ``0.0726 %``, ``49.2 %``, ``320 %`` (``digits=2``), ``1160 %``; beyond :data:`PERCENT_CAP`
    ``> 10000 %`` (``< -10000 %``); ``n/a`` for None or a value that is not finite. Below 1e-4 %
    the value keeps its exponent (``1.2e-05 %``)."""
    if v is None or not math.isfinite(v):
        return "n/a"
    if abs(v) > PERCENT_CAP:
        return f"{'>' if v > 0 else '<'} {'' if v > 0 else '-'}{PERCENT_CAP:.0f} %"
    s = f"{v:.{digits}g}"
    if "e+" in s:                 # 1.16e+03: rounded to its digits already, written out
        s = f"{float(s):.0f}"
    return f"{s} %"
