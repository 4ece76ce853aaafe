"""The error a trajectory that leaves the sane region raises, and the parameters it names.

Divergence (NaN, Inf or a displacement beyond IntegrationSettings.divergence_bound,
checked by the kernels once per excitation period) raises :class:`DivergenceError`
from :func:`sim_core.dynamics.simulate.simulate`, :class:`sim_core.dynamics.stepper.Stepper`,
:func:`sim_core.dynamics.sweep.sweep` and :class:`sim_core.dynamics.stroboscopic.StroboscopicMap`.
"""

from __future__ import annotations

from typing import Any, Mapping, TypedDict

from sim_core.dynamics.params import OperatingPoint, ReducerDynamics

__all__ = ["DivergenceError", "divergence_params"]


class DivergenceError(ValueError):
    """The trajectory left the sane region; ``params`` names what it ran with."""

    def __init__(self, message: str, params: Mapping[str, Any]) -> None:
        self.params = params
        detail = ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in params.items())
        super().__init__(f"{message}; parameters: {detail}. Omega_m may lie in a parametric "
                         "instability window of the mesh stiffness (docs/model.md, 'Parametric instability'), "
                         "or the step may be too coarse (raise steps_per_period)")


class DivergenceParams(TypedDict):
    """What a DivergenceError names (SI, as the dataclasses hold them)."""

    omega_m: float
    steps_per_period: int
    backlash_sun: float
    backlash_ring: float
    k_sun_planet_mean_n_per_m: float
    k_planet_ring_mean_n_per_m: float
    te_amplitude: float
    damping_ratio: float
    motor_torque_nm: float
    wheel_torque_nm: float


def divergence_params(dyn: ReducerDynamics, op: OperatingPoint, n_per: int) -> DivergenceParams:
    """The parameters a DivergenceError names (SI, as the dataclasses hold them)."""
    return {
        "omega_m": float(op.omega_m),
        "steps_per_period": n_per,
        "backlash_sun": float(dyn.backlash.sun_planet),
        "backlash_ring": float(dyn.backlash.planet_ring),
        "k_sun_planet_mean_n_per_m": float(dyn.sun_planet.mean_n_per_m),
        "k_planet_ring_mean_n_per_m": float(dyn.planet_ring.mean_n_per_m),
        "te_amplitude": float(dyn.transmission_error.amplitude),
        "damping_ratio": float(dyn.damping_ratio),
        "motor_torque_nm": float(op.motor_torque_nm),
        "wheel_torque_nm": float(op.wheel_torque_nm),
    }
