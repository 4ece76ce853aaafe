"""The general model follows a schedule and stands still (GeneralModel.run_schedule /
run_standstill over sim_core.dynamics.kernels_general.gen_run_periods): on identical in-phase planets
it is the symmetric model to rounding, at a slow torque ramp with unequal clearances its
wind-up is the static load sharing of planets in parallel, and the reversal test and the
wear observer read the same clearance as on the symmetric model (issue #15)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sim_core.dynamics.models import GENERAL, SYMMETRIC, GeneralModel, ReducerModel
from sim_core.dynamics.params import (
    OperatingPoint,
    PlanetMesh,
    ReducerDynamics,
    StiffnessSeries,
    TransmissionError,
)
from sim_core.dynamics.scaling import common_parameters, scales
from sim_core.dynamics.schedule import OperatingSchedule
from sim_core.dynamics.stepper import Stepper
from sim_core.monitoring.active_reversal import ReversalTest, run_reversal_test
from sim_core.monitoring.observer import ObserverSettings, estimate_wear
from sim_core.monitoring.sensors import SensorSpec
from sim_core.validate import ParameterError

DYN0 = replace(ReducerDynamics(), transmission_error=TransmissionError(0.0))  # e'' is integrated only by one
S = scales(DYN0)
N = DYN0.pset.n_planets


def _schedule(t, omega_m, torque):
    w = np.asarray(omega_m, dtype=float) * S.sun_speed_rad_s(1.0)
    return OperatingSchedule(tuple(np.asarray(t, float)), tuple(w), tuple(np.asarray(torque, float)))


def _compare(a, b):
    """Chunks a (symmetric) and b (general) alike to rounding: mesh and shaft samples, forces,
    the sensors' signals."""
    bd = S.b_d
    for f in ("sun_planet_m", "planet_ring_m"):
        x, y = getattr(a.samples, f), getattr(b.samples, f)
        assert x.shape == y.shape and np.max(np.abs(x - y)) / bd < 1e-10, f
    assert np.max(np.abs(a.samples.shaft_rad - b.samples.shaft_rad)) < 1e-10 * bd / S.R_c
    assert np.max(np.abs(a.sun_planet_force_n - b.sun_planet_force_n)) < 1e-6  # N, forces ~1e2-1e3
    assert np.max(np.abs(a.signals.motor_angle_rad - b.signals.motor_angle_rad)) < 1e-10 * bd / S.R_s
    assert np.array_equal(a.signals.wheel_angle_rad, b.signals.wheel_angle_rad)


def test_general_follows_a_schedule_like_the_symmetric_model():
    sch = _schedule([0.0, 0.05], [0.2, 0.3], [100.0, 250.0])
    st = [Stepper(DYN0, OperatingPoint(0.2, 100.0, 300.0), model=m) for m in ("symmetric", "general")]
    c = [s.follow(sch, 12, 4) for s in st]
    assert c[0] is not None and c[1] is not None
    _compare(c[0], c[1])
    assert st[0].steps_total == st[1].steps_total and st[0].time_s == st[1].time_s
    assert st[1].op == st[0].op  # the last period's operating point


def test_general_standstill_is_the_symmetric_one():
    # the paper's transmission error: at rest it is frozen out of both models alike
    d = ReducerDynamics()
    st = [Stepper(d, OperatingPoint(0.01, 5.0, 15.0), model=m) for m in ("symmetric", "general")]
    assert st[1]._highest_frequency() == pytest.approx(st[0]._highest_frequency(), rel=1e-12)  # same steps

    def tq(t):
        return 5.0 + 15.0 * np.sin(2 * np.pi * 4.0 * t)

    c = [s.advance_standstill(0.3, tq, decimation=3) for s in st]
    _compare(c[0], c[1])
    assert c[1].periods == 0 and st[1].k == 0 and st[1].time_s == pytest.approx(0.3, rel=1e-12)
    assert c[1].signals.motor_torque_nm == pytest.approx(c[0].signals.motor_torque_nm, rel=1e-15)


