"""Helpers of the node tests (importable from tests/ros, which conftest puts on the path)."""

import math
import time


def rate_for(omega_m: float, samples_per_period: int) -> float:
    """publish_rate_hz giving exactly samples_per_period samples per excitation period at omega_m."""
    from sim_core.dynamics_params import ReducerDynamics
    from sim_core.scaling import scales

    return scales(ReducerDynamics()).mesh_frequency_rad_s(omega_m) / (2 * math.pi) * samples_per_period


def until(pred, timeout, what, poll=0.02):
    """pred()'s first true value, polled every ``poll`` s; fails after ``timeout`` s naming ``what``
    (a deadline only to fail instead of hang: no test waits on wall-clock timing for its verdict)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = pred()
        if v:
            return v
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")
