"""Time-varying mesh stiffness by the potential energy method, healthy or worn.

The equations, with their derivation, are in docs/mesh-physics.md
("Mesh stiffness").  In short, for a unit normal force at a profile point:

* Hertz (paper Eq. 35, generalised to two materials):
  1/k_h = 2/(pi L) [(1-nu_1^2)/E_1 + (1-nu_2^2)/E_2]
  = 4 (1-nu^2)/(pi E L) for one material.
* Bending, shear, axial compression of the tooth as a cantilever of
  variable section (Eqs. 23-25, 32-34), integrated along the tooth
  centreline x from the root section to the contact point:
  1/k_b = int M(x)^2 / (E I(x)) dx,  M = (x_c - x) cos a_m - (y_c - y_0(x)) sin a_m
  1/k_s = int 1.2 cos^2 a_m / (G A(x)) dx
  1/k_a = int sin^2 a_m / (E A(x)) dx
  with I = t^3 L / 12, A = t L, t(x) the local tooth thickness and y_0 the
  section centroid.  Wear thins the section (t = 2 y - h_w1/cos - h_w2/cos on
  the two flanks), which is what lowers the stiffness; the paper's Eqs. 23-25
  only shorten the beam, which would make a worn tooth stiffer.
* Fillet-foundation (Sainsot, Velex & Duverger 2004, replacing the garbled
  Eq. 39 and Table 1 whose minus signs were lost):
  1/k_f = cos^2 a_m / (E L) [L* (u_f/S_f)^2 + M* (u_f/S_f) + P* (1 + Q* tan^2 a_m)]
  X* = A/theta_f^2 + B h^2 + C h/theta_f + D/theta_f + E h + F,  h = r_f / r_int.
* Pair: 1/k = 1/k_h + sum over both gears of (1/k_b + 1/k_s + 1/k_a + 1/k_f)
  (Eq. 31); mesh: the sum over the pairs in contact (Eq. 31, double zone).

The integrals are Gauss-Legendre quadratures in the profile radius, written
once for external and internal teeth from the tooth outline psi(r)
(:func:`sim_core.mesh.geometry.tooth_half_angle`).  An independent closed-form
check for external teeth (Tian's angle integrals) lives in the tests.
"""

from __future__ import annotations

import math
import threading
import warnings
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from sim_core.mesh.fourier import fourier_coefficients
from sim_core.mesh.geometry import MeshGeometry, force_angle, mesh_geometry, tooth_half_angle
from sim_core.mesh.params import Gear, MeshPair

__all__ = [
    "SAINSOT_COEFFS",
    "FlankWear",
    "ToothCompliance",
    "OutlineCache",
    "TOOTH_OUTLINES",
    "hertz_compliance",
    "tooth_compliance",
    "fillet_coefficients",
    "pair_stiffness",
    "MeshStiffness",
    "mesh_stiffness",
    "fourier_coefficients",
]

