"""The live verdict's windows at a reference operating point, streamed as sim_node streams
them (Stepper.advance_periods, a sample every 11th RK4 step: ~18 per period, incommensurate
with the period like the twin's 25 kHz) and judged as the analysis node judges them
(window_verdict, then VerdictFilter's hysteresis).  Shared by tests/unit/test_live_verdict.py
bench/chaotic_window_spread.py and bench/calibrate_mle.py, which must cut the same windows."""

from __future__ import annotations

import math

import numpy as np
from operating_points import dynamics_of

from sim_core.analysis.live import window_verdict
from sim_core.analysis.verdict import VerdictFilter
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint
from sim_core.dynamics.stepper import Stepper

WINDOW_PERIODS = 500
WINDOWS = 20
DECIMATION = 11


def coords(s):
    """The Poincare coordinates of planet 0 (the node's order) of StateSamples."""
    return np.c_[s.sun_planet_m[:, 0], s.sun_planet_m_s[:, 0], s.planet_ring_m[:, 0], s.planet_ring_m_s[:, 0],
                 s.shaft_rad, s.shaft_rad_s]


def start_state(point, seed):
    """The static equilibrium, every coordinate moved by a relative 1e-9 (seed 0: unmoved):
    after the transient, trajectories as unrelated as two machines' in chaos."""
    return start_state_of(dynamics_of(point), point["omega_m"], seed)


def start_state_of(dyn, omega_m, seed):
    """:func:`start_state` of any ReducerDynamics at ``omega_m``."""
    y = static_equilibrium(dyn, OperatingPoint(omega_m))
    return y * (1.0 + 1e-9 * np.random.default_rng(seed).standard_normal(y.shape)) if seed else y


def live_windows(point, windows=WINDOWS, transient=None, settings=None, y0=None):
    """[(WindowVerdict, published (motion, period))] of ``windows`` windows after the
    transient (default max(1000, twice the point's))."""
    return stream_windows(dynamics_of(point), point["omega_m"], windows,
                          transient if transient is not None else max(1000, 2 * point["transient_periods"]),
                          settings, y0)


def stream_windows(dyn, omega_m, windows, transient, settings=None, y0=None):
    """:func:`live_windows` of any ReducerDynamics at ``omega_m``, after ``transient`` periods
    (also bench/calibrate_mle.py's windows)."""
    st = Stepper(dyn, OperatingPoint(omega_m), IntegrationSettings(), y0=y0)
    T = 2 * math.pi / st.scales.mesh_frequency_rad_s(omega_m)
    st.advance_periods(transient, DECIMATION)
    f = VerdictFilter(2)
    out = []
    for _ in range(windows):
        c = st.advance_periods(WINDOW_PERIODS, DECIMATION)
        s = c.samples
        r = window_verdict(s.t_s, s.sun_planet_m[:, 0], T, coords(c.poincare), c.poincare.t_s,
                           0.5 * np.ptp(coords(s), axis=0), settings=settings, dxdt=s.sun_planet_m_s[:, 0])
        out.append((r, f.update(r.verdict)))
    return out
