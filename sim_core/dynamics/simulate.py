"""One operating point, integrated in one go: :func:`simulate` and its :class:`SimulationResult`.

Starts at phase 0 (default: from the static equilibrium), drops the transient periods,
records every ``decimation``-th state of the recorded periods with the Poincare samples
and the forces in N.  The model (a name or a sim_core.dynamics.models object) supplies the
parameters, the table, the run kernel and the columns of the result.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.divergence import DivergenceError, divergence_params
from sim_core.dynamics.models import ReducerModel, resolve_model
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.scaling import Scales, scales
from sim_core.validate import ParameterError

__all__ = ["SimulationResult", "simulate", "widen"]


def widen(a: np.ndarray, n: int) -> np.ndarray:
    """Mesh columns (n_samples, P) as (n_samples, n): the symmetric model's one column
    (all planets alike) repeated n times; a model's N columns as they are."""
    return np.repeat(a, n, axis=1) if a.shape[1] == 1 else a


@dataclass
class SimulationResult:
    """Output of :func:`simulate` (recorded part only).

    tau: dimensionless times; t_s: seconds.  state: (n, m) dimensionless
    states (names in ``state_names``).  X, V: dicts of dimensionless relative
    displacements/velocities 'ms', 'sp', 'rp', 'cw' ('sp'/'rp' of shape (n, N)).
    forces_n: dict of line-of-action forces [N] 'ms', 'cw' (shafts, torque
    = R F), 'sp', 'rp' (n, N) mesh forces.  poincare: (periods, m) states at
    the start of each recorded period.  scales: the :class:`Scales`.
    """

    model: str
    tau: np.ndarray
    t_s: np.ndarray
    state: np.ndarray
    state_names: tuple
    X: dict
    V: dict
    forces_n: dict
    poincare: np.ndarray
    scales: Scales
    params: dict
    final_state: np.ndarray | None = field(repr=False, default=None)

    def summary(self) -> dict[str, Any]:
        """Mean and amplitude (half peak-to-peak) of every force [N] and
        displacement [-], plus the operating point in SI."""
        out: dict[str, Any] = {"forces_n": {}, "displacements": {}}
        for name, F in self.forces_n.items():
            F2 = F.reshape(F.shape[0], -1)
            for j in range(F2.shape[1]):
                key = name if F2.shape[1] == 1 else f"{name}{j + 1}"
                col = F2[:, j]
                out["forces_n"][key] = {"mean": float(col.mean()), "amplitude": float(0.5 * (col.max() - col.min())),
                                        "min": float(col.min()), "max": float(col.max())}
        for name, X in self.X.items():
            X2 = X.reshape(X.shape[0], -1)
            for j in range(X2.shape[1]):
                key = name if X2.shape[1] == 1 else f"{name}{j + 1}"
                col = X2[:, j]
                out["displacements"][key] = {"mean": float(col.mean()), "amplitude": float(0.5 * (col.max() - col.min()))}
        out["params"] = self.params
        return out


def _settings(settings: IntegrationSettings | None, periods: int | None, transient_periods: int | None,
              steps_per_period: int | None, decimation: int | None) -> IntegrationSettings:
    st = settings or IntegrationSettings()
    kw = {}
    if periods is not None:
        kw["record_periods"] = periods
    if transient_periods is not None:
        kw["transient_periods"] = transient_periods
    if steps_per_period is not None:
        kw["steps_per_period"] = steps_per_period
    if decimation is not None:
        kw["decimation"] = decimation
    return replace(st, **kw) if kw else st


def simulate(dyn: ReducerDynamics | None = None, op: OperatingPoint | None = None,
             settings: IntegrationSettings | None = None, *, model: str | ReducerModel = "symmetric",
             y0: npt.ArrayLike | None = None, periods: int | None = None, transient_periods: int | None = None,
             steps_per_period: int | None = None, decimation: int | None = None) -> SimulationResult:
    """Integrate one operating point with fixed-step RK4 (h = T_ex / steps_per_period).

    Starts at phase 0 from y0 (dimensionless; default the static equilibrium),
    drops `transient_periods`, records `periods` periods every `decimation`
    steps.  ``model``: 'symmetric', 'general' or a sim_core.dynamics.models object.
    Raises DivergenceError when the motion diverges.
    """
    mdl = resolve_model(model)
    name = mdl.name
    dyn = dyn or ReducerDynamics()
    op = op or OperatingPoint()
    st = _settings(settings, periods, transient_periods, steps_per_period, decimation)
    n = st.steps_per_period
    s = scales(dyn)
    N = dyn.pset.n_planets
    prm = mdl.parameters(dyn, op)
    tab = mdl.tables(dyn, n)
    m = mdl.state_size(dyn)
    y = static_equilibrium(dyn, op, mdl) if y0 is None else np.array(y0, dtype=float)
    if y.shape != (m,):
        raise ParameterError("y0", y.shape, f"shape ({m},) for the {name} model")
    n_rec = st.record_periods * n // st.decimation
    out = np.empty((n_rec, m))
    empty = np.empty((0, m))
    divp = divergence_params(dyn, op, n)
    for nsteps, buf, label in ((st.transient_periods * n, empty, "transient"), (st.record_periods * n, out, "record")):
        if nsteps == 0:
            continue
        status, done, k = mdl.run(y, tab, prm, n, 0, nsteps, st.decimation, st.divergence_bound, buf)
        if status:
            off = 0 if label == "transient" else st.transient_periods * n
            raise DivergenceError(f"{name} model diverged after {(off + done) / n:.0f} excitation periods "
                                  f"(|state| beyond {st.divergence_bound:g} or not finite)", divp)
    step_idx = (np.arange(n_rec) + 1) * st.decimation  # steps after the recording start
    kidx = (step_idx % n).astype(np.int64)
    h = mdl.step_size(op, n)
    tau = (st.transient_periods * n + step_idx) * h
    per = n // st.decimation
    poinc = np.vstack([out[per - 1::per]])  # states at the end of each recorded period (= start of the next)
    S = mdl.series(out, kidx, tab, prm)
    X = {"ms": S.x_ms, "sp": widen(S.x_sp, N), "rp": widen(S.x_rp, N), "cw": S.x_cw}
    V = {"ms": S.v_ms, "sp": widen(S.v_sp, N), "rp": widen(S.v_rp, N), "cw": S.v_cw}
    forces = {"ms": s.force_n(S.f_ms), "sp": s.force_n(widen(S.f_sp, N)), "rp": s.force_n(widen(S.f_rp, N)),
              "cw": s.force_n(S.f_cw)}
    names = mdl.state_names(dyn)
    params = dict(divp)
    params.update({"model": name, "omega_d_rad_s": s.omega_d,
                   "mesh_frequency_hz": s.mesh_frequency_rad_s(op.omega_m) / (2 * np.pi),
                   "motor_speed_rpm": s.sun_speed_rad_s(op.omega_m) * 30 / np.pi,
                   "transient_periods": st.transient_periods, "record_periods": st.record_periods})
    return SimulationResult(name, tau, s.time_s(tau), out, names, X, V, forces, poinc, s, params, y.copy())
