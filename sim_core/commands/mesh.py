"""``wear-reducer mesh``: geometry and TVMS of the planetary set or of one gear pair."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sim_core.commands.common import (
    add_gearset_arguments,
    add_output_arguments,
    add_wear_arguments,
    emit_json,
    gearset_from_args,
    table_row,
    wear_params_from_args,
)
from sim_core.mesh.geometry import MeshGeometry, mesh_geometry, planet_mesh_phases
from sim_core.mesh.params import Gear, Material, MeshPair, WearParams
from sim_core.mesh.stiffness import MeshStiffness, mesh_stiffness
from sim_core.mesh.transmission_error import transmission_error_report
from sim_core.mesh.wear import advance_wear, initial_wear_state

if TYPE_CHECKING:
    import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "mesh",
        help="geometry and time-varying mesh stiffness (healthy or worn)",
        description="Geometry (radii, contact path, contact ratio, single/double zones) and the "
        "time-varying mesh stiffness by the potential energy method: mean, range and Fourier "
        "harmonics (Eq. 47), and the worn mesh's transmission error per mesh and flank (unloaded, and "
        "loaded at the nominal mesh load).  By default the planetary set's two meshes; --pair Z1 Z2 for one "
        "external pair (or --pair Z1 Z2 --internal for a pinion in a ring).  Units: teeth, mm, "
        "deg, Pa; results in SI (m, N/m, rad).",
    )
    add_gearset_arguments(p)
    add_wear_arguments(p)
    p.add_argument("--pair", nargs=2, type=int, metavar=("Z1", "Z2"), default=None,
                   help="one gear pair: driver Z1 drives Z2 (uses --module-mm etc.; no wear)")
    p.add_argument("--internal", action="store_true", help="with --pair: Z2 is an internal gear")
    p.add_argument("--cycles", type=float, default=0.0,
                   help="mesh cycles of wear before the stiffness is computed (planetary set only)")
    p.add_argument("--points", type=int, default=400, help="phases per mesh cycle (default 400)")
    p.add_argument("--harmonics", type=int, default=5, help="Fourier harmonics reported (default 5)")
    add_output_arguments(p)
    p.set_defaults(func=run)


def _geometry_dict(geom: MeshGeometry) -> dict[str, Any]:
    m = geom.mesh
    gears = {}
    for role, g in (("driver", m.driver), ("driven", m.driven)):
        gears[role] = {
            "teeth": g.teeth, "internal": g.internal,
            "pitch_radius_m": g.pitch_radius, "base_radius_m": g.base_radius,
            "tip_radius_m": g.tip_radius, "root_radius_m": g.root_radius,
            "bore_radius_m": g.bore_radius_m,
        }
    return {
        "gears": gears,
        "center_distance_m": geom.center_distance,
        "line_of_action_t1t2_m": geom.t1t2,
        "contact_path_m": [geom.s_start, geom.s_end],
        "base_pitch_m": geom.base_pitch,
        "contact_ratio": geom.contact_ratio,
        "zones": geom.zone_boundaries(),
    }


def _stiffness_dict(ms: MeshStiffness, n_harm: int) -> dict[str, Any]:
    mean, amp, ph = ms.harmonics(n_harm)
    return {
        "mean_n_per_m": mean, "min_n_per_m": float(ms.k.min()), "max_n_per_m": float(ms.k.max()),
        "harmonics": {"amplitude_n_per_m": amp, "phase_rad": ph, "reference": "pitch-point passage"},
        "pitch_phase": ms.pitch_phase,
    }


def run(a: argparse.Namespace) -> int:
    if not a.cycles >= 0:
        raise ValueError(f"--cycles = {a.cycles} is invalid: allowed >= 0 mesh cycles")
    if a.points < 16:
        raise ValueError(f"--points = {a.points} is invalid: allowed >= 16")
    if a.pair is not None:
        mat = Material(a.youngs_pa, a.poisson)
        kw = dict(module_m=a.module_mm * 1e-3, face_width_m=a.face_width_mm * 1e-3,
                  pressure_angle_deg=a.pressure_angle_deg, material=mat)
        mesh = MeshPair(Gear(a.pair[0], **kw), Gear(a.pair[1], internal=a.internal, **kw), "pair")
        results: dict[str, tuple[MeshGeometry, MeshStiffness, MeshStiffness | None]] = {
            "pair": (mesh_geometry(mesh), mesh_stiffness(mesh, a.points), None)}
        extra: dict[str, Any] = {}
    else:
        pset = gearset_from_args(a)
        wp: WearParams = wear_params_from_args(a)
        state = advance_wear(pset, initial_wear_state(pset, wp.n_profile_points), a.cycles, wp) if a.cycles > 0 else None
        sw = state.stiffness_wear(pset) if state is not None else None
        results = {}
        for name, mesh in (("sun_planet", pset.sun_planet), ("planet_ring", pset.planet_ring)):
            ms = mesh_stiffness(mesh, a.points, *(sw[name] if sw else ((None, None), (None, None))))
            healthy = mesh_stiffness(mesh, a.points) if sw else None
            results[name] = (mesh_geometry(mesh), ms, healthy)
        extra = {"mesh_cycles": a.cycles, "phases": planet_mesh_phases(pset)}
        if state is not None:
            extra["wear"] = state.summary()
        extra["transmission_error"] = transmission_error_report(pset, state, wp.sun_torque_nm, a.harmonics, a.points)

    out = dict(extra)
    for name, (geom, ms, healthy) in results.items():
        out[name] = {"geometry": _geometry_dict(geom), "stiffness": _stiffness_dict(ms, a.harmonics)}
        if healthy is not None:
            out[name]["stiffness"]["healthy_mean_n_per_m"] = healthy.mean
    if a.plot:
        _plot(results, a.plot)
        out["plot"] = a.plot
    if a.json:
        emit_json(out)
    else:
        _print_table(out, results)
    return 0


def _print_table(out: dict[str, Any], results: dict[str, tuple[MeshGeometry, MeshStiffness, MeshStiffness | None]]) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    for name, (_geom, _ms, healthy) in results.items():
        t = Table(title=f"{name.replace('_', '-')} mesh", show_header=True)
        t.add_column("quantity")
        t.add_column("value", justify="right")
        g = out[name]["geometry"]
        table_row(t, "teeth driver / driven", f"{g['gears']['driver']['teeth']} / {g['gears']['driven']['teeth']}")
        table_row(t, "centre distance [mm]", f"{g['center_distance_m'] * 1e3:.3f}")
        table_row(t, "contact ratio", f"{g['contact_ratio']:.4f}")
        for k, z in g["zones"].items():
            table_row(t, f"{k}: driver / driven pressure angle [deg]",
                      f"{z['driver_pressure_angle_deg']:.2f} / {z['driven_pressure_angle_deg']:.2f}")
        st = out[name]["stiffness"]
        table_row(t, "mean stiffness [N/m]", f"{st['mean_n_per_m']:.4e}")
        if healthy is not None:
            table_row(t, "healthy mean [N/m]", f"{st['healthy_mean_n_per_m']:.4e}")
        table_row(t, "min / max [N/m]", f"{st['min_n_per_m']:.3e} / {st['max_n_per_m']:.3e}")
        for u, (am, ph) in enumerate(zip(st["harmonics"]["amplitude_n_per_m"], st["harmonics"]["phase_rad"]), 1):
            table_row(t, f"harmonic {u}: amplitude [N/m], phase [rad]", f"{am:.3e}, {ph:+.3f}")
        con.print(t)
    if "phases" in out:
        ph = out["phases"]
        con.print(f"mesh phase ring vs sun mesh gamma_rs = {ph['gamma_rs']}, planets in phase: {ph['in_phase']}")
    if "wear" in out:
        w = out["wear"]
        con.print(f"after {out['mesh_cycles']:.3g} mesh cycles: mean gap sun-planet "
                  f"{w['sun_planet']['gap_mean_m'] * 1e6:.3f} um, planet-ring {w['planet_ring']['gap_mean_m'] * 1e6:.3f} um")
    if "transmission_error" in out:
        te = out["transmission_error"]
        for name in ("sun_planet", "planet_ring"):
            for fl, d in te[name].items():
                con.print(f"transmission error {name.replace('_', '-')} {fl}: unloaded mean / peak-to-peak "
                          f"{d['unloaded']['mean_m'] * 1e6:.3f} / {d['unloaded']['peak_to_peak_m'] * 1e6:.3f} um, "
                          f"loaded at {te['load_n']:.0f} N {d['loaded']['mean_m'] * 1e6:.3f} / "
                          f"{d['loaded']['peak_to_peak_m'] * 1e6:.3f} um")


def _plot(results: dict[str, tuple[MeshGeometry, MeshStiffness, MeshStiffness | None]], path: str) -> None:
    from sim_core.figures import pyplot  # lazy: start-up time

    plt = pyplot()

    fig, axes = plt.subplots(len(results), 1, figsize=(7, 3.2 * len(results)), squeeze=False)
    for ax, (name, (geom, ms, healthy)) in zip(axes[:, 0], results.items()):
        if healthy is not None:
            ax.plot(healthy.phase, healthy.k / 1e8, "k--", lw=1, label="healthy")
        ax.plot(ms.phase, ms.k / 1e8, lw=1.5, label="worn" if healthy is not None else "TVMS")
        ax.set_title(f"{name.replace('_', '-')}: mean {ms.mean:.3e} N/m, contact ratio {geom.contact_ratio:.3f}")
        ax.set_xlabel("mesh cycle fraction (0 = pair enters contact)")
        ax.set_ylabel("k [1e8 N/m]")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
