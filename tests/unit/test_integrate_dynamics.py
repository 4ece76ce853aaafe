"""Fixed-step RK4 integration: energy, order, model equivalence, divergence, stepper, sweep."""

from dataclasses import replace

import numpy as np
import pytest

from sim_core.dynamics.divergence import DivergenceError
from sim_core.dynamics.equations import sym_to_general
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.params import (
    Backlash,
    IntegrationSettings,
    OperatingPoint,
    ReducerDynamics,
    Shafts,
    StiffnessSeries,
    TransmissionError,
)
from sim_core.dynamics.scaling import scales
from sim_core.dynamics.simulate import simulate
from sim_core.dynamics.stepper import Stepper
from sim_core.dynamics.sweep import sweep
from sim_core.validate import ParameterError

KS, KR = 3.824e8, 7.922e8


def conservative():
    return ReducerDynamics(sun_planet=StiffnessSeries.constant(KS), planet_ring=StiffnessSeries.constant(KR),
                           damping_ratio=0.0, transmission_error=TransmissionError(0.0), backlash=Backlash(0.0, 0.0),
                           shafts=Shafts(c_ms_nms_per_rad=0.0, c_cw_nms_per_rad=0.0))


def energy(d, Y):
    """E = 1/2 X'^T W^-1 X' + 1/2 sum k X^2 [J], W = G M^-1 G^T from absolute angles
    (m, s, c, p, w) of the in-phase motion (planet inertia and meshes times N)."""
    ps = d.pset
    inn = d.inertias.resolved(ps)
    s = scales(d)
    N = ps.n_planets
    Rs, Rp, Rc = s.R_s, s.R_p, s.R_c
    M = np.diag([inn["motor_kg_m2"], inn["sun_kg_m2"], inn["carrier_kg_m2"] + N * inn["planet_mass_kg"] * s.r_c**2,
                 N * inn["planet_kg_m2"], inn["wheel_kg_m2"]])
    G = np.array([[Rs, -Rs, 0, 0, 0], [0, Rs, -Rc, -Rp, 0], [0, 0, -Rc, Rp, 0], [0, 0, Rc, 0, -Rc]])
    W = G @ np.linalg.solve(M, G.T)
    k = np.array([d.shafts.k_ms_nm_per_rad / Rs**2, N * KS, N * KR, d.shafts.k_cw_nm_per_rad / Rc**2])
    X = Y[:, 0::2] * s.b_d
    V = Y[:, 1::2] * s.b_d * s.omega_d
    return 0.5 * np.einsum("ni,ij,nj->n", V, np.linalg.inv(W), V) + 0.5 * np.sum(k * X**2, axis=1)


