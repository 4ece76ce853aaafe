"""Sweeps that outgrow one machine: the numba sweep in chunks on a Dask cluster.

Given a scheduler address (or a ``distributed.Client``), the grid is split into
contiguous chunks; each worker runs :func:`sim_core.dynamics.sweep.sweep` on its chunk
(numba prange over its lanes) and the chunks come back in grid order.  Without a
scheduler the local numba path runs.  Every lane is independent and the kernel
uses no fast-math, so the result is identical to the local one, bit for bit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.sweep import SweepResult, sweep

if TYPE_CHECKING:
    from distributed import Client

__all__ = ["distributed_sweep", "GRID_KEYS"]

GRID_KEYS = ("omega_m", "motor_torque_nm", "wheel_torque_nm", "backlash_sun", "backlash_ring")


def _chunk(dyn: ReducerDynamics, settings: IntegrationSettings, on_divergence: str, y0: npt.ArrayLike | None,
           grid: dict[str, np.ndarray]) -> SweepResult:
    return sweep(dyn, grid["omega_m"], settings, motor_torque_nm=grid["motor_torque_nm"],
                 wheel_torque_nm=grid["wheel_torque_nm"], backlash_sun=grid["backlash_sun"],
                 backlash_ring=grid["backlash_ring"], y0=y0, on_divergence=on_divergence)


def distributed_sweep(dyn: ReducerDynamics | None = None, omega_m: npt.ArrayLike | None = None,
                      settings: IntegrationSettings | None = None,
                      *, scheduler: str | Client | None = None, chunk_size: int = 64, on_divergence: str = "nan",
                      y0: npt.ArrayLike | None = None, **grid: Any) -> SweepResult:
    """:func:`sim_core.dynamics.sweep.sweep` over a grid, on Dask when ``scheduler`` is given.

    scheduler: None (local numba prange), a scheduler address "tcp://host:port", or a
    ``distributed.Client``.  chunk_size: lanes per task, >= 1.  ``grid`` takes the other
    per-lane arrays of :func:`sweep` (motor_torque_nm, wheel_torque_nm, backlash_sun,
    backlash_ring), broadcast against ``omega_m``.
    """
    dyn = dyn or ReducerDynamics()
    settings = settings or IntegrationSettings()
    unknown = set(grid) - set(GRID_KEYS)
    if unknown:
        raise ValueError(f"grid keys {sorted(unknown)} are invalid: allowed {GRID_KEYS[1:]}")
    if int(chunk_size) != chunk_size or chunk_size < 1:
        raise ValueError(f"chunk_size = {chunk_size!r} is invalid: allowed an integer >= 1")
    if scheduler is None:
        return sweep(dyn, omega_m, settings, y0=y0, on_divergence=on_divergence, **grid)
    # Defaults as in the local sweep: the operating point's and dyn's backlash.
    op0 = OperatingPoint()
    defaults = {"omega_m": op0.omega_m, "motor_torque_nm": op0.motor_torque_nm, "wheel_torque_nm": op0.wheel_torque_nm,
                "backlash_sun": dyn.backlash.sun_planet, "backlash_ring": dyn.backlash.planet_ring}
    given = dict(grid, omega_m=omega_m)
    vals = [np.atleast_1d(np.asarray(defaults[k] if given.get(k) is None else given[k], float)) for k in GRID_KEYS]
    arrs = dict(zip(GRID_KEYS, (a.ravel() for a in np.broadcast_arrays(*vals))))
    B = arrs["omega_m"].size
    bounds = list(range(0, B, int(chunk_size))) + [B]
    pieces = [{k: v[a:b].copy() for k, v in arrs.items()} for a, b in zip(bounds[:-1], bounds[1:])]

    from distributed import Client

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else cast(Client, scheduler)
    try:
        futures = client.map(_chunk, [dyn] * len(pieces), [settings] * len(pieces),
                             [on_divergence] * len(pieces), [y0] * len(pieces), pieces, pure=False)
        results = client.gather(futures)
    finally:
        if own:
            client.close()
    return SweepResult(
        poincare=np.concatenate([r.poincare for r in results], axis=0),
        status=np.concatenate([r.status for r in results]),
        grid={k: np.concatenate([r.grid[k] for r in results]) for k in results[0].grid},
        final_state=np.concatenate([r.final_state for r in results], axis=1),
    )
