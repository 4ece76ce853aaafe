"""The reducer in the Zoe's drive line on FASTSim's cycles (issue #14 items 3 and 4), without ROS,
followed as sim_node follows them (sim_core.vehicle.schedule_run):

* the default drive line stays bounded through HWFET's fastest stretch (280-450 s: the paper's
  boundaries diverge there, at 92.8 km/h inside the lowest mode's tongue): no mesh deflection
  beyond the clearance plus 20 times the static one (the drive-cycle scenario's
  deflection_limit), where the paper's boundaries exceed it (bench/drive_cycle_bounded.py
  follows both cycles whole);
* regeneration loads the coast flanks: over UDDS's first trip the chunks under a clearly
  negative motor torque load the coast flanks more than the drive flanks (sim_core.mesh.phase_load's
  sums), those under a clearly positive torque the drive flanks.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sim_core.dynamics.divergence import DivergenceError
from sim_core.dynamics.driveline_equations import DriveLine
from sim_core.dynamics.models import DriveLineModel
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics
from sim_core.dynamics.schedule import OperatingSchedule
from sim_core.dynamics.stepper import Stepper
from sim_core.vehicle.schedule_run import run_schedule

pytest.importorskip("fastsim")


def _segment(trace, t0: float, t1: float) -> OperatingSchedule:
    t = np.asarray(trace.time_s)
    k = (t >= t0) & (t <= t1)
    return OperatingSchedule(tuple((t[k] - t0).tolist()), tuple(np.asarray(trace.motor_speed_rad_s)[k].tolist()),
                             tuple(np.asarray(trace.motor_torque_nm)[k].tolist()))


def _limit_m(dyn: ReducerDynamics, multiple: float) -> float:
    y = static_equilibrium(dyn, OperatingPoint(0.25, 1000.0 / 3.0, 1000.0))
    b = dyn.backlash.sun_planet
    return (b + multiple * (y[2] - b)) * dyn.displacement_scale_m


def _start(dyn, sch, model) -> Stepper:
    from sim_core.dynamics.scaling import omega_m_from_motor_speed

    om = max(omega_m_from_motor_speed(dyn, float(sch.motor_speed(0.0))), 0.01)  # (at rest: any start)
    tm = float(sch.motor_torque(0.0))
    return Stepper(dyn, OperatingPoint(om, tm, 3 * tm), model=model)


def test_drive_line_bounded_through_hwfets_top_speed() -> None:
    from sim_core.vehicle.drive_cycle import DriveCycleSpec, run_drive_cycle

    tr = run_drive_cycle(DriveCycleSpec("zoe", "hwfet"))
    dyn = ReducerDynamics()  # the twin's: E = 1.5 b_d
    sch = _segment(tr, 280.0, 450.0)
    limit = _limit_m(dyn, 20.0)
    peaks: list[float] = []
    st = _start(dyn, sch, DriveLineModel(replace(DriveLine(), rolling_radius_m=tr.wheel_radius_m)))
    run_schedule(st, sch, on_chunk=lambda c: peaks.append(c.peak_mesh_deflection_m) and None)
    assert st.time_s == pytest.approx(170.0, abs=0.01)
    assert max(peaks) < limit
    # the paper's boundaries on the same stretch: beyond the limit (or diverged)
    paper: list[float] = []
    st = _start(dyn, sch, "symmetric")
    try:
        run_schedule(st, sch, on_chunk=lambda c: paper.append(c.peak_mesh_deflection_m) or
                     c.peak_mesh_deflection_m > limit)
    except DivergenceError:
        paper.append(np.inf)
    assert max(paper) > limit


def test_regeneration_loads_the_coast_flanks() -> None:
    from sim_core.vehicle.drive_cycle import DriveCycleSpec, run_drive_cycle

    tr = run_drive_cycle(DriveCycleSpec("zoe", "udds"))
    t = np.asarray(tr.time_s)
    stop = float(t[np.nonzero((t > 60) & (np.asarray(tr.motor_speed_rad_s) == 0))[0][0]])
    sch = _segment(tr, 0.0, stop)
    st = _start(ReducerDynamics(), sch, DriveLineModel(replace(DriveLine(), rolling_radius_m=tr.wheel_radius_m)))
    rows = []

    def take(c) -> None:
        if c.periods and c.sun_planet_flank_load_sum_n is not None:
            n = float(c.flank_load_count.sum())
            rows.append((float(sch.motor_torque(0.5 * (c.start_s + c.end_s))),
                         float(c.sun_planet_flank_load_sum_n[1].sum()) / n, float(c.sun_planet_flank_load_sum_n[0].sum()) / n))

    run_schedule(st, sch, on_chunk=take)
    R = np.array(rows)
    regen, drive = R[R[:, 0] < -20.0], R[R[:, 0] > 20.0]
    assert len(regen) > 10 and len(drive) > 10
    # braking: the coast flanks carry more than the drive flanks; driving: the drive flanks (the
    # imposed error's vibration also strikes the back flanks at these light loads: measured 120 N
    # mean on the coast flank against 420 N on the drive flank while driving)
    assert np.median(regen[:, 1]) > 100.0 and np.median(regen[:, 1]) > 2 * np.median(regen[:, 2])
    assert np.median(drive[:, 2]) > 2 * np.median(drive[:, 1])
