"""The reducer model against an independent absolute-angle formulation (docs/model.md)."""

from dataclasses import replace

import numpy as np
import pytest
from jacobians import gen_fd, sym_fd

from sim_core.dynamics.equations import gen_jacobian, gen_rhs, sym_jacobian, sym_rhs, sym_row, sym_to_general
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.models.general import general_parameters
from sim_core.dynamics.models.symmetric import symmetric_parameters
from sim_core.dynamics.params import (
    Backlash,
    OperatingPoint,
    ReducerDynamics,
    Shafts,
    StiffnessSeries,
    TransmissionError,
)
from sim_core.dynamics.scaling import scales
from sim_core.dynamics.tables import gen_excitation_at, sym_excitation_at

KS, KR = 3.824e8, 7.922e8


def linear_dyn(**kw):
    """Constant stiffness, no backlash, no transmission error, no damping."""
    d = ReducerDynamics(sun_planet=StiffnessSeries.constant(KS), planet_ring=StiffnessSeries.constant(KR),
                        damping_ratio=0.0, transmission_error=TransmissionError(0.0), backlash=Backlash(0.0, 0.0),
                        shafts=Shafts(c_ms_nms_per_rad=0.0, c_cw_nms_per_rad=0.0))
    return replace(d, **kw)


def absolute_model(d, n_planets_lumped=None):
    """Independent formulation: absolute angles (m, s, c, p_1..N, w), mass and
    stiffness matrices, and the map G to the relative line displacements."""
    ps = d.pset
    inn = d.inertias.resolved(ps)
    N = ps.n_planets
    Rs, Rp = ps.sun.base_radius, ps.planet.base_radius
    Rc = ps.carrier_radius * np.cos(np.radians(ps.sun.pressure_angle_deg))
    nq = 4 + N
    im, i_s, ic, iw = 0, 1, 2, 3 + N
    M = np.diag([inn["motor_kg_m2"], inn["sun_kg_m2"], inn["carrier_kg_m2"] + N * inn["planet_mass_kg"] * ps.carrier_radius**2]
                + [inn["planet_kg_m2"]] * N + [inn["wheel_kg_m2"]])
    K = np.zeros((nq, nq))
    rows = []

    def spring(g, k):
        nonlocal K
        K += k * np.outer(g, g)

    g = np.zeros(nq); g[im], g[i_s] = 1, -1
    spring(g, d.shafts.k_ms_nm_per_rad); rows.append(("ms", Rs * g))
    g = np.zeros(nq); g[ic], g[iw] = 1, -1
    spring(g, d.shafts.k_cw_nm_per_rad); rows.append(("cw", Rc * g))
    for j in range(N):
        gs = np.zeros(nq); gs[i_s], gs[3 + j], gs[ic] = Rs, -Rp, -Rc
        gr = np.zeros(nq); gr[3 + j], gr[ic] = Rp, -Rc
        spring(gs, KS); spring(gr, KR)
        rows.append((f"sp{j}", gs)); rows.append((f"rp{j}", gr))
    return M, K, dict(rows)


def test_kinematics_rigid_body_mode_has_no_deflection():
    M, K, G = absolute_model(linear_dyn())
    # rigid rotation: carrier 1, sun 3 (1 + Zr/Zs), planets 3 (absolute, opposite sense), motor 3, wheel 1
    phi = np.array([3.0, 3.0, 1.0, 3.0, 3.0, 3.0, 1.0])
    assert np.allclose(K @ phi, 0, atol=1e-6 * np.abs(K).max())
    for g in G.values():
        assert abs(g @ phi) < 1e-15


def _abs_frequencies(d):
    M, K, _ = absolute_model(d)
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    assert abs(w2[0]) < 1e-6 * w2[-1]  # the rigid-body mode
    return np.sqrt(w2[1:])


def _rel_frequencies(J, wd):
    pos = np.arange(0, J.shape[0], 2)
    A = -J[np.ix_(pos + 1, pos)]
    return np.sort(np.sqrt(np.linalg.eigvals(A).real)) * wd


def test_natural_frequencies_general_equal_absolute():
    d = linear_dyn()
    s = scales(d)
    p, q = general_parameters(d, OperatingPoint(0.25, 0.0, 0.0))
    ex = gen_excitation_at(d, 0.0)
    m = 12
    J = np.empty((m, m))
    y = np.zeros(m)
    y[2], y[6::2] = 2.0, 1.0  # meshes in contact (b = 0: slope 1 for x != 0)
    gen_jacobian(y, ex, p, q, J)
    w_rel = _rel_frequencies(J, s.omega_d)
    w_abs = _abs_frequencies(d)
    assert w_rel.size == w_abs.size == 6
    assert np.allclose(w_rel, w_abs, rtol=1e-10)


def test_natural_frequencies_symmetric_are_the_in_phase_modes():
    d = linear_dyn()
    s = scales(d)
    p = symmetric_parameters(d, OperatingPoint(0.25, 0.0, 0.0))
    J = np.empty((8, 8))
    sym_jacobian(np.array([0, 0, 1.0, 0, 1.0, 0, 0, 0]), np.array(sym_row(KS / s.k_ref, KR / s.k_ref)), p, J)
    w_sym = _rel_frequencies(J, s.omega_d)
    w_abs = _abs_frequencies(d)
    for w in w_sym:  # every symmetric mode is a mode of the full system
        assert np.min(np.abs(w_abs - w)) < 1e-10 * w
    # the remaining two are the N-1 = 2 degenerate planet modes (sum over planets zero)
    rest = [w for w in w_abs if np.min(np.abs(w_sym - w)) > 1e-8 * w]
    assert len(rest) == 2 and rest[0] == pytest.approx(rest[1], rel=1e-8)


