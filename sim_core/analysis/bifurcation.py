"""Poincare sections and bifurcation diagrams of any coordinate against any parameter.

Poincare (stroboscopic) samples are the states at the start of each recorded
excitation period, at phase 0 (:func:`sim_core.dynamics.sweep.sweep`), or at any phase of
a simulated time series (:func:`poincare_section`).

:func:`bifurcation` sweeps one parameter: Omega_m, the backlash or the motor torque
run as one parallel numba sweep (or on Dask via ``scheduler``); the damping ratio, the
transmission-error amplitude and wear cycles change the model itself and run one
configuration at a time.  With ``continuation`` each point starts from the previous
point's end state, sweeping "up", "down" or "both" ways, which reveals coexisting
attractors and hysteresis.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Callable, cast

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.distributed import distributed_sweep
from sim_core.dynamics.equations import SYM_STATE
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.sweep import sweep

if TYPE_CHECKING:
    from distributed import Client

__all__ = ["PARAMETERS", "Bifurcation", "bifurcation", "poincare_section", "coordinate_index"]

PARAMETERS = ("omega_m", "backlash", "motor_torque_nm", "damping_ratio", "transmission_error", "wear_cycles")


def coordinate_index(name: str) -> int:
    """Index in the 8-state vector of a coordinate name such as "X_sp" or "V_cw"."""
    try:
        return SYM_STATE.index(name)
    except ValueError:
        raise ValueError(f"coordinate = {name!r} is invalid: allowed {SYM_STATE}") from None


def poincare_section(t: npt.ArrayLike, states: npt.ArrayLike, period: float, phase: float = 0.0,
                     t0: float | None = None) -> np.ndarray:
    """Stroboscopic samples of a uniformly sampled series at t = t0 + (k + phase) period,
    by linear interpolation between the two nearest samples; shape (K, n_coords)."""
    t = np.asarray(t, float)
    X = np.asarray(states, float)
    if X.ndim == 1:
        X = X[:, None]
    if not 0.0 <= phase < 1.0:
        raise ValueError(f"phase = {phase!r} is invalid: allowed [0, 1) of a period")
    if not period > 0:
        raise ValueError(f"period = {period!r} is invalid: allowed > 0")
    start = t[0] if t0 is None else t0
    k0 = int(np.ceil((t[0] - start) / period - phase - 1e-9))
    ts = start + (np.arange(k0, int((t[-1] - start) / period) + 1) + phase) * period
    ts = ts[(ts >= t[0]) & (ts <= t[-1])]
    return np.column_stack([np.interp(ts, t, X[:, c]) for c in range(X.shape[1])])


@dataclass(frozen=True)
class Bifurcation:
    """parameter and its values (P,); points: Poincare states (P, record_periods, 8);
    status (P,): 0 ok, else 1 + the period in which the trajectory diverged; direction:
    "up", "down" or None for each row (continuation "both" stacks up then down)."""

    parameter: str
    values: np.ndarray
    points: np.ndarray
    status: np.ndarray
    direction: np.ndarray

    def coordinate(self, name: str) -> np.ndarray:
        """Poincare samples of one coordinate, shape (P, record_periods)."""
        return self.points[:, :, coordinate_index(name)]


def _configure(dyn: ReducerDynamics, parameter: str, value: float,
               wear_dyn: Callable[[float], ReducerDynamics] | None) -> ReducerDynamics:
    if parameter == "damping_ratio":
        return replace(dyn, damping_ratio=float(value))
    if parameter == "transmission_error":
        return replace(dyn, transmission_error=replace(dyn.transmission_error, amplitude=float(value)))
    if parameter == "wear_cycles":
        # bifurcation() checks that wear_dynamics is given for "wear_cycles".
        return cast("Callable[[float], ReducerDynamics]", wear_dyn)(float(value))
    return dyn


def bifurcation(parameter: str = "omega_m", values: npt.ArrayLike | None = None, dyn: ReducerDynamics | None = None,
                op: OperatingPoint | None = None, settings: IntegrationSettings | None = None,
                continuation: str | None = None, scheduler: str | Client | None = None,
                progress: Callable[[int, int], object] | None = None,
                wear_dynamics: Callable[[float], ReducerDynamics] | None = None) -> Bifurcation:
    """Poincare samples over a grid of one parameter (see module docstring).

    parameter: one of PARAMETERS; values: the grid; op: the operating point for the
    parameters not swept; continuation: None, "up", "down" or "both"; scheduler: Dask
    scheduler address or Client (non-continued omega_m/backlash/torque sweeps only);
    progress: a callable(done, total) or None; wear_dynamics: callable(cycles) ->
    ReducerDynamics, required for "wear_cycles" (e.g. built with
    :func:`sim_core.dynamics.coupling.dynamics_at_wear`).  Divergent points are NaN.
    """
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter = {parameter!r} is invalid: allowed {PARAMETERS}")
    if continuation not in (None, "up", "down", "both"):
        raise ValueError(f"continuation = {continuation!r} is invalid: allowed None, 'up', 'down', 'both'")
    if parameter == "wear_cycles" and wear_dynamics is None:
        raise ValueError("wear_dynamics is required for parameter = 'wear_cycles'")
    dyn = dyn or ReducerDynamics()
    op = op or OperatingPoint()
    st = settings or IntegrationSettings()
    vals = np.sort(np.atleast_1d(np.asarray(values, dtype=float)))
    if vals.size == 0:
        raise ValueError("values is empty: allowed at least one parameter value")

    def lane_kwargs(v: float | np.ndarray) -> dict[str, Any]:
        kw: dict[str, Any] = {"omega_m": op.omega_m, "motor_torque_nm": op.motor_torque_nm,
                              "wheel_torque_nm": op.wheel_torque_nm}
        if parameter == "omega_m":
            kw["omega_m"] = v
        elif parameter == "backlash":
            kw["backlash_sun"] = kw["backlash_ring"] = v
        elif parameter == "motor_torque_nm":
            kw["motor_torque_nm"] = v
        return kw

    vectorisable = parameter in ("omega_m", "backlash", "motor_torque_nm")
    if continuation is None and vectorisable:

        kw = lane_kwargs(vals)
        om = kw.pop("omega_m")
        r = distributed_sweep(dyn, om, st, scheduler=scheduler, on_divergence="nan", **kw)
        if progress:
            progress(vals.size, vals.size)
        return Bifurcation(parameter, vals, r.poincare, r.status, np.array([None] * vals.size, dtype=object))

    if continuation is None:
        orders = [("none", vals)]
    elif continuation == "both":
        orders = [("up", vals), ("down", vals[::-1])]
    else:
        orders = [(continuation, vals if continuation == "up" else vals[::-1])]
    total = sum(o[1].size for o in orders)
    rows, stat, vv, dirs = [], [], [], []
    done = 0
    for direction, seq in orders:
        y0 = None
        for v in seq:
            d = _configure(dyn, parameter, v, wear_dynamics)
            kw = lane_kwargs(v)
            om = kw.pop("omega_m")
            r = sweep(d, om, st, y0=y0 if continuation else None, on_divergence="nan", **kw)
            rows.append(r.poincare[0])
            stat.append(int(r.status[0]))
            vv.append(v)
            dirs.append(None if direction == "none" else direction)
            # Continue from the end state unless the lane diverged (then restart from equilibrium).
            y0 = r.final_state[:, 0].copy() if r.status[0] == 0 else None
            done += 1
            if progress:
                progress(done, total)
    return Bifurcation(parameter, np.array(vv), np.array(rows), np.array(stat), np.array(dirs, dtype=object))
