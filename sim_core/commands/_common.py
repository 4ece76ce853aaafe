"""Arguments shared by subcommands: the gear set in the usual gear units, and output."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace

import numpy as np

from ..params import Gear, Material, PlanetarySet, WearParams


def add_gearset_arguments(p) -> None:
    g = p.add_argument_group("gear set (defaults: the paper's Table 2)")
    g.add_argument("--zs", type=int, default=48, help="sun teeth (default 48)")
    g.add_argument("--zp", type=int, default=24, help="planet teeth (default 24)")
    g.add_argument("--zr", type=int, default=96, help="ring teeth, Zs + 2 Zp (default 96)")
    g.add_argument("--planets", type=int, default=3, help="number of planets (default 3)")
    g.add_argument("--module-mm", type=float, default=2.5, help="module [mm] (default 2.5)")
    g.add_argument("--face-width-mm", type=float, default=25.0, help="face width [mm] (default 25)")
    g.add_argument("--pressure-angle-deg", type=float, default=20.0, help="pressure angle [deg] (default 20)")
    g.add_argument("--youngs-pa", type=float, default=2.06e11, help="Young's modulus E [Pa] (default 2.06e11)")
    g.add_argument("--poisson", type=float, default=0.3, help="Poisson's ratio (default 0.3)")
    g.add_argument("--sun-bore-mm", type=float, default=None,
                   help="sun bore DIAMETER [mm] (default: root diameter / 2, Sainsot h = 2)")
    g.add_argument("--planet-bore-mm", type=float, default=None,
                   help="planet bore DIAMETER [mm] (default: root diameter / 2)")
    g.add_argument("--ring-rim-mm", type=float, default=None,
                   help="ring rim outer DIAMETER [mm] (default: root diameter + 7 modules)")


def add_wear_arguments(p) -> None:
    w = p.add_argument_group("wear")
    w.add_argument("--wear-coefficient", type=float, default=WearParams().coefficient_m2_per_n,
                   help="Archard coefficient k = K/H [m^2/N] (default %(default).3g, calibrated on Table 5)")
    w.add_argument("--sun-torque", type=float, default=WearParams().sun_torque_nm,
                   help="sun torque [N m] setting the mesh load (default 1000/3)")
    w.add_argument("--blocks", type=int, default=WearParams().n_blocks,
                   help="blocks of Eq. 11 between wear checkpoints (default %(default)s)")


def add_output_arguments(p) -> None:
    p.add_argument("--json", action="store_true", help="print machine-readable JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write a figure to FILE.png")


def gearset_from_args(a) -> PlanetarySet:
    mat = Material(a.youngs_pa, a.poisson)
    common = dict(module_m=a.module_mm * 1e-3, face_width_m=a.face_width_mm * 1e-3,
                  pressure_angle_deg=a.pressure_angle_deg, material=mat)

    def bore(d_mm):
        return None if d_mm is None else 0.5 * d_mm * 1e-3

    return PlanetarySet(
        sun=Gear(a.zs, bore_radius_m=bore(a.sun_bore_mm), **common),
        planet=Gear(a.zp, bore_radius_m=bore(a.planet_bore_mm), **common),
        ring=Gear(a.zr, internal=True, bore_radius_m=bore(a.ring_rim_mm), **common),
        n_planets=a.planets,
    )


def wear_params_from_args(a) -> WearParams:
    return replace(WearParams(), coefficient_m2_per_n=a.wear_coefficient,
                   sun_torque_nm=a.sun_torque, n_blocks=a.blocks)


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def emit_json(obj) -> None:
    json.dump(_jsonable(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")


def _row(table, *cells) -> None:
    """Add a rich table row with the cells' brackets shown literally (units like [N/m])."""
    from rich.markup import escape

    table.add_row(*(escape(str(c)) for c in cells))
