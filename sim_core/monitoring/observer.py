"""The wear observer (issue #15 item 3): the reducer's lost motion and equivalent clearance from
the signals a car has (sim_core.monitoring.sensors), with an interval -- never from the model's state.

**What is observed.** The motor's angle ahead of i times the wheel's is (sim_core.dynamics.stream.DriveSignals)

    D = theta_m - i theta_w = (X_ms + X_sp + X_rp + e + 2 X_cw) / R_s,

elastic wind-up plus lost motion. Quasi-statically, on one flank of every mesh, each term is
linear in the torque but the meshes' dead zones: crossing from drive to coast every mesh's
deflection jumps by twice its half clearance, so

    D(T) = a + c T + c' dT/dt + (L / 2) sgn(T),    L = 2 (b_sp + b_rp) / R_s,

with c the whole drive line's compliance referred to the motor (shafts, meshes, at standstill
also the tyre), c' its first-order lag (the damped response trails a slow torque by a nearly
constant time: within a half-cycle that term is odd in time, and a window cut unevenly around
the torque's peak would otherwise read it as part of L), a the offset (the frozen mesh phase's
error, the resolver's zero). The lost
motion L is the only part of D that changes sign with the torque, so it separates from the
wind-up (as large as L under a few N m) by least squares on samples away from the reversals,
where the drive line is quasi-static, and is insensitive to the torque estimate's gain error
(which c absorbs). The equivalent clearance along the lines of action is

    backlash_sum = L R_s / 2   (= b_sp + b_rp for identical in-phase planets and symmetric
                                half clearances; the half-sum over the flanks in the load path
                                with per-flank clearances),

and the implied mean flank wear the depth h that, equal on every flank in the load path, gives
it: each mesh's half clearance grows by the wear of its two flanks in contact (b + h_1 + h_2,
sim_core.mesh.backlash), so h = (backlash_sum - healthy sum) / 4.

**Where it is observable.** At standstill (the wheel-speed sensor reads 0 and its edge count
does not change: the wheel is held by the tyre, whose compliance is linear and joins c) with
torque reversals: the active test of ``--scenario reversal-test`` or a car's creep. While
driving, the ABS-class wheel angle is known only at its tone ring's edges (2 pi / 48 at the
wheel, 0.39 rad at the motor: a thousand times the lost motion), so D is not observable; the
observer says so rather than guess.

**Interval.** Half-cycles are the independent units: the noise of D, filtered at 20 Hz, forgets
within 0.1 s, the half-cycles used are 0.43 s apart at the default test (the sub-threshold span
and ``settle_s``), and the mean noise of neighbours is uncorrelated. L's
variance is the sandwich G^-1 (sum_q u_q u_q') G^-1 over the half-cycles' scores u_q = X_q' r_q
(X_q the half-cycle's regressors, r_q its residuals: all correlation within a half-cycle is
kept), each corrected for the share of its residuals the fit's four parameters absorb (its
leverage H_qq: u_q = X_q' (I - H_qq)^(-1/2) r_q, Bell and McCaffrey's CR2), and the interval is
L +- t_(m-4) of that standard error, Student's t for m half-cycles less four parameters (the
variance is read from 16 units at the default test). Nothing in it is fitted to a study;
docs/observer.md ("Accuracy") says why the former bootstrap over cycles was too narrow and what
the interval covers (noise, not the plant's model error: that bias is 0-1.3 %).

**Load sharing** (sim_core.monitoring.observer_checks; docs/observer.md, "Unequal wear over the planets").
With planets of unequal clearance a planet takes load only beyond its engagement torque, and the
fit then reads the clearance of the planets loaded over its torque range, not the mean. A planet
that engages inside that range makes D(T) stiffen there (a knee); the check refits the same
samples with each flank's own line and a shared curvature sgn(T) T^2 and tests a stiffening
one-sided at ``stiffening_alpha`` with the same half-cycle-clustered CR2 standard error (t of
m - 6 degrees of freedom). ``load_sharing``: "unequal" when significant and at least
``min_stiffening`` (the relative slope drop over the range; the advice names a test amplitude of
twice the knee's torque), "linear" when a drop of ``min_stiffening`` would have shown and none
did, "unknown" when it would not have (the default test on a reducer without the tyre's
compliance: the planets' wind-up over the range is 1e-5 rad, under the 12-bit resolver's
step). It sees nothing of a planet that engages beyond the amplitude (it carries no load), and a
knee only in proportion to the meshes' share of c (at standstill in the drive line the tyre
dominates c: "linear" there says nothing of the planets).

**Choice of samples.** |T| >= ``torque_fraction`` of the window's 99th percentile of |T| (default 0.5: at
a 2 Hz sinusoid that skips 83 ms around each reversal, where the free flight through the
clearance and the impact ring out) and the torque's sign held for at least ``settle_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim_core.monitoring.observer_checks import knee_test, load_sharing
from sim_core.monitoring.sensors import SENSOR_COLUMNS, SensorSamples
from sim_core.validate import ParameterError, check_int, check_range

__all__ = ["ObserverSettings", "WearEstimate", "estimate_wear", "samples_from_csv", "samples_to_csv", "CSV_COLUMNS"]

CSV_COLUMNS = SENSOR_COLUMNS  # the CSV of estimate-wear: the sensors' six drive-line channels


@dataclass(frozen=True)
class ObserverSettings:
    """ratio: motor speed / wheel speed (> 1, default 3: 1 + Z_r / Z_s); sun_base_radius_m: R_s
    (> 0, default 0.0563816 m, the paper's sun); healthy_backlash_sum_m: b_sp + b_rp of the
    healthy reducer (>= 0, default 1e-5 m: 1 + 1 b_d of 5 um); torque_fraction in (0, 1);
    min_torque_nm: a reversal needs |T| beyond this on both sides (> 0, default 2 N m);
    settle_s in [0, 10]; rate_window_s: half the span of the torque rate's central difference,
    in (0, 1]; filter_hz: the zero-phase low-pass of torque and D before the fit, in [0, 1e5]
    (0: none; default 20 Hz, 40 times a 0.5 Hz test); min_reversals (>= 2); level of the
    interval in (0, 1) (default 0.9); the load-sharing check (sim_core.monitoring.observer_checks):
    stiffening_alpha, its one-sided level in (0, 0.5] (default 0.01), and min_stiffening, the
    least relative slope drop over the fitted range it reports, in [0, 1] (default 0.1)."""

    ratio: float = 3.0
    sun_base_radius_m: float = 0.056381557247154504
    healthy_backlash_sum_m: float = 1e-5
    torque_fraction: float = 0.5
    min_torque_nm: float = 2.0
    settle_s: float = 0.1
    rate_window_s: float = 0.005
    filter_hz: float = 20.0
    min_reversals: int = 4
    level: float = 0.9
    stiffening_alpha: float = 0.01
    min_stiffening: float = 0.1

    def __post_init__(self) -> None:
        # (name, value, lo, hi, lo_open, hi_open)
        for args in (("ratio", self.ratio, 1.0, 1e3, True, False),
                     ("sun_base_radius_m", self.sun_base_radius_m, 0.0, 10.0, True, False),
                     ("healthy_backlash_sum_m", self.healthy_backlash_sum_m, 0.0, None, False, True),
                     ("torque_fraction", self.torque_fraction, 0.0, 1.0, True, True),
                     ("min_torque_nm", self.min_torque_nm, 0.0, 1e6, True, False),
                     ("settle_s", self.settle_s, 0.0, 10.0, False, False),
                     ("rate_window_s", self.rate_window_s, 0.0, 1.0, True, False),
                     ("filter_hz", self.filter_hz, 0.0, 1e5, False, False),
                     ("level", self.level, 0.0, 1.0, True, True),
                     ("stiffening_alpha", self.stiffening_alpha, 0.0, 0.5, True, False),
                     ("min_stiffening", self.min_stiffening, 0.0, 1.0, False, False)):
            name, v, lo, hi, lo_open, hi_open = args
            check_range(name, v, lo, hi, lo_open=lo_open, hi_open=hi_open)
        check_int("min_reversals", self.min_reversals, 2)


@dataclass(frozen=True)
class WearEstimate:
    """The observer's answer. observable False: ``reason`` says why, the numbers are NaN.
    lost_motion_rad: L at the motor (sun); backlash_sum_m and its interval [m]; reversals used;
    mean_flank_wear_m (and interval) implied; compliance_rad_per_nm: c; residual_rad: rms of the
    fit; samples used. The load-sharing check (sim_core.monitoring.observer_checks, docs/observer.md
    "Unequal wear over the planets"): load_sharing "unequal" (D(T) stiffens inside the fitted
    torque range: a planet takes load there and the estimate is not the mean over the planets),
    "linear" (the test could resolve a slope drop of min_stiffening and saw none: no planet joins
    inside the range; one that never engages stays invisible) or "unknown" (not observable, or too
    noisy to resolve one); stiffening, the relative slope drop over the range, with its t, one-sided
    p and the drop the check flags half the time (detectable_stiffening); knee_torque_nm, a hinge
    fit's knee (when unequal); advice, what to do."""

    observable: bool
    reason: str
    lost_motion_rad: float
    backlash_sum_m: float
    interval_m: tuple[float, float]
    reversals: int
    mean_flank_wear_m: float
    wear_interval_m: tuple[float, float]
    compliance_rad_per_nm: float
    residual_rad: float
    samples: int
    level: float
    load_sharing: str = "unknown"
    stiffening: float = math.nan
    stiffening_t: float = math.nan
    stiffening_p: float = math.nan
    detectable_stiffening: float = math.nan
    knee_torque_nm: float = math.nan
    advice: str = ""

    def as_dict(self) -> dict[str, Any]:
        def f(x: float) -> float | None:
            return None if not math.isfinite(x) else float(x)

        return {"observable": self.observable, "reason": self.reason, "lost_motion_rad": f(self.lost_motion_rad),
                "backlash_sum_m": f(self.backlash_sum_m), "interval_m": [f(self.interval_m[0]), f(self.interval_m[1])],
                "reversals": self.reversals, "mean_flank_wear_m": f(self.mean_flank_wear_m),
                "wear_interval_m": [f(self.wear_interval_m[0]), f(self.wear_interval_m[1])],
                "compliance_rad_per_nm": f(self.compliance_rad_per_nm), "residual_rad": f(self.residual_rad),
                "samples": self.samples, "level": self.level, "load_sharing": self.load_sharing,
                "stiffening": f(self.stiffening), "stiffening_t": f(self.stiffening_t),
                "stiffening_p": f(self.stiffening_p), "detectable_stiffening": f(self.detectable_stiffening),
                "knee_torque_nm": f(self.knee_torque_nm), "advice": self.advice}


def _none(reason: str, reversals: int, level: float, samples: int = 0) -> WearEstimate:
    n = math.nan
    return WearEstimate(False, reason, n, n, (n, n), reversals, n, (n, n), n, n, samples, level)


def _fit(D: np.ndarray, T: np.ndarray, dT: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, float]:
    """Least squares D = a + c T + c' dT/dt + (L / 2) sgn(T): coefficients (a, c, c', L), rms residual."""
    A = np.column_stack([np.ones_like(T), T, dT, 0.5 * s])
    coef, *_ = np.linalg.lstsq(A, D, rcond=None)
    r = D - A @ coef
    return coef, float(np.sqrt(np.mean(r * r))) if r.size else math.nan


def _half_cycles(samples: SensorSamples, cfg: ObserverSettings) -> (
        tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray], list[int], int] | WearEstimate):
    """D, T, dT/dt (filtered) and the half-cycles used (sample indices, torque sign) with the
    reversals counted; or the reason the window is not observable."""
    t = np.asarray(samples.time_s, dtype=float)
    if t.size < 10:
        return _none(f"too few samples ({t.size})", 0, cfg.level, int(t.size))
    D = np.asarray(samples.motor_angle_rad, dtype=float) - cfg.ratio * np.asarray(samples.wheel_angle_rad, dtype=float)
    T = np.asarray(samples.motor_torque_nm, dtype=float)
    ws = np.asarray(samples.wheel_speed_rad_s, dtype=float)
    wa = np.asarray(samples.wheel_angle_rad, dtype=float)
    still = (ws == 0.0) & (np.abs(np.diff(wa, prepend=wa[0])) == 0.0)
    if not np.any(still):
        return _none("the wheel turns: an ABS-class wheel angle (tone-ring edges, 2 pi / teeth) hides the lost "
                     "motion while driving; observable at standstill with torque reversals (reversal-test)",
                     0, cfg.level, int(t.size))
    # the torque's rate over +-rate_window_s (a central difference of the measured torque): the
    # drive line's response lags the torque (damping), a term odd in time within each half-cycle
    # zero-phase low-pass of the torque estimate and of D (the test is slow, the current sensor's
    # noise broadband: noise in the regressors would bias the fit, errors in variables)
    dt_med = max(float(np.median(np.diff(t))), 1e-12)
    if cfg.filter_hz > 0 and cfg.filter_hz < 0.4 / dt_med and t.size > 30:
        from scipy.signal import butter, sosfiltfilt

        sos = butter(2, cfg.filter_hz, fs=1.0 / dt_med, output="sos")
        T = sosfiltfilt(sos, T)
        D = sosfiltfilt(sos, D)
    w = max(1, int(round(cfg.rate_window_s / dt_med)))
    dT = np.zeros_like(T)
    dT[w:-w] = (T[2 * w:] - T[:-2 * w]) / (t[2 * w:] - t[:-2 * w])
    tmax = float(np.quantile(np.abs(T[still]), 0.99))  # (a start-up transient does not set the scale)
    thr = max(cfg.torque_fraction * tmax, cfg.min_torque_nm)
    sign = np.where(T >= thr, 1, np.where(T <= -thr, -1, 0)) * still
    # half-cycles: maximal runs of one sign (runs separated by sub-threshold samples or motion)
    blocks: list[tuple[int, int, int]] = []  # (start, end, sign)
    i = 0
    n = t.size
    while i < n:
        if sign[i] == 0:
            i += 1
            continue
        j = i
        while j + 1 < n and sign[j + 1] == sign[i]:
            j += 1
        blocks.append((i, j + 1, int(sign[i])))
        i = j + 1
    # drop the first settle_s of each half-cycle (the reversal's ringing)
    used: list[np.ndarray] = []
    signs: list[int] = []
    for a, b, sg in blocks:
        idx = np.arange(a, b)
        idx = idx[t[idx] >= t[a] + cfg.settle_s]
        if idx.size >= 3:
            used.append(idx)
            signs.append(sg)
    rev = sum(1 for k in range(1, len(signs)) if signs[k] != signs[k - 1])
    if rev < cfg.min_reversals or len(set(signs)) < 2:
        return _none(f"{rev} torque reversals at standstill with |T| >= {thr:.3g} N m (need {cfg.min_reversals})",
                     rev, cfg.level, int(t.size))
    return D, T, dT, used, signs, rev