def _load_sharing_windup(dyn, t_nm):
    """Static wind-up D / b_d at motor torque t_nm (wheel held at i T_m): shafts plus S of planets
    in parallel, planet j carrying (S - B_j)+ / c_j (B_j its b_sp + b_rp, c_j its mesh
    compliance), the forces summing to the sun's."""
    from scipy.optimize import brentq

    p = common_parameters(dyn, OperatingPoint(0.01), S)
    pm = dyn.planet_meshes()
    B = np.array([m["backlash_sun"] + m["backlash_ring"] for m in pm])
    c = np.array([S.k_ref / m["sun_planet"].mean_n_per_m + S.k_ref / m["planet_ring"].mean_n_per_m for m in pm])
    F = t_nm / (S.R_s * S.k_ref * S.b_d)
    s = brentq(lambda x: np.sum(np.clip(x - B, 0, None) / c) - F, B.min(), B.max() + c.max() * F + 1.0, xtol=1e-14)
    return F / p[5] + s + 2.0 * (2.0 * F) / p[7], np.clip(s - B, 0, None) / c


def test_slow_ramp_at_standstill_is_the_static_load_sharing():
    """Unequal clearances (0, +0.3 b_d, +1 b_d over planet 0's): a 0.5 s ramp to 20 N m from
    rest. Planet 0 takes the load first; D(T) is the static compliance of the planets in
    parallel (1e-5 b_d, 5e-5 relative, beyond 5 N m), the widest-clearance planet carries
    nothing."""
    d = replace(DYN0, sun_planet=StiffnessSeries.constant(DYN0.sun_planet.mean_n_per_m),
                planet_ring=StiffnessSeries.constant(DYN0.planet_ring.mean_n_per_m),
                planets=(PlanetMesh(), PlanetMesh(backlash_sun=1.2, backlash_ring=1.1),
                         PlanetMesh(backlash_sun=1.5, backlash_ring=1.5)))
    st = Stepper(d, OperatingPoint(0.01, 0.0, 0.0), model="general", y0=np.zeros(GENERAL.state_size(d)))
    st.advance_standstill(0.05, 0.0)
    t0, ramp = st.time_s, 0.5
    c = st.advance_standstill(ramp, lambda t: 20.0 * np.clip((t - t0) / ramp, 0.0, 1.0))
    sg = c.signals
    D = (sg.motor_angle_rad - S.ratio * sg.wheel_angle_rad) * S.R_s / S.b_d
    for tq in (5.0, 10.0, 15.0, 19.9):
        i = int(np.argmin(np.abs(sg.motor_torque_nm - tq)))
        want, f = _load_sharing_windup(d, sg.motor_torque_nm[i])
        assert D[i] == pytest.approx(want, rel=5e-5, abs=1e-5), tq
        assert f[2] == 0.0
        fs = c.sun_planet_force_n[i] / S.force_n(1.0)
        assert fs[0] == pytest.approx(f[0], rel=1e-3)
        assert abs(fs[2]) < 1e-4 * fs[0]


def test_reversal_test_on_the_general_model_reads_the_symmetric_estimate():
    test = ReversalTest(cycles=3)
    obs = ObserverSettings(healthy_backlash_sum_m=2 * S.b_d)
    e = [estimate_wear(run_reversal_test(ReducerDynamics(), m, test, SensorSpec(seed=3)), obs)
         for m in ("symmetric", "general")]
    assert e[0].observable and e[1].observable
    lo, hi = e[0].interval_m
    assert lo <= e[1].backlash_sum_m <= hi
    assert e[1].backlash_sum_m == pytest.approx(e[0].backlash_sum_m, rel=1e-6)  # the same sensors' noise


def test_a_model_without_a_schedule_refuses():
    class NoSchedule(GeneralModel):  # the base class's refusal
        run_schedule = ReducerModel.run_schedule
        run_standstill = ReducerModel.run_standstill

    st = Stepper(DYN0, OperatingPoint(0.2), model=NoSchedule())
    with pytest.raises(ParameterError, match="model"):
        st.follow(_schedule([0.0, 1.0], [0.2, 0.2], [1.0, 1.0]), 2)
    with pytest.raises(ParameterError, match="standstill"):
        st.advance_standstill(0.01, 1.0)
    assert SYMMETRIC.natural_frequencies(DYN0).max() == pytest.approx(GENERAL.natural_frequencies(DYN0).max())
