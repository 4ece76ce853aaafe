"""Benchmarks of the dynamics integrator, every ratio measured side by side in one run.

    python bench/bench_dynamics.py [--quick]

1. scalar RK4 step (symmetric and general model): numba vs plain C (bench/c/*.c,
   compiled here with cc -O3 -march=native into a temporary directory);
2. batched sweep step (structure of arrays, BLOCK lanes): numba vs C, one core;
3. time per excitation period vs scipy solve_ivp (RK45, tolerances tuned so
   its error matches RK4 at T_ex/200 against a fine RK4 reference);
4. the Figure-12 sweep (1000 Omega_m, 800 + 200 periods, T_ex/200) on 1 and 2
   threads, numba compilation (first call) reported separately.
Timings are the best of a few repetitions (the machine may be shared).
"""

from __future__ import annotations

import argparse
import ctypes
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

t_import = time.perf_counter()
import numba  # noqa: E402

from sim_core.dynamics_params import IntegrationSettings, OperatingPoint, ReducerDynamics  # noqa: E402
from sim_core.integrate import (BLOCK, _block_steps, gen_run, gen_tables, static_equilibrium, sweep,  # noqa: E402
                                sym_excitation_at, sym_run, sym_tables)
from sim_core.model import sym_rhs_array  # noqa: E402
from sim_core.scaling import general_parameters, symmetric_parameters  # noqa: E402

t_import = time.perf_counter() - t_import

HERE = Path(__file__).resolve().parent
DP = ctypes.POINTER(ctypes.c_double)
L = ctypes.c_long


def ptr(a):
    return a.ctypes.data_as(DP)


def build_c(tmp):
    libs = {}
    for name in ("rk4_sym", "rk4_gen"):
        so = Path(tmp) / f"{name}.so"
        subprocess.run(["cc", "-O3", "-march=native", "-shared", "-fPIC", str(HERE / "c" / f"{name}.c"), "-o", str(so), "-lm"],
                       check=True)
        libs[name] = ctypes.CDLL(str(so))
    s = libs["rk4_sym"]
    s.sym_run_c.restype = L
    s.sym_run_c.argtypes = [DP, DP, DP, L, L, L]
    s.sym_block_c.restype = L
    s.sym_block_c.argtypes = [DP, DP, DP, L, L, L]
    g = libs["rk4_gen"]
    g.gen_run_c.restype = L
    g.gen_run_c.argtypes = [DP, DP, DP, DP, L, L, L, L]
    return s, g


