"""What every parameter set of sim_core raises on bad input, and the two range checks they use.

One error type for the whole package: :class:`ParameterError` names the parameter, the value
and the allowed range, and every frozen parameter set validates its fields once, at
construction, with :func:`check_range` and :func:`check_int`.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

__all__ = ["ParameterError", "check_range", "check_int"]


class ParameterError(ValueError):
    """A parameter is outside its allowed range; the message names it."""

    def __init__(self, name: str, value: Any, allowed: str) -> None:
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"{name} = {value!r} is invalid: allowed {allowed}")


def check_range(name: str, value: Any, lo: float | None = None, hi: float | None = None,
                 lo_open: bool = True, hi_open: bool = True) -> None:
    """Raise ParameterError unless lo < value < hi (or <= where closed)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a real number") from None
    if not math.isfinite(v):
        raise ParameterError(name, value, "a finite real number")
    bad_lo = lo is not None and (v <= lo if lo_open else v < lo)
    bad_hi = hi is not None and (v >= hi if hi_open else v > hi)
    if bad_lo or bad_hi:
        lb = "-inf" if lo is None else f"{lo:g}"
        ub = "inf" if hi is None else f"{hi:g}"
        rng = ("(" if lo_open else "[") + f"{lb}, {ub}" + (")" if hi_open else "]")
        raise ParameterError(name, value, rng)


def check_int(name: str, value: Any, minimum: int, maximum: int | None = None) -> None:
    """Raise ParameterError unless value is an integer >= minimum (and <= maximum)."""
    ok = (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and math.isfinite(float(value))
        and float(value).is_integer()
    )
    if not ok or int(value) < minimum or (maximum is not None and int(value) > maximum):
        raise ParameterError(name, value, f"an integer >= {minimum}" if maximum is None else
                             f"an integer in [{minimum}, {maximum}]")
