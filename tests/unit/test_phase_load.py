"""The dynamic load by mesh phase and flank, and the wear under it (issue #13, item 3;
sim_core.mesh.phase_load): sums that add up to the chunk's mean force, the profile points
mapped to the phase at which they are in contact, and Archard wear that is the scalar-load
wear for a constant load and nothing where the mesh carries nothing."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.stepper import Stepper
from sim_core.mesh.geometry import mesh_geometry, planet_mesh_phases
from sim_core.mesh.params import WearParams
from sim_core.mesh.phase_load import flank_load_sums, load_on_path, phase_of_path
from sim_core.mesh.wear import initial_wear_state, nominal_mesh_load, simulate_wear, wear_rates

PSET = ReducerDynamics().pset


def test_sums_by_bin_and_flank():
    k = np.array([0, 1, 2, 3, 0, 1, 2, 3])
    f = np.array([1.0, -2.0, 3.0, 0.0, 5.0, -1.0, 0.0, -4.0])
    sums, cnt = flank_load_sums(f, k, 4)
    assert np.array_equal(sums[0], [6.0, 0.0, 3.0, 0.0]) and np.array_equal(sums[1], [0.0, 3.0, 0.0, 4.0])
    assert np.array_equal(cnt, [2, 2, 2, 2])
    # a planet half a period behind reads its force in the bin 2 later
    s2, _ = flank_load_sums(np.c_[f, f], k, 4, (0.0, 0.5))
    assert np.array_equal(s2[0], sums[0] + np.roll(sums[0], 2))


@pytest.mark.parametrize("model", ["symmetric", "general"])
def test_chunk_flank_loads_add_up_to_the_mean_force(model):
    """mean(max(F, 0)) - mean(max(-F, 0)) = mean(F): the per-phase sums of a chunk give its
    mean mesh force exactly; at a point with back-flank contact (0.25) the coast row is not 0."""
    st = Stepper(ReducerDynamics(), OperatingPoint(0.25), IntegrationSettings(), model=model)
    st.advance_periods(300)
    c = st.advance_periods(50)
    n = st.settings.steps_per_period
    for sums, mean in ((c.sun_planet_flank_load_sum_n, c.mean_sun_planet_force_n),
                       (c.planet_ring_flank_load_sum_n, c.mean_planet_ring_force_n)):
        assert sums.shape == (2, n)
        assert (sums[0].sum() - sums[1].sum()) / c.flank_load_count.sum() == pytest.approx(mean, rel=1e-10)
    assert c.sun_planet_flank_load_sum_n[1].max() > 0  # back-flank impacts at Omega_m = 0.25
    assert c.flank_load_count.sum() == 50 * n * (1 if model == "symmetric" else PSET.n_planets)


def test_pitch_point_at_phase_zero():
    g = mesh_geometry(PSET.sun_planet)
    assert phase_of_path(g, [g.s_pitch])[0] == pytest.approx(0.0, abs=1e-12)
    assert phase_of_path(g, [g.s_pitch + 0.25 * g.base_pitch])[0] == pytest.approx(0.25)
    # pairs one base pitch apart are in contact at the same instant
    s = np.linspace(g.s_start, g.s_end - g.base_pitch, 7)
    assert np.allclose(phase_of_path(g, s), phase_of_path(g, s + g.base_pitch))


def test_constant_phase_load_is_the_scalar_load():
    W = nominal_mesh_load(PSET, 1000 / 3)
    for st in (initial_wear_state(PSET), simulate_wear(PSET, [2e12])[-1]):
        r0, _ = wear_rates(PSET, st, WearParams())
        r1, _ = wear_rates(PSET, st, WearParams(), phase_load_n={"sun_planet": np.full(40, W),
                                                                  "planet_ring": np.full(40, W)})
        for k in r0:
            assert np.array_equal(r0[k], r1[k]), k


def test_no_wear_where_the_mesh_carries_nothing():
    """Load only in the first half of the mesh cycle: the profile points in contact during the
    other half do not wear; the unworn mesh's wear is linear in the load (no gaps yet)."""
    W = nominal_mesh_load(PSET, 1000 / 3)
    st = initial_wear_state(PSET)
    n = 200
    half = np.where(np.arange(n) < n // 2, 2 * W, 0.0)
    r_half, _ = wear_rates(PSET, st, WearParams(), phase_load_n={"sun_planet": half, "planet_ring": half})
    r_full, _ = wear_rates(PSET, st, WearParams())
    g = mesh_geometry(PSET.sun_planet)
    tau = phase_of_path(g, st.sun_planet.s)
    off = (tau > 0.5 + 0.02) & (tau < 1 - 0.02)
    on = (tau > 0.02) & (tau < 0.5 - 0.02)
    assert np.all(r_half["sun"][off] == 0) and np.all(r_half["sun"][on] > 0)
    assert np.allclose(r_half["sun"][on], 2 * r_full["sun"][on], rtol=1e-9)
    gr = mesh_geometry(PSET.planet_ring)
    tau_r = phase_of_path(gr, st.planet_ring.s, planet_mesh_phases(PSET)["gamma_rs"])
    assert np.all(r_half["ring"][(tau_r > 0.52) & (tau_r < 0.98)] == 0)


def test_bad_phase_load_is_refused():
    g = mesh_geometry(PSET.sun_planet)
    with pytest.raises(ValueError, match="phase_load"):
        load_on_path(g, [g.s_pitch], [-1.0, 2.0])


def test_coast_load_wears_the_coast_flanks_as_the_drive_load_the_drive_flanks():
    """Unworn standard teeth are mirror-symmetric: a constant coast load W wears the sun's and
    the ring's back flanks, and the planet's flanks in coast contact, exactly as a constant
    drive load W wears the drive flanks; no drive load, no drive wear."""
    W = nominal_mesh_load(PSET, 1000 / 3)
    st = initial_wear_state(PSET)
    n = 64
    coast = {m: np.vstack([np.zeros(n), np.full(n, W)]) for m in ("sun_planet", "planet_ring")}
    drive = {m: np.vstack([np.full(n, W), np.zeros(n)]) for m in ("sun_planet", "planet_ring")}
    rc, _ = wear_rates(PSET, st, WearParams(), phase_load_n=coast)
    rd, _ = wear_rates(PSET, st, WearParams(), phase_load_n=drive)
    assert np.all(rc["sun"] == 0) and np.all(rc["ring"] == 0)
    np.testing.assert_allclose(rc["sun_coast"], rd["sun"], rtol=1e-12)
    np.testing.assert_allclose(rc["ring_coast"], rd["ring"], rtol=1e-12)
    np.testing.assert_allclose(rc["planet_ring_flank_coast"], rd["planet_sun_flank"], rtol=1e-12)
    np.testing.assert_allclose(rc["planet_sun_flank_coast"], rd["planet_ring_flank"], rtol=1e-12)
    assert "sun_coast" not in rd  # no coast load: the coast flanks are not touched


def test_a_planet_flank_carries_the_wear_of_both_meshes():
    """Drive then coast: the planet's sun-side flank is worn by the sun (drive) and by the
    ring (coast); its wear by radius is the sum, and it thins the planet in both meshes."""
    from sim_core.mesh.wear import advance_wear

    W = nominal_mesh_load(PSET, 1000 / 3)
    n = 64
    both = {m: np.vstack([np.full(n, W), np.full(n, 0.5 * W)]) for m in ("sun_planet", "planet_ring")}
    st = advance_wear(PSET, initial_wear_state(PSET), 1e11, phase_load_n=both, n_blocks=2)
    assert st.has_coast_wear
    f = st.gear_flanks(PSET)
    g_sp, g_rp = mesh_geometry(PSET.sun_planet), mesh_geometry(PSET.planet_ring)
    r = g_sp.radius_driven(st.sun_planet.s)
    direct = st.sun_planet.flank(g_sp, "driven").at(r) + st.planet_ring_coast.flank(g_rp, "driver").at(r)
    np.testing.assert_allclose(f["planet_sun_side"].at(r), direct, rtol=1e-12, atol=1e-18)
    summ = st.summary()
    for m in ("sun_planet", "planet_ring"):
        assert summ[m]["coast_driver_max_m"] > 0 and summ[m]["coast_driven_max_m"] > 0
    sw = st.stiffness_wear(PSET)
    assert np.array_equal(sw["sun_planet"][0][1].depth, f["sun_coast"].depth)
    assert np.array_equal(sw["planet_ring"][1][1].depth, f["ring_coast"].depth)
    # more cycles, more wear on every flank (monotone)
    st2 = advance_wear(PSET, st, 1e11, phase_load_n=both, n_blocks=2)
    for a, b in ((st.sun_planet.driver, st2.sun_planet.driver), (st.sun_planet_coast.driver, st2.sun_planet_coast.driver),
                 (st.planet_ring_coast.driven, st2.planet_ring_coast.driven)):
        assert np.all(b >= a) and np.any(b > a)


def test_a_block_of_two_speeds_wears_as_the_two_blocks_worn_apart():
    """Issue #20, item 6: wear accrues per mesh cycle.  A wear block of a slow chunk (below
    Omega_m 0.062 the period has 2^m x 200 steps) and a fast one must wear the flanks as
    the two chunks' blocks worn apart, each for its own mesh cycles: with no wear gap the
    Archard rate is linear in the per-phase load, so the block's mesh-cycle mean load gives
    sum_j rate(mean_j) P_j exactly.  Counting steps instead (the old weighting) would give
    the slow chunk 2^m times its share."""
    from sim_core.mesh.phase_load import FlankLoadBlock

    dyn = ReducerDynamics()
    w_slow, w_fast = 0.03, 0.25
    st = Stepper(dyn, OperatingPoint(w_slow, 150.0), IntegrationSettings())
    s = st.scales.sun_speed_rad_s(1.0)
    from sim_core.dynamics.schedule import OperatingSchedule

    slow = st.follow(OperatingSchedule((0.0, 100.0), (w_slow * s, w_slow * s), (150.0, 150.0)), 6)
    n_slow = st.steps_total // 6
    assert n_slow >= 2 * st.settings.steps_per_period  # the slow periods are refined
    fast = Stepper(dyn, OperatingPoint(w_fast, 150.0), IntegrationSettings()).advance_periods(10)
    block, parts = FlankLoadBlock(), []
    for c in (slow, fast):
        block.add(c.sun_planet_flank_load_sum_n, c.planet_ring_flank_load_sum_n, c.flank_load_count)
        one = FlankLoadBlock()
        one.add(c.sun_planet_flank_load_sum_n, c.planet_ring_flank_load_sum_n, c.flank_load_count)
        parts.append((one.means(), c.periods))
        assert one.mesh_cycles == pytest.approx(c.periods, rel=1e-12)  # one count per mesh cycle
    assert block.mesh_cycles == pytest.approx(16.0, rel=1e-12)
    state, wp = initial_wear_state(PSET), WearParams()
    together, _ = wear_rates(PSET, state, wp, phase_load_n=block.means())
    apart = [wear_rates(PSET, state, wp, phase_load_n=m)[0] for m, _ in parts]
    for flank, rate in together.items():
        expect = sum(a.get(flank, np.zeros_like(rate)) * p for a, (_, p) in zip(apart, parts))  # no coast load: no coast rate
        np.testing.assert_allclose(rate * 16.0, expect, rtol=1e-9, atol=1e-12 * np.max(np.abs(expect)))
    # the step-count weighting differs measurably: the slow chunk would count n_slow / 200 times
    cnt = [c.flank_load_count * (n_slow / 200 if c is slow else 1.0) for c in (slow, fast)]
    biased = (slow.sun_planet_flank_load_sum_n * (n_slow / 200) + fast.sun_planet_flank_load_sum_n) / (cnt[0] + cnt[1])
    assert np.max(np.abs(biased - block.means()["sun_planet"])) > 0.05 * np.max(block.means()["sun_planet"])


@pytest.mark.parametrize("n", [4, 8, 6, 10, 13])
def test_every_bin_counts_one_mesh_cycle_per_period_whatever_the_steps(n):
    """Eq. PL1 for any step count n >= n_bins, a multiple of the bins or not: two periods of a
    constant force F give a count of 2 and a mean of F in every bin."""
    k = np.tile(np.arange(n), 2)
    sums, cnt = flank_load_sums(np.full(2 * n, 3.0), k, 4, steps_per_period=n)
    np.testing.assert_allclose(cnt, 2.0, rtol=1e-12)
    np.testing.assert_allclose(sums[0] / cnt, 3.0, rtol=1e-12)
    with pytest.raises(ValueError, match="steps_per_period = 3 is invalid: allowed >= n_bins = 4"):
        flank_load_sums(np.ones(3), np.arange(3), 4, steps_per_period=3)
    with pytest.raises(ValueError, match="phase_index is invalid"):
        flank_load_sums(np.ones(2), np.array([0, n]), 4, steps_per_period=n)


def test_the_compiled_sums_are_the_bincounts_bit_for_bit():
    """flank_load_sums' one-pass kernel against the numpy formulation it replaced (six
    bincounts per planet): the same sums in the same order, so the same bits."""
    import numpy as np

    from sim_core.mesh.phase_load import flank_load_sums

    def bincounts(f, k, n_bins, ph, n):
        per_bin = np.bincount(np.arange(n) * n_bins // n, minlength=n_bins)
        b0 = k * n_bins // n
        w = 1.0 / per_bin[b0]
        sums, count = np.zeros((2, n_bins)), np.zeros(n_bins)
        for j in range(f.shape[1]):
            b = (b0 - np.floor(ph[j] * n_bins + 0.5 + 1e-9).astype(np.int64)) % n_bins
            sums[0] += np.bincount(b, w * np.maximum(f[:, j], 0.0), n_bins)
            sums[1] += np.bincount(b, w * np.maximum(-f[:, j], 0.0), n_bins)
            count += np.bincount(b, w, n_bins)
        return sums, count

    rng = np.random.default_rng(7)
    for n, n_bins, planets in ((200, 200, 3), (400, 200, 3), (800, 200, 1), (200, 64, 5)):
        f = rng.normal(100.0, 300.0, (37 * n, planets))
        k = np.tile(np.arange(n), 37)
        ph = np.concatenate([[0.0], rng.random(planets - 1) * 3.0 - 1.0])  # phases beyond [0, 1) too
        got, want = flank_load_sums(f, k, n_bins, ph, n), bincounts(f, k, n_bins, ph, n)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]), (n, n_bins, planets)
