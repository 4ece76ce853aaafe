"""``wear-reducer sweep``: bifurcation diagram (and MLE) over one parameter."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

import numpy as np

from sim_core.analysis.bifurcation import PARAMETERS, bifurcation, coordinate_index
from sim_core.analysis.classify import classify
from sim_core.commands.common import (
    Progress,
    add_dynamics_arguments,
    add_integration_arguments,
    add_output_arguments,
    dynamics_from_args,
    emit_json,
    settings_from_args,
)
from sim_core.dynamics.equations import SYM_STATE
from sim_core.dynamics.params import OperatingPoint

if TYPE_CHECKING:
    import argparse

    from sim_core.analysis.bifurcation import Bifurcation


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "sweep",
        help="bifurcation diagram of any coordinate over a parameter, with the MLE",
        description="Poincare (stroboscopic) samples of the symmetric model over a grid of one parameter "
        "(omega_m, backlash, motor_torque_nm, damping_ratio, transmission_error).  omega_m, backlash "
        "and torque grids run as one parallel numba sweep (or on Dask with --scheduler); --continuation "
        "starts each point from the previous end state.  --mle adds the tangent-space exponent per "
        "excitation period, and every point is classified (period-n, quasi-periodic, chaotic).",
    )
    p.add_argument("--param", choices=[x for x in PARAMETERS if x != "wear_cycles"], default="omega_m")
    p.add_argument("--start", type=float, default=0.1, help="first value (default 0.1)")
    p.add_argument("--stop", type=float, default=1.0, help="last value (default 1.0)")
    p.add_argument("--points", type=int, default=200, help="grid points (default 200)")
    p.add_argument("--omega-m", type=float, default=0.251, help="Omega_m when another parameter is swept")
    p.add_argument("--coordinate", nargs="+", default=["X_sp"], help=f"coordinates to report, of {SYM_STATE}")
    p.add_argument("--continuation", choices=["up", "down", "both"], default=None)
    p.add_argument("--mle", action="store_true", help="also the tangent-space MLE per point (omega_m only)")
    p.add_argument("--mle-periods", type=int, default=300, help="periods of the MLE (default 300)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://host:port (default: local)")
    add_dynamics_arguments(p)
    add_integration_arguments(p, transient=800, record=200)
    add_output_arguments(p)
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    if a.points < 1:
        raise ValueError(f"--points = {a.points} is invalid: allowed >= 1")
    if not a.stop > a.start:
        raise ValueError(f"--stop = {a.stop} is invalid: allowed > --start = {a.start}")
    for c in a.coordinate:
        coordinate_index(c)
    if a.mle and a.param != "omega_m":
        raise ValueError("--mle is invalid with --param != omega_m: allowed only for Omega_m sweeps")
    dyn = dynamics_from_args(a)
    op = OperatingPoint(a.omega_m, a.motor_torque, a.wheel_torque)
    st = settings_from_args(a)
    vals = np.linspace(a.start, a.stop, a.points)
    with Progress(f"sweep {a.param}", enabled=not a.json and sys.stderr.isatty()) as prog:
        bif = bifurcation(a.param, vals, dyn, op, st, continuation=a.continuation, scheduler=a.scheduler,
                          progress=prog)
    mle = None
    if a.mle:
        from sim_core.analysis.tangent import benettin_sweep  # lazy: start-up time

        mle = benettin_sweep(dyn, bif.values, st, periods=a.mle_periods, op=op)
    labels = []
    for i in range(bif.values.size):
        pts = bif.points[i]
        lam = None if mle is None else mle[i]
        labels.append(classify(pts, lam).label if pts.shape[0] >= 34 else "n/a")
    out = {"parameter": a.param, "values": bif.values, "status": bif.status,
           "direction": [d for d in bif.direction], "classification": labels,
           "poincare": {c: bif.coordinate(c) for c in a.coordinate}}
    if mle is not None:
        out["mle_per_period"] = mle
    if a.plot:
        plot_bifurcation(bif, a.coordinate, mle, a.plot)
        out["plot"] = a.plot
    if a.json:
        emit_json(out)
        return 0
    from collections import Counter

    from rich.console import Console

    con = Console()
    con.print(f"{a.param}: {a.points} points from {a.start:g} to {a.stop:g}, "
              f"{int(np.count_nonzero(bif.status))} diverged")
    for lab, n in Counter(labels).most_common():
        con.print(f"  {lab:16s} {n}")
    if a.plot:
        con.print(f"wrote {a.plot}")
    return 0


def plot_bifurcation(bif: Bifurcation, coords: list[str], mle: np.ndarray | None, path: str) -> None:
    from sim_core.figures import pyplot  # lazy: start-up time

    plt = pyplot()

    rows = len(coords) + (mle is not None)
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.6 * rows), sharex=True, squeeze=False)
    for ax, c in zip(axes[:, 0], coords):
        y = bif.coordinate(c)
        x = np.repeat(bif.values[:, None], y.shape[1], axis=1)
        ax.plot(x.ravel(), y.ravel(), ",k", alpha=0.6)
        ax.set_ylabel(c)
        ax.grid(alpha=0.3)
    if mle is not None:
        ax = axes[-1, 0]
        ax.plot(bif.values, mle, lw=0.8)
        ax.axhline(0, color="grey", lw=0.6)
        ax.set_ylabel("MLE [1/period]")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(bif.parameter)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
