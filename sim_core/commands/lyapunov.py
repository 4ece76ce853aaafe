"""``wear-reducer lyapunov``: largest Lyapunov exponent, model-free from a time series."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sim_core.analysis.lyapunov import SeriesError, rosenstein
from sim_core.commands.common import (
    add_dynamics_arguments,
    add_integration_arguments,
    dynamics_from_args,
    emit_json,
    settings_from_args,
    table_row,
)

if TYPE_CHECKING:
    import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "lyapunov",
        help="largest Lyapunov exponent: model (tangent space + Rosenstein) or any time series",
        description="Model mode (no --series): at --omega-m, the tangent-space (Benettin) exponent of the "
        "symmetric model and Rosenstein's estimate from its simulated X_sp series, side by side, per "
        "excitation period and per second.  Series mode: Rosenstein's largest Lyapunov exponent of one "
        "column of a CSV or .npy file sampled every --dt seconds, and the verdict chaotic / not chaotic / "
        "unknown with its reason, from Rosenstein's and Kantz's exponents (interval, agreement), the 0-1 test "
        "for chaos and the line or continuous spectrum (docs/analysis.md).  Embedding parameters are in samples; "
        "unset ones take the documented defaults (delay: 1/e autocorrelation; Theiler window: one mean "
        "period; horizon: min(M/10, 5 mean periods); fit: first half of the horizon).",
    )
    p.add_argument("--series", default=None, metavar="FILE", help="time series: .csv/.txt (columns) or .npy")
    p.add_argument("--dt", type=float, default=None, help="sampling interval [s] of --series (exponent per second)")
    p.add_argument("--omega-m", type=float, default=0.251, help="model mode: dimensionless mesh frequency")
    p.add_argument("--samples-per-period", type=int, default=20, help="model mode: X_sp samples per period (default 20)")
    p.add_argument("--column", type=int, default=0, help="column of a 2-D file (default 0)")
    p.add_argument("--skip-header", type=int, default=None, help="header lines of a CSV (default: auto)")
    p.add_argument("--dimension", type=int, default=5, help="embedding dimension m (default 5)")
    p.add_argument("--delay", type=int, default=None, help="embedding delay [samples]")
    p.add_argument("--theiler", type=int, default=None, help="Theiler window [samples]")
    p.add_argument("--horizon", type=int, default=None, help="divergence horizon [samples]")
    p.add_argument("--fit", type=int, nargs=2, metavar=("K1", "K2"), default=None, help="fit range of k [samples]")
    add_dynamics_arguments(p)
    add_integration_arguments(p, transient=800, record=1000)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="plot the divergence curve and the fit")
    p.set_defaults(func=run)


def load_series(path: str, column: int = 0, skip_header: int | None = None) -> np.ndarray:
    """One column of a .npy or delimited text file, as float; clear errors otherwise."""
    f = Path(path)
    if not f.is_file():
        raise SeriesError(f"--series = {path!r}: no such file")
    if f.suffix == ".npy":
        a = np.load(f, allow_pickle=False)
    else:
        text = f.read_text().splitlines()
        delim = "," if any("," in ln for ln in text[:5]) else None
        if skip_header is None:
            skip_header = 0
            for ln in text:
                try:
                    [float(v) for v in (ln.split(delim) if delim else ln.split())]
                    break
                except ValueError:
                    skip_header += 1
            if skip_header == len(text):
                raise SeriesError(f"--series = {path!r}: not numeric text (no line of numbers found)")
        try:
            a = np.loadtxt(f, delimiter=delim, skiprows=skip_header, ndmin=1)
        except ValueError as exc:
            raise SeriesError(f"--series = {path!r}: not numeric text ({exc})") from None
    a = np.asarray(a, dtype=float)
    if a.ndim == 2:
        if not 0 <= column < a.shape[1]:
            raise SeriesError(f"--column = {column} is invalid: allowed 0..{a.shape[1] - 1}")
        a = a[:, column]
    elif a.ndim != 1:
        raise SeriesError(f"--series = {path!r}: expected 1 or 2 dimensions, got {a.ndim}")
    return a


def _model(a: argparse.Namespace) -> tuple[np.ndarray, float, dict[str, Any]]:
    """Benettin and Rosenstein at one operating point; returns (x, dt [s], extra output)."""
    from sim_core.analysis.tangent import benettin  # lazy: start-up time
    from sim_core.dynamics.params import OperatingPoint  # lazy: start-up time
    from sim_core.dynamics.simulate import simulate  # lazy: start-up time

    n = a.steps_per_period
    if a.samples_per_period < 1 or n % a.samples_per_period:
        raise ValueError(f"--samples-per-period = {a.samples_per_period} is invalid: allowed a divisor of "
                         f"--steps-per-period = {n}")
    dyn = dynamics_from_args(a)
    op = OperatingPoint(a.omega_m, a.motor_torque, a.wheel_torque)
    st = settings_from_args(a)
    tan = benettin(dyn, op, st, periods=a.periods)
    r = simulate(dyn, op, st, decimation=n // a.samples_per_period)
    x = r.X["sp"][:, 0]
    dt = float(r.t_s[1] - r.t_s[0])
    return x, dt, {"benettin": tan.as_dict(), "omega_m": a.omega_m, "periods": a.periods,
                   "samples_per_period": a.samples_per_period}


def run(a: argparse.Namespace) -> int:
    extra: dict[str, Any] = {}
    if a.series is None:
        x, dt, extra = _model(a)
        src = f"model X_sp at Omega_m = {a.omega_m}"
    else:
        if a.dt is None:
            raise ValueError("--dt is required with --series: allowed the sampling interval in seconds (> 0)")
        if not (math.isfinite(a.dt) and a.dt > 0):
            raise ValueError(f"--dt = {a.dt!r} is invalid: allowed a finite sampling interval in seconds (> 0)")
        x, dt, src = load_series(a.series, a.column, a.skip_header), a.dt, a.series
    a.dt = dt
    fit = tuple(a.fit) if a.fit else None
    r = rosenstein(x, a.dt, a.dimension, a.delay, a.theiler, a.horizon, fit)
    out = {"source": src, "samples": int(x.size), "method": "rosenstein", "units": "1/s", **r.as_dict(), **extra}
    sv = None
    if not extra:
        from sim_core.analysis.series_verdict import series_verdict  # lazy: start-up time

        try:
            sv = series_verdict(x, a.dt, a.dimension, a.delay, a.theiler, a.horizon)
            out.update(sv.as_dict())
        except SeriesError as exc:  # e.g. a series long enough for Rosenstein but not for the verdict
            out.update({"verdict": "unknown", "reason": f"no verdict: {exc}"})
    if extra:
        out["rosenstein_per_period"] = r.per_sample * a.samples_per_period
    if a.plot:
        from sim_core.figures import pyplot  # lazy: start-up time

        plt = pyplot()

        fig, ax = plt.subplots(figsize=(6.5, 4))
        ax.plot(r.k * a.dt, r.divergence, lw=1.2, label="<ln d(k)>")
        k1, k2 = r.fit
        kk = np.arange(k1, k2 + 1)
        icpt = np.nanmean(r.divergence[k1:k2 + 1] - r.per_sample * kk)
        ax.plot(kk * a.dt, icpt + r.per_sample * kk, "r--", label=f"fit: {r.per_time:.4g} 1/s")
        ax.set(xlabel="time [s]", ylabel="mean log divergence", title=f"Rosenstein, m={r.dimension}, tau={r.delay}")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)
        plt.close(fig)
        out["plot"] = a.plot
    if a.json:
        emit_json(out)
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"largest Lyapunov exponent of {src}")
    t.add_column("quantity")
    t.add_column("value", justify="right")
    table_row(t, "lambda [1/s]", f"{r.per_time:.6g}")
    table_row(t, "lambda [1/sample]", f"{r.per_sample:.6g}")
    table_row(t, "dimension / delay / Theiler", f"{r.dimension} / {r.delay} / {r.theiler}")
    table_row(t, "horizon / fit [samples]", f"{r.horizon} / {r.fit[0]}..{r.fit[1]}")
    table_row(t, "fit r^2 / pairs", f"{r.r2:.4f} / {r.pairs}")
    if not extra:
        table_row(t, "verdict", str(out["verdict"]))
        table_row(t, "reason", str(out["reason"]))
    if sv is not None:
        m, mv = sv.mle, sv.motion
        if m is not None:
            table_row(t, "Rosenstein / Kantz [1/s]", f"{m.rosenstein:.6g} / {m.kantz:.6g}")
            table_row(t, "exponent, 95 % interval [1/s]", f"{m.value:.6g} ({m.ci[0]:.6g}, {m.ci[1]:.6g})")
            table_row(t, "estimators agree / exponential", f"{'yes' if m.agree else 'no'} / {'yes' if m.exponential else 'no'}")
        else:
            table_row(t, "two-estimator exponent", f"none: {sv.mle_error}")
        table_row(t, "0-1 test K / broadband share", f"{mv.zero_one_k:.3f} / {sv.broadband:.3g}")
        table_row(t, "motion (section)", f"{mv.label} ({sv.section})")
    if extra:
        b = extra["benettin"]
        table_row(t, "Rosenstein [1/excitation period]", f"{out['rosenstein_per_period']:.6g}")
        table_row(t, "tangent space (Benettin) [1/excitation period]", f"{b['lyapunov_per_period']:.6g}")
        table_row(t, "tangent space (Benettin) [1/s]", f"{b['lyapunov_per_second']:.6g}")
    Console().print(t)
    return 0
