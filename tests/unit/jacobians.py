"""Central-difference Jacobians of the models' right-hand sides (step 1e-6 in every state
coordinate), the reference the analytic sim_core.dynamics.equations Jacobians are tested against."""

from __future__ import annotations

import numpy as np

from sim_core.dynamics.equations import gen_rhs, sym_rhs

STEP = 1e-6


def central(f, y: np.ndarray) -> np.ndarray:
    """d f / d y by central differences; f(y) returns an array of len(y)."""
    J = np.empty((y.size, y.size))
    for c in range(y.size):
        dp = y.copy()
        dp[c] += STEP
        dm = y.copy()
        dm[c] -= STEP
        J[:, c] = (f(dp) - f(dm)) / (2 * STEP)
    return J


def sym_fd(y: np.ndarray, row, p: np.ndarray) -> np.ndarray:
    """Of :func:`sim_core.dynamics.equations.sym_rhs` at (y, row, p)."""
    return central(lambda x: np.array(sym_rhs(x, row, p)), y)


def gen_fd(y: np.ndarray, ex: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Of :func:`sim_core.dynamics.equations.gen_rhs` at (y, ex, p, q)."""
    def f(x):
        out = np.empty(x.size)
        gen_rhs(x, ex, p, q, out)
        return out

    return central(f, y)
