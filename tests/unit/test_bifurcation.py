"""Bifurcation diagrams, Poincare sections, continuation, and the Dask path (exact)."""

import numpy as np
import pytest

from sim_core.analysis.bifurcation import bifurcation, coordinate_index, poincare_section
from sim_core.dynamics.coupling import dynamics_at_wear, dynamics_with_means
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.simulate import simulate
from sim_core.dynamics.sweep import sweep

ST = IntegrationSettings(transient_periods=200, record_periods=40)


def test_poincare_section_of_a_sampled_series():
    t = np.linspace(0, 100, 100001)
    x = np.sin(2 * np.pi * t / 2.0)
    p = poincare_section(t, x, 2.0, phase=0.25)
    assert p.shape == (50, 1)
    assert np.allclose(p, 1.0, atol=1e-6)
    with pytest.raises(ValueError, match="phase"):
        poincare_section(t, x, 2.0, phase=1.5)


def test_sweep_poincare_equals_simulated_stroboscopic_samples():
    om = 0.7
    b = bifurcation("omega_m", [om], settings=ST)
    r = simulate(op=OperatingPoint(omega_m=om), settings=ST)
    # sweep samples the start of each recorded period, simulate its end.
    assert np.allclose(b.points[0, 1:], r.poincare[: ST.record_periods - 1], rtol=0, atol=1e-9)


def test_continuation_starts_each_point_from_the_previous_end_state():
    vals = [0.60, 0.62, 0.64]
    up = bifurcation("omega_m", vals, settings=ST, continuation="up")
    assert list(up.direction) == ["up"] * 3
    # Point 2 continued from point 1's end state: same as a sweep started there.
    first = sweep(None, vals[0], ST)
    second = sweep(None, vals[1], ST, y0=first.final_state[:, 0])
    assert np.array_equal(up.points[1], second.poincare[0])
    both = bifurcation("omega_m", vals, settings=ST, continuation="both")
    assert both.points.shape[0] == 6 and list(both.direction[3:]) == ["down"] * 3
    assert np.allclose(both.values[3:], vals[::-1])


@pytest.mark.parametrize("param,values", [("damping_ratio", [0.03, 0.08]), ("transmission_error", [0.5, 1.5]),
                                          ("backlash", [1.0, 2.0])])
def test_other_parameters(param, values):
    b = bifurcation(param, values, op=OperatingPoint(omega_m=0.9), settings=ST)
    assert b.points.shape == (2, ST.record_periods, 8) and np.all(b.status == 0)
    assert not np.allclose(b.points[0], b.points[1])


def test_wear_cycles_parameter(pset):
    from sim_core.mesh.wear import advance_wear, initial_wear_state

    dyn = ReducerDynamics()

    def wear_dyn(cycles):
        return dynamics_at_wear(dyn, advance_wear(pset, initial_wear_state(pset), cycles))

    b = bifurcation("wear_cycles", [0.0, 2e12], op=OperatingPoint(omega_m=0.9), settings=ST, wear_dynamics=wear_dyn)
    assert b.points.shape[0] == 2
    worn = wear_dyn(2e12)
    assert worn.k_ref == dyn.k_ref
    assert worn.backlash.sun_planet == pytest.approx(2.0, abs=0.02)
    assert worn.sun_planet.mean_n_per_m < dyn.sun_planet.mean_n_per_m


def test_table_cases_rescale_the_means():
    base = ReducerDynamics()
    d = dynamics_with_means(base, 3.612e8, 7.691e8, 2.0)
    # One Omega_m axis: the time scale stays the healthy one.
    assert d.k_ref == base.k_ref == pytest.approx(3.824e8)
    assert d.sun_planet.mean_n_per_m == pytest.approx(3.612e8)
    assert d.planet_ring.mean_n_per_m == pytest.approx(7.691e8)
    assert d.backlash.sun_planet == 2.0 and d.backlash.planet_ring == 2.0


def test_bad_arguments():
    with pytest.raises(ValueError, match="parameter"):
        bifurcation("speed", [1.0])
    with pytest.raises(ValueError, match="continuation"):
        bifurcation("omega_m", [0.5], continuation="sideways")
    with pytest.raises(ValueError, match="wear_dynamics"):
        bifurcation("wear_cycles", [1e10])
    with pytest.raises(ValueError, match="coordinate"):
        coordinate_index("X_zz")


def test_dask_local_cluster_equals_local_path():
    distributed = pytest.importorskip("distributed")
    from sim_core.dynamics.distributed import distributed_sweep

    om = np.linspace(0.2, 1.2, 13)
    st = IntegrationSettings(transient_periods=50, record_periods=10)
    local = distributed_sweep(None, om, st)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as cluster:
        remote = distributed_sweep(None, om, st, scheduler=cluster.scheduler_address, chunk_size=4)
    assert np.array_equal(local.poincare, remote.poincare)
    assert np.array_equal(local.final_state, remote.final_state)
    assert np.array_equal(local.grid["omega_m"], remote.grid["omega_m"])
