"""``wear-reducer simulate``: one operating point of the torsional reducer model."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sim_core.commands.common import (
    add_dynamics_arguments,
    add_output_arguments,
    dynamics_from_args,
    emit_json,
    table_row,
)
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint

if TYPE_CHECKING:
    import argparse

    from sim_core.dynamics.simulate import SimulationResult


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "simulate",
        help="integrate the reducer dynamics at one operating point (RK4, T_ex/200)",
        description="Fixed-step RK4 of the dimensionless torsional model (docs/model.md) at one "
        "dimensionless mesh frequency; prints the mean and amplitude of every mesh force [N]. "
        "Defaults: the paper's Table 3 (Tm = 1000/3 N m, Tw = 1000 N m, k_ms = 2e7, c_ms = 150, "
        "k_cw = 8e7, c_cw = 210, xi = 0.05, E/b_d = 1.5, b_d = 5 um, b = 1).",
    )
    p.add_argument("--omega-m", type=float, default=0.251, help="dimensionless mesh frequency (default 0.251)")
    p.add_argument("--periods", type=int, default=200, help="recorded excitation periods (default 200)")
    p.add_argument("--transient-periods", type=int, default=800, help="dropped periods (default 800)")
    p.add_argument("--steps-per-period", type=int, default=200, help="RK4 steps per period (default 200)")
    p.add_argument("--decimation", type=int, default=1, help="keep every n-th step (default 1)")
    p.add_argument("--model", choices=("symmetric", "general"), default="symmetric")
    add_dynamics_arguments(p)
    add_output_arguments(p)
    p.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    from sim_core.dynamics.simulate import simulate  # lazy: start-up time

    dyn = dynamics_from_args(a)
    op = OperatingPoint(a.omega_m, a.motor_torque, a.wheel_torque)
    st = IntegrationSettings(steps_per_period=a.steps_per_period, transient_periods=a.transient_periods,
                             record_periods=a.periods, decimation=a.decimation)
    r = simulate(dyn, op, st, model=a.model)
    summ = r.summary()
    out = {"summary": summ}
    if a.plot:
        _plot(r, a.plot)
        out["plot"] = a.plot
    if a.json:
        out["time_series"] = {"t_s": r.t_s, "tau": r.tau,
                              "X": {k: v for k, v in r.X.items()}, "forces_n": r.forces_n}
        out["poincare"] = {"state_names": list(r.state_names), "samples": r.poincare}
        emit_json(out)
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"simulate: Omega_m = {a.omega_m}, motor {summ['params']['motor_speed_rpm']:.0f} rpm, "
              f"mesh {summ['params']['mesh_frequency_hz']:.0f} Hz ({a.model} model)")
    t.add_column("force [N]")
    t.add_column("mean", justify="right")
    t.add_column("amplitude", justify="right")
    t.add_column("min / max", justify="right")
    for k, v in summ["forces_n"].items():
        table_row(t, k, f"{v['mean']:.1f}", f"{v['amplitude']:.1f}", f"{v['min']:.1f} / {v['max']:.1f}")
    Console().print(t)
    return 0


def _plot(r: SimulationResult, path: str) -> None:
    from sim_core.figures import pyplot  # lazy: start-up time

    plt = pyplot()

    fig, ax = plt.subplots(2, 2, figsize=(10, 6))
    n = min(len(r.tau), 2000)
    ax[0, 0].plot(r.t_s[-n:] * 1e3, r.X["sp"][-n:, 0], lw=0.8)
    ax[0, 0].set(xlabel="t [ms]", ylabel="X_sp [-]", title="time history")
    ax[0, 1].plot(r.X["sp"][:, 0], r.V["sp"][:, 0], lw=0.3)
    ax[0, 1].plot(r.poincare[:, 2], r.poincare[:, 3], "r.", ms=3)
    ax[0, 1].set(xlabel="X_sp", ylabel="X_sp'", title="phase plane, Poincare (red)")
    ax[1, 0].plot(r.t_s[-n:] * 1e3, r.forces_n["sp"][-n:, 0], lw=0.8, label="sun-planet")
    ax[1, 0].plot(r.t_s[-n:] * 1e3, r.forces_n["rp"][-n:, 0], lw=0.8, label="planet-ring")
    ax[1, 0].set(xlabel="t [ms]", ylabel="mesh force [N]")
    ax[1, 0].legend()
    sp = np.abs(np.fft.rfft(r.X["sp"][:, 0] - r.X["sp"][:, 0].mean()))
    f = np.fft.rfftfreq(r.X["sp"].shape[0], d=(r.t_s[1] - r.t_s[0]))
    ax[1, 1].semilogy(f / 1e3, sp + 1e-12, lw=0.8)
    ax[1, 1].set(xlabel="f [kHz]", ylabel="|X_sp|", title="spectrum")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
