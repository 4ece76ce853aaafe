"""Arguments shared by subcommands: the gear set in the usual gear units, and output."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from sim_core.mesh.params import Gear, Material, PlanetarySet, WearParams

if TYPE_CHECKING:
    import argparse

    from rich.progress import TaskID
    from rich.table import Table

    from sim_core.dynamics.params import IntegrationSettings, ReducerDynamics


def add_gearset_arguments(p: argparse.ArgumentParser) -> None:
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


def add_wear_arguments(p: argparse.ArgumentParser) -> None:
    w = p.add_argument_group("wear")
    w.add_argument("--wear-coefficient", type=float, default=WearParams().coefficient_m2_per_n,
                   help="Archard coefficient k = K/H [m^2/N] (default %(default).3g, calibrated on Table 5)")
    w.add_argument("--sun-torque", type=float, default=WearParams().sun_torque_nm,
                   help="sun torque [N m] setting the mesh load (default 1000/3)")
    w.add_argument("--blocks", type=int, default=WearParams().n_blocks,
                   help="blocks of Eq. 11 between wear checkpoints (default %(default)s)")


def add_output_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print machine-readable JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write a figure to FILE.png")


def gearset_from_args(a: argparse.Namespace) -> PlanetarySet:
    mat = Material(a.youngs_pa, a.poisson)
    common = dict(module_m=a.module_mm * 1e-3, face_width_m=a.face_width_mm * 1e-3,
                  pressure_angle_deg=a.pressure_angle_deg, material=mat)

    def bore(d_mm: float | None) -> float | None:
        return None if d_mm is None else 0.5 * d_mm * 1e-3

    return PlanetarySet(
        sun=Gear(a.zs, bore_radius_m=bore(a.sun_bore_mm), **common),
        planet=Gear(a.zp, bore_radius_m=bore(a.planet_bore_mm), **common),
        ring=Gear(a.zr, internal=True, bore_radius_m=bore(a.ring_rim_mm), **common),
        n_planets=a.planets,
    )


def wear_params_from_args(a: argparse.Namespace) -> WearParams:
    return replace(WearParams(), coefficient_m2_per_n=a.wear_coefficient,
                   sun_torque_nm=a.sun_torque, n_blocks=a.blocks)


def _jsonable(x: Any) -> Any:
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


def emit_json(obj: Any) -> None:
    json.dump(_jsonable(obj), sys.stdout, indent=2)
    sys.stdout.write("\n")


def table_row(table: Table, *cells: object) -> None:
    """Add a rich table row with the cells' brackets shown literally (units like [N/m])."""
    from rich.markup import escape

    table.add_row(*(escape(str(c)) for c in cells))


def add_dynamics_arguments(p: argparse.ArgumentParser) -> None:
    """The torsional model's parameters; defaults read from the dataclasses (the paper's Table 3)."""
    from sim_core.dynamics.params import OperatingPoint, ReducerDynamics  # lazy: start-up time
    from sim_core.paper import K_PLANET_RING_N_PER_M, K_SUN_PLANET_N_PER_M  # lazy: start-up time

    d, op = ReducerDynamics(), OperatingPoint()
    g = p.add_argument_group("dynamic model (defaults: the paper's Table 3)")
    g.add_argument("--motor-torque", type=float, default=op.motor_torque_nm,
                   help=f"sun torque Tm [N m] (default {op.motor_torque_nm:g})")
    g.add_argument("--wheel-torque", type=float, default=op.wheel_torque_nm,
                   help=f"wheel load Tw [N m] (default {op.wheel_torque_nm:g})")
    g.add_argument("--k-sp", type=float, default=K_SUN_PLANET_N_PER_M,
                   help="mean sun-planet stiffness [N/m] (TVMS shape scaled)")
    g.add_argument("--k-rp", type=float, default=K_PLANET_RING_N_PER_M, help="mean planet-ring stiffness [N/m]")
    g.add_argument("--constant-stiffness", action="store_true", help="time-invariant mesh stiffness")
    g.add_argument("--backlash", type=float, default=d.backlash.sun_planet,
                   help=f"dimensionless backlash b/b_d of both meshes (default {d.backlash.sun_planet:g})")
    g.add_argument("--te", type=float, default=d.transmission_error.amplitude,
                   help=f"transmission error E/b_d (default {d.transmission_error.amplitude:g})")
    g.add_argument("--damping-ratio", type=float, default=d.damping_ratio,
                   help=f"mesh damping ratio (default {d.damping_ratio:g})")
    g.add_argument("--k-ms", type=float, default=d.shafts.k_ms_nm_per_rad,
                   help=f"motor-sun shaft [N m/rad] (default {d.shafts.k_ms_nm_per_rad:g})")
    g.add_argument("--k-cw", type=float, default=d.shafts.k_cw_nm_per_rad,
                   help=f"carrier-wheel shaft [N m/rad] (default {d.shafts.k_cw_nm_per_rad:g})")


def dynamics_from_args(a: argparse.Namespace) -> ReducerDynamics:
    from sim_core.dynamics.params import (
        Backlash,
        ReducerDynamics,
        Shafts,
        StiffnessSeries,
        TransmissionError,
        paper_stiffness,
    )  # lazy: start-up time

    if a.constant_stiffness:
        sp, rp = StiffnessSeries.constant(a.k_sp), StiffnessSeries.constant(a.k_rp)
    else:
        sp0, rp0 = paper_stiffness()
        sp, rp = sp0.scaled(a.k_sp), rp0.scaled(a.k_rp)
    return ReducerDynamics(sun_planet=sp, planet_ring=rp, damping_ratio=a.damping_ratio,
                           transmission_error=TransmissionError(a.te), backlash=Backlash(a.backlash, a.backlash),
                           shafts=replace(Shafts(), k_ms_nm_per_rad=a.k_ms, k_cw_nm_per_rad=a.k_cw))


def add_integration_arguments(p: argparse.ArgumentParser, transient: int = 800, record: int = 200) -> None:
    g = p.add_argument_group("integration")
    g.add_argument("--transient-periods", type=int, default=transient, help=f"dropped periods (default {transient})")
    g.add_argument("--periods", type=int, default=record, help=f"recorded periods (default {record})")
    g.add_argument("--steps-per-period", type=int, default=200, help="RK4 steps per excitation period (default 200)")


def settings_from_args(a: argparse.Namespace) -> IntegrationSettings:
    from sim_core.dynamics.params import IntegrationSettings  # lazy: start-up time

    return IntegrationSettings(steps_per_period=a.steps_per_period, transient_periods=a.transient_periods,
                               record_periods=a.periods)


class Progress:
    """A rich progress bar as a callable(done, total), shown only on a terminal-ish stderr."""

    def __init__(self, description: str, enabled: bool = True) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, TimeRemainingColumn
        from rich.progress import Progress as _P

        self._p = _P("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                     TimeRemainingColumn(), console=Console(stderr=True), disable=not enabled, transient=False)
        self._desc = description
        self._task: TaskID | None = None

    def __enter__(self) -> Progress:
        self._p.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        return self._p.__exit__(*exc)

    def __call__(self, done: int, total: int) -> None:
        if self._task is None:
            self._task = self._p.add_task(self._desc, total=total)
        self._p.update(self._task, completed=done, total=total)
