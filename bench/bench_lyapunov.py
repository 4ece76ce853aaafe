"""Rosenstein on a 50,000-sample series: KD-tree neighbour search against a plain O(N^2) scan.

Run:  .venv/bin/python bench/bench_lyapunov.py [--samples 50000]
Both searches run in this process on the same embedded Lorenz series; the ratio is printed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sim_core.analysis.lyapunov import divergence_curve, embed, nearest_neighbours, nearest_neighbours_bruteforce, rosenstein


def lorenz_x(n, dt=0.01):
    # Fixed-step RK4 of Lorenz (10, 28, 8/3), 1000 samples of transient dropped.
    def f(u):
        x, y, z = u
        return np.array([10 * (y - x), x * (28 - z) - y, x * y - 8 / 3 * z])

    u = np.array([1.0, 1.0, 1.0])
    out = np.empty(n + 1000)
    for i in range(n + 1000):
        k1 = f(u)
        k2 = f(u + 0.5 * dt * k1)
        k3 = f(u + 0.5 * dt * k2)
        k4 = f(u + dt * k3)
        u = u + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[i] = u[0]
    return out[1000:], dt


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=50000)
    a = ap.parse_args()
    x, dt = lorenz_x(a.samples)
    m, tau, w, K = 5, 10, 100, 300
    Y = embed(x, m, tau)
    usable = Y.shape[0] - K
    # Warm up numba (compilation is not timed).
    nearest_neighbours_bruteforce(Y[:500], w, 400)
    divergence_curve(Y[:1000], np.arange(500) + 200, 10)

    t = time.perf_counter()
    r = rosenstein(x, dt, m, tau, w, K, (50, 250))
    t_total = time.perf_counter() - t
    t = time.perf_counter()
    nn_tree = nearest_neighbours(Y, w, usable)
    t_tree = time.perf_counter() - t
    t = time.perf_counter()
    nn_brute = nearest_neighbours_bruteforce(Y, w, usable)
    t_brute = time.perf_counter() - t
    d_tree = np.linalg.norm(Y[:usable] - Y[nn_tree], axis=1)
    d_brute = np.linalg.norm(Y[:usable] - Y[nn_brute], axis=1)
    print(f"series: Lorenz x, {x.size} samples, m={m}, tau={tau}, Theiler={w}, horizon={K}")
    print(f"lambda = {r.per_time:.4f} per time unit (reference 0.9056)")
    print(f"rosenstein() total              {t_total:8.3f} s")
    print(f"neighbour search, KD-tree       {t_tree:8.3f} s")
    print(f"neighbour search, O(N^2) numba  {t_brute:8.3f} s")
    print(f"speed-up KD-tree vs O(N^2)      {t_brute / t_tree:8.1f} x")
    print(f"same neighbour distances        {np.allclose(d_tree, d_brute, atol=1e-12)}")


if __name__ == "__main__":
    main()
