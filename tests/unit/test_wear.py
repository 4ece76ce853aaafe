"""Archard wear: pitch-point zero, linearity in cycles, Hertz identities, cycle counting."""

import math
from dataclasses import replace

import numpy as np
import pytest

from sim_core.mesh.backlash import dead_zone, dead_zone_array, dead_zone_slope, worn_backlash
from sim_core.mesh.geometry import mesh_geometry
from sim_core.mesh.params import WearParams
from sim_core.mesh.wear import (
    MeshWear,
    advance_wear,
    calibrate_wear_coefficient,
    contact_state,
    initial_wear_state,
    load_sharing,
    nominal_mesh_load,
    simulate_wear,
    wear_rates,
    worn_mesh_stiffness,
)


def test_no_sliding_and_no_wear_at_the_pitch_point(pset, wear_params):
    for mesh in (pset.sun_planet, pset.planet_ring):
        g = mesh_geometry(mesh)
        s = np.array([g.s_start, g.s_pitch, g.s_end])
        cs = contact_state(g, MeshWear(s, np.zeros(3), np.zeros(3)), 2000.0, wear_params.coefficient_m2_per_n)
        assert cs.sliding_driver[1] == pytest.approx(0.0, abs=1e-18)
        assert cs.sliding_driven[1] == pytest.approx(0.0, abs=1e-18)
        assert abs(cs.dh_driver[1]) < 1e-25 and abs(cs.dh_driven[1]) < 1e-25
        assert np.all(cs.sliding_driver[[0, 2]] > 0)


def test_hertz_contact_identities(pset, wear_params):
    """The elliptical pressure carries the line load, and Archard's integral over the strip
    equals k_w F' |U1 - U2| / U1 (independent of a_H)."""
    g = mesh_geometry(pset.sun_planet)
    st = initial_wear_state(pset)
    load = nominal_mesh_load(pset, wear_params.sun_torque_nm)
    cs = contact_state(g, st.sun_planet, load, wear_params.coefficient_m2_per_n)
    f_line = cs.load_share * load / pset.sun_planet.face_width
    assert np.allclose(0.5 * math.pi * cs.max_pressure * cs.half_width, f_line, rtol=1e-12)
    # Direct Hertz: a^2 = 4 F' R / (pi E*) with E* = E / (2 (1 - nu^2)).
    E, nu = 2.06e11, 0.3
    rho1, rho2 = g.rho_driver(cs.s), g.rho_driven(cs.s)
    R = rho1 * rho2 / (rho1 + rho2)
    assert np.allclose(cs.half_width**2, 4 * f_line * R / (math.pi * E / (2 * (1 - nu**2))), rtol=1e-12)
    u1, u2 = rho1 / pset.sun.base_radius, rho2 / pset.planet.base_radius
    assert np.allclose(cs.dh_driver, wear_params.coefficient_m2_per_n * f_line * np.abs(u1 - u2) / u1, rtol=1e-12)


def test_healthy_load_sharing_is_stiffness_proportional(pset):
    g = mesh_geometry(pset.sun_planet)
    s = np.linspace(g.s_start, g.s_end, 301)
    k = 1e8 * (1 + 0.5 * np.sin(40 * s))
    share = load_sharing(g, s, k, np.zeros_like(s), 2000.0)
    n = g.pairs_in_contact(s)
    assert np.allclose(share[n == 1], 1.0)
    # Two pairs at s and s + p_b share the load in proportion to their stiffness.
    # Pairs whose partner is strictly inside the path (the share jumps at the zone ends).
    i = np.where((s > g.s_start + 1e-9) & (s + g.base_pitch < g.s_end - 1e-4))[0][::20]
    k2 = np.interp(s[i] + g.base_pitch, s, k)
    assert np.allclose(share[i], k[i] / (k[i] + k2), rtol=1e-9)
    # (the partner's share is read off the grid by linear interpolation)
    assert np.allclose(share[i] + np.interp(s[i] + g.base_pitch, s, share), 1.0, rtol=1e-5)


