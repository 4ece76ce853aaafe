"""The per-flank mesh (issue #13, item 2; docs/model.md, "Flanks"): each flank's stiffness
and clearance b + e(tau) in the force law of both models.

Physics checked: without flank data the model is the paper's to the last bit; a uniform
profile error is a clearance shift (closed-form static equilibrium, both flanks, both
models); the coast flank's data act only when the coast flank is in contact; the quasi-static
response of a worn mesh is the loaded static transmission error of the contact solution
(sim_core.mesh.transmission_error, an independent formulation: pair by pair, no Fourier series);
the Jacobian is the derivative of the right-hand side; the general model on in-phase states
is the symmetric one.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest
from jacobians import gen_fd, sym_fd

from sim_core.dynamics.coupling import COAST_PITCH_OFFSET_CYCLES, dynamics_at_wear, flank_series
from sim_core.dynamics.equations import gen_jacobian, gen_rhs, sym_jacobian, sym_rhs, sym_to_general
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.models.general import general_parameters
from sim_core.dynamics.models.symmetric import symmetric_parameters
from sim_core.dynamics.params import (
    Backlash,
    Flanks,
    MeshFlanks,
    OperatingPoint,
    ProfileErrorSeries,
    ReducerDynamics,
    StiffnessSeries,
    TransmissionError,
)
from sim_core.dynamics.scaling import scales
from sim_core.dynamics.simulate import simulate
from sim_core.dynamics.tables import gen_excitation_at, sym_excitation_at
from sim_core.mesh.excitation import planetary_excitation
from sim_core.mesh.transmission_error import planetary_transmission_errors
from sim_core.mesh.wear import nominal_mesh_load, simulate_wear
from sim_core.validate import ParameterError

KS, KR = 3.824e8, 7.922e8


@functools.lru_cache(maxsize=1)
def worn_state():
    return simulate_wear(ReducerDynamics().pset, [2e12])[-1]


def test_without_flank_data_the_paper_model_to_the_last_bit():
    op = OperatingPoint(0.31)
    a = simulate(ReducerDynamics(), op, periods=30, transient_periods=50)
    b = simulate(ReducerDynamics(flanks=Flanks()), op, periods=30, transient_periods=50)
    assert np.array_equal(a.state, b.state)
    assert np.array_equal(a.forces_n["sp"], b.forces_n["sp"])
    g1 = simulate(ReducerDynamics(), op, periods=5, transient_periods=5, model="general")
    g2 = simulate(ReducerDynamics(flanks=Flanks()), op, periods=5, transient_periods=5, model="general")
    assert np.array_equal(g1.state, g2.state)


@pytest.mark.parametrize("model", ["symmetric", "general"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_uniform_profile_error_is_a_clearance_shift(model, sign):
    """Constant stiffness, e_d = 2 um, e_c = 3 um: the loaded flank sits F/k + b + e beyond
    the centre, on the drive side for positive torque and on the coast side for negative."""
    b_d = 5e-6
    ed, ec = 2e-6, 3e-6
    fl = MeshFlanks(None, ProfileErrorSeries(ed), ProfileErrorSeries(ec))
    d = ReducerDynamics(sun_planet=StiffnessSeries.constant(KS), planet_ring=StiffnessSeries.constant(KR),
                        backlash=Backlash(1.0, 1.2), flanks=Flanks(fl, fl))
    op = OperatingPoint(0.25, sign * 1000.0 / 3.0, sign * 1000.0)
    s = scales(d)
    y = static_equilibrium(d, op, model)
    F = abs(op.motor_torque_nm) / (3 * s.R_s)
    e = ed if sign > 0 else ec
    x_sp = sign * (F / KS + e) / b_d + sign * 1.0
    x_rp = sign * (F / KR + e) / b_d + sign * 1.2
    if model == "symmetric":
        assert y[2] == pytest.approx(x_sp, rel=1e-12) and y[4] == pytest.approx(x_rp, rel=1e-12)
    else:
        assert np.allclose(y[6::2], x_sp, rtol=1e-12)
        assert y[2] == pytest.approx(x_sp + x_rp, rel=1e-12)


def test_coast_data_act_only_in_coast_contact():
    """At a periodic operating point the mesh never reaches its coast flank: any coast
    stiffness and error give the same bits.  Reversed torque puts it on the coast flank."""
    op = OperatingPoint(0.15)
    base = ReducerDynamics(transmission_error=TransmissionError(0.0))
    coast = MeshFlanks(StiffnessSeries.constant(0.5 * KS), ProfileErrorSeries(0.0), ProfileErrorSeries(4e-6))
    a = simulate(base, op, periods=20, transient_periods=100)
    assert a.X["sp"].min() > 0.0  # in drive contact throughout
    b = simulate(replace(base, flanks=Flanks(coast, MeshFlanks())), op, periods=20, transient_periods=100)
    assert np.array_equal(a.state, b.state)
    rev = OperatingPoint(0.15, -1000.0 / 3.0, -1000.0)
    c = simulate(base, rev, periods=5, transient_periods=100)
    d = simulate(replace(base, flanks=Flanks(coast, MeshFlanks())), rev, periods=5, transient_periods=100)
    assert c.X["sp"].max() < 0.0 and d.X["sp"].max() < 0.0
    # the coast clearance is 4 um wider and the coast mesh half as stiff: mean deflection
    # beyond the clearance about doubles
    s = c.scales
    F = 1000.0 / 3.0 / (3 * s.R_s)
    assert d.X["sp"].mean() - c.X["sp"].mean() == pytest.approx(-4e-6 / s.b_d - F / (0.5 * KS) / s.b_d
                                                                + F / KS / s.b_d, rel=0.05)


def test_quasi_static_response_is_the_loaded_static_transmission_error():
    """A worn mesh driven slowly (Omega_m = 0.004, far below every mode) at the nominal load:
    its deflection beyond the clearance, x b_d - b, is the loaded STE that the pair-by-pair
    contact solution gives, within what a 20-harmonic series of e(tau) and k(tau) keeps
    (the jumps where pairs enter and leave contact).  The model's means are the potential
    energy method's own (scale factor 1), so both sides see the same stiffness."""
    pset = ReducerDynamics().pset
    ex = planetary_excitation(pset, None, 20)
    dyn0 = ReducerDynamics(sun_planet=StiffnessSeries.from_excitation(ex["sun_planet"]),
                           planet_ring=StiffnessSeries.from_excitation(ex["planet_ring"]),
                           transmission_error=TransmissionError(0.0))
    st = worn_state()
    dyn = dynamics_at_wear(dyn0, st, n_harmonics=20, coupling="flanks")
    om = 0.004
    r = simulate(dyn, OperatingPoint(om, 1000 / 3, 1000), periods=2, transient_periods=20, steps_per_period=40000,
                 decimation=100)
    te = planetary_transmission_errors(pset, st)["sun_planet"]["drive"]
    ld = te.loaded(nominal_mesh_load(pset, 1000 / 3))
    s = r.scales
    x = (r.X["sp"][:, 0] - dyn.backlash.sun_planet) * s.b_d
    tau = (r.tau * om / (2 * np.pi)) % 1.0
    ste = np.interp((tau + te.pitch_phase) % 1.0, te.phase, ld.ste, period=1.0)  # harmonics count from the pitch
    assert np.ptp(ld.ste) > 4e-6  # the worn variation is there to be reproduced
    assert x.mean() == pytest.approx(ld.ste.mean(), rel=2e-3)
    assert np.ptp(x) == pytest.approx(np.ptp(ld.ste), rel=0.03)
    assert np.sqrt(np.mean((x - ste) ** 2)) < 0.05 * np.ptp(ld.ste)


