"""Transmission error of the worn mesh: healthy zero, uniform-depth shift, load sharing,
the large-load limit, and the end-of-life peak-to-peak (docs/mesh-physics.md, section 4b)."""

import numpy as np
import pytest

from sim_core.mesh.geometry import mesh_geometry
from sim_core.mesh.params import WearParams
from sim_core.mesh.stiffness import FlankWear, mesh_stiffness
from sim_core.mesh.transmission_error import (
    FLANKS,
    MeshFlankWear,
    mesh_flank_wear,
    planetary_transmission_errors,
    solve_approach,
    transmission_error,
    transmission_error_report,
)
from sim_core.mesh.wear import advance_wear, initial_wear_state, load_sharing, nominal_mesh_load

N = 200  # phases per mesh cycle


@pytest.fixture(scope="module")
def worn_2e12(pset):
    return advance_wear(pset, initial_wear_state(pset), 2e12, WearParams())


@pytest.fixture(scope="module")
def load(pset):
    return nominal_mesh_load(pset, WearParams().sun_torque_nm)


def _uniform(gear, d):
    r = np.linspace(gear.root_radius, gear.tip_radius, 50)
    r = np.sort(r)
    return FlankWear(r, np.full_like(r, d))


@pytest.mark.parametrize("mesh", ["sun_planet", "planet_ring"])
@pytest.mark.parametrize("flank", FLANKS)
def test_healthy_unloaded_error_is_zero(pset, mesh, flank):
    geom = mesh_geometry(getattr(pset, mesh))
    te = transmission_error(geom, mesh_flank_wear(pset, None, mesh, flank), flank, N)
    assert np.max(np.abs(te.unloaded)) == 0.0
    # The flank's stiffness is the TVMS of sim_core.mesh.stiffness (the coast flank in reverse time).
    k = mesh_stiffness(geom, N).k
    if flank == "drive":
        np.testing.assert_allclose(te.k, k, rtol=1e-12)
    else:
        h_te, h_k = te.stiffness_harmonics(5), mesh_stiffness(geom, N).harmonics(5)
        assert h_te.mean == pytest.approx(h_k[0], rel=1e-3)
        np.testing.assert_allclose(h_te.amplitudes, h_k[1], rtol=2e-2, atol=1e-3 * h_k[0])


@pytest.mark.parametrize("mesh", ["sun_planet", "planet_ring"])
def test_uniform_depth_shifts_the_unloaded_error_and_softens_the_loaded_one(pset, mesh, load):
    m = getattr(pset, mesh)
    geom = mesh_geometry(m)
    d = 20e-6
    wear = MeshFlankWear(_uniform(m.driver, d), None, _uniform(m.driven, d), None)
    healthy = transmission_error(geom, MeshFlankWear(), "drive", N)
    worn = transmission_error(geom, wear, "drive", N)
    # Unloaded: shifted by both gears' depth (projection factor 1), shape unchanged.
    np.testing.assert_allclose(worn.unloaded, 2 * d, rtol=1e-12)
    hh, hw = healthy.harmonics(5), worn.harmonics(5)
    assert hw.mean - hh.mean == pytest.approx(2 * d, rel=1e-12)
    np.testing.assert_allclose(hw.amplitudes, hh.amplitudes, atol=1e-18)
    # Loaded: the thinned teeth are softer, so the deflection part F/k(tau) grows and
    # changes shape; the STE is still error + F/k (all pairs share the same gap).
    assert np.all(worn.k < healthy.k)
    lh, lw = healthy.loaded(load), worn.loaded(load)
    np.testing.assert_allclose(lw.ste, 2 * d + load / worn.k, rtol=1e-12)
    extra = lw.ste - lh.ste - 2 * d
    assert np.all(extra > 0)
    assert np.ptp(extra) > 1e-3 * np.mean(extra)
    a_h, a_w = lh.harmonics(5).amplitudes, lw.harmonics(5).amplitudes
    assert np.max(np.abs(a_w - a_h)) > 1e-4 * np.max(a_h)


