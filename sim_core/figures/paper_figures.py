"""Figures 10-21 of the paper (nonlinear dynamics), from sim_core results.

:func:`write_paper_figures` runs the sweeps once and writes PNGs plus
``reproduction_summary.json`` with the numbers docs/reproduction.md quotes.
Wear and backlash cases take the paper's Tables 4 and 5 as inputs, as the paper
does; our own Archard wear state (Table-5 calibrated) is shown beside them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable

import numpy as np
import numpy.typing as npt

from sim_core.analysis.bifurcation import Bifurcation, bifurcation
from sim_core.analysis.classify import classify
from sim_core.analysis.floquet import StroboscopicMap, find_periodic_orbits
from sim_core.analysis.tangent import benettin, benettin_sweep
from sim_core.dynamics.coupling import dynamics_at_wear, dynamics_with_means
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.simulate import simulate
from sim_core.figures import pyplot
from sim_core.paper import TABLE4_MEAN_STIFFNESS_N_PER_M, TABLE5_BACKLASH

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from sim_core.mesh.params import PlanetarySet
    from sim_core.mesh.wear import WearState

# Table 4 (mean stiffness, N/m) and Table 5 (dimensionless backlash) by meshing cycles.
TABLE4 = TABLE4_MEAN_STIFFNESS_N_PER_M
TABLE5 = TABLE5_BACKLASH
POINTS_OF_INTEREST = (0.251, 0.534, 0.628)
COORDS = ("X_ms", "X_sp", "X_rp", "X_cw")



def _labels(bif: Bifurcation, mle: np.ndarray | None) -> list[str]:
    return [classify(bif.points[i], None if mle is None else mle[i]).label for i in range(bif.values.size)]


def _intervals(values: Iterable[float], labels: Iterable[str]) -> list[tuple[Any, ...]]:
    """Contiguous runs of equal labels: [(label, first value, last value)]."""
    runs: list[list[Any]] = []
    for v, lab in zip(values, labels):
        if runs and runs[-1][0] == lab:
            runs[-1][2] = float(v)
        else:
            runs.append([lab, float(v), float(v)])
    return [tuple(r) for r in runs]


def _periodic(label: str) -> bool:
    return label.startswith("period-")


def _transitions(values: np.ndarray, labels: list[str]) -> list[float]:
    """Omega_m where the motion changes between periodic and non-periodic."""
    out = []
    for i in range(1, len(labels)):
        if _periodic(labels[i]) != _periodic(labels[i - 1]):
            out.append(float(0.5 * (values[i] + values[i - 1])))
    return out


def _finite_max(y: npt.ArrayLike) -> float | None:
    f = np.abs(np.asarray(y, float))
    f = f[np.isfinite(f)]
    return float(f.max()) if f.size else None


def _chaos_summary(values: np.ndarray, mle: np.ndarray, threshold: float = 0.01) -> dict[str, Any]:
    chaotic = values[np.nan_to_num(mle, nan=-1) > threshold]
    return {"points": int(chaotic.size), "first": float(chaotic[0]) if chaotic.size else None,
            "last": float(chaotic[-1]) if chaotic.size else None,
            "max_mle": float(np.max(mle[np.isfinite(mle)])) if np.isfinite(mle).any() else None,
            "diverged": int(np.count_nonzero(~np.isfinite(mle)))}


def _bif_axes(ax: Axes, bif: Bifurcation, coord: str, **kw: Any) -> None:
    """Poincare samples against the parameter, with robust y-limits: near-resonant points
    whose samples lie far outside the bulk would flatten the diagram, so the axis spans the
    0.5-99.5 % range and the points beyond it are counted in the corner."""
    y = bif.coordinate(coord)
    x = np.repeat(bif.values[:, None], y.shape[1], axis=1)
    ax.plot(x.ravel(), y.ravel(), ",", alpha=0.7, **kw)
    fin = y[np.isfinite(y)]
    if fin.size:
        lo, hi = np.percentile(fin, [0.5, 99.5])
        pad = 0.1 * max(hi - lo, 1e-9)
        lo, hi = lo - pad, hi + pad
        cur = ax.get_ylim() if ax.get_label() == "robust" else (lo, hi)
        lo, hi = min(lo, cur[0]), max(hi, cur[1])
        ax.set_ylim(lo, hi)
        ax.set_label("robust")
        out = bif.values[np.any((y < lo) | (y > hi), axis=1)]
        if out.size:
            ax.text(0.99, 0.02, f"{out.size} points off scale (Omega_m {out.min():.3f}-{out.max():.3f})",
                    transform=ax.transAxes, ha="right", va="bottom", fontsize=7, color="grey")


def write_paper_figures(out_dir: str | Path, points: int = 500, transient: int = 800, record: int = 200,
                        omega_range: tuple[float, float] = (0.1, 1.0), mle_periods: int = 200,
                        progress: Callable[[int, int], object] | None = None,
                        wear_state: WearState | None = None, pset: PlanetarySet | None = None) -> dict[str, Any]:
    """Figures 10-21 and reproduction_summary.json into ``out_dir``; returns the summary."""
    plt = pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    st = IntegrationSettings(transient_periods=transient, record_periods=record)
    base = ReducerDynamics()
    om = np.linspace(omega_range[0], omega_range[1], points)
    summary: dict = {"settings": {"points": points, "transient_periods": transient, "record_periods": record,
                                  "omega_range": list(omega_range), "mle_periods": mle_periods}}
    step = [0]
    total_steps = 4 + 2 * len(TABLE4) + len(TABLE5)

    def tick() -> None:
        step[0] += 1
        if progress:
            progress(step[0], total_steps)

    # --- Fig. 10: coexisting periodic orbits at 0.251 --------------------------------
    smap = StroboscopicMap(base, OperatingPoint(omega_m=0.251), st)
    orbits = find_periodic_orbits(smap, (1, 2), trace_periods=400, transient=max(transient, 2600))
    fig, ax = plt.subplots(1, max(1, len(orbits)), figsize=(5 * max(1, len(orbits)), 4), squeeze=False)
    for axi, o in zip(ax[0], orbits):
        r = simulate(base, smap.op, st, y0=o.state, transient_periods=0, periods=o.period)
        axi.plot(r.X["sp"][:, 0], r.V["sp"][:, 0], lw=1)
        axi.plot(o.state[2], o.state[3], "ro")
        axi.set(xlabel="X_sp", ylabel="dX_sp/dtau", title=f"period-{o.period}: max|mu| = {o.max_multiplier:.3f} "
                f"({'stable' if o.stable else 'unstable'})")
        axi.grid(alpha=0.3)
    fig.suptitle("Fig. 10 equivalent: periodic orbits at Omega_m = 0.251 (red: fixed point)")
    fig.tight_layout()
    fig.savefig(out / "fig10_periodic_orbits.png", dpi=120)
    plt.close(fig)
    summary["orbits_0251"] = [o.as_dict() for o in orbits]
    tick()

    # --- Fig. 11, 14-16: responses at the points of interest ---------------------------
    resp, lam_poi = {}, {}
    for w in POINTS_OF_INTEREST:
        r = simulate(base, OperatingPoint(omega_m=w), st, decimation=4)
        resp[w] = r
        lam_poi[w] = benettin(base, OperatingPoint(omega_m=w), st, periods=max(mle_periods, 1000)).per_period
    lab: Any  # a motion label here, the list of a sweep's labels in the wear and backlash cases
    for w, name in zip(POINTS_OF_INTEREST, ("fig14_response_0251.png", "fig15_response_0534.png", "fig16_response_0628.png")):
        r = resp[w]
        fig, ax = plt.subplots(1, 3, figsize=(14, 3.8))
        n = 50 * (200 // 4)
        ax[0].plot(r.tau[-n:], r.X["sp"][-n:, 0], lw=0.6)
        ax[0].set(xlabel="tau", ylabel="X_sp", title="(a) time history, last 50 periods")
        ax[1].plot(r.X["sp"][:, 0], r.V["sp"][:, 0], lw=0.2)
        ax[1].set(xlabel="X_sp", ylabel="dX_sp/dtau", title="(b) phase trajectory")
        ax[2].plot(r.poincare[:, 2], r.poincare[:, 3], ".", ms=3)
        ax[2].set(xlabel="X_sp", ylabel="dX_sp/dtau", title="(c) Poincare map")
        lab = classify(r.poincare, lam_poi[w]).label
        fig.suptitle(f"Omega_m = {w}: {lab}, MLE {lam_poi[w]:+.4f}/period (no wear, xi = 0.05, E = 1.5, b = 1)")
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
    r = resp[0.251]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    n = 20 * (200 // 4)
    c: Any  # a coordinate name here, a wear case's dict of results below
    for c in COORDS:
        key = c.split("_")[1]
        x = r.X[key][:, 0] if r.X[key].ndim == 2 else r.X[key]
        ax[0].plot(r.tau[-n:], x[-n:], lw=0.7, label=c)
    ax[0].set(xlabel="tau", ylabel="relative displacement", title="(a) time history")
    ax[0].legend(fontsize=7)
    ax[1].plot(r.poincare[:, 2], r.poincare[:, 3], "o", ms=3)
    ax[1].set(xlabel="X_sp", ylabel="dX_sp/dtau", title="(b) Poincare map")
    fig.suptitle("Fig. 11 equivalent: response at Omega_m = 0.251")
    fig.tight_layout()
    fig.savefig(out / "fig11_response_0251.png", dpi=110)
    plt.close(fig)
    summary["points_of_interest"] = {str(w): {"class": classify(resp[w].poincare, lam_poi[w]).label,
                                              "mle_1000_periods": lam_poi[w]} for w in POINTS_OF_INTEREST}
    tick()

    # --- Fig. 12-13: global bifurcation and MLE, healthy ----------------------------
    bif = bifurcation("omega_m", om, base, settings=st)
    tick()
    mle = benettin_sweep(base, om, st, periods=mle_periods)
    tick()
    labels = _labels(bif, mle)
    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    for ax, c in zip(axes, COORDS):
        _bif_axes(ax, bif, c, color="k")
        ax.set_ylabel(c)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("Omega_m")
    fig.suptitle("Fig. 12 equivalent: bifurcation diagrams (no wear)")
    fig.tight_layout()
    fig.savefig(out / "fig12_bifurcation.png", dpi=130)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(om, mle, lw=0.8)
    ax.axhline(0, color="grey", lw=0.6)
    ax.set(xlabel="Omega_m", ylabel="MLE [1/excitation period]", title="Fig. 13 equivalent: largest Lyapunov exponent")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fig13_mle.png", dpi=130)
    plt.close(fig)
    for w in POINTS_OF_INTEREST:
        i = int(np.argmin(np.abs(om - w)))
        summary["points_of_interest"][str(w)].update({"sweep_class": labels[i], "mle_per_period": float(mle[i]),
                                                      "grid_omega": float(om[i])})
    ax_sp = np.abs(bif.coordinate("X_sp"))
    amp = np.where(np.isfinite(ax_sp).any(axis=1), np.max(np.where(np.isfinite(ax_sp), ax_sp, -np.inf), axis=1), np.nan)
    summary["healthy_max_abs_X_sp"] = {"values": om.tolist(), "max_abs": amp.tolist()}
    summary["healthy"] = {"intervals": _intervals(om, labels), "transitions": _transitions(om, labels),
                          "chaos": _chaos_summary(om, mle),
                          "counts": {lab: labels.count(lab) for lab in sorted(set(labels))}}

    # --- Fig. 17-20: wear cases (Table 4 stiffness + Table 5 backlash) ----------------
    cases = {}
    for cyc, (ksp, krp) in TABLE4.items():
        d_both = dynamics_with_means(base, ksp, krp, TABLE5[cyc])
        d_stiff = dynamics_with_means(base, ksp, krp)
        b_both = bifurcation("omega_m", om, d_both, settings=st)
        l_both = benettin_sweep(d_both, om, st, periods=mle_periods)
        tick()
        b_stiff = bifurcation("omega_m", om, d_stiff, settings=st)
        l_stiff = benettin_sweep(d_stiff, om, st, periods=mle_periods)
        tick()
        cases[cyc] = {"both": (b_both, l_both, d_both), "stiffness": (b_stiff, l_stiff, d_stiff)}
    fig, axes = plt.subplots(len(TABLE4), 1, figsize=(8, 2.4 * len(TABLE4)), sharex=True)
    for ax, (cyc, c) in zip(axes, cases.items()):
        _bif_axes(ax, c["both"][0], "X_sp", color="k")
        ax.set_ylabel("X_sp")
        ax.set_title(f"N = {cyc:.0e}: k_sp = {TABLE4[cyc][0]:.4g}, k_rp = {TABLE4[cyc][1]:.4g} N/m, b = {TABLE5[cyc]}",
                     fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("Omega_m")
    fig.suptitle("Fig. 17 equivalent: X_sp under wear (Tables 4 and 5 together)")
    fig.tight_layout()
    fig.savefig(out / "fig17_wear_bifurcation.png", dpi=130)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for cyc, c in cases.items():
        ax.plot(om, c["both"][1], lw=0.8, label=f"N = {cyc:.0e}")
    ax.axhline(0, color="grey", lw=0.6)
    ax.set(xlabel="Omega_m", ylabel="MLE [1/period]", title="Fig. 18 equivalent: MLE under wear")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fig18_wear_mle.png", dpi=130)
    plt.close(fig)
    fig, axes = plt.subplots(len(TABLE4), 1, figsize=(8, 2.4 * len(TABLE4)), sharex=True)
    for ax, (cyc, c) in zip(axes, cases.items()):
        _bif_axes(ax, c["stiffness"][0], "X_sp", color="k")
        ax.set_title(f"case {list(TABLE4).index(cyc) + 1}: k_sp = {TABLE4[cyc][0]:.4g}, k_rp = {TABLE4[cyc][1]:.4g} N/m",
                     fontsize=9)
        ax.set_ylabel("X_sp")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("Omega_m")
    fig.suptitle("Fig. 19 equivalent: X_sp for the stiffness cases of Table 4 (b = 1)")
    fig.tight_layout()
    fig.savefig(out / "fig19_stiffness_cases.png", dpi=130)
    plt.close(fig)
    fig, ax = plt.subplots(1, 3, figsize=(14, 3.8))
    summary["wear_0251"] = {}
    for cyc, c in cases.items():
        r = simulate(c["both"][2], OperatingPoint(omega_m=0.251), st, decimation=4)
        n = 30 * (200 // 4)
        ax[0].plot(r.tau[-n:], r.X["sp"][-n:, 0], lw=0.6, label=f"N = {cyc:.0e}")
        ax[1].plot(r.X["sp"][:, 0], r.V["sp"][:, 0], lw=0.2)
        ax[2].plot(r.poincare[:, 2], r.poincare[:, 3], ".", ms=3, label=f"N = {cyc:.0e}")
        lam = benettin(c["both"][2], OperatingPoint(omega_m=0.251), st, periods=mle_periods).per_period
        summary["wear_0251"][f"{cyc:.0e}"] = {"class": classify(r.poincare, lam).label, "mle_per_period": lam,
                                             "amplitude": float(0.5 * np.ptp(r.X["sp"][:, 0]))}
    ax[0].set(xlabel="tau", ylabel="X_sp", title="(a) time history")
    ax[1].set(xlabel="X_sp", ylabel="dX_sp/dtau", title="(b) phase trajectories")
    ax[2].set(xlabel="X_sp", ylabel="dX_sp/dtau", title="(c) Poincare map")
    ax[0].legend(fontsize=7)
    fig.suptitle("Fig. 20 equivalent: X_sp at Omega_m = 0.251 for the wear degrees")
    fig.tight_layout()
    fig.savefig(out / "fig20_wear_0251.png", dpi=110)
    plt.close(fig)
    summary["wear_cases"] = {}
    for cyc, c in cases.items():
        for kind in ("both", "stiffness"):
            b_, l_, _ = c[kind]
            lab = _labels(b_, l_)
            summary["wear_cases"][f"{kind}_{cyc:.0e}"] = {
                "chaos": _chaos_summary(om, l_), "transitions": _transitions(om, lab),
                "max_amplitude_X_sp": _finite_max(b_.coordinate("X_sp")),
            }

    # --- Fig. 21: backlash cases (Table 5, healthy stiffness) ---------------------------
    bl = {}
    for _cyc, b in TABLE5.items():
        d = dynamics_with_means(base, backlash=b)
        bl[b] = (bifurcation("omega_m", om, d, settings=st), benettin_sweep(d, om, st, periods=mle_periods), d)
        tick()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    summary["backlash_cases"] = {}
    for (b, (bb, ll, d)), col in zip(bl.items(), colors):
        _bif_axes(ax[0], bb, "X_sp", color=col)
        ax[0].plot([], [], color=col, label=f"b = {b}")
        r = simulate(d, OperatingPoint(omega_m=0.251), st, decimation=4)
        ax[1].plot(r.X["sp"][:, 0], r.V["sp"][:, 0], lw=0.3, color=col)
        ax[2].plot(om, ll, lw=0.8, color=col, label=f"b = {b}")
        lab = _labels(bb, ll)
        summary["backlash_cases"][str(b)] = {"chaos": _chaos_summary(om, ll), "transitions": _transitions(om, lab),
                                             "max_amplitude_X_sp": _finite_max(bb.coordinate("X_sp")),
                                             "amplitude_0251": float(0.5 * np.ptp(r.X["sp"][:, 0]))}
    ax[0].set(xlabel="Omega_m", ylabel="X_sp", title="(a) bifurcation diagrams")
    ax[0].legend(fontsize=8)
    ax[1].set(xlabel="X_sp", ylabel="dX_sp/dtau", title="(b) phase trajectories at 0.251")
    ax[2].axhline(0, color="grey", lw=0.6)
    ax[2].set(xlabel="Omega_m", ylabel="MLE [1/period]", title="(c) MLE")
    ax[2].legend(fontsize=8)
    fig.suptitle("Fig. 21 equivalent: backlash cases of Table 5")
    fig.tight_layout()
    fig.savefig(out / "fig21_backlash_cases.png", dpi=120)
    plt.close(fig)

    # --- our own Archard wear state, for comparison ------------------------------------
    if wear_state is not None:
        d = dynamics_at_wear(base, wear_state)
        b_own = bifurcation("omega_m", om, d, settings=st)
        l_own = benettin_sweep(d, om, st, periods=mle_periods)
        summary["own_wear_2e12"] = {
            "k_sp": d.sun_planet.mean_n_per_m, "k_rp": d.planet_ring.mean_n_per_m,
            "backlash": [d.backlash.sun_planet, d.backlash.planet_ring],
            "chaos": _chaos_summary(om, l_own), "transitions": _transitions(om, _labels(b_own, l_own)),
        }
    (out / "reproduction_summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return summary