def estimate_wear(samples: SensorSamples, settings: ObserverSettings | None = None) -> WearEstimate:
    """The lost motion and equivalent clearance (module docstring) from sensor readings."""
    cfg = settings or ObserverSettings()
    hc = _half_cycles(samples, cfg)
    if isinstance(hc, WearEstimate):
        return hc
    D, T, dT, used, signs, rev = hc
    allidx = np.concatenate(used)
    s = np.concatenate([np.full(u.size, sg, dtype=float) for u, sg in zip(used, signs)])
    coef, res = _fit(D[allidx], T[allidx], dT[allidx], s)
    L = float(coef[3])
    Llo, Lhi = _interval(*_normal_equations(D, T, dT, used, signs), coef, cfg.level)
    R = cfg.sun_base_radius_m
    bs = L * R / 2
    iv = (Llo * R / 2, Lhi * R / 2)
    h0 = cfg.healthy_backlash_sum_m
    return WearEstimate(True, "", L, bs, iv, rev, (bs - h0) / 4, ((iv[0] - h0) / 4, (iv[1] - h0) / 4),
                        float(coef[1]), res, int(allidx.size), cfg.level,
                        **load_sharing(knee_test(D, T, dT, used, signs), cfg.stiffening_alpha, cfg.min_stiffening))


