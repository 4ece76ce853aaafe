"""The drive-cycle source (sim_core.vehicle.drive_cycle, docs/drive-cycle.md): one in-wheel reducer on a FASTSim run.

Physics, not shapes: the motor speed follows FASTSim's speed through the wheel radius and
the ratio, the energy through one reducer is FASTSim's wheel energy of that wheel,
regeneration is negative torque, a grade adds m g sin(atan(grade)) r / (n i), the schedule
is C1 and reproduces its samples.  Tests that run FASTSim skip where it is not installed
(scripts/setup.sh installs it: pyproject extra 'drive-cycle'); the input checks run everywhere.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from sim_core.mesh.params import Gear, PlanetarySet
from sim_core.validate import ParameterError
from sim_core.vehicle.drive_cycle import (
    SHIPPED_CYCLES,
    VEHICLE_ALIASES,
    VEHICLES,
    DriveCycleSpec,
    driven_wheels,
    read_cycle_csv,
    run_drive_cycle,
)


@pytest.fixture(scope="module")
def fastsim():
    return pytest.importorskip("fastsim")


@pytest.fixture(scope="module")
def udds(fastsim):
    return run_drive_cycle(DriveCycleSpec("zoe", "udds"))


@pytest.fixture(scope="module")
def hwfet(fastsim):
    return run_drive_cycle(DriveCycleSpec("zoe", "hwfet"))


def _fine(trace, per_s=200):
    return np.linspace(trace.time_s[0], trace.time_s[-1], int(trace.duration_s * per_s) + 1)


def _write_csv(path, header, rows):
    path.write_text(header + "\n" + "".join(",".join(repr(float(x)) for x in r) + "\n" for r in rows))
    return path


# -- FASTSim's tables --------------------------------------------------------------------

def test_tables_match_the_installed_fastsim(fastsim):
    assert fastsim.__version__ == "3.1.0"
    shipped = {str(p) for p in fastsim.Vehicle.list_resources()}
    assert set(VEHICLES.values()) <= shipped
    assert {str(p) for p in fastsim.Cycle.list_resources()} >= set(SHIPPED_CYCLES.values())
    for name, res in VEHICLES.items():
        assert fastsim.Vehicle.from_resource(res).to_dict()["name"] == name


# -- the relations V1-V6 -------------------------------------------------------------------

@pytest.mark.parametrize("which", ["udds", "hwfet"])
def test_motor_speed_follows_fastsim_speed(which, udds, hwfet):
    tr = {"udds": udds, "hwfet": hwfet}[which]
    assert tr.ratio == 3.0 and tr.n_driven_wheels == 2 and tr.wheel_radius_m == pytest.approx(0.31045)
    # FASTSim's speed is linear within each 1 s step (constant acceleration): compare the
    # schedule's motor speed everywhere with w_m = i v / r_w of that trace.
    t = _fine(tr)
    v_fs = np.interp(t, tr.fastsim_time_s, tr.fastsim_speed_m_s)
    w = tr.at(t).motor_speed_rad_s
    top = tr.ratio * tr.fastsim_speed_m_s.max() / tr.wheel_radius_m
    err = np.abs(w - tr.ratio * v_fs / tr.wheel_radius_m).max()
    assert err < 0.01 * top
    # at FASTSim's own samples it is exact
    w_k = tr.at(tr.fastsim_time_s).motor_speed_rad_s
    np.testing.assert_allclose(w_k, tr.ratio * tr.fastsim_speed_m_s / tr.wheel_radius_m, rtol=1e-12, atol=1e-9)
    # the achieved speed is the cycle's (the Zoe follows both cycles)
    assert np.abs(tr.fastsim_speed_m_s - tr.fastsim_cycle_speed_m_s).max() < 1e-6
    np.testing.assert_allclose(tr.wheel_torque_nm, tr.ratio * tr.motor_torque_nm)
    np.testing.assert_allclose(tr.wheel_power_w, tr.motor_torque_nm * tr.motor_speed_rad_s)
    np.testing.assert_allclose(tr.wheel_speed_rad_s * tr.wheel_radius_m, tr.vehicle_speed_m_s)
    # distance is the integral of that speed (exact: trapezoids of a speed linear in each step)
    d_k = np.concatenate(([0.0], np.cumsum(np.diff(tr.fastsim_time_s) * 0.5 * (tr.fastsim_speed_m_s[1:]
                                                                                + tr.fastsim_speed_m_s[:-1]))))
    np.testing.assert_allclose(tr.distance_m[0::2], d_k, rtol=1e-12, atol=1e-9)
    assert np.all(np.diff(tr.distance_m) >= 0)


@pytest.mark.parametrize("which", ["udds", "hwfet"])
def test_energy_through_one_reducer_is_fastsims_wheel_energy(which, udds, hwfet):
    tr = {"udds": udds, "hwfet": hwfet}[which]
    e = tr.step_energies_j()
    # FASTSim's cumulative tractive energy, shared over the driven wheels
    assert e["net"] == pytest.approx(np.sum(np.diff(tr.fastsim_time_s) * tr.fastsim_wheel_power_w[1:]) / 2)
    t = _fine(tr)
    s = tr.at(t)
    p = s.motor_torque_nm * s.motor_speed_rad_s
    net = np.trapezoid(p, t)
    assert net == pytest.approx(e["net"], rel=0.01)
    # the smooth schedule moves a little energy between the signs where P changes sign
    # within a step (docs/drive-cycle.md); each sign stays within 2.5 %
    assert np.trapezoid(np.clip(p, 0, None), t) == pytest.approx(e["drive"], rel=0.025)
    assert np.trapezoid(np.clip(p, None, 0), t) == pytest.approx(e["regen"], rel=0.025)
    assert e["regen"] < 0 < e["drive"]


def test_regeneration_is_negative_torque(udds, hwfet):
    for tr in (udds, hwfet):
        p_step = tr.fastsim_wheel_power_w[1:]
        mid = 0.5 * (tr.fastsim_time_s[1:] + tr.fastsim_time_s[:-1])
        tq = tr.at(mid).motor_torque_nm  # each step's own torque (V4), a sample of the schedule
        regen, drive = p_step < -1.0, p_step > 1.0
        assert regen.sum() > 50 and drive.sum() > 200
        assert np.all(tq[regen] < 0.0) and np.all(tq[drive] > 0.0)
        np.testing.assert_allclose(tq * tr.at(mid).motor_speed_rad_s, p_step / tr.n_driven_wheels, rtol=1e-9,
                                   atol=1e-6)
    s = udds.summary()
    assert 0.2 < s["regen_share_of_time"] < 0.35 and 0.3 < s["regen_share_of_energy"] < 0.6
    assert s["peak_regen_motor_torque_nm"] < -50.0


def test_standstill_has_zero_torque_and_launch_a_finite_one(udds, fastsim):
    t_k, v = udds.fastsim_time_s, udds.fastsim_speed_m_s
    rest = (v[1:] == 0) & (v[:-1] == 0)
    launch = (v[:-1] == 0) & (v[1:] > 0)
    mid = 0.5 * (t_k[1:] + t_k[:-1])
    tq = udds.at(mid).motor_torque_nm
    assert rest.sum() > 100 and np.all(tq[rest] == 0.0)
    assert np.all(np.isfinite(udds.motor_torque_nm))
    # a launch from rest: the step's mean force as motor torque, not 0 / 0: the vehicle's
    # and the wheels' inertia (n_wheels I_w / r^2) times the acceleration plus rolling
    # resistance (drag is negligible at a mean speed below 1 m/s; FASTSim's g is 9.8)
    ch = fastsim.Vehicle.from_resource(VEHICLES[udds.vehicle_name]).to_dict()["chassis"]
    m, r = udds.vehicle_mass_kg, udds.wheel_radius_m
    m_eq = m + udds.n_wheels * ch["wheel_inertia_kilogram_square_meters"] / r**2
    k = np.flatnonzero(launch)
    a = v[1:][k] - v[:-1][k]
    expected = (m_eq * a + m * 9.8 * ch["wheel_rr_coef"]) * r / (udds.n_driven_wheels * udds.ratio)
    np.testing.assert_allclose(tq[k], expected, rtol=0.01)


def test_grade_adds_its_weight_component(tmp_path, fastsim):
    # 15 s ramp to 15 m/s, cruise: on a 2 % grade the cruise torque is higher by
    # m g sin(atan(0.02)) r_w / (n i) (FASTSim's g is 9.8)
    t = np.arange(0.0, 121.0)
    v = np.minimum(t, 15.0)
    tq = {}
    for g in (0.0, 0.02):
        p = _write_csv(tmp_path / f"g{g}.csv", "time_s,speed_m_s,grade", [(a, b, g) for a, b in zip(t, v)])
        tr = run_drive_cycle(DriveCycleSpec("zoe", str(p)))
        cruise = (tr.time_s > 40) & (tr.time_s < 110)
        tq[g] = tr.motor_torque_nm[cruise].mean()
    expected = tr.vehicle_mass_kg * 9.8 * math.sin(math.atan(0.02)) * tr.wheel_radius_m / (tr.n_driven_wheels * tr.ratio)
    assert tq[0.02] - tq[0.0] == pytest.approx(expected, rel=0.005)


def test_mesh_frequency_and_omega_m(udds, hwfet):
    tr = udds
    np.testing.assert_allclose(tr.mesh_frequency_hz, 96 * tr.vehicle_speed_m_s / tr.wheel_radius_m / (2 * math.pi))
    # the issue: 25 m/s with the Zoe's wheel and the paper's ratio is a ~1230 Hz mesh, Omega_m ~ 0.19
    assert 96 * 25 / tr.wheel_radius_m / (2 * math.pi) == pytest.approx(1230, abs=2)
    # UDDS stays below the lowest mode's tongue (Omega_m 0.1956-0.1986), HWFET crosses it
    assert udds.summary()["omega_m_max"] < 0.1956 < 0.1986 < hwfet.summary()["omega_m_max"]


def test_power_split_and_limits(fastsim):
    assert driven_wheels("FWD", 4) == 2 and driven_wheels("RWD", 4) == 2 and driven_wheels("AWD", 4) == 4
    with pytest.raises(ParameterError, match="drive_type"):
        driven_wheels("XWD", 4)
    tr = run_drive_cycle(DriveCycleSpec("model3", "hwfet"))
    assert tr.drive_type == "RWD" and tr.n_driven_wheels == 2
    # FASTSim's motor, one per driven wheel: the Model 3's 239 kW shared over 2
    assert tr.motor_power_limit_w == pytest.approx(239e3 / 2)
    assert np.max(tr.wheel_power_w) <= tr.wheel_power_limit_w
    assert np.max(np.abs(tr.motor_torque_nm)) < tr.motor_torque_limit_nm
    # the limit curve: adhesion at standstill (where P_lim / w is undefined), P_lim / w above base speed
    lim = tr.torque_limit_nm(np.array([0.0, 0.5 * tr.base_speed_rad_s, 2.0 * tr.base_speed_rad_s]))
    np.testing.assert_allclose(lim, [tr.motor_torque_limit_nm, tr.motor_torque_limit_nm,
                                     tr.wheel_power_limit_w / (2.0 * tr.base_speed_rad_s)])
    assert tr.torque_limit_nm(300.0, regen=True) == pytest.approx(min(tr.motor_torque_limit_nm,
                                                                      tr.regen_power_limit_w / 300.0))
    # every sample of the run keeps within it, drive and regeneration
    assert 0.0 < tr.summary()["peak_share_of_torque_limit"] <= 1.0


def test_repeat_and_user_csv_match_the_shipped_cycle(tmp_path, fastsim, udds):
    c = fastsim.Cycle.from_resource("udds.csv").to_dict()
    # the same cycle from a CSV in km/h (WLTC is brought this way: docs/drive-cycle.md)
    rows = [(t, v * 3.6) for t, v in zip(c["time_seconds"], c["speed_meters_per_second"])]
    p = _write_csv(tmp_path / "my_udds.csv", "# UDDS, km/h\ntime_s,speed_km_h", rows)
    own = run_drive_cycle(DriveCycleSpec("zoe", str(p)))
    assert own.cycle_name == "my_udds"
    np.testing.assert_allclose(own.motor_speed_rad_s, udds.motor_speed_rad_s, rtol=1e-9, atol=1e-9)
    assert own.step_energies_j()["net"] == pytest.approx(udds.step_energies_j()["net"], rel=1e-9)
    twice = run_drive_cycle(DriveCycleSpec("zoe", "udds", repeat=2))
    assert twice.duration_s == 2 * udds.duration_s + 1
    assert twice.distance_m[-1] == pytest.approx(2 * udds.distance_m[-1], rel=1e-9)
    assert twice.step_energies_j()["drive"] == pytest.approx(2 * udds.step_energies_j()["drive"], rel=1e-3)


# -- the schedule ------------------------------------------------------------------------

def test_schedule_is_c1_and_reproduces_its_samples(udds):
    tr = udds
    s = tr.at(tr.time_s)
    np.testing.assert_allclose(s.motor_speed_rad_s, tr.motor_speed_rad_s, rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.motor_torque_nm, tr.motor_torque_nm, rtol=0, atol=1e-9)
    # no jump of the derivatives at the interior samples
    eps = 1e-7
    knots = tr.time_s[1:-1]
    lo, hi = tr.at(knots - eps), tr.at(knots + eps)
    acc_scale = np.abs(s.motor_accel_rad_s2).max()
    rate_scale = np.abs(s.motor_torque_rate_nm_per_s).max()
    assert np.abs(hi.motor_accel_rad_s2 - lo.motor_accel_rad_s2).max() < 1e-4 * acc_scale
    assert np.abs(hi.motor_torque_rate_nm_per_s - lo.motor_torque_rate_nm_per_s).max() < 1e-4 * rate_scale
    # ...whereas the values' slopes between samples do change: a zero-order hold or
    # linear interpolation would show it here as a jump
    slopes = np.diff(tr.motor_torque_nm) / np.diff(tr.time_s)
    assert np.abs(np.diff(slopes)).max() > 100 * 1e-4 * rate_scale
    # the derivatives are those of the values
    t, h = np.linspace(100.0, 110.0, 2001), 1e-6
    w, wp, wm = tr.at(t), tr.at(t + h), tr.at(t - h)
    np.testing.assert_allclose((wp.motor_speed_rad_s - wm.motor_speed_rad_s) / (2 * h), w.motor_accel_rad_s2,
                               atol=1e-4 * acc_scale)
    np.testing.assert_allclose((wp.motor_torque_nm - wm.motor_torque_nm) / (2 * h), w.motor_torque_rate_nm_per_s,
                               atol=1e-4 * rate_scale)
    # monotone between samples: no torque reversal that the samples do not have
    t = _fine(tr, 50)
    tq = tr.at(t).motor_torque_nm
    k = np.clip(np.searchsorted(tr.time_s, t, side="right") - 1, 0, len(tr.time_s) - 2)
    a, b = tr.motor_torque_nm[k], tr.motor_torque_nm[k + 1]
    assert np.all(tq >= np.minimum(a, b) - 1e-9) and np.all(tq <= np.maximum(a, b) + 1e-9)
    assert np.all(tr.at(t).motor_speed_rad_s >= -1e-12)
    # outside the cycle it holds still; scalars in, scalars out
    out = tr.at(np.array([-5.0, tr.time_s[-1] + 5.0]))
    assert np.all(out.motor_accel_rad_s2 == 0) and np.all(out.motor_torque_rate_nm_per_s == 0)
    assert out.motor_speed_rad_s[1] == tr.motor_speed_rad_s[-1]
    assert isinstance(tr.at(12.3).motor_torque_nm, float)
    with pytest.raises(ParameterError, match="t = "):
        tr.at(float("nan"))
    with pytest.raises(ValueError, match="read-only"):  # frozen: the samples too
        tr.motor_torque_nm[0] = 1.0


def test_schedule_for_the_stepper_is_the_same_curve(hwfet):
    # sim_core.dynamics.schedule.OperatingSchedule (item 1) on the trace's samples: the same PCHIP
    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.dynamics.scaling import scales

    sch = hwfet.schedule()
    t = np.linspace(-2.0, hwfet.time_s[-1] + 2.0, 20001)
    s = hwfet.at(t)
    np.testing.assert_allclose(sch.motor_speed(t), s.motor_speed_rad_s, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(sch.motor_acceleration(t), s.motor_accel_rad_s2, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(sch.motor_torque(t), s.motor_torque_nm, rtol=1e-12, atol=1e-9)
    dyn = ReducerDynamics()
    np.testing.assert_allclose(sch.omega_m(scales(dyn), hwfet.time_s), hwfet.omega_m(dyn), rtol=1e-12)
    # the Stepper's wheel load: V5's quasi-steady i T_m less the drive line's inertia times
    # the wheel acceleration of this trace (T_w = i T_m - J_eq dw_w/dt)
    from sim_core.dynamics.schedule import rigid_body_balance

    rb = rigid_body_balance(dyn)
    assert rb.ratio == pytest.approx(hwfet.ratio)
    plan = sch.plan(dyn, 400.0, 50)
    assert plan is not None
    mid = plan.start_s + 0.5 * plan.length_s
    a = hwfet.at(mid)
    np.testing.assert_allclose(plan.motor_torque_nm, a.motor_torque_nm, rtol=1e-12)
    np.testing.assert_allclose(hwfet.ratio * a.motor_torque_nm - plan.wheel_torque_nm,
                               rb.inertia_kg_m2 * a.motor_accel_rad_s2 / hwfet.ratio, rtol=1e-9, atol=1e-9)


# -- bad input (no FASTSim needed) ---------------------------------------------------------

def test_spec_defaults_and_aliases():
    s = DriveCycleSpec()
    assert s.vehicle_name == "2022 Renault Zoe ZE50 R135" and s.cycle_name == "udds" and s.repeat == 1
    assert s.pset.ratio == 3.0
    for alias, name in VEHICLE_ALIASES.items():
        assert DriveCycleSpec(alias).vehicle_name == name
        assert DriveCycleSpec(name).vehicle_name == name
    assert DriveCycleSpec("2022_renault_zoe_ze50_r135.yaml").vehicle_name == "2022 Renault Zoe ZE50 R135"
    assert DriveCycleSpec("2016 Nissan Leaf 30 kWh thrml").vehicle_name == "2016 Nissan Leaf 30 kWh"
    assert DriveCycleSpec(cycle="HWFET.csv").cycle_name == "hwfet"
    # the ratio comes from the gear set
    ps = PlanetarySet(Gear(24), Gear(36), Gear(96, internal=True), 3)
    assert DriveCycleSpec(pset=ps).pset.ratio == 5.0


def test_bad_input_names_the_parameter_and_what_is_allowed(tmp_path):
    with pytest.raises(ParameterError, match=r"vehicle = 'trabant' .*zoe, leaf, bolt, model3.*Renault Zoe") as ei:
        DriveCycleSpec("trabant")
    assert ei.value.name == "vehicle"
    with pytest.raises(ParameterError, match=r"cycle = 'wltc' .*\['udds', 'hwfet'\].*CSV") as ei:
        DriveCycleSpec(cycle="wltc")
    assert ei.value.name == "cycle"
    p = _write_csv(tmp_path / "nospeed.csv", "time_s,velocity", [(0.0, 0.0), (1.0, 1.0)])
    with pytest.raises(ParameterError, match=r"speed column, one of \['speed_m_s', .*'speed_km_h'\].*velocity") as ei:
        DriveCycleSpec(cycle=str(p))
    assert ei.value.name == "cycle"
    p = _write_csv(tmp_path / "notime.csv", "speed_m_s", [(0.0,), (1.0,)])
    with pytest.raises(ParameterError, match=r"time column, one of \['time_s'"):
        read_cycle_csv(p)
    p = _write_csv(tmp_path / "back.csv", "time_s,speed_m_s", [(0.0, 0.0), (2.0, 1.0), (1.0, 0.0)])
    with pytest.raises(ParameterError, match="increases strictly"):
        read_cycle_csv(p)
    p = _write_csv(tmp_path / "neg.csv", "time_s,speed_m_s", [(0.0, 0.0), (1.0, -1.0)])
    with pytest.raises(ParameterError, match=">= 0"):
        read_cycle_csv(p)
    p = _write_csv(tmp_path / "pct.csv", "time_s,speed_m_s,grade", [(0.0, 0.0, 2.0), (1.0, 1.0, 2.0)])
    with pytest.raises(ParameterError, match="rise / run, not percent"):
        read_cycle_csv(p)
    p = _write_csv(tmp_path / "open.csv", "time_s,speed_m_s", [(0.0, 0.0), (1.0, 5.0)])
    assert DriveCycleSpec(cycle=str(p)).repeat == 1
    with pytest.raises(ParameterError, match="repeat = 2 .*does not end at the speed it starts"):
        DriveCycleSpec(cycle=str(p), repeat=2)
    for bad in (0, -1, 1.5, "2", True, 1001):
        with pytest.raises(ParameterError, match=r"repeat = .* is invalid: allowed an integer") as ei:
            DriveCycleSpec(repeat=bad)
        assert ei.value.name == "repeat"
    with pytest.raises(ParameterError, match="pset"):
        DriveCycleSpec(pset=3.0)
    with pytest.raises(ParameterError, match="spec"):
        run_drive_cycle("zoe")


def test_sim_core_imports_without_fastsim():
    code = ("import sys; sys.modules['fastsim'] = None\n"
            "import sim_core.vehicle.drive_cycle as v\n"
            "try:\n    v.run_drive_cycle(v.DriveCycleSpec())\nexcept ImportError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "pip install fastsim==3.1.0" in out.stdout


def test_cli_cycle_json(capsys, fastsim):
    from sim_core.commands import cycle

    p = argparse.ArgumentParser(prog="wear-reducer")
    cycle.register(p.add_subparsers(dest="command"))
    a = p.parse_args(["cycle", "--vehicle", "zoe", "--cycle", "hwfet", "--json"])
    assert a.func(a) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["vehicle"] == "2022 Renault Zoe ZE50 R135" and out["cycle"] == "hwfet"
    assert out["top_speed_km_h"] == pytest.approx(96.4, abs=0.05)
    assert out["n_driven_wheels"] == 2 and out["ratio"] == 3.0


def test_fastsim_is_a_pinned_extra_that_setup_installs():
    from pathlib import Path

    import tomllib

    root = Path(__file__).resolve().parents[2]
    pp = tomllib.loads((root / "pyproject.toml").read_text())
    assert pp["project"]["optional-dependencies"]["drive-cycle"] == ["fastsim==3.1.0"]
    assert "fastsim" not in " ".join(pp["project"]["dependencies"])  # sim_core imports without it
    assert pp["project"]["entry-points"]["wear_reducer.commands"]["cycle"] == "sim_core.commands.cycle:register"
    setup = (root / "scripts" / "setup.sh").read_text()
    assert '-e ".[test,drive-cycle]"' in setup


def test_cycle_through_the_wear_reducer_cli(capsys, fastsim):
    from importlib.metadata import entry_points

    from sim_core import cli

    if not [e for e in entry_points(group=cli.PLUGIN_GROUP) if e.name == "cycle"]:
        pytest.skip("the installed wear-reducer metadata predates the 'cycle' entry point (rerun scripts/setup.sh)")
    assert cli.main(["cycle", "--cycle", "udds", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["top_speed_km_h"] == pytest.approx(91.25, abs=0.05) and out["n_driven_wheels"] == 2
    assert cli.main(["cycle", "--vehicle", "trabant"]) == 2
    assert "vehicle = 'trabant' is invalid" in capsys.readouterr().err