def test_flank_series_of_the_healthy_mesh():
    """Unworn: no profile error on either flank; the coast stiffness has the drive flank's
    mean (mirror-symmetric teeth) and its own phase (the coast pitch passage half a cycle on)."""
    pset = ReducerDynamics().pset
    fs = flank_series(pset, None)
    ex = planetary_excitation(pset, None, 10)
    for mesh in ("sun_planet", "planet_ring"):
        f = fs[mesh]
        assert f.drive_error[0] == 0.0 and not np.any(f.drive_error[1])
        assert f.coast_error[0] == 0.0 and not np.any(f.coast_error[1])
        assert f.coast_stiffness[0] == pytest.approx(ex[mesh].mean_n_per_m, rel=1e-3)
    assert COAST_PITCH_OFFSET_CYCLES == 0.5


def test_worn_flanks_in_the_model():
    """At 2e12 cycles the drive error's mean is the mean worn gap (weighted by stiffness,
    so within 15 % of the symmetric coupling's backlash growth), and the clearance stays b."""
    st = worn_state()
    d = ReducerDynamics()
    sym = dynamics_at_wear(d, st)
    fl = dynamics_at_wear(d, st, coupling="flanks")
    assert fl.backlash == d.backlash
    growth = (sym.backlash.sun_planet - d.backlash.sun_planet) * d.displacement_scale_m
    e = fl.flanks.sun_planet.drive_error
    assert e.mean_m == pytest.approx(growth, rel=0.15)
    assert 2e-6 < float(np.ptp(e.evaluate(np.linspace(0, 1, 400)))) < 10e-6
    assert sym.sun_planet == fl.sun_planet  # the drive stiffness is the same in both couplings
    with pytest.raises(ValueError, match="coupling"):
        dynamics_at_wear(d, st, coupling="both")


