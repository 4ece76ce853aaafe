"""Geometry against textbook closed forms (the implementation intersects circles in the plane)."""

import math

import numpy as np
import pytest

from sim_core.mesh.geometry import mesh_geometry, planet_mesh_phases, tooth_half_angle
from sim_core.mesh.params import Gear, MeshPair, PlanetarySet
from sim_core.validate import ParameterError


def contact_ratio_textbook(z1, z2, m, alpha_deg, internal=False):
    """eps = [sqrt(ra1^2 - rb1^2) +/- sqrt(ra2^2 - rb2^2) -/+ a sin(alpha)] / (pi m cos(alpha))."""
    al = math.radians(alpha_deg)
    r1, r2 = z1 * m / 2, z2 * m / 2
    rb1, rb2 = r1 * math.cos(al), r2 * math.cos(al)
    ra1 = r1 + m
    if internal:
        ra2, a = r2 - m, r2 - r1
        num = math.sqrt(ra1**2 - rb1**2) - math.sqrt(ra2**2 - rb2**2) + a * math.sin(al)
    else:
        ra2, a = r2 + m, r1 + r2
        num = math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - a * math.sin(al)
    return num / (math.pi * m * math.cos(al))


@pytest.mark.parametrize("z1,z2", [(48, 24), (24, 48), (20, 40), (18, 100), (30, 30), (17, 17)])
@pytest.mark.parametrize("alpha", [20.0, 25.0])
def test_external_contact_ratio(z1, z2, alpha):
    m = 2.5e-3
    try:
        geom = mesh_geometry(MeshPair(Gear(z1, module_m=m, pressure_angle_deg=alpha),
                                      Gear(z2, module_m=m, pressure_angle_deg=alpha)))
    except ParameterError:
        pytest.skip("interference for this pair")
    assert geom.contact_ratio == pytest.approx(contact_ratio_textbook(z1, z2, m, alpha), rel=1e-12)


@pytest.mark.parametrize("z1,z2", [(24, 96), (20, 80), (30, 72), (24, 60)])
def test_internal_contact_ratio(z1, z2):
    m = 3e-3
    geom = mesh_geometry(MeshPair(Gear(z1, module_m=m), Gear(z2, module_m=m, internal=True)))
    assert geom.contact_ratio == pytest.approx(contact_ratio_textbook(z1, z2, m, 20.0, internal=True), rel=1e-12)


def test_paper_set_geometry(pset):
    sp, rp = mesh_geometry(pset.sun_planet), mesh_geometry(pset.planet_ring)
    assert sp.center_distance == pytest.approx(0.090) and rp.center_distance == pytest.approx(0.090)
    assert sp.contact_ratio == pytest.approx(1.6747, abs=1e-4)
    assert rp.contact_ratio == pytest.approx(1.8871, abs=1e-4)
    # Pitch point: both profiles at the standard pressure angle.
    for g in (sp, rp):
        assert math.degrees(g.pressure_angle_driver(g.s_pitch)) == pytest.approx(20.0, abs=1e-9)
        assert math.degrees(g.pressure_angle_driven(g.s_pitch)) == pytest.approx(20.0, abs=1e-9)


def test_single_double_zones(pset):
    g = mesh_geometry(pset.sun_planet)
    z = g.zone_boundaries()
    # The single zone is one base pitch shorter than the path at each end.
    assert z["single_start"]["s_m"] == pytest.approx(g.s_end - g.base_pitch)
    assert z["single_end"]["s_m"] == pytest.approx(g.s_start + g.base_pitch)
    # The paper's "16 and 24 degrees" cannot occur: the sun's single zone is 19.2-21.3 deg.
    assert z["single_start"]["driver_pressure_angle_deg"] == pytest.approx(19.16, abs=0.01)
    assert z["single_end"]["driver_pressure_angle_deg"] == pytest.approx(21.31, abs=0.01)
    s = np.linspace(g.s_start, g.s_end, 2001)
    n = g.pairs_in_contact(s)
    assert set(np.unique(n)) == {1, 2}
    # Fraction of the path in double contact: 2 (eps - 1) / eps.
    eps = g.contact_ratio
    assert np.mean(n == 2) == pytest.approx(2 * (eps - 1) / eps, abs=2e-3)


def test_interference_is_reported():
    # External: 17 teeth are just below the rack limit 2/sin^2(20 deg) = 17.1, so a
    # near-rack mating gear reaches below the pinion's base circle.
    with pytest.raises(ParameterError) as ei:
        mesh_geometry(MeshPair(Gear(17), Gear(3000)))
    assert ei.value.name == "driven.teeth" and "interference" in str(ei.value)
    # Internal: an 18-tooth pinion in a 60-tooth ring.
    with pytest.raises(ParameterError) as ei:
        mesh_geometry(MeshPair(Gear(18), Gear(60, internal=True)))
    assert ei.value.name == "driven.teeth" and "interference" in str(ei.value)


def test_tooth_thickness_at_pitch_circle_is_half_pitch():
    for z, internal in ((24, False), (48, False), (96, True)):
        g = Gear(z, internal=internal)
        psi = float(tooth_half_angle(g, g.pitch_radius))
        assert 2 * psi * g.pitch_radius == pytest.approx(math.pi * g.module_m / 2, rel=1e-12)


def test_mesh_phasing():
    ph = planet_mesh_phases(PlanetarySet())
    assert ph["in_phase"] and ph["gamma_rs"] == 0.5  # Z_p = 24 is even
    odd = planet_mesh_phases(PlanetarySet(sun=Gear(45), planet=Gear(25), ring=Gear(95, internal=True), n_planets=4))
    assert odd["gamma_rs"] == 0.0
    assert odd["gamma_s"] == pytest.approx([0.0, 0.25, 0.5, 0.75])
    # Assembly condition (Z_s + Z_r)/N integer: ring and sun phases of each planet coincide.
    uneven = planet_mesh_phases(PlanetarySet(sun=Gear(20), planet=Gear(25), ring=Gear(70, internal=True)))
    assert uneven["gamma_s"] == pytest.approx([0.0, 2 / 3, 1 / 3])
    assert uneven["gamma_r"] == pytest.approx(uneven["gamma_s"])
