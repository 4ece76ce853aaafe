"""What a drive-cycle run gives a user (issue #14, item 5, first part): from a recording
with ``reducer/operating_point``, the distance driven, the shares of standstill and
regeneration, the wear of each flank against kilometres with the wear acceleration stated
and the backlash extrapolated to a stated mileage, and the mesh-force distribution (the
load spectrum).  Figures in :func:`fig_drive_cycle`; the numbers in the replay report.

Distance is the integral of the samples' ``speed_demand`` (the cycle's vehicle speed).  The
wear states carry ``wear_acceleration`` (worn mesh cycles per simulated one), so wear at
distance d of the run is the wear of d x acceleration real kilometres; the extrapolation is
linear in kilometres (Archard at the cycle's load history: the rate of the last states).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, cast

import numpy as np

from sim_core.figures import pyplot
from wear_reducer.recording.read import TwinData

__all__ = ["EXTRAPOLATE_KM", "drive_cycle_summary", "fig_drive_cycle"]

EXTRAPOLATE_KM = 150_000.0  #: the mileage the backlash is extrapolated to [km] (a car's life)
_FLANKS = (("driver_wear_max", "drive, driver"), ("driven_wear_max", "drive, driven"),
           ("coast_driver_wear_max", "coast, driver"), ("coast_driven_wear_max", "coast, driven"))


def _op_arrays(data: TwinData) -> dict[str, np.ndarray] | None:
    ops = sorted(data.operating_point, key=lambda d: d["stamp"])
    if len(ops) < 2:
        return None
    return {k: np.array([d[k] for d in ops]) for k in ("stamp", "motor_speed", "motor_torque", "speed_demand")}


def _distance(t: np.ndarray, v: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Distance [m] at times ``at``: the integral of the monotone cubic through the speed
    samples (the curve sim_node follows, sim_core.dynamics.schedule), from the first sample."""
    from scipy.interpolate import PchipInterpolator

    return np.asarray(PchipInterpolator(t, v).antiderivative()(np.clip(at, t[0], t[-1])))


def drive_cycle_summary(data: TwinData) -> dict[str, Any] | None:
    """The drive cycle's numbers (module docstring); None without operating-point samples."""
    op = _op_arrays(data)
    if op is None:
        return None
    t_all, v_all = op["stamp"], op["speed_demand"]
    end = float(data.state["time"][-1]) if data.state is not None else float(t_all[-1])
    keep = t_all <= end + 1e-9  # samples the run reached (the curve beyond the last one still counts to `end`)
    t, v, tq = t_all[keep], v_all[keep], op["motor_torque"][keep]
    out: dict[str, Any] = {"samples": int(t.size), "duration_s": float(t[-1] - t[0]) if t.size > 1 else 0.0}
    if t.size < 2:
        return out
    dt = np.diff(t)
    mid_v = 0.5 * (v[1:] + v[:-1])
    mid_tq = 0.5 * (tq[1:] + tq[:-1])
    has_speed = bool(np.all(np.isfinite(v_all)))
    if has_speed:
        out["distance_km"] = float(_distance(t_all, v_all, np.array([end]))[0] / 1e3)
        out["top_speed_km_h"] = float(np.max(v) * 3.6)
        moving = mid_v > 0.1
        out["standstill_share"] = float(np.sum(dt[~moving]) / np.sum(dt))
        out["regeneration_share_of_moving"] = float(np.sum(dt[moving & (mid_tq < 0)]) / max(np.sum(dt[moving]), 1e-12))
    out["motor_torque_nm"] = {"min": float(np.min(tq)), "max": float(np.max(tq))}
    if data.wear and has_speed:
        acc = float(data.wear[-1]["wear_acceleration"])
        ws = [w for w in data.wear if w["stamp"] >= t[0] - 1e-9]
        km = _distance(t_all, v_all, np.array([w["stamp"] for w in ws])) / 1e3
        out["wear_acceleration"] = acc
        meshes: dict[str, Any] = {}
        for key in sorted({k for w in ws for k in w["meshes"]}):
            gap = np.array([w["meshes"][key]["gap_mean"] if key in w["meshes"] else np.nan for w in ws])
            m: dict[str, Any] = {f: float(cast(float, ws[-1]["meshes"][key].get(f, np.nan))) for f, _ in _FLANKS}
            if km.size >= 2 and km[-1] > km[0] and np.all(np.isfinite(gap[[0, -1]])):
                rate = (gap[-1] - gap[0]) / ((km[-1] - km[0]) * acc)  # m per real km
                m["gap_growth_um_per_1000_real_km"] = float(rate * 1e6 * 1e3)
                m[f"gap_at_{int(EXTRAPOLATE_KM)}_km_um"] = float(rate * EXTRAPOLATE_KM * 1e6)
            meshes[f"{key[0]}[{key[1]}]"] = m
        out["meshes"] = meshes
        out["real_km_equivalent"] = float((km[-1] - km[0]) * acc) if km.size else 0.0
    f = data.forces
    if f is not None and f["time"].size:
        F = f["sun_planet_force"][:, 0]
        F = F[np.isfinite(F)]
        q = np.percentile(F, [1, 5, 50, 95, 99])
        out["load_spectrum_sun_planet_n"] = {"p1": float(q[0]), "p5": float(q[1]), "median": float(q[2]),
                                             "p95": float(q[3]), "p99": float(q[4]), "max": float(np.max(F)),
                                             "min": float(np.min(F)),
                                             # the mesh force includes its damping, which acts in the clearance too
                                             "negative_share": float(np.mean(F < 0.0))}
    return out