def test_accelerations_equal_absolute_formulation():
    """x'' = -W grad V with W = G M^-1 G^T: the relative model is the exact
    transformation of the absolute-angle Lagrangian (general model, N = 3)."""
    d = linear_dyn()
    s = scales(d)
    M, K, G = absolute_model(d)
    rng = np.random.default_rng(1)
    theta = rng.normal(size=7) * 1e-5
    acc_abs = -np.linalg.solve(M, K @ theta)  # rad/s^2
    p, q = general_parameters(d, OperatingPoint(0.25, 0.0, 0.0))
    ex = gen_excitation_at(d, 0.0)
    y = np.zeros(12)
    y[0] = G["ms"] @ theta
    y[4] = G["cw"] @ theta
    y[2] = G["sp0"] @ theta + G["rp0"] @ theta
    for j in range(3):
        y[6 + 2 * j] = G[f"sp{j}"] @ theta
    y /= s.b_d
    dy = np.empty(12)
    gen_rhs(y, ex, p, q, dy)
    scale = s.b_d * s.omega_d**2
    assert dy[1] * scale == pytest.approx(G["ms"] @ acc_abs, rel=1e-9)
    assert dy[5] * scale == pytest.approx(G["cw"] @ acc_abs, rel=1e-9)
    assert dy[3] * scale == pytest.approx((G["sp0"] + G["rp0"]) @ acc_abs, rel=1e-9)
    for j in range(3):
        assert dy[7 + 2 * j] * scale == pytest.approx(G[f"sp{j}"] @ acc_abs, rel=1e-9)


@pytest.mark.parametrize("model", ["symmetric", "general"])
def test_static_equilibrium_closed_form(model):
    d = ReducerDynamics(sun_planet=StiffnessSeries.constant(KS), planet_ring=StiffnessSeries.constant(KR),
                        backlash=Backlash(1.0, 1.2))
    op = OperatingPoint(0.25, 1000.0 / 3.0, 1000.0)
    s = scales(d)
    y = static_equilibrium(d, op, model)
    F = op.motor_torque_nm / (3 * s.R_s)  # equal load sharing over 3 planets [N]
    x_sp = F / KS / s.b_d + 1.0
    x_rp = F / KR / s.b_d + 1.2
    x_ms = s.R_s * op.motor_torque_nm / d.shafts.k_ms_nm_per_rad / s.b_d
    x_cw = s.R_c * op.wheel_torque_nm / d.shafts.k_cw_nm_per_rad / s.b_d
    # the wheel torque is carried by 2 N mesh forces on R_c: balance of the carrier
    assert 3 * 2 * F * s.R_c == pytest.approx(op.wheel_torque_nm)
    if model == "symmetric":
        assert np.allclose(y, [x_ms, 0, x_sp, 0, x_rp, 0, x_cw, 0], rtol=1e-12, atol=1e-13)
    else:
        assert np.allclose(y[[0, 2, 4]], [x_ms, x_sp + x_rp, x_cw], rtol=1e-12)
        assert np.allclose(y[6::2], x_sp, rtol=1e-12)
        assert np.allclose(y[1::2], 0)


def test_jacobians_match_finite_differences():
    d = ReducerDynamics()
    op = OperatingPoint(0.3)
    p = symmetric_parameters(d, op)
    e = sym_excitation_at(d, 0.37)
    rng = np.random.default_rng(3)
    y = rng.normal(size=8) * 2 + np.array([0, 0, 2.5, 0, -2.2, 0, 0, 0])  # both meshes outside the clearance
    J = np.empty((8, 8))
    sym_jacobian(y, e, p, J)
    assert np.allclose(J, sym_fd(y, e, p), rtol=1e-7, atol=1e-7)
    pg, q = general_parameters(d, op)
    ex = gen_excitation_at(d, 0.37)
    yg = rng.normal(size=12)
    yg[2] = 6.0
    yg[6::2] = [2.5, -2.0, 1.5]  # planet 3 sun mesh and the ring meshes outside the clearance
    Jg = np.empty((12, 12))
    gen_jacobian(yg, ex, pg, q, Jg)
    assert np.allclose(Jg, gen_fd(yg, ex, pg, q), rtol=1e-7, atol=1e-7)
    # inside the clearance the mesh contributes no stiffness
    y2 = y.copy(); y2[2] = 0.3
    sym_jacobian(y2, e, p, J)
    assert J[3, 2] == pytest.approx(0.0)


def test_general_rhs_equals_symmetric_rhs_on_in_phase_states():
    d = ReducerDynamics()
    op = OperatingPoint(0.3)
    p = symmetric_parameters(d, op)
    pg, q = general_parameters(d, op)
    ph = 0.21
    e = sym_excitation_at(d, ph)
    ex = gen_excitation_at(d, ph)
    om = op.omega_m
    y = np.array([0.2, 0.1, 2.3, -0.4, 1.7, 0.3, 0.2, -0.05])
    yg = sym_to_general(y, 3, ex[2, 0], om * ex[3, 0], ex[4, 0], om * ex[5, 0])
    r = np.array(sym_rhs(y, e, p))
    rg = np.empty(12)
    gen_rhs(yg, ex, pg, q, rg)
    assert np.allclose(rg[[0, 1, 4, 5]], r[[0, 1, 6, 7]], rtol=1e-13, atol=1e-13)
    assert np.allclose(rg[6::2], r[2]) and np.allclose(rg[7::2], r[3], rtol=1e-13)
    # S'' = X_sp'' + X_rp'' + e_sp'' + e_rp''
    assert rg[3] == pytest.approx(r[3] + r[5] - om**2 * (ex[2, 0] + ex[4, 0]), rel=1e-12)