def test_load_sharing_sums_to_the_load_and_matches_the_wear_model(pset, worn_2e12, load):
    te = planetary_transmission_errors(pset, worn_2e12, N)
    for mesh in te:
        for flank in FLANKS:
            for f in (0.1 * load, load, 3 * load):
                ld = te[mesh][flank].loaded(f)
                np.testing.assert_allclose(ld.pair_force.sum(axis=1), f, rtol=1e-12)
                assert np.all(ld.pair_force >= 0)
                assert np.all(ld.loaded_pairs >= 1)
    # Same sharing as sim_core.mesh.wear.load_sharing on the drive flank of the sun mesh.
    geom = mesh_geometry(pset.sun_planet)
    sp = te["sun_planet"]["drive"]
    ld = sp.loaded(load)
    inside = sp.k_pair > 0
    s_all, k_all, e_all = sp.s[inside], sp.k_pair[inside], sp.e_pair[inside]
    order = np.argsort(s_all)
    s_u, idx = np.unique(s_all[order], return_index=True)
    share = load_sharing(geom, s_u, k_all[order][idx], e_all[order][idx], load)
    np.testing.assert_allclose(np.interp(sp.s[inside], s_u, share) * load, ld.pair_force[inside],
                               rtol=2e-2, atol=2e-2 * load)


def test_large_load_tends_to_deflection_plus_error(pset, worn_2e12):
    te = planetary_transmission_errors(pset, worn_2e12, N)["sun_planet"]["drive"]
    big = 1e7  # N: every geometric pair is loaded
    ld = te.loaded(big)
    assert np.all(ld.loaded_pairs == np.sum(te.k_pair > 0, axis=1))
    np.testing.assert_allclose(ld.ste, big / te.k + te.unloaded, rtol=1e-12)
    np.testing.assert_allclose(ld.equivalent_error, te.unloaded, atol=1e-15)
    # Mean STE: the mean deflection F mean(1/k) plus the mean error.  F mean(1/k) exceeds
    # F / k_mean (Jensen) by 6.4 % on this mesh, the single/double-contact alternation.
    assert np.mean(ld.ste) == pytest.approx(big * np.mean(1 / te.k) + np.mean(te.unloaded), rel=1e-12)
    assert 1.0 < np.mean(ld.ste) / (big / np.mean(te.k)) < 1.1
    # At a small load the worn pairs separate and the linear decomposition fails.
    small = te.loaded(1.0)
    assert np.any(small.loaded_pairs < np.sum(te.k_pair > 0, axis=1))
    assert np.max(np.abs(small.equivalent_error - te.unloaded)) > 1e-7


def test_end_of_life_peak_to_peak(pset, worn_2e12):
    """docs/mesh-physics.md: the worn gap varies by about 6 um within a cycle at 2e12; the
    stiffness-weighted error of the sun-planet drive flank measures 6.16 um."""
    te = planetary_transmission_errors(pset, worn_2e12, 400)
    ptp = {(m, f): te[m][f].harmonics(5).peak_to_peak for m in te for f in FLANKS}
    assert 5e-6 < ptp["sun_planet", "drive"] < 7e-6
    assert 1e-6 < ptp["planet_ring", "drive"] < 3e-6
    # The coast flanks are worn only through the planet's other flank.
    assert 0 < ptp["sun_planet", "coast"] < ptp["sun_planet", "drive"]
    h = te["sun_planet"]["drive"].harmonics(5)
    assert 2e-6 < h.amplitudes[0] < 3e-6


