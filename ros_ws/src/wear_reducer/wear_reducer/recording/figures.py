"""The figures of the replay report, each a function from a recording's arrays to a PNG file.

``fig_time`` (time_histories.png), ``fig_poincare`` (poincare.png), ``fig_mle`` (mle.png),
``fig_spectrum`` (spectrum.png), ``fig_wear`` (wear.png) and ``fig_tvms`` (tvms.png) return
whether they wrote the figure (False when the recording holds nothing to draw).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Optional, cast

import numpy as np

from sim_core.figures import pyplot
from wear_reducer.messages.fields import WEAR_FLOATS, MeshKey, class_name, tvms_curve
from wear_reducer.messages.topics import TOPIC_LYAPUNOV, TOPIC_TRUTH
from wear_reducer.recording.read import TwinData

__all__ = ["fig_time", "poincare_points", "fig_poincare", "fig_mle", "fig_spectrum", "wear_series", "fig_wear",
           "fig_tvms"]

#: (t, x, v, source) of the Poincare points (poincare_points)
PoincarePoints = Optional[tuple[np.ndarray, np.ndarray, np.ndarray, str]]


def _decimate(t: np.ndarray, y: np.ndarray, nmax: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) with at most ~2*nmax points: per bin its min and max (an envelope that keeps peaks)."""
    n = t.size
    if n <= 2 * nmax:
        return t, y
    b = n // nmax
    m = b * nmax
    yb = y[:m].reshape(nmax, b)
    yb = np.where(np.isfinite(yb), yb, np.nan)
    ok = ~np.all(np.isnan(yb), axis=1)
    yb, base = yb[ok], (np.arange(nmax) * b)[ok]
    i = base + np.nanargmin(yb, axis=1)
    j = base + np.nanargmax(yb, axis=1)
    idx = np.sort(np.concatenate([i, j, np.arange(m, n)]))
    return t[idx], y[idx]


def fig_time(data: TwinData, path: Path) -> bool:
    s, f = data.state, data.forces
    if s is None and f is None:
        return False
    plt = pyplot()
    rows = [r for r in (("sun_planet_displacement", "planet_ring_displacement") if s is not None else ())]
    frows = ("sun_planet_force", "planet_ring_force") if f is not None else ()
    n = len(rows) + len(frows)
    fig, axes = plt.subplots(n, 1, figsize=(10, 2.4 * n), sharex=True, squeeze=False)
    i = 0
    for key in rows:
        assert s is not None  # rows only with the state
        ax = axes[i, 0]
        for p in range(s[key].shape[1]):
            tt, yy = _decimate(s["time"], s[key][:, p] * 1e6)
            ax.plot(tt, yy, lw=0.6, label=f"planet {p}")
        ax.set_ylabel(f"{key.split('_disp')[0]}\n[um]")
        ax.legend(fontsize=7, loc="upper right")
        i += 1
    for key in frows:
        assert f is not None  # frows only with the forces
        ax = axes[i, 0]
        for p in range(f[key].shape[1]):
            tt, yy = _decimate(f["time"], f[key][:, p] * 1e-3)
            ax.plot(tt, yy, lw=0.6, label=f"planet {p}")
        ax.set_ylabel(f"{key.replace('_force', '')} force\n[kN]")
        ax.legend(fontsize=7, loc="upper right")
        i += 1
    axes[-1, 0].set_xlabel("simulation time [s]")
    fig.suptitle("Mesh displacements (along the line of action) and dynamic mesh forces")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def poincare_points(data: TwinData) -> PoincarePoints:
    """(t, x, v, source) of the Poincare points: recorded ones, else computed from the state."""
    if data.poincare:
        t = np.array([d["stamp"] for d in data.poincare])
        x = np.array([d["sun_planet_displacement"][0, 0] if d["sun_planet_displacement"].size else np.nan
                      for d in data.poincare])
        v = np.array([d["sun_planet_velocity"][0, 0] if d["sun_planet_velocity"].size else np.nan
                      for d in data.poincare])
        return t, x, v, "recorded /reducer/poincare"
    s = data.state
    if s is not None and data.mesh_frequency > 0 and s["time"].size > 10:
        from sim_core.analysis.bifurcation import poincare_section

        P = poincare_section(s["time"], np.column_stack([s["sun_planet_displacement"][:, 0],
                                                         s["sun_planet_velocity"][:, 0]]), 1.0 / data.mesh_frequency)
        t0 = s["time"][0]
        t = t0 + np.arange(P.shape[0]) / data.mesh_frequency
        t = t[:P.shape[0]]
        return t, P[:, 0], P[:, 1], "sampled from /reducer/state once per mesh period"
    return None