def test_a_gap_larger_than_the_deflection_unloads_the_worn_pair(pset):
    g = mesh_geometry(pset.sun_planet)
    s = np.linspace(g.s_start, g.s_end, 301)
    k = np.full_like(s, 2e8)
    gap = np.where(s < g.s_start + 0.5 * (g.s_end - g.base_pitch - g.s_start), 50e-6, 0.0)  # worn tip-entry region
    share = load_sharing(g, s, k, gap, 2000.0)
    assert np.all(share[gap > 0] == 0.0)
    # Its partner carries all of it.
    i = np.where(gap > 0)[0][:-1]
    assert np.allclose(np.interp(s[i] + g.base_pitch, s, share), 1.0)


def test_wear_is_linear_in_cycles_with_frozen_load_sharing(pset, wear_params):
    st0 = initial_wear_state(pset)
    a = advance_wear(pset, st0, 1e11, wear_params, freeze_load_sharing=True)
    b = advance_wear(pset, st0, 3e11, wear_params, freeze_load_sharing=True)
    for m in ("sun_planet", "planet_ring"):
        for side in ("driver", "driven"):
            assert np.allclose(getattr(getattr(b, m), side), 3 * getattr(getattr(a, m), side), rtol=1e-12, atol=0)


def test_worn_load_sharing_makes_wear_sublinear(pset, wear_params):
    frozen = advance_wear(pset, initial_wear_state(pset), 2e12, wear_params, freeze_load_sharing=True)
    live = advance_wear(pset, initial_wear_state(pset), 2e12, wear_params)
    assert np.mean(live.sun_planet.total) < np.mean(frozen.sun_planet.total)
    assert np.mean(live.sun_planet.total) > 0.8 * np.mean(frozen.sun_planet.total)


def test_wear_profile_shape(pset, wear_params):
    st = simulate_wear(pset, [2e12], wear_params)[-1]
    g = mesh_geometry(pset.sun_planet)
    h = st.sun_planet.driver
    ang = np.degrees(g.pressure_angle_driver(st.sun_planet.s))
    i_pitch = np.argmin(np.abs(ang - 20.0))
    # Minimum near the pitch point, most wear at root and tip.
    assert h[i_pitch] < 0.1 * h.max()
    assert h[0] > 5 * h[i_pitch] and h[-1] > 5 * h[i_pitch]
    # Jumps at the single/double contact boundaries (load share 1/2 -> 1).
    z = g.zone_boundaries()
    for key in ("single_start", "single_end"):
        j = np.searchsorted(st.sun_planet.s, z[key]["s_m"])
        assert abs(h[j] - h[j - 1]) > 3 * abs(h[j - 1] - h[j - 2])


def test_default_coefficient_reproduces_its_calibration(pset, wear_params):
    """Calibration target: mean sun-planet gap h_s + h_p = 5 um after 2e12 mesh cycles
    (Table 5: b_bar 1 -> 2 with b_d = 5 um); tolerance 1 %."""
    st = advance_wear(pset, initial_wear_state(pset), 2e12, wear_params)
    assert np.mean(st.sun_planet.total) == pytest.approx(5e-6, rel=0.01)
    # Physically plausible depths for an m = 2.5 mm tooth: micrometres, not millimetres.
    for m in (st.sun_planet, st.planet_ring):
        assert 0 < m.total.max() < 20e-6


