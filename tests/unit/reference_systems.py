"""Generating equations of the Lyapunov reference set and their tangent-space exponents.

Each flow is integrated by fixed-step RK4 together with its variational equation
dv/dt = J(u) v (Benettin, Galgani, Giorgilli & Strelcyn 1980): the tangent vector is
renormalised every ``renorm`` steps and lambda_1 = sum ln ||v|| / (n h).  For the maps
the tangent vector is carried by the map's Jacobian.  The series given to the
model-free estimators are the first coordinate, sampled every ``stride`` RK4 steps, so
series and ground truth come from one trajectory.

Systems (id):
0 Lorenz (10, 28, 8/3);  1 Roessler (0.2, 0.2, 5.7);
2 Ueda: x'' + k x' + x^3 = B cos t (k = 0.05, B = 7.5), state (x, v, t);
3 gear pair with backlash, dimensionless: x'' + 2 zeta x' + k(t) f(x) = F + F_a cos(Omega t),
  k(t) = 1 + kappa cos(Omega t), f(x) = x - 1 (x > 1), 0 (|x| <= 1), x + 1 (x < -1);
  the dead zone's slope (0 or 1) in the variational equation is that at the stage's state;
4 van der Pol x'' - mu (1 - x^2) x' + x = 0 (a limit cycle: lambda_1 = 0).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Gear pair: zeta, F, F_a, Omega, kappa.  Chaotic (tangent space ~0.08 per unit time);
# checked in the test module, not only asserted here.
GEAR = (0.05, 0.1, 1.0, 1.25, 0.2)


@njit(cache=True)
def _rhs(sid: int, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    out = np.empty(u.size)
    if sid == 0:
        out[0] = p[0] * (u[1] - u[0])
        out[1] = u[0] * (p[1] - u[2]) - u[1]
        out[2] = u[0] * u[1] - p[2] * u[2]
    elif sid == 1:
        out[0] = -u[1] - u[2]
        out[1] = u[0] + p[0] * u[1]
        out[2] = p[1] + u[2] * (u[0] - p[2])
    elif sid == 2:
        out[0] = u[1]
        out[1] = -p[0] * u[1] - u[0] ** 3 + p[1] * math.cos(u[2])
        out[2] = 1.0
    elif sid == 3:
        x = u[0]
        f = x - 1.0 if x > 1.0 else (x + 1.0 if x < -1.0 else 0.0)
        k = 1.0 + p[4] * math.cos(p[3] * u[2])
        out[0] = u[1]
        out[1] = -2.0 * p[0] * u[1] - k * f + p[1] + p[2] * math.cos(p[3] * u[2])
        out[2] = 1.0
    else:
        out[0] = u[1]
        out[1] = p[0] * (1.0 - u[0] * u[0]) * u[1] - u[0]
    return out


@njit(cache=True)
def _jac(sid: int, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    n = u.size
    J = np.zeros((n, n))
    if sid == 0:
        J[0, 0] = -p[0]; J[0, 1] = p[0]
        J[1, 0] = p[1] - u[2]; J[1, 1] = -1.0; J[1, 2] = -u[0]
        J[2, 0] = u[1]; J[2, 1] = u[0]; J[2, 2] = -p[2]
    elif sid == 1:
        J[0, 1] = -1.0; J[0, 2] = -1.0
        J[1, 0] = 1.0; J[1, 1] = p[0]
        J[2, 0] = u[2]; J[2, 2] = u[0] - p[2]
    elif sid == 2:
        J[0, 1] = 1.0
        J[1, 0] = -3.0 * u[0] ** 2; J[1, 1] = -p[0]; J[1, 2] = -p[1] * math.sin(u[2])
    elif sid == 3:
        x = u[0]
        df = 1.0 if abs(x) > 1.0 else 0.0
        f = x - 1.0 if x > 1.0 else (x + 1.0 if x < -1.0 else 0.0)
        k = 1.0 + p[4] * math.cos(p[3] * u[2])
        J[0, 1] = 1.0
        J[1, 0] = -k * df; J[1, 1] = -2.0 * p[0]
        J[1, 2] = p[4] * p[3] * math.sin(p[3] * u[2]) * f - p[2] * p[3] * math.sin(p[3] * u[2])
    else:
        J[0, 1] = 1.0
        J[1, 0] = -2.0 * p[0] * u[0] * u[1] - 1.0; J[1, 1] = p[0] * (1.0 - u[0] * u[0])
    return J


@njit(cache=True)
def _flow(sid: int, u0: np.ndarray, p: np.ndarray, h: float, transient: int, n_samples: int, stride: int,
          renorm: int) -> tuple[np.ndarray, float]:  # pragma: no cover - numba
    u = u0.copy()
    for _ in range(transient):
        k1 = _rhs(sid, u, p)
        k2 = _rhs(sid, u + 0.5 * h * k1, p)
        k3 = _rhs(sid, u + 0.5 * h * k2, p)
        k4 = _rhs(sid, u + h * k3, p)
        u = u + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    v = np.ones(u.size) / math.sqrt(u.size)
    if sid == 2 or sid == 3:
        v[2] = 0.0  # the time coordinate is not perturbed
        v /= math.sqrt(np.sum(v * v))
    out = np.empty(n_samples)
    logsum = 0.0
    steps = n_samples * stride
    for s in range(steps):
        if s % stride == 0:
            out[s // stride] = u[0]
        k1 = _rhs(sid, u, p)
        l1 = _jac(sid, u, p) @ v
        u2 = u + 0.5 * h * k1
        v2 = v + 0.5 * h * l1
        k2 = _rhs(sid, u2, p)
        l2 = _jac(sid, u2, p) @ v2
        u3 = u + 0.5 * h * k2
        v3 = v + 0.5 * h * l2
        k3 = _rhs(sid, u3, p)
        l3 = _jac(sid, u3, p) @ v3
        u4 = u + h * k3
        v4 = v + h * l3
        k4 = _rhs(sid, u4, p)
        l4 = _jac(sid, u4, p) @ v4
        u = u + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        v = v + h / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4)
        if (s + 1) % renorm == 0:
            nrm = math.sqrt(np.sum(v * v))
            logsum += math.log(nrm)
            v /= nrm
    nrm = math.sqrt(np.sum(v * v))
    logsum += math.log(nrm)
    return out, logsum / (steps * h)


@njit(cache=True)
def _maps(sid: int, n: int, transient: int) -> tuple[np.ndarray, float]:  # pragma: no cover - numba
    """sid 0: Henon (1.4, 0.3); 1: logistic r = 4.  Returns (x series, lambda per iteration)."""
    out = np.empty(n)
    if sid == 0:
        x, y = 0.1, 0.0
        v0, v1 = 1.0, 0.0
        logsum = 0.0
        for i in range(transient + n):
            # tangent map of (x, y) -> (1 - a x^2 + y, b x): [[-2 a x, 1], [b, 0]]
            w0 = -2.8 * x * v0 + v1
            w1 = 0.3 * v0
            x, y = 1.0 - 1.4 * x * x + y, 0.3 * x
            nrm = math.sqrt(w0 * w0 + w1 * w1)
            v0, v1 = w0 / nrm, w1 / nrm
            if i >= transient:
                out[i - transient] = x
                logsum += math.log(nrm)
        return out, logsum / n
    q = 0.3
    logsum = 0.0
    for i in range(transient + n):
        d = abs(4.0 - 8.0 * q)
        q = 4.0 * q * (1.0 - q)
        if i >= transient:
            out[i - transient] = q
            logsum += math.log(d)
    return out, logsum / n


def flow(name: str, n_samples: int) -> tuple[np.ndarray, float, float, float]:
    """(series, dt, lambda_1 per unit time from tangent space, dominant period) of a flow."""
    if name == "lorenz":
        sid, u0, p, h, stride, period = 0, [1.0, 1.0, 1.0], [10.0, 28.0, 8.0 / 3.0], 0.005, 4, 0.75
    elif name == "roessler":
        sid, u0, p, h, stride, period = 1, [1.0, 1.0, 0.0], [0.2, 0.2, 5.7], 0.02, 10, 6.07
    elif name == "ueda":
        sid, u0, p, h, stride, period = 2, [1.0, 0.0, 0.0], [0.05, 7.5], 2 * math.pi / 256, 8, 2 * math.pi
    elif name == "gear":
        om = GEAR[3]
        sid, u0, p, h, stride, period = 3, [0.0, 0.0, 0.0], list(GEAR), 2 * math.pi / om / 256, 8, 2 * math.pi / om
    elif name == "vdp":
        sid, u0, p, h, stride, period = 4, [2.0, 0.0], [1.0], 0.01, 20, 6.663
    else:
        raise KeyError(name)
    u0a, pa = np.array(u0, float), np.array(p, float)
    x, lam = _flow(sid, u0a, pa, h, int(200 * period / h), n_samples, stride, 10)
    return x, h * stride, float(lam), period


def iterated_map(name: str, n: int) -> tuple[np.ndarray, float]:
    """(series, lambda_1 per iteration from the tangent map) of the Henon or logistic map."""
    return _maps({"henon": 0, "logistic": 1}[name], n, 1000)
