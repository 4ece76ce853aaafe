"""Benchmarks of the dynamics integrator, every ratio measured side by side in one run.

    python bench/bench_dynamics.py [--quick]

1. scalar RK4 step (symmetric and general model): numba vs plain C (bench/c/*.c,
   compiled here with cc -O3 -march=native into a temporary directory);
2. batched sweep step (structure of arrays, BLOCK lanes): numba vs C, one core;
3. time per excitation period vs scipy solve_ivp (RK45, tolerances tuned so
   its error matches RK4 at T_ex/200 against a fine RK4 reference);
4. the Figure-12 sweep (1000 Omega_m, 800 + 200 periods, T_ex/200) on 1 and 2
   threads (numba.set_num_threads), numba compilation reported separately: a cold
   compile into an empty cache directory and a cached start, each in a fresh process.
Numba and C timings are interleaved and the best of several repetitions is kept
(the machine may be shared: the load average is printed at the start and the end).
A summary table at the end repeats every figure and ratio side by side.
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

from sim_core.dynamics.equations import sym_rhs_array  # noqa: E402
from sim_core.dynamics.kernels import BLOCK, PS_ROWS, block_steps, block_steps_shared, lane_steps, sym_run  # noqa: E402
from sim_core.dynamics.kernels_general import gen_run  # noqa: E402
from sim_core.dynamics.models.equilibrium import static_equilibrium  # noqa: E402
from sim_core.dynamics.models.general import general_parameters  # noqa: E402
from sim_core.dynamics.models.symmetric import symmetric_parameters  # noqa: E402
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics  # noqa: E402
from sim_core.dynamics.sweep import sweep  # noqa: E402
from sim_core.dynamics.tables import gen_tables, sym_excitation_at, sym_tables  # noqa: E402

t_import = time.perf_counter() - t_import

HERE = Path(__file__).resolve().parent
DP = ctypes.POINTER(ctypes.c_double)
L = ctypes.c_long


def ptr(a):
    return a.ctypes.data_as(DP)


def build_c(tmp):
    """cc -O3 -march=native builds of bench/c (the references), and the symmetric one
    again with -mprefer-vector-width=256 (GCC's znver1 tuning otherwise vectorises
    128 bits wide) and with -ffp-contract=off (GCC fuses a*b+c into FMAs by default;
    numba without fastmath does not, so this build computes numba's exact arithmetic)."""
    libs = {}
    for name, src, extra in (("rk4_sym", "rk4_sym", []), ("rk4_gen", "rk4_gen", []),
                             ("rk4_sym256", "rk4_sym", ["-mprefer-vector-width=256"]),
                             ("rk4_sym_nofma", "rk4_sym", ["-ffp-contract=off"])):
        so = Path(tmp) / f"{name}.so"
        subprocess.run(["cc", "-O3", "-march=native", *extra, "-shared", "-fPIC", str(HERE / "c" / f"{src}.c"),
                        "-o", str(so), "-lm"], check=True)
        libs[name] = ctypes.CDLL(str(so))
    for s in (libs["rk4_sym"], libs["rk4_sym256"], libs["rk4_sym_nofma"]):
        s.sym_run_c.restype = L
        s.sym_run_c.argtypes = [DP, DP, DP, L, L, L]
        for fn in (s.sym_block_c, s.sym_block_shared_c):
            fn.restype = L
            fn.argtypes = [DP, DP, DP, L, L, L]
    g = libs["rk4_gen"]
    g.gen_run_c.restype = L
    g.gen_run_c.argtypes = [DP, DP, DP, DP, L, L, L, L]
    return libs["rk4_sym"], g, libs["rk4_sym256"], libs["rk4_sym_nofma"]


def best_pair(fa, fb, reps):
    """Best-of-reps wall times of fa and fb, run alternately (shared machine)."""
    ta, tb = [], []
    for _ in range(reps):
        t = time.perf_counter()
        fa()
        ta.append(time.perf_counter() - t)
        t = time.perf_counter()
        fb()
        tb.append(time.perf_counter() - t)
    return min(ta), min(tb)


def best(f, reps=3):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def clock_ghz():
    """Core clock estimated from a dependent chain of double adds (latency 3 cycles
    on AMD Zen / recent Intel cores); an estimate, printed as such."""
    @numba.njit(cache=False)
    def chain(n, s):
        x = 0.0
        for _ in range(n):
            x += s
        return x

    chain(10, 1e-9)
    n = 10_000_000
    t = best(lambda: chain(n, 1e-9), 20)
    return 3.0 / (t / n * 1e9)


def vector_mix(kernel):
    """Instruction mix of a batched lane loop (compiled afresh, since cached code
    cannot be inspected): packed AVX (ymm) vs scalar arithmetic, and ymm spills."""
    import re

    f = numba.njit(cache=False)(kernel.py_func)
    ys = np.zeros(8 * BLOCK)
    ps = np.ones(PS_ROWS * BLOCK)
    f(ys, ps, np.zeros((3, 4)), 1, 0, 1)
    asm = f.inspect_asm(f.signatures[0])
    mix = {}
    for op in ("vaddpd", "vsubpd", "vmulpd", "vmaxpd", "vminpd", "vfmadd", "vaddsd", "vmulsd"):
        mix[op] = len(re.findall(rf"\b{op}\w*\s+[^\n]*ymm", asm)) if op.endswith("pd") or op == "vfmadd" else \
            len(re.findall(rf"\b{op}\b", asm))
    mix["ymm memory operands"] = len(re.findall(r"ymm[^\n]*\(%|\(%[^\n]*ymm", asm))
    mix["ymm stack stores (spills)"] = len(re.findall(r"vmov\w+\s+%ymm\d+, -?\d*\(%rsp\)", asm))
    return mix


def compile_times(tmpdir):
    """Sweep path in a fresh process with an empty numba cache directory, then again
    with the cache it left: [(imports, first sweep call)] for the cold and the cached
    run, and the cached first call of a trivial njit function (numba's fixed cost)."""
    code = ("import time; t0 = time.perf_counter(); import numpy as np; "
            "from sim_core.dynamics.sweep import sweep; from sim_core.dynamics.params import IntegrationSettings; "
            "t1 = time.perf_counter(); "
            "sweep(None, np.array([0.3, 0.4]), IntegrationSettings(transient_periods=1, record_periods=1)); "
            "print(t1 - t0, time.perf_counter() - t1)")
    triv = Path(tmpdir) / "bench_trivial_njit.py"
    triv.write_text("from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x + 1.0\n")
    code_triv = ("import time; t0 = time.perf_counter(); import numpy, numba, bench_trivial_njit as m; "
                 "t1 = time.perf_counter(); m.f(1.0); print(t1 - t0, time.perf_counter() - t1)")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmpdir) / "numba_cache"))
    env["PYTHONPATH"] = os.pathsep.join([str(HERE.parent), str(tmpdir), env.get("PYTHONPATH", "")])
    out = []
    for c in (code, code, code_triv, code_triv):
        r = subprocess.run([sys.executable, "-c", c], env=env, capture_output=True, text=True, check=True)
        out.append(tuple(float(x) for x in r.stdout.strip().splitlines()[-1].split()))
    return out[0], out[1], out[3]


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer steps and a smaller sweep (a smoke run)")
    ap.add_argument("--reps", type=int, default=None, help="repetitions per timing (best kept)")
    a = ap.parse_args(argv)
    nsteps = 50_000 if a.quick else 200_000
    reps = a.reps or (3 if a.quick else 15)
    dyn = ReducerDynamics()
    op = OperatingPoint(0.251)
    n = 200
    rows = []  # (benchmark, numba, reference, ratio, goal, met)
    print(f"load average at start: {load()}   (cores: {os.cpu_count()}, numba threads: {numba.config.NUMBA_NUM_THREADS})")
    ghz = clock_ghz()
    print(f"estimated core clock: {ghz:.2f} GHz (dependent-add chain, 3-cycle latency assumed)")
    with tempfile.TemporaryDirectory() as tmp:
        csym, cgen, csym256, csym_nofma = build_c(tmp)
        numba.set_num_threads(1)
        # -- 1. scalar ---------------------------------------------------------
        p = symmetric_parameters(dyn, op)
        tab = sym_tables(dyn, n)
        # the C kernels are the paper's model (one stiffness per mesh, symmetric clearance):
        # its 4 columns of the table; numba runs the flank form on all 10 (errors 0)
        tab4 = np.ascontiguousarray(tab[:, :4])
        y0 = static_equilibrium(dyn, op)
        empty = np.empty((0, 8))
        sym_run(y0.copy(), tab, p, n, 0, 10, 1, 1e4, empty)
        yn, yc = y0.copy(), y0.copy()
        tn, tc = best_pair(lambda: sym_run(yn, tab, p, n, 0, nsteps, 1, 1e4, empty),
                           lambda: csym.sym_run_c(ptr(yc), ptr(tab4), ptr(p), n, 0, nsteps), reps)
        print(f"[scalar symmetric] numba {tn / nsteps * 1e9:6.1f} ns/step   C {tc / nsteps * 1e9:6.1f} ns/step   "
              f"numba/C = {tn / tc:.2f}  (goal <= 1.2)")
        rows.append(("scalar RK4 step, symmetric", f"{tn / nsteps * 1e9:.1f} ns", f"{tc / nsteps * 1e9:.1f} ns",
                     tn / tc, "<= 1.2x C", tn / tc <= 1.2))
        pg, q = general_parameters(dyn, op)
        tg = gen_tables(dyn, n)
        tg6 = np.ascontiguousarray(tg[:, :6, :])  # the paper's rows, as tab4
        qc = np.ascontiguousarray(q)
        yg0 = static_equilibrium(dyn, op, "general")
        eg = np.empty((0, yg0.size))
        gen_run(yg0.copy(), tg, pg, q, n, 0, 10, 1, 1e4, eg)
        ygn, ygc = yg0.copy(), yg0.copy()
        ngen = nsteps // 4
        tn, tc = best_pair(lambda: gen_run(ygn, tg, pg, q, n, 0, ngen, 1, 1e4, eg),
                           lambda: cgen.gen_run_c(ptr(ygc), ptr(tg6), ptr(pg), ptr(qc), q.shape[1], n, 0, ngen), reps)
        print(f"[scalar general N=3] numba {tn / ngen * 1e9:6.1f} ns/step   C {tc / ngen * 1e9:6.1f} ns/step   "
              f"numba/C = {tn / tc:.2f}  (goal <= 1.2)")
        rows.append(("scalar RK4 step, general N=3", f"{tn / ngen * 1e9:.1f} ns", f"{tc / ngen * 1e9:.1f} ns",
                     tn / tc, "<= 1.2x C", tn / tc <= 1.2))
        # -- 2. batched ---------------------------------------------------------
        om = np.linspace(0.1, 0.8, BLOCK)
        ps = np.empty(PS_ROWS * BLOCK)
        for c in range(17):
            ps[c * BLOCK:(c + 1) * BLOCK] = p[c]
        ps[16 * BLOCK:17 * BLOCK] = om
        for b in range(BLOCK):
            lane_steps(ps, BLOCK, b, 2 * np.pi / (om[b] * n))
        ys0 = np.repeat(y0, BLOCK)
        nb = nsteps // 40
        n_lane_steps = nb * BLOCK
        block_steps(ys0.copy(), ps, tab, n, 0, 10)
        block_steps_shared(ys0.copy(), ps, tab, n, 0, 10)
        bn = None
        for label, fnum, cname in (("all parameters per lane", block_steps, "sym_block_c"),
                                   ("shared rows as scalars, the sweep's path", block_steps_shared,
                                    "sym_block_shared_c")):
            yb, ybc, yb2, yb3 = ys0.copy(), ys0.copy(), ys0.copy(), ys0.copy()
            cf, cf256, cfnf = getattr(csym, cname), getattr(csym256, cname), getattr(csym_nofma, cname)
            tn, tc = best_pair(lambda fnum=fnum, yb=yb: fnum(yb, ps, tab, n, 0, nb),
                               lambda cf=cf, ybc=ybc: cf(ptr(ybc), ptr(ps), ptr(tab4), n, 0, nb), reps)
            tc256 = best(lambda cf256=cf256, yb2=yb2: cf256(ptr(yb2), ptr(ps), ptr(tab4), n, 0, nb), reps)
            tcnf = best(lambda cfnf=cfnf, yb3=yb3: cfnf(ptr(yb3), ptr(ps), ptr(tab4), n, 0, nb), reps)
            same_n, same_c = ys0.copy(), ys0.copy()
            fnum(same_n, ps, tab, n, 0, 400)
            cfnf(ptr(same_c), ptr(ps), ptr(tab4), n, 0, 400)
            ns = tn / n_lane_steps * 1e9
            bn = ns if bn is None else min(bn, ns)
            print(f"[batched, {BLOCK} lanes, 1 core, {label}] numba {ns:6.2f} ns/traj-step   "
                  f"C {tc / n_lane_steps * 1e9:6.2f} ns/traj-step   numba/C = {tn / tc:.2f}  (goal <= 2)")
            print(f"    C variants: -mprefer-vector-width=256 {tc256 / n_lane_steps * 1e9:.2f} ns (numba/C = {tn / tc256:.2f}); "
                  f"-ffp-contract=off {tcnf / n_lane_steps * 1e9:.2f} ns (numba/C = {tn / tcnf:.2f}; "
                  f"bit-identical to numba after 400 steps: {np.array_equal(same_n, same_c)})")
            kind = "per-lane" if fnum is block_steps else "shared"
            rows.append((f"batched, {kind} params", f"{ns:.2f} ns/traj-step", f"{tc / n_lane_steps * 1e9:.2f} ns",
                         tn / tc, "<= 2x C", tn / tc <= 2.0))
        rows.append(("batched, absolute (best)", f"{bn:.2f} ns/traj-step", "-", None, "single-digit ns",
                     bn < 10.0))
        mix = vector_mix(block_steps_shared)
        fadd = mix["vaddpd"] + mix["vsubpd"] + mix["vmaxpd"] + mix["vminpd"]
        print("[batched] block_steps_shared instruction mix (ymm = 4 lanes): " + ", ".join(f"{k} {v}" for k, v in mix.items()))
        # Zen 1 (family 17h, what this host reports): two 128-bit FADD pipes, so a ymm
        # add/sub/max/min is 2 uops and costs 1 cycle of the pair -> fadd / 4 cycles per lane;
        # loads/stores: a ymm memory access is 2 uops on 2 AGUs -> mem / 4 cycles per lane.
        bound = fadd / 4 / ghz
        print(f"[batched] add-pipe bound on Zen 1 (no FMA contraction without fastmath): {fadd} packed "
              f"add/sub/max/min per 4 lanes -> {fadd / 4:.0f} cycles = {bound:.1f} ns per traj-step at {ghz:.2f} GHz; "
              f"measured {bn:.1f} ns = {bound / bn:.0%} of it ({mix['ymm stack stores (spills)']} ymm spill stores)")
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
            sym_rhs_array(y, e, p, dy)
            return dy.copy()

        tol = 1e-3
        for _ in range(12):
            sol = solve_ivp(f, (0, periods * T), y0, method="RK45", rtol=tol, atol=tol * 1e-2)
            err = np.max(np.abs(sol.y[:, -1] - ref))
            if err <= err_rk4:
                break
            tol /= 4
        t_ivp = best(lambda: solve_ivp(f, (0, periods * T), y0, method="RK45", rtol=tol, atol=tol * 1e-2), 1)
        t_rk = best(lambda: rk4(n), 5)
        print(f"[solve_ivp RK45 rtol={tol:.1e}] error {err:.2e} (RK4 T_ex/200: {err_rk4:.2e}) "
              f"{t_ivp / periods * 1e3:8.3f} ms/period  RK4 {t_rk / periods * 1e6:8.2f} us/period   "
              f"speed-up = {t_ivp / t_rk:.0f}x  (goal >= 500)")
        rows.append(("period vs solve_ivp (ratio = speed-up)", f"{t_rk / periods * 1e6:.1f} us",
                     f"{t_ivp / periods * 1e3:.1f} ms", t_ivp / t_rk, ">= 500x faster", t_ivp / t_rk >= 500))
        # -- 4. Figure-12 sweep -----------------------------------------------------
        (imp_cold, t_cold), (imp_cached, t_cached), (_, t_triv) = compile_times(tmp)
        print(f"[compile] sweep path in a fresh process: cold (empty cache) compile + first call {t_cold:.2f} s "
              f"(imports {imp_cold:.2f} s); cached: first call {t_cached:.3f} s (imports {imp_cached:.2f} s); "
              f"numba's fixed cost, the cached first call of a trivial njit function: {t_triv:.3f} s")
        rows.append(("numba compile: cold / cached first call", f"{t_cold:.2f} s / {t_cached:.3f} s",
                     f"trivial fn {t_triv:.3f} s", None, "cached << 1 s", t_cached < 1.0))
        om_grid = np.linspace(0.1, 0.8, 100 if a.quick else 1000)
        st = IntegrationSettings(transient_periods=80 if a.quick else 800, record_periods=20 if a.quick else 200)
        sweep(dyn, om_grid[:2], IntegrationSettings(transient_periods=1, record_periods=1), on_divergence="nan")
        lanes = om_grid.size * (st.transient_periods + st.record_periods) * n
        res = {}
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            walls, cpus = [], []
            for _ in range(1 if a.quick else 2):
                c0, w0 = time.process_time(), time.perf_counter()
                sweep(dyn, om_grid, st, on_divergence="nan")
                walls.append(time.perf_counter() - w0)
                cpus.append(time.process_time() - c0)
            t = min(walls)
            res[threads] = t
            print(f"[sweep Fig. 12: {om_grid.size} Omega_m x {st.transient_periods}+{st.record_periods} periods x {n}] "
                  f"{threads} thread(s): {t:.2f} s wall ({t / lanes * 1e9:.2f} ns/traj-step), {min(cpus):.2f} CPU-s  "
                  f"(goal < 2 s on 2 cores)   load {load()}")
        t1, t2 = res[1], res[max(res)]
        rows.append(("Fig.-12 sweep, 1 thread", f"{t1:.2f} s", "-", None, "-", None))
        rows.append((f"Fig.-12 sweep, {max(res)} threads", f"{t2:.2f} s", f"x{t1 / t2:.2f} vs 1 thread", None,
                     "< 2 s", None if a.quick else t2 < 2.0))
    print(f"\nload average at end: {load()}")
    print(f"{'benchmark':40s} {'numba':>22s} {'reference':>18s} {'ratio':>7s}  {'goal':16s} met")
    for name, a_, b_, r, goal, met in rows:
        rs = "" if r is None else f"{r:.2f}"
        ms = "-" if met is None else ("yes" if met else "NO")
        print(f"{name:40s} {a_:>22s} {b_:>18s} {rs:>7s}  {goal:16s} {ms}")


if __name__ == "__main__":
    sys.exit(main())