def test_contacts_per_tooth_by_brute_force(pset):
    """Count tooth passages over one carrier revolution by stepping the kinematics."""
    zs, zp, zr, n = pset.sun.teeth, pset.planet.teeth, pset.ring.teeth, pset.n_planets
    theta_c = np.linspace(0, 2 * np.pi, 200001) + 1e-7  # off integer tooth boundaries
    theta_s = pset.ratio * theta_c  # ring fixed
    counts = {"sun": 0, "ring": 0, "planet": 0}
    for j in range(n):
        psi = 2 * np.pi * j / n + theta_c
        # Which sun tooth faces planet j; which ring tooth; which planet tooth faces the sun.
        sun_tooth = np.floor((theta_s - psi) * zs / (2 * np.pi))
        ring_tooth = np.floor(psi * zr / (2 * np.pi))
        counts["sun"] += np.count_nonzero(np.diff(sun_tooth))
        counts["ring"] += np.count_nonzero(np.diff(ring_tooth))
    planet_rel = (zr / zp) * theta_c  # planet spin relative to the carrier
    counts["planet"] = np.count_nonzero(np.diff(np.floor(planet_rel * zp / (2 * np.pi))))
    mesh_cycles = zr  # per carrier revolution, per planet mesh
    cpm = pset.contacts_per_mesh_cycle()
    assert counts["sun"] / zs == pytest.approx(cpm["sun"] * mesh_cycles)
    assert counts["ring"] / zr == pytest.approx(cpm["ring"] * mesh_cycles)
    assert counts["planet"] / zp == pytest.approx(cpm["planet_sun_flank"] * mesh_cycles)


def test_stiffness_falls_and_backlash_grows_with_cycles(pset, wear_params):
    states = simulate_wear(pset, [0, 2e10, 2e11, 2e12, 2e13], wear_params)
    ks = [worn_mesh_stiffness(pset, st, 200) for st in states]
    for i in (0, 1):
        means = [k[i].mean for k in ks]
        assert all(b < a for a, b in zip(means, means[1:]))
    bl = [worn_backlash(5e-6, st)["sun_planet"] for st in states]
    assert bl[0] == 5e-6 and all(b > a for a, b in zip(bl, bl[1:]))
    assert bl[3] == pytest.approx(5e-6 + np.mean(states[3].sun_planet.total))


def test_load_override_scales_wear(pset, wear_params):
    st0 = initial_wear_state(pset)
    r1, _ = wear_rates(pset, st0, wear_params, load_n=1000.0)
    r2, _ = wear_rates(pset, st0, wear_params, load_n=2000.0)
    # Archard: depth per contact proportional to load (a_H cancels in the strip integral).
    assert np.allclose(r2["sun"], 2 * r1["sun"], rtol=1e-10)


def test_bad_cycle_input(pset):
    with pytest.raises(ValueError, match="cycles"):
        advance_wear(pset, initial_wear_state(pset), -1.0)
    with pytest.raises(ValueError, match="checkpoints"):
        simulate_wear(pset, [2e11, 2e10])


def test_dead_zone():
    x = np.array([-3.0, -1.0, -0.5, 0.0, 0.5, 1.0, 3.0])
    expect = np.array([-2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0])
    assert np.array_equal(dead_zone_array(x, 1.0), expect)
    assert [dead_zone(v, 1.0) for v in x] == list(expect)
    assert [dead_zone_slope(v, 1.0) for v in x] == [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    with pytest.raises(ValueError, match="b_m"):
        worn_backlash(-1.0, None)


def test_table4_calibration_implies_implausible_wear(pset, wear_params):
    """Tables 4 and 5 cannot share one k_w: the Table 4 coefficient (-5.5 % stiffness at 2e12)
    gives wear ~700 um deep and b_bar ~140 instead of 2."""
    from sim_core.mesh.wear import TABLE4_COEFFICIENT_M2_PER_N
    p = replace(wear_params, coefficient_m2_per_n=TABLE4_COEFFICIENT_M2_PER_N)
    st = advance_wear(pset, initial_wear_state(pset), 2e12, p)
    k0 = worn_mesh_stiffness(pset, initial_wear_state(pset), 200)[0].mean
    k1 = worn_mesh_stiffness(pset, st, 200)[0].mean
    assert 1 - k1 / k0 == pytest.approx(1 - 3.612 / 3.824, abs=0.005)
    assert np.mean(st.sun_planet.total) > 100 * 5e-6
    assert TABLE4_COEFFICIENT_M2_PER_N / wear_params.coefficient_m2_per_n > 100


def test_calibration_finds_the_default(pset):
    kw = calibrate_wear_coefficient(pset, "gap", 5e-6, 2e12, WearParams(n_blocks=10), rtol=1e-2)
    assert kw == pytest.approx(WearParams().coefficient_m2_per_n, rel=0.03)
