"""A batch of operating points in parallel: :func:`sweep` and its :class:`SweepResult`.

The symmetric model's batched path: Omega_m, torques and backlashes per lane, the other
parameters shared, every lane from phase 0; the lanes run in blocks of
:data:`sim_core.dynamics.kernels.BLOCK` (numba prange over blocks, structure-of-arrays state,
branch-free dead zone) in :func:`sim_core.dynamics.kernels.sym_sweep_kernel`, which records the
Poincare samples.  A batched kernel is a capability of the symmetric model alone; a
model that gains one would offer it beside its scalar ``run`` (sim_core.dynamics.models.base).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.divergence import DivergenceError, divergence_params
from sim_core.dynamics.kernels import sym_sweep_kernel
from sim_core.dynamics.models import SYMMETRIC
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.models.symmetric import symmetric_parameters
from sim_core.dynamics.params import Backlash, IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.scaling import N_PARAMS, PARAM_INDEX, motor_torque_bar, scales, wheel_torque_bar
from sim_core.validate import ParameterError

__all__ = ["SweepResult", "sweep"]

_OMEGA_M, _T_M, _T_W, _B_SP, _B_RP = (PARAM_INDEX[n] for n in ("omega_m", "T_m", "T_w", "b_sp", "b_rp"))


@dataclass
class SweepResult:
    """Output of :func:`sweep`: poincare (B, record_periods, 8) dimensionless
    states at the start of each recorded period; status (B,) 0 ok, else
    1 + the period at which the lane diverged (its samples are then NaN);
    grid: the per-lane parameter arrays; final_state (8, B)."""

    poincare: np.ndarray
    status: np.ndarray
    grid: dict
    final_state: np.ndarray


def sweep(dyn: ReducerDynamics | None = None, omega_m: npt.ArrayLike | None = None,
          settings: IntegrationSettings | None = None, *,
          motor_torque_nm: npt.ArrayLike | None = None, wheel_torque_nm: npt.ArrayLike | None = None,
          backlash_sun: npt.ArrayLike | None = None, backlash_ring: npt.ArrayLike | None = None,
          y0: npt.ArrayLike | None = None, on_divergence: str = "raise") -> SweepResult:
    """Symmetric-model trajectories over a grid, in parallel (numba prange).

    omega_m, the torques [N m] and the backlashes (dimensionless) are
    broadcast to a common 1-D grid; the other parameters come from `dyn`.
    Every lane starts at phase 0 from y0 (default: its static equilibrium).
    on_divergence: 'raise' (DivergenceError naming the first divergent
    lane's parameters) or 'nan' (its Poincare samples become NaN).
    """
    dyn = dyn or ReducerDynamics()
    st = settings or IntegrationSettings()
    if on_divergence not in ("raise", "nan"):
        raise ParameterError("on_divergence", on_divergence, "'raise' or 'nan'")
    op0 = OperatingPoint()
    arrs = np.broadcast_arrays(
        np.atleast_1d(np.asarray(op0.omega_m if omega_m is None else omega_m, dtype=float)),
        np.atleast_1d(np.asarray(op0.motor_torque_nm if motor_torque_nm is None else motor_torque_nm, dtype=float)),
        np.atleast_1d(np.asarray(op0.wheel_torque_nm if wheel_torque_nm is None else wheel_torque_nm, dtype=float)),
        np.atleast_1d(np.asarray(dyn.backlash.sun_planet if backlash_sun is None else backlash_sun, dtype=float)),
        np.atleast_1d(np.asarray(dyn.backlash.planet_ring if backlash_ring is None else backlash_ring, dtype=float)),
    )
    om, tm, tw, bs, br = (a.ravel().copy() for a in arrs)
    B = om.size

    m = SYMMETRIC.state_size(dyn)
    P = np.empty((N_PARAMS, B))
    Y = np.empty((m, B))
    base = symmetric_parameters(dyn, op0)
    s = scales(dyn)
    # The static equilibrium does not depend on Omega_m (zero velocities, no
    # transmission error: Omega_m enters the RHS only as Omega_m^2 * 0), so it is
    # solved once per distinct (torques, backlash) and shared, bit for bit.
    equilibria = {}
    for b in range(B):  # validates every lane's values through the dataclasses
        op = OperatingPoint(om[b], tm[b], tw[b])
        Backlash(bs[b], br[b])
        P[:, b] = base
        P[_OMEGA_M, b] = op.omega_m
        P[_T_M, b] = motor_torque_bar(op.motor_torque_nm, s)
        P[_T_W, b] = wheel_torque_bar(op.wheel_torque_nm, s)
        P[_B_SP, b], P[_B_RP, b] = bs[b], br[b]
        if y0 is None:
            key = (tm[b], tw[b], bs[b], br[b])
            if key not in equilibria:
                equilibria[key] = static_equilibrium(replace(dyn, backlash=Backlash(bs[b], br[b])), op, SYMMETRIC)
            Y[:, b] = equilibria[key]
        else:
            Y[:, b] = np.asarray(y0, dtype=float)
    n = st.steps_per_period
    tab = SYMMETRIC.tables(dyn, n)
    out = np.empty((B, st.record_periods, m))
    status = np.zeros(B, dtype=np.int64)
    sym_sweep_kernel(Y, P, tab, n, st.transient_periods, st.record_periods, st.divergence_bound, out, status)
    bad = np.nonzero(status)[0]
    grid = {"omega_m": om, "motor_torque_nm": tm, "wheel_torque_nm": tw, "backlash_sun": bs, "backlash_ring": br}
    if bad.size:
        if on_divergence == "raise":
            b = int(bad[0])
            d = replace(dyn, backlash=Backlash(bs[b], br[b]))
            prm = {**divergence_params(d, OperatingPoint(om[b], tm[b], tw[b]), n), "divergent_lanes": int(bad.size)}
            raise DivergenceError(f"sweep lane {b} diverged in excitation period {int(status[b]) - 1}", prm)
        out[bad] = np.nan
    return SweepResult(out, status, grid, Y)