# Sainsot et al. (2004), Table 1 with its signs: rows L*, M*, P*, Q*; columns
# A, B, C, D, E, F of X = A/theta^2 + B h^2 + C h/theta + D/theta + E h + F.
SAINSOT_COEFFS = np.array(
    [
        [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
        [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
        [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
        [-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904],
    ]
)
# Range over which the fit is trusted here; outside it a warning is issued.
SAINSOT_H_RANGE = (1.4, 7.0)
SAINSOT_THETA_RANGE = (0.01, 0.13)

# Relative distance [-] from an end of a wear profile's radius range within which a radius
# reads the end's depth (FlankWear.at): 1e-9 of a 60 mm radius is 60 pm, below any
# measurable wear and some 1e7 ulps, far above the rounding of the geometry (a few ulps).
PROFILE_END_RTOL = 1e-9

_GL_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    if n not in _GL_CACHE:
        _GL_CACHE[n] = np.polynomial.legendre.leggauss(n)
    return _GL_CACHE[n]


@dataclass(frozen=True)
class FlankWear:
    """Wear depth [m] (normal to the profile) of one flank, against radius [m].

    ``radius`` must be increasing.  Outside the tabulated range the depth is
    zero (below the active profile nothing is worn).  A radius within
    :data:`PROFILE_END_RTOL` of an end of the range reads the end's depth: the
    contact radius at an end of the path (the tip, the start of active profile) is
    computed by a different route than the grid's end (hypot of the path coordinate
    against the tip radius of the gear data), and the two agree only to a few ulps,
    in either direction depending on the CPU's rounding.  Without the tolerance a
    pair entering contact at the driven tip read zero wear on one machine and the
    full depth on another (issue #20, item 1).
    """

    radius: np.ndarray
    depth: np.ndarray

    def __post_init__(self) -> None:
        r, h = np.asarray(self.radius, dtype=float), np.asarray(self.depth, dtype=float)
        if r.ndim != 1 or r.shape != h.shape or r.size < 1:
            raise ValueError(f"FlankWear radius {r.shape} / depth {h.shape} are invalid: allowed two 1-D arrays "
                             "of one length >= 1")
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(h)) and np.all(np.diff(r) >= 0)):
            raise ValueError("FlankWear radius / depth are invalid: allowed finite values, radius non-decreasing [m]")

    def at(self, r: npt.ArrayLike) -> np.ndarray:
        x = np.asarray(r, dtype=float)
        lo, hi = self.radius[0], self.radius[-1]
        tol = PROFILE_END_RTOL * max(abs(lo), abs(hi))
        d = np.interp(x, self.radius, self.depth)  # beyond the grid: the end's depth
        return np.where((x < lo - tol) | (x > hi + tol), 0.0, d)

    @staticmethod
    def from_path(r: npt.ArrayLike, h: npt.ArrayLike) -> "FlankWear":
        r, h = np.asarray(r, float), np.asarray(h, float)
        order = np.argsort(r)
        return FlankWear(r[order], h[order])

    def plus(self, other: "FlankWear | None") -> "FlankWear":
        """The flank worn by both (a planet flank meets the sun in one direction of torque and
        the ring in the other): depths added on the union of the two radius grids."""
        if other is None:
            return self
        r = np.union1d(self.radius, other.radius)
        return FlankWear(r, self.at(r) + other.at(r))


@dataclass(frozen=True)
class ToothCompliance:
    """Compliances [m/N] of one tooth for a unit normal force at each radius."""

    bending: np.ndarray
    shear: np.ndarray
    axial: np.ndarray
    fillet: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.bending + self.shear + self.axial + self.fillet


def contact_compliance_per_pa(g1: Gear, g2: Gear) -> float:
    """1/E* [1/Pa] of two gears' materials: sum (1 - nu_i^2) / E_i, Hertz's contact modulus
    E* inverted (used by the Hertz stiffness, Eq. 35, and the wear model's Hertz width)."""
    return sum((1 - g.material.poisson_ratio**2) / g.material.youngs_modulus_pa for g in (g1, g2))


def hertz_compliance(g1: Gear, g2: Gear) -> float:
    """1/k_h [m/N] of a line contact of face width min(L1, L2) (Eq. 35): 2 / (pi L E*)."""
    L = min(g1.face_width_m, g2.face_width_m)
    return 2.0 * contact_compliance_per_pa(g1, g2) / (math.pi * L)


def _root_geometry(gear: Gear) -> tuple[float, float, float]:
    """Root section: radius where the beam starts, its centreline coordinate
    X0 and the half angle theta_f of the tooth on the root circle."""
    rf = gear.root_radius
    theta_f = float(tooth_half_angle(gear, rf))
    return rf, rf * math.cos(theta_f), theta_f


def fillet_coefficients(gear: Gear, warn: bool = True) -> tuple[float, float, float, float, float, float]:
    """(L*, M*, P*, Q*, h, theta_f) of Sainsot's formula for this gear.

    External gear: h = r_f / r_bore.  Internal gear: Sainsot fitted external
    gears only; the ring rim is treated by the mirrored ratio
    h = r_rim / r_f (documented extrapolation).
    """
    rf, _, theta_f = _root_geometry(gear)
    # bore_radius_m is never None after Gear.__post_init__.
    h = cast(float, gear.bore_radius_m) / rf if gear.internal else rf / cast(float, gear.bore_radius_m)
    if warn and not (SAINSOT_H_RANGE[0] <= h <= SAINSOT_H_RANGE[1]
                     and SAINSOT_THETA_RANGE[0] <= theta_f <= SAINSOT_THETA_RANGE[1]):
        warnings.warn(
            f"Sainsot fillet fit used outside its range for z={gear.teeth}: h={h:.3f} "
            f"(fit {SAINSOT_H_RANGE}), theta_f={theta_f:.4f} rad (fit {SAINSOT_THETA_RANGE})",
            stacklevel=2,
        )
    v = np.array([1 / theta_f**2, h**2, h / theta_f, 1 / theta_f, h, 1.0])
    Ls, Ms, Ps, Qs = SAINSOT_COEFFS @ v
    return Ls, Ms, Ps, Qs, h, theta_f


@dataclass(frozen=True)
class _Segment:
    """Quadrature nodes of one part of the tooth centreline (healthy geometry)."""

    x: np.ndarray  # centreline coordinate of the nodes, root -> tip [m]
    w: np.ndarray  # Gauss weights times dx/dr [m]
    y: np.ndarray  # healthy half thickness at the nodes [m]
    r: np.ndarray | None  # node radii [m] where wear thins the section (None: the straight root part)
    cos_n: np.ndarray | None  # cos of the profile normal's angle at the nodes


@dataclass(frozen=True)
class _ToothQuadrature:
    """Everything of :func:`tooth_compliance` that depends on the gear and the contact radii only.

    The healthy outline (psi, the force angle, dX/dr) takes most of a call's time and is the same
    at every wear update, since the contact radii are fixed grids (the phases of a mesh cycle, the
    wear profile's points): it is computed once per (gear, radii, n_gauss) and kept.  Only the
    worn thicknesses and the sums are evaluated per call, with the same operations in the same
    order as before, so the result is unchanged to the bit.
    """

    Xc: np.ndarray
    y_c: np.ndarray
    cos_c: np.ndarray
    xc: np.ndarray
    ca: np.ndarray
    sa: np.ndarray
    tan_am: np.ndarray
    segments: tuple[_Segment, ...]
    rf: float  # root radius [m]
    theta_f: float  # half angle of the tooth on the root circle [rad]
    fillet: tuple[float, float, float, float]  # Sainsot's L*, M*, P*, Q*

    @property
    def nbytes(self) -> int:
        arrays = [self.Xc, self.y_c, self.cos_c, self.xc, self.ca, self.sa, self.tan_am]
        arrays += [a for sg in self.segments for a in (sg.x, sg.w, sg.y, sg.r, sg.cos_n) if a is not None]
        return sum(a.nbytes if a.base is None or a.flags.owndata else a.base.nbytes for a in arrays)


def _outline(gear: Gear, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(X, y, cos of the normal's angle, psi) of the healthy flank at radii r."""
    psi = tooth_half_angle(gear, r)
    return r * np.cos(psi), r * np.sin(psi), np.cos(force_angle(gear, np.maximum(r, gear.base_radius))), psi


def _tooth_quadrature(gear: Gear, rc: np.ndarray, n_gauss: int) -> _ToothQuadrature:
    rb = gear.base_radius
    rf, X0, _ = _root_geometry(gear)
    sign = -1.0 if gear.internal else 1.0  # x = sign (X - X0): root -> tip
    Xc, y_c, cos_c, _ = _outline(gear, rc)
    am = force_angle(gear, rc)
    xi, wi = _gauss(n_gauss)
    segments = []
    if not gear.internal and rf < rb:
        # Straight part between root circle and base circle: constant thickness.
        yb = float(rb * math.sin(tooth_half_angle(gear, rb)))
        xb = rb * math.cos(float(tooth_half_angle(gear, rb))) - X0
        xs = 0.5 * xb * (xi + 1.0)
        xk = np.broadcast_to(xs, (rc.size, n_gauss))
        segments.append(_Segment(xk, np.broadcast_to(0.5 * xb * wi, xk.shape), np.full_like(xk, yb), None, None))
    # Involute part, Gauss nodes in radius between the root end and r_contact.
    ra = rc[:, None]
    rs = rf if gear.internal else max(rf, rb)  # external: the involute starts at the base circle at the lowest
    half = 0.5 * (ra - rs)
    rk = rs + half * (xi[None, :] + 1.0)
    Xk, yk, cos_k, psi_k = _outline(gear, rk)
    # dX/dr = cos(psi) - r sin(psi) psi'(r), psi' = -/+ tan(alpha_r)/r.
    tan_ar = np.sqrt(np.maximum((rk / rb) ** 2 - 1.0, 0.0))
    dpsi = (tan_ar / rk) * (1.0 if gear.internal else -1.0)
    dXdr = np.cos(psi_k) - rk * np.sin(psi_k) * dpsi
    segments.append(_Segment(sign * (Xk - X0), np.abs(dXdr) * np.abs(half) * wi[None, :], yk, rk, cos_k))
    for a in (Xc, y_c, cos_c, am, *(v for sg in segments for v in (sg.x, sg.w, sg.y))):
        a.flags.writeable = False  # shared between calls
    Ls, Ms, Ps, Qs, _, theta_f = fillet_coefficients(gear, warn=False)
    return _ToothQuadrature(Xc, y_c, cos_c, sign * (Xc - X0), np.cos(am), np.sin(am), np.tan(am), tuple(segments),
                            rf, theta_f, (Ls, Ms, Ps, Qs))


class OutlineCache:
    """The healthy tooth outlines kept by :func:`tooth_compliance`: least recently used first
    out once their arrays pass ``max_bytes`` (default 64 MB: the twin's gear set needs 12
    outlines of a few hundred kB; a finer grid costs n_radii x n_gauss x 7 doubles).  Keyed by
    the gear (a frozen dataclass), the radii's bytes and the Gauss order, so a caller changing
    its array afterwards changes nothing kept.  ``max_bytes = 0`` neither keeps nor reads
    anything (every call recomputes: what bench/bench_wear_update.py compares against).
    Thread-safe: the nodes' worker threads share it."""

    def __init__(self, max_bytes: int = 64 << 20) -> None:
        self.max_bytes = int(max_bytes)
        self._kept: OrderedDict[tuple[Gear, bytes, int], tuple[_ToothQuadrature, int]] = OrderedDict()  # and its bytes
        self._bytes = 0
        self._lock = threading.Lock()
        self.hits = self.misses = 0

    def get(self, gear: Gear, rc: np.ndarray, n_gauss: int) -> _ToothQuadrature:
        """The outline of ``gear`` at contact radii ``rc`` (1-D float array) [m]."""
        if self.max_bytes <= 0:
            return _tooth_quadrature(gear, rc.copy(), int(n_gauss))
        key = (gear, rc.tobytes(), int(n_gauss))
        with self._lock:
            kept = self._kept.get(key)
            if kept is not None:
                self._kept.move_to_end(key)
                self.hits += 1
                return kept[0]
            self.misses += 1
        q = _tooth_quadrature(gear, rc.copy(), int(n_gauss))
        nb = q.nbytes
        with self._lock:
            if key not in self._kept and nb <= self.max_bytes:
                self._kept[key] = (q, nb)
                self._bytes += nb
                while self._bytes > self.max_bytes:
                    self._bytes -= self._kept.popitem(last=False)[1][1]
        return q

    def clear(self) -> None:
        with self._lock:
            self._kept.clear()
            self._bytes = 0
            self.hits = self.misses = 0

    @property
    def kept_bytes(self) -> int:
        return self._bytes

    def __len__(self) -> int:
        return len(self._kept)


TOOTH_OUTLINES = OutlineCache()


def _thinned(y: np.ndarray, wear: FlankWear | None, r: np.ndarray, cos_n: np.ndarray) -> np.ndarray:
    """Half thickness of a flank worn by ``wear`` (normal depth h_w thins it by h_w / cos a_m)."""
    return y - (wear.at(r) / cos_n if wear is not None else 0.0)


def tooth_compliance(
    gear: Gear,
    r_contact: npt.ArrayLike,
    loaded_wear: FlankWear | None = None,
    other_wear: FlankWear | None = None,
    n_gauss: int = 32,
) -> ToothCompliance:
    """Compliances of one tooth loaded at radius ``r_contact`` (array) [m/N].

    ``loaded_wear`` is the wear of the flank in contact, ``other_wear`` that
    of the opposite flank (the planet's two flanks both wear: one meets the
    sun, the other the ring).  Wear reduces the local thickness by
    h_w / cos(a_m), a_m being the angle of the profile normal to the
    perpendicular to the centreline.
    """
    rc = np.ascontiguousarray(np.atleast_1d(np.asarray(r_contact, dtype=float)))
    q = TOOTH_OUTLINES.get(gear, rc, int(n_gauss))
    E = gear.material.youngs_modulus_pa
    G = gear.material.shear_modulus_pa
    L = gear.face_width_m
    rf, theta_f = q.rf, q.theta_f
    sign = -1.0 if gear.internal else 1.0

    # Contact point (on the worn loaded flank).
    yc = _thinned(q.y_c, loaded_wear, rc, q.cos_c)
    xc, ca, sa = q.xc, q.ca, q.sa

    cb = np.zeros(rc.size)
    cs = np.zeros(rc.size)
    cax = np.zeros(rc.size)
    for sg in q.segments:
        if sg.r is None:
            ylk = yok = sg.y
        else:
            assert sg.cos_n is not None
            ylk = _thinned(sg.y, loaded_wear, sg.r, sg.cos_n)
            yok = _thinned(sg.y, other_wear, sg.r, sg.cos_n)
        xk, wk = sg.x, sg.w
        t = ylk + yok
        y0 = 0.5 * (ylk - yok)  # centroid offset towards the loaded flank
        M = (xc[:, None] - xk) * ca[:, None] - (yc[:, None] - y0) * sa[:, None]
        inertia = t**3 * L / 12.0
        area = t * L
        cb += np.sum(wk * M**2 / (E * inertia), axis=1)
        cs += np.sum(wk * 1.2 * ca[:, None] ** 2 / (G * area), axis=1)
        cax += np.sum(wk * sa[:, None] ** 2 / (E * area), axis=1)

    # Fillet foundation: u_f from the root circle to where the load line
    # crosses the centreline, S_f the root chord arc 2 r_f theta_f.
    Ls, Ms, Ps, Qs = q.fillet
    X_int = q.Xc - sign * yc * q.tan_am
    uf = sign * (X_int - rf)
    Sf = 2.0 * rf * theta_f
    ratio = uf / Sf
    cf = ca**2 / (E * L) * (Ls * ratio**2 + Ms * ratio + Ps * (1.0 + Qs * q.tan_am ** 2))
    return ToothCompliance(cb, cs, cax, cf)


def pair_stiffness(
    geom: MeshGeometry,
    s: npt.ArrayLike,
    driver_wear: tuple[FlankWear | None, FlankWear | None] = (None, None),
    driven_wear: tuple[FlankWear | None, FlankWear | None] = (None, None),
    n_gauss: int = 32,
    detail: bool = False,
) -> Any:
    """Stiffness [N/m] of one tooth pair in contact at line-of-action position s.

    ``driver_wear`` / ``driven_wear`` are (loaded flank, opposite flank) wear.
    With ``detail`` also returns the two ToothCompliance and the Hertz term.
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    m = geom.mesh
    c1 = tooth_compliance(m.driver, geom.radius_driver(s), *driver_wear, n_gauss=n_gauss)
    c2 = tooth_compliance(m.driven, geom.radius_driven(s), *driven_wear, n_gauss=n_gauss)
    ch = hertz_compliance(m.driver, m.driven)
    k = 1.0 / (ch + c1.total + c2.total)
    return (k, c1, c2, ch) if detail else k


@dataclass(frozen=True)
class MeshStiffness:
    """One mesh cycle of the time-varying mesh stiffness.

    phase: mesh-cycle fraction in [0, 1); phase 0 is the instant a tooth
    pair enters contact at s_start, and the reference pair's position is
    s = s_start + phase * p_b.
    k: mesh stiffness [N/m] at each phase; pairs: tooth pairs in contact.
    pitch_phase: phase at which the reference pair passes the pitch point.
    """

    geometry: MeshGeometry
    phase: np.ndarray
    k: np.ndarray
    pairs: np.ndarray

    @property
    def mean(self) -> float:
        return float(np.mean(self.k))

    @property
    def pitch_phase(self) -> float:
        g = self.geometry
        return ((g.s_pitch - g.s_start) / g.base_pitch) % 1.0

    def harmonics(self, n: int = 10, reference: str = "pitch") -> tuple[float, np.ndarray, np.ndarray]:
        """(mean, amplitudes k_u, phases phi_u) of Eq. 47,
        k(tau) = k_mean + sum_u k_u cos(2 pi u tau + phi_u), where tau is the
        mesh-cycle fraction counted from the pitch-point passage (``reference
        = "pitch"``) or from the start of contact (``"start"``)."""
        shift = self.pitch_phase if reference == "pitch" else 0.0
        return fourier_coefficients(self.k, n, shift)


def mesh_stiffness(
    mesh: MeshPair | MeshGeometry,
    n_points: int = 400,
    driver_wear: tuple[FlankWear | None, FlankWear | None] = (None, None),
    driven_wear: tuple[FlankWear | None, FlankWear | None] = (None, None),
    n_gauss: int = 32,
) -> MeshStiffness:
    """The TVMS over one mesh cycle at ``n_points`` phases (Eqs. 31, 45-46)."""
    geom = mesh if isinstance(mesh, MeshGeometry) else mesh_geometry(mesh)
    phase = np.arange(n_points) / n_points
    pb = geom.base_pitch
    n_max = int(math.ceil(geom.contact_ratio)) + 1
    s = geom.s_start + (phase[:, None] + np.arange(n_max)[None, :]) * pb
    inside = s <= geom.s_end + 1e-15
    kp = np.zeros_like(s)
    kp[inside] = pair_stiffness(geom, s[inside], driver_wear, driven_wear, n_gauss)
    return MeshStiffness(geom, phase, kp.sum(axis=1), inside.sum(axis=1))
