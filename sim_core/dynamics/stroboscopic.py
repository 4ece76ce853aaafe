"""The stroboscopic (Poincare) map of the symmetric model and its monodromy matrix.

P advances the model by one excitation period T_ex = 2 pi / Omega_m from phase 0;
:class:`StroboscopicMap` gives P^m with the exact derivative of the RK4 map over those
periods (sim_core.dynamics.kernels.sym_monodromy, through the model's tangent map) and the
stroboscopic samples of a trajectory (the model's run kernel).  The analyses built on
it (periodic orbits and Floquet multipliers, sim_core.analysis.floquet; the Benettin
exponent, sim_core.analysis.tangent) import it from there.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.divergence import DivergenceError
from sim_core.dynamics.models import SYMMETRIC, ReducerModel
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics

__all__ = ["StroboscopicMap"]


class StroboscopicMap:
    """P^m and its monodromy matrix for one configuration and operating point.

    The symmetric model (the one with a tangent map); ``p`` and ``tab`` are its
    parameter vector and excitation table."""

    model: ReducerModel = SYMMETRIC

    def __init__(self, dyn: ReducerDynamics | None = None, op: OperatingPoint | None = None,
                 settings: IntegrationSettings | None = None):
        self.dyn = dyn or ReducerDynamics()
        self.op = op or OperatingPoint()
        self.settings = settings or IntegrationSettings()
        self.n = self.settings.steps_per_period
        (self.p,) = self.model.parameters(self.dyn, self.op)
        self.tab = self.model.tables(self.dyn, self.n)

    @property
    def period(self) -> float:
        """T_ex in dimensionless time."""
        return 2.0 * math.pi / self.op.omega_m

    def __call__(self, y: npt.ArrayLike, periods: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """(P^periods(y), monodromy matrix of the RK4 map over those periods)."""
        return self.model.monodromy(np.asarray(y, dtype=float), self.tab, (self.p,), self.n, int(periods))

    def orbit(self, y: npt.ArrayLike, periods: int) -> np.ndarray:
        """Stroboscopic samples y, P(y), ..., P^periods(y), shape (periods + 1, 8)
        (plain RK4 steps, no tangent; NaN rows after a divergence)."""
        out = np.full((periods + 1, self.model.state_size(self.dyn)), np.nan)
        out[0] = y
        yy = np.array(y, dtype=float)
        status, _, _ = self.model.run(yy, self.tab, (self.p,), self.n, 0, periods * self.n, self.n,
                                      self.settings.divergence_bound, out[1:])
        if status:
            raise DivergenceError(f"stroboscopic map diverged at Omega_m = {self.op.omega_m}",
                                  {"omega_m": self.op.omega_m})
        return out