def _normal_equations(D: np.ndarray, T: np.ndarray, dT: np.ndarray, used: list[np.ndarray],
                      signs: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Each half-cycle's normal equations of the fit (the fit is linear: the whole fit's are their sum)."""
    G = np.empty((len(used), 4, 4))
    h = np.empty((len(used), 4))
    for q, (u, sg) in enumerate(zip(used, signs)):
        X = np.column_stack([np.ones(u.size), T[u], dT[u], np.full(u.size, 0.5 * sg)])
        G[q], h[q] = X.T @ X, X.T @ D[u]
    return G, h


def _interval(G: np.ndarray, h: np.ndarray, coef: np.ndarray, level: float) -> tuple[float, float]:
    """The interval of L (module docstring, "Interval"): a cluster-robust standard error over the
    half-cycles (their normal equations G, h; the fit's coefficients), each half-cycle's score
    corrected for its own leverage (Bell and McCaffrey's CR2), with Student's t of m - 4 degrees of
    freedom for m half-cycles."""
    Gi = np.linalg.inv(G.sum(axis=0))
    m = len(G)
    U = np.empty((m, 4))
    for q in range(m):
        g = h[q] - G[q] @ coef  # X_q' r_q: the half-cycle's score at the fit
        # X_q = Q R in the half-cycle's own column space (rank 3: the constant and the sign are
        # one column within a half-cycle); its leverage on the fit is Q M Q', M = R G^-1 R', and
        # X_q' (I - Q M Q')^(-1/2) r_q = R' (I - M)^(-1/2) Q' r_q, with Q' r_q = R'^+ g
        lam, V = np.linalg.eigh(G[q])
        k = lam > 1e-10 * lam.max()
        R = np.sqrt(lam[k])[:, None] * V[:, k].T
        w, E = np.linalg.eigh(np.eye(int(k.sum())) - R @ Gi @ R.T)
        Qr = (V[:, k].T @ g) / np.sqrt(lam[k])
        U[q] = R.T @ (E @ ((E.T @ Qr) / np.sqrt(np.clip(w, 1e-9, None))))
    se = math.sqrt(max(float((Gi @ (U.T @ U) @ Gi)[3, 3]), 0.0))
    from scipy.special import stdtrit

    half = float(stdtrit(max(m - 4, 1), 1 - (1 - level) / 2)) * se
    return float(coef[3]) - half, float(coef[3]) + half


def samples_from_csv(path: str) -> SensorSamples:
    """Sensor readings from a CSV with the header :data:`CSV_COLUMNS` (any order; SI units).

    A bad value is refused with its place, line (the header is line 1) and column, since a
    sensor export of hours has millions of rows: a ragged row, a value that is not a number or
    not finite, time_s not increasing, a file that is not UTF-8 text (a binary file)."""
    import csv

    def bad(where: str, allowed: str) -> ParameterError:
        return ParameterError("signals", path, f"{allowed} ({where})")

    with open(path, newline="", encoding="utf-8") as fh:
        rd = csv.reader(fh)
        try:
            try:
                head = [h.strip() for h in next(rd)]
            except StopIteration:
                raise ParameterError("signals", path, f"a CSV with the header {', '.join(CSV_COLUMNS)}") from None
            missing = [c for c in CSV_COLUMNS if c not in head]
            if missing:
                raise ParameterError("signals", path, f"a CSV with the columns {', '.join(CSV_COLUMNS)} (missing: "
                                     f"{', '.join(missing)})")
            cols = [head.index(c) for c in CSV_COLUMNS]
            rows: list[list[float]] = []
            lines: list[int] = []
            for r in rd:
                if not r:
                    continue
                if len(r) != len(head):
                    raise bad(f"line {rd.line_num}: {len(r)} values, the header has {len(head)} columns",
                              f"a row of {len(head)} values")
                vals = []
                for c, k in zip(CSV_COLUMNS, cols):
                    try:
                        v = float(r[k])
                    except ValueError:
                        raise bad(f"line {rd.line_num}, column {c}: {r[k].strip()[:40]!r}", "numbers") from None
                    if not math.isfinite(v):
                        raise bad(f"line {rd.line_num}, column {c}: {r[k].strip()}", "finite numbers")
                    vals.append(v)
                if rows and vals[0] <= rows[-1][0]:
                    raise bad(f"line {rd.line_num}, column time_s: {r[cols[0]].strip()} after "
                              f"{rows[-1][0]!r} on line {lines[-1]}", "increasing time_s")
                rows.append(vals)
                lines.append(rd.line_num)
        except UnicodeDecodeError:
            raise bad(_first_undecodable(path), "a UTF-8 text CSV") from None
        except csv.Error as exc:
            raise bad(f"line {rd.line_num}: {exc}", "a CSV") from None
    a = np.array(rows, dtype=float).reshape(-1, 6)
    return SensorSamples(*(a[:, k].copy() for k in range(6)))


def _first_undecodable(path: str) -> str:
    """Where a file stops being UTF-8: the text layer decodes ahead of the CSV reader in blocks,
    so its error does not tell the line; line by line does (no UTF-8 sequence holds a newline)."""
    with open(path, "rb") as fh:
        for n, line in enumerate(fh, 1):
            try:
                line.decode("utf-8")
            except UnicodeDecodeError as exc:
                return f"line {n}, byte {exc.start + 1}: {exc.reason}; a binary file?"
    return "not UTF-8"


def samples_to_csv(samples: SensorSamples, path: str) -> None:
    """Write sensor readings as the CSV :func:`samples_from_csv` reads (full float precision)."""
    cols = [samples.time_s, samples.motor_angle_rad, samples.motor_speed_rad_s, samples.wheel_angle_rad,
            samples.wheel_speed_rad_s, samples.motor_torque_nm]
    a = np.column_stack([np.asarray(c, dtype=float) for c in cols]) if len(samples) else np.zeros((0, 6))
    np.savetxt(path, a, delimiter=",", header=",".join(CSV_COLUMNS), comments="", fmt="%.17g")
