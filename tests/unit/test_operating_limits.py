"""What an operating-point sample may say (issue #24 item 2): sim_core.vehicle.operating_limits.

The top speed is the root of the road-load balance (L1); every sample of every shipped
vehicle on every shipped cycle passes the vehicle's own limits without any widening (the
largest share of any bound is 0.52, so the 5 % margin is not what lets them through); each
bound rejects what breaks it, naming it; the forged samples of the issue are rejected.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.validate import ParameterError
from sim_core.vehicle.operating_limits import OperatingLimits, top_speed_m_s


def test_top_speed_is_where_power_meets_the_road_load():
    P, m, cda, crr, rho = 92e3, 1600.0, 0.33 * 2.51, 0.009, 1.2
    v = top_speed_m_s(P, m, cda, crr, rho)
    load = (0.5 * rho * cda * v * v + m * 9.80665 * crr) * v
    assert load == pytest.approx(P, rel=1e-12)
    # no rolling resistance: the cube root of 2 P / (rho C_d A), in closed form
    assert top_speed_m_s(P, m, cda, 0.0, rho) == pytest.approx((2 * P / (rho * cda)) ** (1 / 3), rel=1e-12)
    with pytest.raises(ParameterError, match="top_speed_m_s inputs"):
        top_speed_m_s(-1.0, m, cda, crr)


@pytest.fixture(scope="module")
def traces():
    pytest.importorskip("fastsim")
    from sim_core.vehicle.drive_cycle import VEHICLE_ALIASES, DriveCycleSpec, run_drive_cycle

    return {(v, c): run_drive_cycle(DriveCycleSpec(vehicle=v, cycle=c)) for v in VEHICLE_ALIASES for c in ("udds", "hwfet")}


def test_every_shipped_trace_keeps_its_vehicles_limits_unwidened(traces):
    for (v, c), tr in traces.items():
        lim = tr.operating_limits(lookahead_max_s=10.0, margin=0.0)
        assert 150 / 3.6 < tr.top_speed_m_s < 320 / 3.6, (v, tr.top_speed_m_s)  # a car's, from FASTSim's chassis
        t, w, q = tr.time_s, tr.motor_speed_rad_s, tr.motor_torque_nm
        for k in range(len(t)):
            why = lim.check(t[k], w[k], q[k], t[k] - 5.0, (t[k - 1], w[k - 1]) if k else None)
            assert why == "", (v, c, k, why)
        share = max(w.max() / lim.motor_speed_max_rad_s, np.abs(q).max() / lim.motor_torque_max_nm,
                    np.abs(q * w).max() / lim.power_max_w,
                    np.max(np.abs(np.diff(w) / np.diff(t))) / lim.motor_accel_max_rad_s2)
        assert share < 0.6, (v, c, share)


def test_each_bound_names_what_it_rejects(traces):
    lim = traces[("zoe", "udds")].operating_limits(lookahead_max_s=10.0)
    assert lim.check(1.0, 2 * lim.motor_speed_max_rad_s, 0.0, 1.0).startswith("motor speed")
    assert lim.check(1.0, -1.0, 0.0, 1.0).startswith("motor speed -1")
    assert lim.check(1.0, 10.0, 2 * lim.motor_torque_max_nm, 1.0).startswith("motor torque")
    w = 0.9 * lim.motor_speed_max_rad_s
    assert lim.check(1.0, w, 0.9 * lim.motor_torque_max_nm, 1.0).startswith("power")
    assert "ahead of the simulation" in lim.check(1e6, 10.0, 0.0, 1.0)
    assert "acceleration" in lim.check(1.001, 160.0, 50.0, 1.0, previous=(1.0, 97.2))  # the forgery
    assert lim.check(30.0, 1e9, 0.0, 30.0) != ""
    assert lim.check(1.0, math.nan, 0.0, 1.0) == "not finite"
    assert OperatingLimits().check(1e9, 1e9, 1e9, 0.0) == ""  # no bounds: anything finite
    with pytest.raises(ParameterError, match="motor_speed_max_rad_s"):
        OperatingLimits(motor_speed_max_rad_s=0.0)
    with pytest.raises(ParameterError, match="margin"):
        OperatingLimits(margin=2.0)
