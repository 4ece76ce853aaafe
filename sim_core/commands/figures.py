"""``wear-reducer figures``: write the paper-equivalent figures under logs/."""

from __future__ import annotations

from pathlib import Path

from ._common import add_gearset_arguments, add_wear_arguments, gearset_from_args, wear_params_from_args


def register(sub) -> None:
    p = sub.add_parser(
        "figures",
        help="write the paper-equivalent figures (PNG) and a JSON summary",
        description="Group 'mesh': Figures 4-6, 8, 9 (wear depth, sliding distance, load sharing, "
        "TVMS healthy and worn, backlash with wear) and mesh_summary.json.",
    )
    p.add_argument("--group", choices=["mesh"], default="mesh", help="figure group (default mesh)")
    p.add_argument("--out", default="logs/figures", help="output folder (default logs/figures)")
    add_gearset_arguments(p)
    add_wear_arguments(p)
    p.set_defaults(func=run)


def run(a) -> int:
    from rich.console import Console

    from ..figures.mesh_figures import write_mesh_figures

    con = Console()
    with con.status("computing wear, stiffness and figures ..."):
        s = write_mesh_figures(a.out, gearset_from_args(a), wear_params_from_args(a))
    out = Path(a.out)
    for f in sorted(out.glob("fig0*.png")) + [out / "mesh_summary.json"]:
        con.print(f"wrote {f}")
    h = s["healthy_mean_n_per_m"]
    con.print(f"healthy mean stiffness: sun-planet {h['sun_planet']:.4e} N/m "
              f"({s['ratio_to_paper']['sun_planet']:.3f} x paper), planet-ring {h['planet_ring']:.4e} N/m "
              f"({s['ratio_to_paper']['planet_ring']:.3f} x paper)")
    return 0
