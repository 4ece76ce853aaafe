"""``wear-reducer figures``: write the paper-equivalent figures under logs/."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from sim_core.commands.common import (
    Progress,
    add_gearset_arguments,
    add_wear_arguments,
    gearset_from_args,
    wear_params_from_args,
)

if TYPE_CHECKING:
    import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "figures",
        help="write the paper-equivalent figures (PNG) and JSON summaries",
        description="Group 'mesh': Figures 4-6, 8, 9 (wear depth, sliding distance, load sharing, TVMS healthy "
        "and worn, backlash with wear) and mesh_summary.json.  Group 'paper': Figures 10-21 (periodic orbits, "
        "responses at 0.251/0.534/0.628, bifurcation diagrams and MLE over Omega_m, wear cases of Table 4, "
        "backlash cases of Table 5) and reproduction_summary.json.  Group 'all': both.",
    )
    p.add_argument("--group", choices=["mesh", "paper", "all"], default="mesh", help="figure group (default mesh)")
    p.add_argument("--out", default="logs/figures", help="output folder (default logs/figures)")
    p.add_argument("--points", type=int, default=500, help="paper: Omega_m grid points (default 500)")
    p.add_argument("--transient-periods", type=int, default=800, help="paper: dropped periods (default 800)")
    p.add_argument("--record-periods", type=int, default=200, help="paper: recorded periods (default 200)")
    p.add_argument("--mle-periods", type=int, default=200, help="paper: tangent-space periods per MLE (default 200)")
    add_gearset_arguments(p)
    add_wear_arguments(p)
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    from rich.console import Console

    con = Console()
    out = Path(a.out)
    if a.points < 2:
        raise ValueError(f"--points = {a.points} is invalid: allowed >= 2")
    pset, wp = gearset_from_args(a), wear_params_from_args(a)
    if a.group in ("mesh", "all"):
        from sim_core.figures.mesh_figures import write_mesh_figures  # lazy: start-up time

        with con.status("mesh physics: wear, stiffness and figures ..."):
            s = write_mesh_figures(out, pset, wp)
        h = s["healthy_mean_n_per_m"]
        con.print(f"healthy mean stiffness: sun-planet {h['sun_planet']:.4e} N/m "
                  f"({s['ratio_to_paper']['sun_planet']:.3f} x paper), planet-ring {h['planet_ring']:.4e} N/m "
                  f"({s['ratio_to_paper']['planet_ring']:.3f} x paper)")
    if a.group in ("paper", "all"):
        from sim_core.figures.paper_figures import write_paper_figures  # lazy: start-up time
        from sim_core.mesh.wear import advance_wear, initial_wear_state  # lazy: start-up time

        state = advance_wear(pset, initial_wear_state(pset, wp.n_profile_points), 2e12, wp)
        with Progress("paper figures 10-21", enabled=sys.stderr.isatty()) as prog:
            s = write_paper_figures(out, a.points, a.transient_periods, a.record_periods, mle_periods=a.mle_periods,
                                    progress=prog, wear_state=state)
        con.print(f"healthy: transitions at Omega_m = {[round(x, 3) for x in s['healthy']['transitions']]}")
    for f in sorted(out.glob("fig*.png")) + sorted(out.glob("*_summary.json")):
        con.print(f"wrote {f}")
    return 0