def test_coast_wear_swaps_the_flanks(pset, worn_2e12):
    sw = worn_2e12.stiffness_wear(pset)
    for mesh in ("sun_planet", "planet_ring"):
        drive = mesh_flank_wear(pset, worn_2e12, mesh, "drive")
        coast = mesh_flank_wear(pset, worn_2e12, mesh, "coast")
        flat = [w for pair in drive.stiffness_wear for w in pair]
        ref = [w for pair in sw[mesh] for w in pair]
        assert [w is None for w in flat] == [w is None for w in ref]
        assert all(np.array_equal(a.depth, b.depth) and np.array_equal(a.radius, b.radius)
                   for a, b in zip(flat, ref) if a is not None and b is not None)
        sw_drive = drive.swapped()
        for a, b in ((coast.driver_loaded, sw_drive.driver_loaded), (coast.driven_loaded, sw_drive.driven_loaded),
                     (coast.driver_other, drive.driver_loaded), (coast.driven_other, drive.driven_loaded)):
            assert (a is None) == (b is None)
            assert a is None or b is None or np.array_equal(a.depth, b.depth)
    # Unworn back flanks of sun and ring: only the planet's flank errs on the coast side.
    assert mesh_flank_wear(pset, worn_2e12, "sun_planet", "coast").driver_loaded is None
    assert mesh_flank_wear(pset, worn_2e12, "planet_ring", "coast").driven_loaded is None


def test_report_and_bad_input(pset, worn_2e12):
    rep = transmission_error_report(pset, worn_2e12, WearParams().sun_torque_nm, 3, N)
    d = rep["sun_planet"]["drive"]
    assert len(d["unloaded"]["amplitude_m"]) == 3
    assert d["loaded"]["mean_m"] > d["unloaded"]["mean_m"] > 0
    assert "healthy_loaded" in d and "healthy_stiffness" in rep["planet_ring"]["coast"]
    with pytest.raises(ValueError, match="flank"):
        mesh_flank_wear(pset, None, "sun_planet", "back")
    with pytest.raises(ValueError, match="mesh"):
        mesh_flank_wear(pset, None, "sun_ring", "drive")
    with pytest.raises(ValueError, match="load_n"):
        solve_approach(np.ones((2, 2)), np.zeros((2, 2)), 0.0)
    with pytest.raises(ValueError, match="one pair in contact"):
        solve_approach(np.zeros((2, 2)), np.zeros((2, 2)), 1.0)
    with pytest.raises(ValueError, match="n_points"):
        transmission_error(mesh_geometry(pset.sun_planet), n_points=8)


@pytest.mark.parametrize("mesh", ["sun_planet", "planet_ring"])
@pytest.mark.parametrize("ulps", [-4, -1, 1, 4])
def test_a_contact_at_the_end_of_the_path_reads_the_profile_end_whatever_the_rounding(pset, mesh, ulps):
    """Issue #20, item 1: at phase 0 the pair enters at s_start, where the driven contact
    radius is the tip radius computed by hypot(); on one CPU it came out one ulp above the
    profile grid's end and the pair read zero wear (unloaded error 32.1 um for 40).  The
    profile's end is now read within PROFILE_END_RTOL, so radii a few ulps beyond either
    end of the grid give the same error to 1e-12."""
    m = getattr(pset, mesh)
    geom = mesh_geometry(m)
    d = 20e-6
    base = transmission_error(geom, MeshFlankWear(_uniform(m.driver, d), None, _uniform(m.driven, d), None), "drive", N)

    def nudged(gear):
        fw = _uniform(gear, d)
        r = fw.radius.copy()
        for _ in range(abs(ulps)):  # both ends pulled inwards (ulps > 0) or pushed out (< 0)
            r[0] = np.nextafter(r[0], np.inf if ulps > 0 else -np.inf)
            r[-1] = np.nextafter(r[-1], -np.inf if ulps > 0 else np.inf)
        return FlankWear(r, fw.depth)

    te = transmission_error(geom, MeshFlankWear(nudged(m.driver), None, nudged(m.driven), None), "drive", N)
    np.testing.assert_allclose(te.unloaded, 2 * d, rtol=1e-12)
    np.testing.assert_allclose(te.k, base.k, rtol=1e-12)
