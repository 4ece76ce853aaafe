"""Figures 4-6, 8 and 9 of the paper (mesh physics), from sim_core results.

:func:`write_mesh_figures` computes everything once and writes PNGs and a
``mesh_summary.json`` with the numbers quoted in docs/mesh-physics.md.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sim_core.figures import pyplot
from sim_core.mesh.backlash import dead_zone_array, worn_backlash
from sim_core.mesh.geometry import mesh_geometry
from sim_core.mesh.params import PlanetarySet, WearParams
from sim_core.mesh.wear import (
    TABLE4_COEFFICIENT_M2_PER_N,
    advance_wear,
    initial_wear_state,
    simulate_wear,
    wear_rates,
    worn_mesh_stiffness,
)
from sim_core.paper import (
    K_PLANET_RING_N_PER_M,
    K_SUN_PLANET_N_PER_M,
    TABLE4_MEAN_STIFFNESS_N_PER_M,
    TABLE5_BACKLASH,
    WEAR_CHECKPOINTS,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

CHECKPOINTS = WEAR_CHECKPOINTS
PAPER: dict[str, Any] = {"k_sp": K_SUN_PLANET_N_PER_M, "k_rp": K_PLANET_RING_N_PER_M,
                         "table4": TABLE4_MEAN_STIFFNESS_N_PER_M, "table5_bbar": TABLE5_BACKLASH}



def write_mesh_figures(out_dir: str | Path, pset: PlanetarySet | None = None, params: WearParams | None = None,
                       b_d_m: float = 5e-6) -> dict[str, Any]:
    """Write fig04..fig09 PNGs and mesh_summary.json into ``out_dir``; return the summary."""
    plt = pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pset = pset or PlanetarySet()
    params = params or WearParams()
    g_sp = mesh_geometry(pset.sun_planet)
    states = simulate_wear(pset, CHECKPOINTS, params)
    healthy = initial_wear_state(pset, params.n_profile_points)
    _, cs = wear_rates(pset, healthy, params)
    c = cs["sun_planet"]
    ang_sun = np.degrees(g_sp.pressure_angle_driver(c.s))
    ang_pl = np.degrees(g_sp.pressure_angle_driven(c.s))
    zones = g_sp.zone_boundaries()

    def zone_lines(ax: Axes, key: str) -> None:
        for z in ("single_start", "single_end"):
            if z in zones:
                ax.axvline(zones[z][key], color="grey", ls=":", lw=1)

    # Fig. 4: wear depth vs pressure angle, sun and planet (sun-planet pair).
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for st in states:
        ax[0].plot(ang_sun, st.sun_planet.driver * 1e6, label=f"N = {st.mesh_cycles:.0e}")
        ax[1].plot(ang_pl, st.sun_planet.driven * 1e6, label=f"N = {st.mesh_cycles:.0e}")
    for a_, t, key in ((ax[0], "(a) sun gear", "driver_pressure_angle_deg"),
                       (ax[1], "(b) planet gear", "driven_pressure_angle_deg")):
        zone_lines(a_, key)
        a_.set(title=t, xlabel="pressure angle at contact [deg]", ylabel="wear depth [um]")
        a_.legend()
        a_.grid(alpha=0.3)
    fig.suptitle("Fig. 4 equivalent: wear depth, sun-planet pair (dotted: single-contact zone)")
    fig.tight_layout()
    fig.savefig(out / "fig04_wear_depth.png", dpi=120)
    plt.close(fig)

    # Fig. 5: sliding distance per contact.
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(ang_sun, c.sliding_driver * 1e6, label="driving (sun)")
    ax.plot(ang_sun, c.sliding_driven * 1e6, label="driven (planet)")
    zone_lines(ax, "driver_pressure_angle_deg")
    ax.set(title="Fig. 5 equivalent: sliding distance per contact", xlabel="sun pressure angle at contact [deg]",
           ylabel="sliding distance [um]")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fig05_sliding_distance.png", dpi=120)
    plt.close(fig)

    # Fig. 6: load sharing along the profile, healthy and worn.
    _, cs_w = wear_rates(pset, states[-1], params)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(ang_sun, c.load_share, label="healthy")
    ax.plot(ang_sun, cs_w["sun_planet"].load_share, "--", label=f"worn, {states[-1].mesh_cycles:.0e} cycles")
    ax.set(title="Fig. 6 equivalent: load share of a tooth pair", xlabel="sun pressure angle at contact [deg]",
           ylabel="load share [-]", ylim=(0, 1.05))
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fig06_load_sharing.png", dpi=120)
    plt.close(fig)

    # Fig. 8: TVMS of both meshes, healthy and worn.
    tv = {0.0: worn_mesh_stiffness(pset, healthy)}
    for st in states:
        tv[st.mesh_cycles] = worn_mesh_stiffness(pset, st)
    st_t4 = advance_wear(pset, initial_wear_state(pset, params.n_profile_points), CHECKPOINTS[-1],
                         replace(params, coefficient_m2_per_n=TABLE4_COEFFICIENT_M2_PER_N))
    tv_t4 = worn_mesh_stiffness(pset, st_t4)
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for n, pair in tv.items():
        lab = "healthy" if n == 0 else f"N = {n:.0e}"
        for col in (0, 1):
            ax[0, col].plot(pair[col].phase, pair[col].k / 1e8, label=lab)
            if n:
                ax[1, col].plot(pair[col].phase, 100 * (pair[col].k / tv[0.0][col].k - 1), label=lab)
    for col in (0, 1):
        ax[0, col].plot(tv_t4[col].phase, tv_t4[col].k / 1e8, "k--", lw=1,
                        label="N = 2e+12, k_w calibrated on Table 4")
        ax[1, col].plot(tv_t4[col].phase, 100 * (tv_t4[col].k / tv[0.0][col].k - 1), "k--", lw=1,
                        label="Table-4 k_w (wear ~0.7 mm deep)")
    for col, t in ((0, "(a) sun-planet"), (1, "(b) planet-ring")):
        ax[0, col].set(title=t, ylabel="mesh stiffness [1e8 N/m]")
        ax[1, col].set(xlabel="mesh cycle fraction (0 = pair enters contact)", ylabel="change vs healthy [%]")
        ax[1, col].set_yscale("symlog", linthresh=1e-4)
        ax[1, col].set_ylim(-20, 0)
        for r in (0, 1):
            ax[r, col].legend(fontsize=7)
            ax[r, col].grid(alpha=0.3)
    fig.suptitle(f"Fig. 8 equivalent: TVMS with wear (k_w = {params.coefficient_m2_per_n:.3g} m^2/N, Table-5 calibration)")
    fig.tight_layout()
    fig.savefig(out / "fig08_tvms.png", dpi=120)
    plt.close(fig)

    # Fig. 9: backlash function with wear (dimensionless, b = b_d).
    x = np.linspace(-4, 4, 801)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    bl = {0.0: {"sun_planet": b_d_m}}
    for st in states:
        bl[st.mesh_cycles] = worn_backlash(b_d_m, st)
    for n, b in bl.items():
        bb = b["sun_planet"] / b_d_m
        ax.plot(x, dead_zone_array(x, bb), label=("healthy" if n == 0 else f"N = {n:.0e}") + f", b = {bb:.3f}")
    ax.set(title="Fig. 9 equivalent: sun-planet dead zone (x, b in units of b_d = 5 um)",
           xlabel="relative mesh displacement x / b_d", ylabel="f(x) / b_d")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fig09_backlash.png", dpi=120)
    plt.close(fig)

    summary: dict[str, Any] = {
        "wear_coefficient_m2_per_n": params.coefficient_m2_per_n,
        "sun_torque_nm": params.sun_torque_nm,
        "zones_sun_planet": zones,
        "zones_planet_ring": mesh_geometry(pset.planet_ring).zone_boundaries(),
        "contact_ratio": {"sun_planet": g_sp.contact_ratio, "planet_ring": mesh_geometry(pset.planet_ring).contact_ratio},
        "healthy_mean_n_per_m": {"sun_planet": tv[0.0][0].mean, "planet_ring": tv[0.0][1].mean},
        "ratio_to_paper": {"sun_planet": tv[0.0][0].mean / PAPER["k_sp"], "planet_ring": tv[0.0][1].mean / PAPER["k_rp"]},
        "states": [],
        "table4_calibration": {
            "wear_coefficient_m2_per_n": TABLE4_COEFFICIENT_M2_PER_N,
            "mesh_cycles": CHECKPOINTS[-1],
            "stiffness_change": {"sun_planet": tv_t4[0].mean / tv[0.0][0].mean - 1,
                                 "planet_ring": tv_t4[1].mean / tv[0.0][1].mean - 1},
            "wear": st_t4.summary(),
            "backlash_bbar": {k: v / b_d_m for k, v in worn_backlash(b_d_m, st_t4).items()},
        },
    }
    for st in states:
        ksp, krp = tv[st.mesh_cycles]
        n = st.mesh_cycles
        summary["states"].append({
            "mesh_cycles": n,
            "wear": st.summary(),
            "mean_n_per_m": {"sun_planet": ksp.mean, "planet_ring": krp.mean},
            "stiffness_change": {"sun_planet": ksp.mean / tv[0.0][0].mean - 1, "planet_ring": krp.mean / tv[0.0][1].mean - 1},
            "paper_table4_change": {"sun_planet": PAPER["table4"][n][0] / PAPER["k_sp"] - 1,
                                    "planet_ring": PAPER["table4"][n][1] / PAPER["k_rp"] - 1},
            "backlash_bbar": {k: v / b_d_m for k, v in bl[n].items()},
            "paper_table5_bbar": PAPER["table5_bbar"][n],
        })
    (out / "mesh_summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return summary