def test_jacobian_with_flanks_is_the_derivative():
    st = worn_state()
    d = replace(dynamics_at_wear(ReducerDynamics(), st, coupling="flanks"))
    op = OperatingPoint(0.3)
    p = symmetric_parameters(d, op)
    e = sym_excitation_at(d, 0.37)
    rng = np.random.default_rng(5)
    for x_sp, x_rp in ((2.9, -2.6), (-2.4, 2.8)):  # drive / coast contact on each mesh
        y = rng.normal(size=8) * 0.1 + np.array([0, 0, x_sp, 0, x_rp, 0, 0, 0])
        J = np.empty((8, 8))
        sym_jacobian(y, e, p, J)
        assert np.allclose(J, sym_fd(y, e, p), rtol=1e-7, atol=1e-7)
    pg, q = general_parameters(d, op)
    ex = gen_excitation_at(d, 0.37)
    yg = rng.normal(size=12) * 0.1
    yg[2] = 6.0
    yg[6::2] = [2.9, -2.5, 1.5]
    Jg = np.empty((12, 12))
    gen_jacobian(yg, ex, pg, q, Jg)
    assert np.allclose(Jg, gen_fd(yg, ex, pg, q), rtol=1e-7, atol=1e-7)


def test_general_equals_symmetric_with_flanks_on_in_phase_planets():
    """Planets meshing in phase (phase_cycles 0): the general model's right-hand side on an
    in-phase state is the symmetric one, with the flank data on both."""
    from sim_core.dynamics.params import PlanetMesh

    st = worn_state()
    base = dynamics_at_wear(ReducerDynamics(), st, coupling="flanks")
    d = replace(base, planets=tuple(PlanetMesh(phase_cycles=0.0) for _ in range(3)))
    op = OperatingPoint(0.3)
    p = symmetric_parameters(d, op)
    pg, q = general_parameters(d, op)
    ph = 0.21
    e = sym_excitation_at(d, ph)
    ex = gen_excitation_at(d, ph)
    assert np.allclose(ex[6:, 0], e[4:], rtol=0, atol=0)
    om = op.omega_m
    for y in (np.array([0.2, 0.1, 2.3, -0.4, 1.7, 0.3, 0.2, -0.05]),
              np.array([0.2, 0.1, -2.3, -0.4, -2.9, 0.3, 0.2, -0.05])):
        yg = sym_to_general(y, 3, ex[2, 0], om * ex[3, 0], ex[4, 0], om * ex[5, 0])
        r = np.array(sym_rhs(y, e, p))
        rg = np.empty(12)
        gen_rhs(yg, ex, pg, q, rg)
        assert np.allclose(rg[[0, 1, 4, 5]], r[[0, 1, 6, 7]], rtol=1e-12, atol=1e-12)
        assert np.allclose(rg[7::2], r[3], rtol=1e-12)


def test_bad_flank_input_names_the_parameter():
    with pytest.raises(ParameterError, match="mean_m"):
        ProfileErrorSeries(2e-3)
    with pytest.raises(ParameterError, match="amplitudes_m"):
        ProfileErrorSeries(0.0, (-1e-6,), (0.0,))
    with pytest.raises(ParameterError, match="coast_stiffness"):
        MeshFlanks(coast_stiffness=1e8)
    with pytest.raises(ParameterError, match="flanks"):
        ReducerDynamics(flanks=MeshFlanks())
