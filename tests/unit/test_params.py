"""Every validation path of the parameter dataclasses names the parameter and its range."""

import math

import numpy as np
import pytest

from sim_core.mesh.params import Gear, Material, MeshPair, PlanetarySet, WearParams
from sim_core.validate import ParameterError


def _raises(fn, name, *range_words):
    with pytest.raises(ParameterError) as ei:
        fn()
    msg = str(ei.value)
    assert ei.value.name == name
    assert name in msg
    for w in range_words:
        assert w in msg, msg
    return ei.value


@pytest.mark.parametrize("teeth", [10, 16, 17.5, "x", True, -3])
def test_tooth_count_external(teeth):
    _raises(lambda: Gear(teeth), "teeth", ">= 17")


def test_tooth_count_accepts_numpy_integer_and_integral_float():
    assert Gear(np.int64(24)).teeth == 24
    assert Gear(24.0).teeth == 24 and isinstance(Gear(24.0).teeth, int)


def test_tooth_count_internal():
    _raises(lambda: Gear(12, internal=True), "teeth", ">= 20")


@pytest.mark.parametrize("m", [0.0, -1e-3, math.nan, math.inf])
def test_module(m):
    _raises(lambda: Gear(24, module_m=m), "module_m")


@pytest.mark.parametrize("b", [0.0, -0.01])
def test_face_width(b):
    _raises(lambda: Gear(24, face_width_m=b), "face_width_m", "(0, 2)")


@pytest.mark.parametrize("a", [5.0, 9.99, 35.1, 60])
def test_pressure_angle(a):
    _raises(lambda: Gear(40, pressure_angle_deg=a), "pressure_angle_deg", "[10, 35]")


@pytest.mark.parametrize("nu", [0.0, 0.5, -0.1, 0.7])
def test_poisson(nu):
    _raises(lambda: Material(poisson_ratio=nu), "poisson_ratio", "(0, 0.5)")


def test_youngs_modulus():
    _raises(lambda: Material(youngs_modulus_pa=0.0), "youngs_modulus_pa")


def test_bore_must_be_inside_root_circle():
    g = Gear(24)
    _raises(lambda: Gear(24, bore_radius_m=g.root_radius * 1.01), "bore_radius_m")
    r = Gear(96, internal=True)
    _raises(lambda: Gear(96, internal=True, bore_radius_m=r.root_radius * 0.99), "bore_radius_m (ring rim outer radius)")


def test_coaxiality():
    _raises(lambda: PlanetarySet(ring=Gear(98, internal=True)), "ring.teeth", "96")


def test_equal_spacing():
    # Zs + Zr = 144 is not divisible by 5.
    _raises(lambda: PlanetarySet(n_planets=5), "n_planets", "divisor")


def test_planets_must_fit():
    # 48/24/96 with 9 planets: equal spacing holds (144/9) but neighbouring tips overlap.
    _raises(lambda: PlanetarySet(n_planets=9), "n_planets", "<= 8")
    assert PlanetarySet(n_planets=8).n_planets == 8


def test_roles_of_gears():
    _raises(lambda: PlanetarySet(ring=Gear(96)), "ring.internal")
    _raises(lambda: PlanetarySet(sun=Gear(48, internal=True)), "sun.internal")


def test_mesh_requires_matching_module_and_angle():
    _raises(lambda: MeshPair(Gear(24), Gear(30, module_m=3e-3)), "driven.module_m")
    _raises(lambda: MeshPair(Gear(24), Gear(30, pressure_angle_deg=25)), "driven.pressure_angle_deg")
    _raises(lambda: MeshPair(Gear(40, internal=True), Gear(60)), "driver.internal")


def test_internal_mesh_tooth_difference():
    _raises(lambda: MeshPair(Gear(30), Gear(36, internal=True)), "driven.teeth", ">= driver.teeth + 10")
    # An internal tip circle inside the base circle (z < 2/(1 - cos 20deg) = 33.2).
    _raises(lambda: Gear(33, internal=True), "teeth", "base circle")


@pytest.mark.parametrize(
    "kw,name",
    [
        ({"coefficient_m2_per_n": -1.0}, "coefficient_m2_per_n"),
        ({"sun_torque_nm": 0.0}, "sun_torque_nm"),
        ({"n_profile_points": 5}, "n_profile_points"),
        ({"n_blocks": 0}, "n_blocks"),
    ],
)
def test_wear_params(kw, name):
    _raises(lambda: WearParams(**kw), name)


def test_paper_defaults(pset):
    assert (pset.sun.teeth, pset.planet.teeth, pset.ring.teeth, pset.n_planets) == (48, 24, 96, 3)
    assert pset.ratio == pytest.approx(3.0)
    assert pset.sun.base_radius == pytest.approx(0.06 * math.cos(math.radians(20)))
    # Table 2's 98.75 mm "base radius" is 1.75 x z m cos(20)/2: not used.
    assert 98.75e-3 / pset.sun.base_radius == pytest.approx(1.75, rel=2e-3)
