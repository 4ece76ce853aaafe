"""Helpers of the node tests (importable from tests/ros, which conftest puts on the path)."""

import math


def rate_for(omega_m: float, samples_per_period: int) -> float:
    """publish_rate_hz giving exactly samples_per_period samples per excitation period at omega_m."""
    from sim_core.dynamics_params import ReducerDynamics
    from sim_core.scaling import scales

    return scales(ReducerDynamics()).mesh_frequency_rad_s(omega_m) / (2 * math.pi) * samples_per_period