def fig_poincare(pp: PoincarePoints, path: Path) -> bool:
    if pp is None or pp[0].size == 0:
        return False
    plt = pyplot()
    t, x, v, src = pp
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    sc = a.scatter(x * 1e6, v * 1e3, c=t, s=4, cmap="viridis")
    a.set_xlabel("sun-planet displacement x_sp [um]")
    a.set_ylabel("sun-planet velocity v_sp [mm/s]")
    a.set_title("Poincare map (colour: time)")
    fig.colorbar(sc, ax=a, label="simulation time [s]")
    b.plot(t, x * 1e6, ".", ms=2)
    b.set_xlabel("simulation time [s]")
    b.set_ylabel("x_sp at the section [um]")
    b.set_title("Poincare points over time")
    fig.suptitle(f"Poincare section, planet 0 ({src})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def fig_mle(mle: dict[str, Any] | None, data: TwinData, path: Path) -> bool:
    if mle is None and not data.lyapunov:
        return False
    plt = pyplot()
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    if mle is not None:
        w = mle["windows"]
        # at each window's end, as the live estimates are stamped
        a.plot([r["t_end"] for r in w], [r["per_s"] for r in w], "o-", ms=3,
               label=f"this report: Rosenstein + Kantz, each {mle['window_duration']:.3g} s window alone")
    for topic, est in data.lyapunov.items():
        si = [e for e in est if e["units"] == "1/s"]
        if si:
            what = "published, with the hysteresis" if topic.endswith(TOPIC_LYAPUNOV) else "recorded"
            a.plot([e["stamp"] for e in si], [e["value"] for e in si], ".", ms=3, label=f"{topic} ({what})")
    a.axhline(0.0, color="k", lw=0.5)
    a.set_ylabel("MLE [1/s]")
    a.legend(fontsize=7)
    a.set_title("Largest Lyapunov exponent over time")
    # motion classes: the report's windows, and the recorded live verdicts and ground truth
    order = ["period-1", "period-2", "period-3", "period-4", "converging", "periodic", "quasi-periodic",
             "quasi_periodic", "chaotic", "transient", "unknown", "diverged"]
    series = []
    if mle is not None:
        series.append(("this report's windows, each alone", [r["t_end"] for r in mle["windows"]],
                       [r["label"] for r in mle["windows"]], "s"))
    for topic, mark in ((TOPIC_LYAPUNOV, "o"), (TOPIC_TRUTH, "x")):
        rec = data.lyapunov.get(topic)
        if rec:
            series.append((f"{topic} (recorded)", [e["stamp"] for e in rec],
                           [class_name(e) for e in rec], mark))
    labels = {l_ for _, _, ls, _ in series for l_ in ls}
    seen = [c for c in order if c in labels] + sorted(labels - set(order))
    for name, ts, ls, mark in series:
        b.plot(ts, [seen.index(l_) for l_ in ls], mark, ms=4, mfc="none" if mark == "o" else None, label=name)
    if series:
        b.set_yticks(range(len(seen)))
        b.set_yticklabels(seen, fontsize=7)
        b.legend(fontsize=6, loc="upper right")
    b.set_xlabel("simulation time [s]")
    b.set_ylabel("motion")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def fig_spectrum(spec: dict[str, Any] | None, path: Path) -> bool:
    if spec is None:
        return False
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 4.2))
    for name, part in spec["parts"].items():
        sp = part["spectrum"]
        ax.semilogy(sp.frequency[1:], np.maximum(sp.amplitude[1:], 1e-30) * 1e6, lw=0.7, label=f"{name} of the run")
    fm = spec["mesh_frequency"]
    part = spec["parts"].get("end") or spec["parts"]["start"]
    for h in part["harmonics"]:
        ax.axvline(h["frequency"], color="r", lw=0.8, ls="--")
        for sb in h["sidebands"]:
            ax.axvline(sb["frequency"], color="orange", lw=0.5, ls=":")
    if fm > 0:
        ax.set_xlim(0, min(spec["parts"]["start"]["spectrum"].frequency[-1], 3.5 * fm))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude of x_sp [um]")
    ax.set_title(f"Spectrum of the sun-planet displacement (planet 0); mesh frequency {fm:.4g} Hz (red), "
                 "sidebands (orange)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def wear_series(data: TwinData) -> tuple[np.ndarray, np.ndarray, dict[MeshKey, dict[str, np.ndarray]]]:
    keys = sorted({k for w in data.wear for k in w["meshes"]})
    t = np.array([w["stamp"] for w in data.wear])
    cyc = np.array([w["mesh_cycles"] for w in data.wear])
    series: dict[MeshKey, dict[str, np.ndarray]] = {}
    for k in keys:
        series[k] = {f: np.array([cast(Mapping[str, Any], w["meshes"][k])[f] if k in w["meshes"] else np.nan for w in data.wear])
                     for f in WEAR_FLOATS}
        series[k]["harmonic_1"] = np.array([w["meshes"][k]["harmonic_amplitude"][0]
                                            if k in w["meshes"] and w["meshes"][k]["harmonic_amplitude"].size
                                            else np.nan for w in data.wear])
    return t, cyc, series


def fig_wear(data: TwinData, path: Path) -> bool:
    if not data.wear:
        return False
    plt = pyplot()
    t, cyc, series = wear_series(data)
    use_cycles = cyc.size > 1 and np.all(np.diff(cyc) >= 0) and cyc[-1] > cyc[0]
    x = cyc if use_cycles else t
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    for i, ((mesh, pi), s) in enumerate(series.items()):
        lab = mesh + ("" if pi < 0 else f" planet {pi}")
        c = f"C{i % 10}"  # one colour per mesh in every panel
        axes[0, 0].plot(x, s["driver_wear_max"] * 1e6, "-", color=c, label=f"{lab} driver max")
        axes[0, 0].plot(x, s["driven_wear_max"] * 1e6, "--", color=c, label=f"{lab} driven max")
        if np.nanmax(np.nan_to_num(s["coast_driver_wear_max"]), initial=0.0) > 0:  # coast flanks worn
            axes[0, 0].plot(x, s["coast_driver_wear_max"] * 1e6, ":", color=c, label=f"{lab} coast driver max")
            axes[0, 0].plot(x, s["coast_driven_wear_max"] * 1e6, "-.", color=c, label=f"{lab} coast driven max")
        axes[0, 1].plot(x, s["mean_stiffness"] * 1e-6, "-", color=c, label=lab)
        axes[1, 0].plot(x, s["backlash"] * 1e6, "-", color=c, label=lab)
        axes[1, 1].plot(x, s["harmonic_1"] * 1e-6, "-", color=c, label=lab)
    axes[0, 0].set_ylabel("wear depth [um]")
    axes[0, 1].set_ylabel("mean mesh stiffness [N/um]")
    axes[1, 0].set_ylabel("backlash [um]")
    axes[1, 1].set_ylabel("1st stiffness harmonic [N/um]")
    for ax in axes.ravel():
        ax.legend(fontsize=6)
    for ax in axes[1]:
        ax.set_xlabel("meshing cycles" if use_cycles else "simulation time [s]")
    fig.suptitle("Wear, stiffness and backlash")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def fig_tvms(data: TwinData, path: Path) -> bool:
    if not data.wear:
        return False
    plt = pyplot()
    first, last = data.wear[0], data.wear[-1]
    keys = sorted(set(first["meshes"]) | set(last["meshes"]))
    fig, axes = plt.subplots(1, len(keys), figsize=(5 * len(keys), 3.8), squeeze=False)
    for ax, k in zip(axes[0], keys):
        for w, style in ((first, "-"), (last, "--")):
            if k in w["meshes"]:
                m = w["meshes"][k]
                tau, kk = tvms_curve(m["mean_stiffness"], m["harmonic_amplitude"], m["harmonic_phase"])
                ax.plot(tau, kk * 1e-6, style, label=f"{w['mesh_cycles']:.3g} cycles (t = {w['stamp']:.3g} s)")
        ax.set_title(k[0] + ("" if k[1] < 0 else f" planet {k[1]}"))
        ax.set_xlabel("mesh cycle from the pitch point")
        ax.set_ylabel("mesh stiffness [N/um]")
        ax.legend(fontsize=7)
    fig.suptitle("Time-varying mesh stiffness: first and last wear state")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
