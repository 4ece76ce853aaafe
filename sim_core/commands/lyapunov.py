"""``wear-reducer lyapunov``: largest Lyapunov exponent, model-free from a time series."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.lyapunov import SeriesError, rosenstein
from ._common import _row, emit_json


def register(sub) -> None:
    p = sub.add_parser(
        "lyapunov",
        help="largest Lyapunov exponent (Rosenstein) of a time series",
        description="Rosenstein's largest Lyapunov exponent of one column of a CSV or .npy file "
        "sampled every --dt seconds.  Embedding parameters are in samples; unset ones take the "
        "documented defaults (delay: 1/e autocorrelation; Theiler window: one mean period; "
        "horizon: min(M/10, 5 mean periods); fit: first half of the horizon).",
    )
    p.add_argument("--series", required=True, metavar="FILE", help="time series: .csv/.txt (columns) or .npy")
    p.add_argument("--dt", type=float, required=True, help="sampling interval [s] (the exponent is per second)")
    p.add_argument("--column", type=int, default=0, help="column of a 2-D file (default 0)")
    p.add_argument("--skip-header", type=int, default=None, help="header lines of a CSV (default: auto)")
    p.add_argument("--dimension", type=int, default=5, help="embedding dimension m (default 5)")
    p.add_argument("--delay", type=int, default=None, help="embedding delay [samples]")
    p.add_argument("--theiler", type=int, default=None, help="Theiler window [samples]")
    p.add_argument("--horizon", type=int, default=None, help="divergence horizon [samples]")
    p.add_argument("--fit", type=int, nargs=2, metavar=("K1", "K2"), default=None, help="fit range of k [samples]")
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


def run(a) -> int:
    x = load_series(a.series, a.column, a.skip_header)
    fit = tuple(a.fit) if a.fit else None
    r = rosenstein(x, a.dt, a.dimension, a.delay, a.theiler, a.horizon, fit)
    out = {"source": a.series, "samples": int(x.size), "method": "rosenstein", "units": "1/s", **r.as_dict()}
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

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

    t = Table(title=f"largest Lyapunov exponent of {a.series}")
    t.add_column("quantity")
    t.add_column("value", justify="right")
    _row(t, "lambda [1/s]", f"{r.per_time:.6g}")
    _row(t, "lambda [1/sample]", f"{r.per_sample:.6g}")
    _row(t, "dimension / delay / Theiler", f"{r.dimension} / {r.delay} / {r.theiler}")
    _row(t, "horizon / fit [samples]", f"{r.horizon} / {r.fit[0]}..{r.fit[1]}")
    _row(t, "fit r^2 / pairs", f"{r.r2:.4f} / {r.pairs}")
    Console().print(t)
    return 0