def test_energy_conserved_with_h4_error():
    d = conservative()
    op = OperatingPoint(0.4, 0.0, 0.0)
    y0 = np.array([0.3, 0.0, 1.0, 0.5, -0.7, 0.0, 0.2, -0.3])
    errs = []
    for n in (100, 200, 400):
        r = simulate(d, op, model="symmetric", y0=y0, periods=20, transient_periods=0, steps_per_period=n, decimation=n // 20)
        E = energy(d, np.vstack([y0, r.state]))
        errs.append(np.max(np.abs(E - E[0])) / E[0])
    # the energy error shrinks at least as h^4 (tolerance C h^4 with C set by the coarsest step);
    # for this linear conservative system RK4's error is in fact O(h^5) over a fixed time
    # (amplification 1 - (w h)^6 / 144 per step), a ratio of 32 per halving
    tol = errs[0] * (np.array([1.0, 0.5, 0.25]) ** 4)
    assert np.all(np.array(errs) <= tol * 1.0001), errs
    assert errs[-1] < 1e-5
    for a, b in zip(errs, errs[1:]):
        assert 14 < a / b < 40, errs


def test_rk4_fourth_order_on_smooth_case():
    """TVMS, transmission error, damping and load; no backlash (smooth)."""
    d = replace(ReducerDynamics(), backlash=Backlash(0.0, 0.0))
    exc = type("E", (), {"mean_n_per_m": d.sun_planet.mean_n_per_m,
                         "amplitudes_n_per_m": np.array(d.sun_planet.amplitudes_n_per_m[:3]),
                         "phases_rad": np.array(d.sun_planet.phases_rad[:3])})
    d = replace(d, sun_planet=StiffnessSeries.from_excitation(exc))
    op = OperatingPoint(0.35)
    y0 = static_equilibrium(d, op)
    y0[2] += 5.0  # static offset keeps the mesh force positive: dead zone b = 0 has a kink at 0 only

    def final(n):
        return simulate(d, op, y0=y0, periods=3, transient_periods=0, steps_per_period=n, decimation=n).state[-1]

    ref = final(3200)
    e = [np.max(np.abs(final(n) - ref)) for n in (100, 200, 400)]
    orders = np.log2(np.array(e[:-1]) / np.array(e[1:]))
    assert np.all(orders > 3.6) and np.all(orders < 4.4), orders


def test_symmetric_equals_general_with_in_phase_planets():
    d = replace(ReducerDynamics(), transmission_error=TransmissionError(0.0))
    op = OperatingPoint(0.3)
    y0 = static_equilibrium(d, op)
    y0[3] = 0.4
    a = simulate(d, op, y0=y0, periods=30, transient_periods=0)
    b = simulate(d, op, model="general", y0=sym_to_general(y0, 3), periods=30, transient_periods=0)
    assert np.max(np.abs(a.X["sp"] - b.X["sp"])) < 1e-11
    assert np.max(np.abs(a.X["rp"] - b.X["rp"])) < 1e-11
    assert np.max(np.abs(a.forces_n["sp"] - b.forces_n["sp"])) < 1e-6  # N, forces ~1e4
    # with a transmission error the two differ only by RK4's error in integrating e'':
    d2 = ReducerDynamics()
    E, om = d2.transmission_error.amplitude, op.omega_m

    def diff(n):
        a = simulate(d2, op, y0=y0, periods=1, transient_periods=0, steps_per_period=n)
        b = simulate(d2, op, model="general", y0=sym_to_general(y0, 3, 0.0, om * E, 0.0, om * E), periods=1,
                     transient_periods=0, steps_per_period=n)
        return np.max(np.abs(a.X["rp"] - b.X["rp"]))

    d200, d400 = diff(200), diff(400)
    assert d200 < 1e-4 and d200 / d400 > 8


def test_divergence_raises_naming_parameters():
    d = ReducerDynamics()
    with pytest.raises(DivergenceError) as e:  # T_ex/8 at Omega_m = 0.05: h w_max far beyond RK4's limit
        simulate(d, OperatingPoint(0.05), periods=5, transient_periods=5, steps_per_period=8)
    assert "omega_m = 0.05" in str(e.value) and "steps_per_period = 8" in str(e.value)
    assert e.value.params["omega_m"] == 0.05
    r = sweep(d, [0.05, 0.3], IntegrationSettings(steps_per_period=8, transient_periods=5, record_periods=2),
              on_divergence="nan")
    assert r.status[0] > 0 and np.isnan(r.poincare[0]).all()
    with pytest.raises(DivergenceError):
        sweep(d, [0.05], IntegrationSettings(steps_per_period=8, transient_periods=5, record_periods=2))


def test_sweep_matches_simulate_poincare():
    d = ReducerDynamics()
    st = IntegrationSettings(transient_periods=5, record_periods=4)
    oms = np.array([0.2, 0.251, 0.45])
    r = sweep(d, oms, st)
    assert r.poincare.shape == (3, 4, 8) and np.all(r.status == 0)
    for i, om in enumerate(oms):
        s = simulate(d, OperatingPoint(om), st)
        # sweep records the start of each recorded period, simulate the end
        assert np.allclose(r.poincare[i, 1:], s.poincare[:-1], rtol=1e-12, atol=1e-12)


def test_stepper_matches_simulate_and_accepts_changes():
    d = ReducerDynamics()
    op = OperatingPoint(0.3)
    s = simulate(d, op, periods=2, transient_periods=0)
    st = Stepper(d, op)
    for _ in range(4):
        st.advance(100)
    assert np.allclose(st.y, s.state[-1], rtol=1e-13, atol=1e-13)
    f = st.mesh_forces_n()
    assert f["sp"].shape == (3,) and np.isclose(f["sp"][0], s.forces_n["sp"][-1, 0])
    st.set_operating_point(OperatingPoint(0.35))
    st.set_backlash(1.2, 1.2)
    st.set_stiffness(d.sun_planet.scaled(3.612e8))
    y = st.advance(50)
    assert np.all(np.isfinite(y)) and st.k == 50
    with pytest.raises(ParameterError):
        st.advance(-1)
    g = Stepper(d, op, model="general")
    g.advance(10)
    assert g.mesh_forces_n()["rp"].shape == (3,)


def test_symmetric_model_rejects_unequal_planets():
    from sim_core.dynamics.params import PlanetMesh

    d = replace(ReducerDynamics(), planets=(PlanetMesh(backlash_sun=2.0), PlanetMesh(), PlanetMesh()))
    with pytest.raises(ParameterError):
        simulate(d, periods=1, transient_periods=0)
    r = simulate(d, model="general", periods=2, transient_periods=2)
    # the worn planet (larger clearance) carries a different load history
    assert not np.allclose(r.X["sp"][:, 0], r.X["sp"][:, 1])
