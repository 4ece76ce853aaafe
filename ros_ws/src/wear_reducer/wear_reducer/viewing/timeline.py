"""The one Rerun timeline of the twin: simulation time, as a duration in ns.

Every entity of the live sink and of an MCAP conversion is logged on :data:`TIMELINE`
(simulation seconds) through :func:`ns`, so that live and offline recordings line up.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["TIMELINE", "ns"]

TIMELINE = "sim_time"


def ns(t: npt.ArrayLike) -> np.ndarray:
    """Seconds -> timedelta64[ns], rounded to the nearest ns (rerun would truncate float seconds)."""
    return np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64).astype("timedelta64[ns]")
