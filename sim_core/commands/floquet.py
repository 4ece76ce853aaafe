"""``wear-reducer floquet``: periodic orbits and their Floquet multipliers at one operating point."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sim_core.analysis.floquet import StroboscopicMap, find_periodic_orbits, liouville_determinant
from sim_core.commands.common import (
    add_dynamics_arguments,
    add_integration_arguments,
    add_output_arguments,
    dynamics_from_args,
    emit_json,
    settings_from_args,
    table_row,
)
from sim_core.dynamics.equations import SYM_STATE
from sim_core.dynamics.params import OperatingPoint

if TYPE_CHECKING:
    import argparse

    from sim_core.analysis.floquet import PeriodicOrbit


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "floquet",
        help="periodic orbits (pseudo-fixed points + Newton shooting) and Floquet multipliers",
        description="Coexisting period-m orbits of the stroboscopic map of the symmetric model, found "
        "from pseudo-fixed points traced from the static equilibrium (and extra --seed-periods of "
        "transient), refined by Newton shooting; multipliers are the eigenvalues of the monodromy matrix "
        "from the variational equations.",
    )
    p.add_argument("--omega-m", type=float, default=0.251, help="dimensionless mesh frequency (default 0.251)")
    p.add_argument("--orbit-periods", type=int, nargs="+", default=[1, 2], help="periods m to search (default 1 2)")
    p.add_argument("--trace-periods", type=int, default=400, help="periods traced for pseudo-fixed points")
    add_dynamics_arguments(p)
    add_integration_arguments(p, transient=200, record=1)
    add_output_arguments(p)
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    if any(m < 1 for m in a.orbit_periods):
        raise ValueError(f"--orbit-periods = {a.orbit_periods} is invalid: allowed integers >= 1")
    smap = StroboscopicMap(dynamics_from_args(a), OperatingPoint(a.omega_m, a.motor_torque, a.wheel_torque),
                           settings_from_args(a))
    orbits = find_periodic_orbits(smap, tuple(a.orbit_periods), trace_periods=a.trace_periods,
                                  transient=a.transient_periods)
    out = {"omega_m": a.omega_m, "state_names": list(SYM_STATE), "orbits": []}
    for o in orbits:
        d = o.as_dict()
        d["det_monodromy"] = float(np.linalg.det(o.monodromy))
        d["liouville_det"] = liouville_determinant(smap, o.state, o.period)
        out["orbits"].append(d)
    if a.plot:
        _plot(smap, orbits, a.plot)
        out["plot"] = a.plot
    if a.json:
        emit_json(out)
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"periodic orbits at Omega_m = {a.omega_m}")
    for c in ("period", "stable", "max |multiplier|", "X_sp at phase 0", "residual"):
        t.add_column(c, justify="right")
    for o in orbits:
        table_row(t, o.period, "yes" if o.stable else "no", f"{o.max_multiplier:.4f}", f"{o.state[2]:.4f}", f"{o.residual:.1e}")
    Console().print(t)
    if not orbits:
        Console().print("no periodic orbit converged from the pseudo-fixed points")
    return 0


def _plot(smap: StroboscopicMap, orbits: list[PeriodicOrbit], path: str) -> None:
    from sim_core.figures import pyplot  # lazy: start-up time

    plt = pyplot()

    from sim_core.dynamics.simulate import simulate  # lazy: start-up time

    fig, ax = plt.subplots(1, max(1, len(orbits)), figsize=(5 * max(1, len(orbits)), 4), squeeze=False)
    for axi, o in zip(ax[0], orbits):
        r = simulate(smap.dyn, smap.op, smap.settings, y0=o.state, transient_periods=0, periods=o.period)
        axi.plot(r.X["sp"][:, 0], r.V["sp"][:, 0], lw=1)
        axi.plot(o.state[2], o.state[3], "ro")
        axi.set(xlabel="X_sp", ylabel="X_sp'", title=f"period-{o.period}, max|mu| = {o.max_multiplier:.3f}")
        axi.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