def best(f, reps=3):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer steps (a smoke run)")
    a = ap.parse_args(argv)
    nsteps = 200_000 if a.quick else 2_000_000
    dyn = ReducerDynamics()
    op = OperatingPoint(0.251)
    n = 200
    with tempfile.TemporaryDirectory() as tmp:
        csym, cgen = build_c(tmp)
        numba.set_num_threads(1)
        # -- 1. scalar ---------------------------------------------------------
        p = symmetric_parameters(dyn, op)
        tab = sym_tables(dyn, n)
        y0 = static_equilibrium(dyn, op)
        empty = np.empty((0, 8))
        sym_run(y0.copy(), tab, p, n, 0, 10, 1, 1e4, empty)
        yn, yc = y0.copy(), y0.copy()
        tn = best(lambda: sym_run(yn, tab, p, n, 0, nsteps, 1, 1e4, empty))
        tc = best(lambda: csym.sym_run_c(ptr(yc), ptr(tab), ptr(p), n, 0, nsteps))
        print(f"[scalar symmetric] numba {tn / nsteps * 1e9:6.1f} ns/step   C {tc / nsteps * 1e9:6.1f} ns/step   "
              f"numba/C = {tn / tc:.2f}  (goal <= 1.2)")
        pg, q = general_parameters(dyn, op)
        tg = gen_tables(dyn, n)
        yg0 = static_equilibrium(dyn, op, "general")
        eg = np.empty((0, yg0.size))
        gen_run(yg0.copy(), tg, pg, q, n, 0, 10, 1, 1e4, eg)
        ygn, ygc = yg0.copy(), yg0.copy()
        tn = best(lambda: gen_run(ygn, tg, pg, q, n, 0, nsteps, 1, 1e4, eg))
        tc = best(lambda: cgen.gen_run_c(ptr(ygc), ptr(tg), ptr(pg), ptr(np.ascontiguousarray(q)), q.shape[1], n, 0, nsteps))
        print(f"[scalar general N=3] numba {tn / nsteps * 1e9:6.1f} ns/step   C {tc / nsteps * 1e9:6.1f} ns/step   "
              f"numba/C = {tn / tc:.2f}  (goal <= 1.2)")
        # -- 2. batched ---------------------------------------------------------
        om = np.linspace(0.1, 0.8, BLOCK)
        ps = np.empty(18 * BLOCK)
        for c in range(17):
            ps[c * BLOCK:(c + 1) * BLOCK] = p[c]
        ps[16 * BLOCK:17 * BLOCK] = om
        ps[17 * BLOCK:] = 2 * np.pi / (om * n)
        ys0 = np.repeat(y0, BLOCK)
        nb = nsteps // 16
        _block_steps(ys0.copy(), ps, tab, n, 0, 10)
        yb, ybc = ys0.copy(), ys0.copy()
        tn = best(lambda: _block_steps(yb, ps, tab, n, 0, nb))
        tc = best(lambda: csym.sym_block_c(ptr(ybc), ptr(ps), ptr(tab), n, 0, nb))
        lane_steps = nb * BLOCK
        print(f"[batched, {BLOCK} lanes, 1 core] numba {tn / lane_steps * 1e9:6.2f} ns/traj-step   "
              f"C {tc / lane_steps * 1e9:6.2f} ns/traj-step   numba/C = {tn / tc:.2f}  (goal <= 2)")
        # -- 3. solve_ivp ---------------------------------------------------------
        from scipy.integrate import solve_ivp

        periods = 5 if a.quick else 20
        T = 2 * np.pi / op.omega_m

        def rk4(nper):
            y = y0.copy()
            sym_run(y, sym_tables(dyn, nper), p, nper, 0, periods * nper, 1, 1e4, empty)
            return y

        ref = rk4(3200)
        err_rk4 = np.max(np.abs(rk4(n) - ref))
        dy = np.empty(8)

        def f(t, y):
            e = sym_excitation_at(dyn, (op.omega_m * t / (2 * np.pi)) % 1.0)
            sym_rhs_array(y, e[0], e[1], e[2], e[3], p, dy)
            return dy.copy()

        tol = 1e-3
        for _ in range(12):
            sol = solve_ivp(f, (0, periods * T), y0, method="RK45", rtol=tol, atol=tol * 1e-2)
            err = np.max(np.abs(sol.y[:, -1] - ref))
            if err <= err_rk4:
                break
            tol /= 4
        t_ivp = best(lambda: solve_ivp(f, (0, periods * T), y0, method="RK45", rtol=tol, atol=tol * 1e-2), 1)
        t_rk = best(lambda: rk4(n))
        print(f"[solve_ivp RK45 rtol={tol:.1e}] error {err:.2e} (RK4 T_ex/200: {err_rk4:.2e}) "
              f"{t_ivp / periods * 1e3:8.3f} ms/period  RK4 {t_rk / periods * 1e6:8.2f} us/period   "
              f"speed-up = {t_ivp / t_rk:.0f}x  (goal >= 500)")
        # -- 4. Figure-12 sweep -----------------------------------------------------
        om_grid = np.linspace(0.1, 0.8, 100 if a.quick else 1000)
        st = IntegrationSettings(transient_periods=80 if a.quick else 800, record_periods=20 if a.quick else 200)
        t0 = time.perf_counter()
        sweep(dyn, om_grid[:2], IntegrationSettings(transient_periods=1, record_periods=1), on_divergence="nan")
        t_first = time.perf_counter() - t0
        print(f"[sweep] first call (cached kernels load, or compile): {t_first:.2f} s; imports {t_import:.2f} s")
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            t = best(lambda: sweep(dyn, om_grid, st, on_divergence="nan"), 1)
            r = sweep(dyn, om_grid[:1], IntegrationSettings(transient_periods=1, record_periods=1), on_divergence="nan")
            del r
            lanes = om_grid.size * (st.transient_periods + st.record_periods) * n
            print(f"[sweep Fig. 12: {om_grid.size} Omega_m x {st.transient_periods}+{st.record_periods} periods x {n}] "
                  f"{threads} thread(s): {t:.2f} s ({t / lanes * 1e9:.2f} ns/traj-step)  (goal < 2 s on 2 cores)")


if __name__ == "__main__":
    sys.exit(main())
