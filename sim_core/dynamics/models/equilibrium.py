"""Static equilibrium of a reducer model: Newton on the model's own right-hand side.

The model (sim_core.dynamics.models) supplies the start, the residual and its Jacobian
(:meth:`~sim_core.dynamics.models.base.ReducerModel.equilibrium_problem`: mean stiffness, no
transmission error); the Newton iteration on the accelerations against the
displacements (zero velocities) is the same for every model.
"""

from __future__ import annotations

import numpy as np

from sim_core.dynamics.models.base import ReducerModel, resolve_model
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics

__all__ = ["static_equilibrium"]


def static_equilibrium(dyn: ReducerDynamics | None = None, op: OperatingPoint | None = None,
                       model: str | ReducerModel = "symmetric") -> np.ndarray:
    """State with zero velocities where the model's accelerations vanish under
    the mean stiffness and no transmission error (Newton on the RHS)."""
    mdl = resolve_model(model)
    dyn = dyn or ReducerDynamics()
    op = op or OperatingPoint()
    closed = mdl.static_state(dyn, op)
    if closed is not None:
        return closed
    prob = mdl.equilibrium_problem(dyn, op)
    y, F, jac = prob.y, prob.rhs, prob.jacobian
    m = y.shape[0]
    pos = np.arange(0, m, 2)
    for _ in range(50):
        r = F(y)[pos + 1]
        A = jac(y)[np.ix_(pos + 1, pos)]
        dx = np.linalg.lstsq(A, -r, rcond=None)[0]
        y[pos] += dx
        if np.max(np.abs(dx)) < 1e-13 * (1.0 + np.max(np.abs(y))):
            break
    return y
