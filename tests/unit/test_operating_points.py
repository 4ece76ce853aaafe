"""The reference operating points of tests/fixtures/operating_points.json (bench/find_operating_points.py):
re-check the cheap facts with a reduced run (transient + 300 periods, 300 tangent periods)."""

import math

import numpy as np
import pytest
from operating_points import FIXTURE, POINTS, _archard
from operating_points import dynamics_of as _dynamics

from sim_core.analysis.classify import classify, motion_of
from sim_core.analysis.tangent import benettin
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.stroboscopic import StroboscopicMap


@pytest.fixture(scope="module", params=sorted(POINTS))
def run(request):
    point = POINTS[request.param]
    dyn = _dynamics(point)
    op = OperatingPoint(omega_m=point["omega_m"], **point["parameters"])
    smap = StroboscopicMap(dyn, op, IntegrationSettings(steps_per_period=FIXTURE["settings"]["steps_per_period"]))
    P = smap.orbit(static_equilibrium(dyn, op), point["transient_periods"] + 300)
    lam = benettin(dyn, op, smap.settings, periods=300, transient_periods=0, y0=P[-1]).per_period
    return point, P[-200:], lam


def test_the_five_classes_are_there():
    assert {p["motion"] for p in POINTS.values()} == {"periodic", "quasi_periodic", "chaotic"}
    assert {p["period"] for p in POINTS.values()} >= {0, 1, 2}
    assert any(p["wear"] is not None for p in POINTS.values())
    assert all(p["robust"] and p["ok"] for p in POINTS.values())
    assert all(p["transient_periods"] < 3000 for p in POINTS.values())


def test_class_and_period(run):
    point, P, lam = run
    c = classify(P, lam, n_max=16, rtol=FIXTURE["settings"]["period_rtol"])
    assert c.label == point["class"]
    assert motion_of(c, lam) == (point["motion"], point["period"])


def test_exponent(run):
    point, _, lam = run
    ref = point["lyapunov_per_period"]
    if point["motion"] == "periodic":
        # a stable orbit: the exponent is ln|mu| / n of its largest Floquet multiplier
        assert point["floquet_exponent_per_period"] == pytest.approx(ref, abs=3e-3)
        assert lam == pytest.approx(ref, abs=0.01) and lam < -0.01
    elif point["motion"] == "quasi_periodic":
        assert abs(lam) < 0.01 and abs(ref) < 0.005
    else:
        assert lam > 0.1 and ref > 0.1
        assert lam == pytest.approx(ref, rel=0.5)


def test_poincare_extent(run):
    point, P, _ = run
    ext = float(np.max(np.ptp(P, axis=0)))
    if point["motion"] == "periodic" and point["period"] == 1:
        assert ext < 1e-6 and point["poincare_extent"] < 1e-6
    elif point["motion"] == "chaotic":
        assert ext == pytest.approx(point["poincare_extent"], rel=0.5)
    else:
        assert ext == pytest.approx(point["poincare_extent"], rel=0.02)


def test_quasi_periodic_evidence():
    qp = [p for p in POINTS.values() if p["motion"] == "quasi_periodic"]
    assert qp
    for p in qp:
        ev = p["quasi_periodic_evidence"]
        assert ev["extent_second_half"] == pytest.approx(ev["extent_first_half"], rel=1e-3)
        assert ev["no_period_up_to_16_in_10000"]
        assert ev["curve_xsp_vsp"]["r_min"] > 0.1 and ev["curve_xsp_vsp"]["max_angular_gap_turns"] < 0.01
        pair = [m["pair_modulus"] for m in ev["period1_orbit_multipliers"] if m["omega_m"] < p["omega_m"]]
        assert min(pair) < 1 and ev["period1_orbit_multipliers"][-1]["pair_modulus"] > 1  # Neimark-Sacker before it
        assert math.isclose(ev["curve_xsp_vsp"]["rotation_per_period"],
                            abs(ev["period1_orbit_multipliers"][-1]["arg_over_2pi"]), abs_tol=0.01)


ARCHARD = sorted(n for n, p in POINTS.items() if p["wear"] is not None and "archard_cycles" in p["wear"])


def test_archard_points_are_there():
    # the twin's own worn state: one chaotic and one periodic point, both unlike the healthy gear there
    assert {POINTS[n]["motion"] for n in ARCHARD} == {"chaotic", "periodic"}
    for n in ARCHARD:
        p = POINTS[n]
        assert p["wear"]["wear_params"] == {"coefficient_m2_per_n": 1.3e-21, "sun_torque_nm": 1000.0 / 3.0,
                                            "n_blocks": 1}  # wear_node's defaults
        assert all(nb["motion"] == p["motion"] and nb["period"] == p["period"] for nb in p["neighbours"])
        assert p["healthy_at_omega_m"]["class"] != p["class"]


@pytest.mark.parametrize("name", ARCHARD)
def test_archard_rebuild(name):
    w = POINTS[name]["wear"]
    d = _archard(w)
    assert d.sun_planet.mean_n_per_m == pytest.approx(w["resulting_k_sun_planet_n_per_m"], rel=1e-9)
    assert d.planet_ring.mean_n_per_m == pytest.approx(w["resulting_k_planet_ring_n_per_m"], rel=1e-9)
    assert d.backlash.sun_planet == pytest.approx(w["resulting_backlash_sun_planet"], rel=1e-9)
    assert d.backlash.planet_ring == pytest.approx(w["resulting_backlash_planet_ring"], rel=1e-9)
    assert d.k_ref == ReducerDynamics().k_ref  # one Omega_m axis for worn and healthy


@pytest.mark.parametrize("name", ARCHARD)
def test_archard_healthy_differs(name):
    """The healthy gear at the same Omega_m (1000 + 300 periods, 300 tangent periods) is of the recorded,
    different class: wear changes the motion."""
    point = POINTS[name]
    dyn = ReducerDynamics()
    op = OperatingPoint(omega_m=point["omega_m"])
    smap = StroboscopicMap(dyn, op, IntegrationSettings(steps_per_period=FIXTURE["settings"]["steps_per_period"]))
    P = smap.orbit(static_equilibrium(dyn, op), 1300)
    lam = benettin(dyn, op, smap.settings, periods=300, transient_periods=0, y0=P[-1]).per_period
    c = classify(P[-200:], lam, n_max=16, rtol=FIXTURE["settings"]["period_rtol"])
    h = point["healthy_at_omega_m"]
    assert c.label == h["class"] != point["class"]
