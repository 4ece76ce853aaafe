"""The cases' inputs, built on first use through the resolver.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import math
from typing import Any

import numpy as np

from harness.core import A, lazy

# ---------------------------------------------------------------------------------------------
# Inputs (fixtures): built on first use, through the resolver
# ---------------------------------------------------------------------------------------------

P = "sim_core."
OMEGAS = (0.16, 0.3, 0.371, 0.56)  # period-1, period-2, chaotic, quasi-periodic (tests/fixtures/operating_points.json)

pset = lazy(lambda: A(P + "params:PlanetarySet")())
wear_params = lazy(lambda: A(P + "params:WearParams")())
s_healthy = lazy(lambda: A(P + "wear:initial_wear_state")(pset()))
s_mid = lazy(lambda: A(P + "wear:advance_wear")(pset(), s_healthy(), 2e11, wear_params()))
# the twin's own worn state (tests/fixtures/operating_points.json, "worn-archard-*")
s_worn = lazy(lambda: A(P + "wear:advance_wear")(pset(), s_healthy(), 2e12, A(P + "params:WearParams")(n_blocks=1)))
STATES = {"healthy": s_healthy, "2e11": s_mid, "2e12": s_worn}
g_sp = lazy(lambda: A(P + "geometry:mesh_geometry")(pset().sun_planet))
g_rp = lazy(lambda: A(P + "geometry:mesh_geometry")(pset().planet_ring))
GEOMS = {"sun_planet": g_sp, "planet_ring": g_rp}
dyn = lazy(lambda: A(P + "dynamics_params:ReducerDynamics")())
dyn_worn = lazy(lambda: A(P + "coupling:dynamics_at_wear")(dyn(), s_worn()))
dyn_flanks = lazy(lambda: A(P + "coupling:dynamics_at_wear")(dyn(), s_worn(), coupling="flanks"))
DYNS = {"default": dyn, "worn": dyn_worn, "flanks": dyn_flanks}


def op(w: float = 0.251, **kw: Any) -> Any:
    return A(P + "dynamics_params:OperatingPoint")(omega_m=w, **kw)


def settings(transient: int = 40, record: int = 40, steps: int = 200, decimation: int = 1) -> Any:
    return A(P + "dynamics_params:IntegrationSettings")(steps_per_period=steps, transient_periods=transient,
                                                         record_periods=record, decimation=decimation)


def _series(kind: str) -> np.ndarray:
    """Short series for the estimators: Henon (chaotic), a sine with noise (periodic), a torus."""
    if kind == "henon":
        x, y, out = 0.1, 0.1, []
        for _ in range(3000):
            x, y = 1.0 - 1.4 * x * x + y, 0.3 * x
            out.append(x)
        return np.array(out[500:])
    rng = np.random.default_rng(7)
    t = np.arange(2500) * 0.05
    if kind == "sine":
        return np.sin(2 * np.pi * t / 1.3) + 1e-3 * rng.standard_normal(t.size)
    return np.sin(t) + 0.6 * np.sin(math.sqrt(2) * t)


SERIES = {k: lazy(lambda k=k: _series(k)) for k in ("henon", "sine", "torus")}
# a simulated chaotic X_sp at 0.371 (20 samples per period) and its Poincare points
sim_chaos = lazy(lambda: A(P + "simulate:simulate")(dyn(), op(0.371), settings(200, 300, 200, 10)))
sim_p1 = lazy(lambda: A(P + "simulate:simulate")(dyn(), op(0.16), settings(200, 300, 200, 10)))
