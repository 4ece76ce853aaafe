"""analysis_node on a changing operating point (issue #14 item 5): sim_node follows a schedule
(cruise, accelerate, cruise) and the analysis node, with ``operating_point_input``, publishes
the windows of the acceleration as ``operating-point-changing`` (class unknown, the change in
the reason, no estimate) and classifies the cruises.  The answer for each window is computed
here independently, on the schedule sampled densely over the window's span."""

from __future__ import annotations

import math

import numpy as np
from sim_node_helpers import InProcessRos, until

SCHEDULE_T = (0.0, 0.5, 0.9, 1.4)  # s
SCHEDULE_OM = (0.25, 0.25, 0.30, 0.30)  # Omega_m: cruise, accelerate (about 3 % per 100-period window), cruise
SCHEDULE_TQ = (200.0, 200.0, 200.0, 200.0)  # N m


def test_windows_of_a_changing_operating_point_are_not_classified(ros_domain):
    import rclpy

    from sim_core.analysis.steady import CHANGING
    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.dynamics.scaling import scales
    from sim_core.dynamics.schedule import OperatingSchedule
    from wear_reducer.analysis_node import AnalysisNode
    from wear_reducer.messages.convert import operating_point_to_msg
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer.sim_node import SimNode
    from wear_reducer_interfaces.msg import LyapunovEstimate, OperatingPoint

    w_per_om = scales(ReducerDynamics()).sun_speed_rad_s(1.0)
    w = tuple(om * w_per_om for om in SCHEDULE_OM)
    r = InProcessRos()
    try:
        feeder = r.add(rclpy.create_node("feeder", context=r.ctx))
        pub = feeder.create_publisher(OperatingPoint, "/reducer/operating_point", qos_profile("latched", 1000))
        for i, t in enumerate(SCHEDULE_T):
            pub.publish(operating_point_to_msg(t, w[i], SCHEDULE_TQ[i], last=i == len(SCHEDULE_T) - 1))
        got: list = []
        feeder.create_subscription(LyapunovEstimate, "/reducer/lyapunov", got.append, qos_profile("reliable", 100))
        an = r.add(AnalysisNode({"window_periods": 100, "estimate_every_periods": 100, "operating_point_input": True,
                                 "units": "1/T_ex"}, context=r.ctx))
        sim = r.add(SimNode({"operating_point_input": True, "omega_m": 0.25, "publish_rate_hz": 20000.0,
                             "chunk_periods": 40, "te_amplitude": 0.0}, context=r.ctx))
        until(lambda: sim.finished.is_set() or sim.error, 120, "sim_node to follow the schedule to its end")
        assert sim.error is None, sim.error
        n_windows = int(sim.stepper.periods_total) // 100
        until(lambda: len(got) >= n_windows, 60, f"{n_windows} estimates")
        hist = list(an.history)
    finally:
        r.close()
    sch = OperatingSchedule(SCHEDULE_T, w, SCHEDULE_TQ)
    assert an.windows_skipped_gap == 0
    changing = steady = 0
    for m, h in zip(got, hist):
        t_end = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
        assert math.isclose(t_end, h["time"], abs_tol=1e-9)
        span = np.linspace(t_end - m.window_duration, t_end, 2001)
        sp = sch.motor_speed(span)
        expect_changing = (sp.max() - sp.min()) / sp.mean() > 0.01
        assert (m.verdict == CHANGING) == expect_changing, (t_end, m.verdict, m.reason)
        if expect_changing:
            changing += 1
            assert m.motion_class == m.window_motion_class == LyapunovEstimate.MOTION_UNKNOWN
            assert math.isnan(m.value) and "changing (speed)" in m.reason and m.window_samples == 0
            assert math.isclose(h["operating"].speed_change, (sp.max() - sp.min()) / sp.mean(), rel_tol=1e-3)
        else:
            steady += 1
            # classified: an exponent, or none for a settled periodic window (the reason says which)
            assert (math.isfinite(m.value) or "periodic" in m.reason) and m.window_samples > 0 and m.poincare_points > 0
            assert "operating point steady" in m.reason
    # the acceleration's windows (0.5 to 0.9 s, about 0.06 s each) are changing, the cruises' steady
    assert changing >= 4 and steady >= 10, (changing, steady)
    inside = [m for m in got if 0.56 < m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec - m.window_duration
              and m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec < 0.9]
    assert inside and all(m.verdict == CHANGING for m in inside)