def fig_drive_cycle(data: TwinData, summary: dict[str, Any] | None, path: Path) -> bool:
    """Speed and torque against time, each flank's wear against kilometres, the load spectrum."""
    op = _op_arrays(data)
    if op is None or summary is None:
        return False
    plt = pyplot()
    fig, ax = plt.subplots(3, 1, figsize=(10, 9))
    t = op["stamp"]
    ax[0].plot(t, op["speed_demand"] * 3.6, color="C0", label="vehicle speed [km/h]")
    a2 = ax[0].twinx()
    a2.plot(t, op["motor_torque"], color="C3", lw=0.8, label="motor torque [N m]")
    a2.axhline(0.0, color="grey", lw=0.5)
    ax[0].set_xlabel("simulation time [s]")
    ax[0].set_ylabel("vehicle speed [km/h]")
    a2.set_ylabel("motor torque [N m] (< 0: regeneration)")
    if data.wear and np.all(np.isfinite(op["speed_demand"])):
        km = _distance(t, op["speed_demand"], np.array([w["stamp"] for w in data.wear])) / 1e3
        for i, key in enumerate(sorted({k for w in data.wear for k in w["meshes"]})):
            for j, (fld, lab) in enumerate(_FLANKS):
                y = np.array([w["meshes"][key].get(fld, np.nan) if key in w["meshes"] else np.nan for w in data.wear])
                if np.nanmax(np.nan_to_num(y), initial=0.0) > 0:
                    ax[1].plot(km, y * 1e6, ("-", "--", ":", "-.")[j], color=f"C{i}", label=f"{key[0]} {lab}")
        ax[1].set_xlabel(f"distance driven [km] (x {summary.get('wear_acceleration', float('nan')):.3g} "
                         "worn: wear acceleration)")
        ax[1].set_ylabel("largest wear depth [um]")
        ax[1].legend(fontsize=7)
    f = data.forces
    if f is not None and f["time"].size:
        F = f["sun_planet_force"][:, 0]
        F = F[np.isfinite(F)]
        ax[2].hist(F, bins=200, log=True, color="C2")
        ax[2].set_xlabel("sun-planet mesh force [N] (samples; < 0: coast flank)")
        ax[2].set_ylabel("samples")
    fig.suptitle("Drive cycle: operating point, wear per flank against distance, load spectrum")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
