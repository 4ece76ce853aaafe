"""``wear-reducer wear``: Archard wear depth profiles of all flanks of the planetary set."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from sim_core.commands.common import (
    add_gearset_arguments,
    add_output_arguments,
    add_wear_arguments,
    emit_json,
    gearset_from_args,
    table_row,
    wear_params_from_args,
)
from sim_core.mesh.backlash import worn_backlash
from sim_core.mesh.geometry import mesh_geometry
from sim_core.mesh.wear import simulate_wear

if TYPE_CHECKING:
    import argparse

    from sim_core.mesh.params import PlanetarySet
    from sim_core.mesh.wear import WearState


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "wear",
        help="wear depth profiles after N mesh cycles",
        description="Archard wear (Eq. 11) along the profiles of the sun, both planet flanks and the "
        "ring, with load sharing and Hertz pressure recomputed from the worn profile in blocks. "
        "Cycles are mesh cycles of one planet mesh (f_m = Z_r f_carrier); each tooth's own contact "
        "count is reported too.",
    )
    add_gearset_arguments(p)
    add_wear_arguments(p)
    p.add_argument("--cycles", type=float, nargs="+", default=[2e10, 2e11, 2e12],
                   help="mesh-cycle checkpoints (default 2e10 2e11 2e12)")
    p.add_argument("--backlash-um", type=float, default=5.0,
                   help="initial half backlash b [um] for the worn-backlash report (default 5 = b_d)")
    p.add_argument("--profiles", action="store_true", help="with --json: include the depth profiles")
    add_output_arguments(p)
    p.set_defaults(func=run)


FLANKS = [
    ("sun", "sun_planet", "driver"),
    ("planet_sun_flank", "sun_planet", "driven"),
    ("planet_ring_flank", "planet_ring", "driver"),
    ("ring", "planet_ring", "driven"),
]


def flank_profiles(pset: PlanetarySet, state: WearState) -> dict[str, dict[str, np.ndarray]]:
    """Pressure angle [deg] and wear depth [m] of each flank's active profile."""
    geo = {"sun_planet": mesh_geometry(pset.sun_planet), "planet_ring": mesh_geometry(pset.planet_ring)}
    out = {}
    for flank, mesh, role in FLANKS:
        g = geo[mesh]
        mw = getattr(state, mesh)
        ang = g.pressure_angle_driver(mw.s) if role == "driver" else g.pressure_angle_driven(mw.s)
        out[flank] = {"pressure_angle_deg": np.degrees(ang), "depth_m": getattr(mw, role)}
    return out


def run(a: argparse.Namespace) -> int:
    pset = gearset_from_args(a)
    wp = wear_params_from_args(a)
    states = simulate_wear(pset, sorted(a.cycles), wp)
    b = a.backlash_um * 1e-6
    rows = []
    for st in states:
        row: dict[str, Any] = {
            "mesh_cycles": st.mesh_cycles,
            "contacts_per_tooth": st.contacts(pset),
            "summary": st.summary(),
            "backlash_half_m": worn_backlash(b, st),
        }
        if a.profiles:
            row["profiles"] = flank_profiles(pset, st)
        rows.append(row)
    out = {"wear_coefficient_m2_per_n": wp.coefficient_m2_per_n, "sun_torque_nm": wp.sun_torque_nm, "states": rows}
    if a.plot:
        plot_profiles(pset, states, a.plot)
        out["plot"] = a.plot
    if a.json:
        emit_json(out)
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"Archard wear, k_w = {wp.coefficient_m2_per_n:.3g} m^2/N, T_s = {wp.sun_torque_nm:.4g} N m")
    for col in ("mesh cycles", "flank", "contacts/tooth", "mean depth [um]", "max depth [um]"):
        t.add_column(col, justify="right")
    for st, row in zip(states, rows):
        prof = flank_profiles(pset, st)
        for flank, _, _ in FLANKS:
            d = prof[flank]["depth_m"]
            table_row(t, f"{st.mesh_cycles:.3g}", flank, f"{row['contacts_per_tooth'][flank]:.3g}",
                      f"{np.mean(d) * 1e6:.4f}", f"{np.max(d) * 1e6:.4f}")
        bl = row["backlash_half_m"]
        table_row(t, "", "half backlash b+h [um]", "",
                  f"sp {bl['sun_planet'] * 1e6:.3f}", f"rp {bl['planet_ring'] * 1e6:.3f}")
    Console().print(t)
    return 0


def plot_profiles(pset: PlanetarySet, states: list[WearState], path: str) -> None:
    from sim_core.figures import pyplot  # lazy: start-up time

    plt = pyplot()

    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for ax, (flank, mesh, _) in zip(axes.flat, FLANKS):
        for st in states:
            p = flank_profiles(pset, st)[flank]
            ax.plot(p["pressure_angle_deg"], p["depth_m"] * 1e6, label=f"{st.mesh_cycles:.0e} cycles")
        ax.set_title(f"{flank.replace('_', ' ')} ({mesh.replace('_', '-')} mesh)")
        ax.set_xlabel("pressure angle at contact point [deg]")
        ax.set_ylabel("wear depth [um]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
