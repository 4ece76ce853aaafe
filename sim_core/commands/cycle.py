"""``wear-reducer cycle``: one in-wheel reducer's operating point along a FASTSim drive cycle.

Registered through the ``wear_reducer.commands`` entry point (pyproject.toml), so that it
appears once the project is installed (scripts/setup.sh) and FASTSim stays optional.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

from sim_core.commands.common import (
    add_gearset_arguments,
    add_output_arguments,
    emit_json,
    gearset_from_args,
    table_row,
)
from sim_core.vehicle.drive_cycle import SHIPPED_CYCLES, VEHICLE_ALIASES, DriveCycleSpec, run_drive_cycle

if TYPE_CHECKING:
    import argparse

    from sim_core.vehicle.drive_cycle import DriveCycleTrace


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "cycle",
        help="a vehicle's drive cycle (FASTSim) as the operating point of one in-wheel reducer",
        description="Runs FASTSim 3.1.0 for a shipped battery-electric vehicle on UDDS, HWFET or a CSV cycle "
        "(time_s, speed_m_s or speed_km_h, optional grade; docs/drive-cycle.md) and prints, per driven wheel, "
        "top speed, peak motor speed and torque, regeneration share of time and energy, the mesh frequency "
        "range and the limits FASTSim states.",
    )
    p.add_argument("--vehicle", default="zoe",
                   help=f"alias ({', '.join(VEHICLE_ALIASES)}) or FASTSim vehicle name (default zoe)")
    p.add_argument("--cycle", default="udds", help=f"{' / '.join(SHIPPED_CYCLES)} or FILE.csv (default udds)")
    p.add_argument("--repeat", type=int, default=1, help="drive the cycle N times back to back (default 1)")
    add_gearset_arguments(p)
    add_output_arguments(p)
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    spec = DriveCycleSpec(a.vehicle, a.cycle, a.repeat, gearset_from_args(a))
    try:
        trace = run_drive_cycle(spec)
    except ImportError as exc:
        print(f"wear-reducer cycle: {exc}", file=sys.stderr)
        return 2
    out = trace.summary()
    if a.plot:
        _plot(trace, a.plot)
        out["plot"] = a.plot
    if a.json:
        emit_json(out)
    else:
        _print_table(out)
    return 0


_ROWS: tuple[tuple[str, str, float, str], ...] = (
    ("duration [s]", "duration_s", 1.0, ".0f"),
    ("distance [km]", "distance_km", 1.0, ".3f"),
    ("driven wheels", "n_driven_wheels", 1.0, "d"),
    ("wheel radius [m]", "wheel_radius_m", 1.0, ".5f"),
    ("reducer ratio 1 + Zr/Zs", "ratio", 1.0, ".3f"),
    ("top speed [km/h]", "top_speed_km_h", 1.0, ".1f"),
    ("peak motor speed [rpm]", "peak_motor_speed_rpm", 1.0, ".0f"),
    ("peak motor torque, drive [N m]", "peak_drive_motor_torque_nm", 1.0, ".1f"),
    ("peak motor torque, regeneration [N m]", "peak_regen_motor_torque_nm", 1.0, ".1f"),
    ("peak wheel power, drive [kW]", "peak_drive_wheel_power_w", 1e-3, ".2f"),
    ("peak wheel power, regeneration [kW]", "peak_regen_wheel_power_w", 1e-3, ".2f"),
    ("wheel energy net / drive / regeneration [MJ]", "", 0.0, ""),
    ("regeneration share of time", "regen_share_of_time", 1.0, ".3f"),
    ("regeneration share of energy (regen / drive)", "regen_share_of_energy", 1.0, ".3f"),
    ("mesh frequency max [Hz]", "mesh_frequency_max_hz", 1.0, ".0f"),
    ("Omega_m max (paper's model)", "omega_m_max", 1.0, ".4f"),
    ("motor power limit [kW]", "motor_power_limit_w", 1e-3, ".1f"),
    ("motor torque limit, adhesion [N m]", "motor_torque_limit_nm", 1.0, ".1f"),
    ("base speed, power meets adhesion [km/h]", "base_speed_km_h", 1.0, ".1f"),
    ("peak share of the torque limit", "peak_share_of_torque_limit", 1.0, ".3f"),
)


def _print_table(out: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"{out['vehicle']} on {out['cycle']} x{out['repeat']}: one in-wheel reducer", show_header=True)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    for label, key, scale, fmt in _ROWS:
        if not key:
            table_row(t, label, f"{out['wheel_energy_net_j'] / 1e6:.3f} / {out['wheel_energy_drive_j'] / 1e6:.3f} / "
                           f"{out['wheel_energy_regen_j'] / 1e6:.3f}")
        elif fmt == "d":
            table_row(t, label, f"{int(out[key])}")
        else:
            table_row(t, label, format(out[key] * scale, fmt))
    Console().print(t)


def _plot(trace: DriveCycleTrace, path: str) -> None:
    from sim_core.figures import pyplot  # lazy: start-up time

    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(trace.time_s, trace.vehicle_speed_m_s * 3.6, lw=1)
    axes[0].set_ylabel("speed [km/h]")
    axes[1].plot(trace.time_s, trace.motor_speed_rad_s * 30.0 / 3.141592653589793, lw=1)
    axes[1].set_ylabel("motor [rpm]")
    axes[2].plot(trace.time_s, trace.motor_torque_nm, lw=1)
    axes[2].axhline(0.0, color="k", lw=0.5)
    axes[2].set_ylabel("motor torque [N m]")
    axes[2].set_xlabel("time [s]")
    axes[0].set_title(f"{trace.vehicle_name}, {trace.cycle_name} x{trace.repeat}: one in-wheel reducer")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
