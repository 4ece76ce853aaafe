"""Can the six stepping loops be one generic loop at the same speed? (issue 21 item 5)

    .venv/bin/python bench/bench_stepping_loops.py [--steps N] [--reps R] [--quick]

The RK4 stepping loop exists six times: :func:`sim_core.dynamics.kernels.sym_run`,
:func:`~sim_core.dynamics.kernels.sym_run_periods`, :func:`~sim_core.dynamics.kernels.gen_run`,
:func:`sim_core.dynamics.kernels_general.gen_run_periods`, :func:`sim_core.dynamics.driveline_equations.dl_run` and
:func:`~sim_core.dynamics.driveline_equations.dl_run_periods`.  They differ in the step (8-tuple state of
``_tab_step``, array state of ``_gen_step`` advanced in place, 15-tuple state of the drive
line's ``_step``), the sanity check, the state they record and, in the ``*_periods``
variants, what is set per period.  This file holds a prototype of the two loops written
once (``run`` and ``run_periods``) in two forms:

* **A, function arguments**: :func:`loop_run` / :func:`loop_periods` take the model's
  pieces (``load``, ``context``, ``step``, ``sane``; ``prepare``, ``setup``) as jitted
  functions in their first arguments; numba compiles one specialisation per combination of
  dispatchers (each dispatcher is a type of its own);
* **B, closure factory**: :func:`make_loops` builds, per model at import time, the same two
  loops with the pieces as closure variables (freevars: numba resolves them as globals, so
  ``inline='always'`` applies as in the hand-written kernels).

The pieces are thin adapters over the existing step functions (no copy of the equations);
the model parameters are the ``ModelParams`` tuple of sim_core.dynamics.models (``(p,)``, ``(p, q)``,
``(p, d)``) and a schedule the tuple of its per-period arrays.

For each of the six loops it

1. checks bit-equality of A and B against the existing kernel (final state, recorded
   states, returned status / counts) on the inputs sim_core's models build: ``parameters``,
   ``tables``, ``static_equilibrium`` for ``run``; for ``run_schedule`` and
   ``run_standstill`` the arguments the model passes to its kernel are captured by wrapping
   the kernel for one call (a real OperatingSchedule plan, the frozen standstill rows);
   also a diverging run (tiny bound) for the status path;
2. times existing, A and B alternately, ``--reps`` repetitions of ``--steps`` RK4 steps
   each (default 1e6, recording active all along: every 5th state for ``run``, every state
   for the ``*_periods`` loops, into an ``out`` that holds them all), and prints the median
   ns/step and the ratios A / existing, B / existing (with the spread of the per-repetition
   ratios, the machine is shared);
3. reports the first-call time (compile, or load from numba's cache) of every kernel, in
   this process, and, in a fresh process with an empty NUMBA_CACHE_DIR run twice, the cold
   compile and the cached load of each form (whether numba's cache works for it).

Nothing here changes sim_core; the prototype lives in this file only.

Findings (numba 0.68.1, 2-core EPYC, 1e6 steps x 11 repetitions, two runs):

* bit-equality: A and B equal the existing kernel bit for bit in all nine cases
  (run / schedule / standstill of the three models, a diverging run included);
* A (function arguments) is slower: the step is called out of line (numba inlines
  ``inline='always'`` only for globals and freevars, LLVM does not inline the large step
  either; the 8- or 15-tuple comes back through memory): ratios 1.07-1.22 for the
  symmetric and drive-line loops (one noisy 1.96), 1.01-1.13 for the general one; its cache
  misses in every new process (the dispatcher types in its signature name the function's
  address), 0.3-1 s of compilation per loop at each start;
* B (closure factory) runs at the existing speed (ratios 0.94-1.05, within the noise)
  except at standstill of the general model (1.12-1.18): there a period is one step, and
  the per-period context tuple of seven arrays (packing, reference counts) costs per step;
  hoisting it out of the period loop (setup mutating the work arrays, returning h only)
  brought it to 1.02 in a one-off check.  But numba's cache never hits for B: the closure
  variables (dispatchers) are hashed into the index key by pickling, which differs from
  process to process, so every process start compiles each loop again (2-7 s per loop,
  about 30 s for the six, against 0.005-0.2 s of cache loads for the existing kernels).
"""

# ruff: noqa: B023 - every closure below is called within the loop iteration that makes it

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import sim_core.dynamics.models.driveline as MD  # noqa: E402
import sim_core.dynamics.models.general as MG  # noqa: E402
import sim_core.dynamics.models.symmetric as MS  # noqa: E402
from sim_core.dynamics.driveline_equations import dl_dtuple as _dtuple  # noqa: E402
from sim_core.dynamics.driveline_equations import dl_run, dl_run_periods  # noqa: E402
from sim_core.dynamics.driveline_equations import dl_sane as _dl_sane  # noqa: E402
from sim_core.dynamics.driveline_equations import dl_step as _dl_step  # noqa: E402
from sim_core.dynamics.equations import sym_ptuple  # noqa: E402
from sim_core.dynamics.kernels import sane8 as _sane8  # noqa: E402
from sim_core.dynamics.kernels import sym_run, sym_run_periods  # noqa: E402
from sim_core.dynamics.kernels import tab_step as _tab_step  # noqa: E402
from sim_core.dynamics.kernels_general import gen_run, gen_run_periods  # noqa: E402
from sim_core.dynamics.kernels_general import gen_step as _gen_step  # noqa: E402
from sim_core.dynamics.kernels_general import sane as _gen_sane  # noqa: E402

TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------
# the model pieces (uniform signatures over the existing step functions)
# ---------------------------------------------------------------------------
# load(y0) -> y                the loop's state: a tuple in registers, or y0 itself (arrays)
# context(prm, n_per, m)       -> (ctx, h) of a run at the operating point of prm
# step(y, h, tab, k, ctx) -> y one RK4 step from phase index k
# sane(y, bound) -> bool       the once-per-period check
# prepare(prm, m) -> work      the mutable copies (and scratch) of a schedule run
# setup(work, sched, j, n_per) -> (ctx, h) of period j of a schedule
@njit(cache=True, inline="always")
def sym_load(y0):
    return (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5], y0[6], y0[7])


@njit(cache=True, inline="always")
def sym_context(prm, n_per, m):
    p = prm[0]
    return (sym_ptuple(p),), 2.0 * math.pi / (p[16] * n_per)


@njit(cache=True, inline="always")
def sym_step(y, h, tab, k, ctx):
    return _tab_step(y, h, tab, k, ctx[0])


@njit(cache=True, inline="always")
def sym_prepare(prm, m):
    return prm[0].copy()


@njit(cache=True, inline="always")
def sym_setup(q, sched, j, n_per):
    omegas, tm_bar, tw_bar = sched
    q[13] = tm_bar[j]
    q[14] = tw_bar[j]
    q[16] = omegas[j]
    return (sym_ptuple(q),), 2.0 * math.pi / (omegas[j] * n_per)


@njit(cache=True, inline="always")
def gen_load(y0):
    return y0


@njit(cache=True, inline="always")
def _gen_scratch(m):
    # one buffer for the stages, as gen_run (fixed relative layout)
    w = np.empty(5 * m)
    return w[0:m], w[m:2 * m], w[2 * m:3 * m], w[3 * m:4 * m], w[4 * m:5 * m]


@njit(cache=True, inline="always")
def gen_context(prm, n_per, m):
    p, q = prm
    k1, k2, k3, k4, yt = _gen_scratch(m)
    return (p, q, k1, k2, k3, k4, yt), 2.0 * math.pi / (p[16] * n_per)


@njit(cache=True, inline="always")
def gen_step(y, h, tab, k, ctx):
    p, q, k1, k2, k3, k4, yt = ctx
    _gen_step(y, h, tab, k, p, q, k1, k2, k3, k4, yt)
    return y


@njit(cache=True, inline="always")
def gen_prepare(prm, m):
    p, q = prm
    k1, k2, k3, k4, yt = _gen_scratch(m)
    return (p.copy(), q, k1, k2, k3, k4, yt)


@njit(cache=True, inline="always")
def gen_setup(work, sched, j, n_per):
    omegas, tm_bar, tw_bar = sched
    pp = work[0]
    pp[13] = tm_bar[j]
    pp[14] = tw_bar[j]
    pp[16] = omegas[j]
    return work, 2.0 * math.pi / (omegas[j] * n_per)


@njit(cache=True, inline="always")
def dl_load(y0):
    return (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5], y0[6], y0[7], y0[8], y0[9], y0[10], y0[11], y0[12],
            y0[13], y0[14])


@njit(cache=True, inline="always")
def dl_context(prm, n_per, m):
    p, d = prm
    return (sym_ptuple(p), _dtuple(d), p[16], False), 2.0 * math.pi / (p[16] * n_per)


@njit(cache=True, inline="always")
def dl_step(y, h, tab, k, ctx):
    pt, dt, om, frozen = ctx
    return _dl_step(y, h, tab, 2 * k, 2 * k + 1, 2 * k + 2, pt, dt, om)


@njit(cache=True, inline="always")
def dl_step_periods(y, h, tab, k, ctx):
    """dl_run_periods' step: at standstill (frozen) row 0 three times."""
    pt, dt, om, frozen = ctx
    i = 0 if frozen else 2 * k
    return _dl_step(y, h, tab, i, i if frozen else i + 1, i if frozen else i + 2, pt, dt, om)


@njit(cache=True, inline="always")
def dl_prepare(prm, m):
    p, d = prm
    return p.copy(), d.copy()


@njit(cache=True, inline="always")
def dl_setup(work, sched, j, n_per):
    q, e = work
    omegas, tm_bar, f_ref, a_nom, frozen = sched
    q[13] = tm_bar[j]
    q[16] = omegas[j]
    e[5] = a_nom[j]
    e[10] = f_ref[j]
    om = 0.0 if frozen else omegas[j]
    return (sym_ptuple(q), _dtuple(e), om, frozen), 2.0 * math.pi / (omegas[j] * n_per)


# ---------------------------------------------------------------------------
# A: the generic loops, model pieces as function arguments
# ---------------------------------------------------------------------------
@njit(cache=True)
def loop_run(load, context, step, sane, y0, tab, prm, n_per, k0, nsteps, dec, bound, out):
    """sym_run / gen_run / dl_run written once: nsteps steps from phase index k0, every dec-th
    state to out (up to its rows), checked once per period and at the end; y0 gets the final
    state.  Returns (status, steps_done, k_final)."""
    y = load(y0)
    ctx, h = context(prm, n_per, y0.shape[0])
    k = k0
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for i in range(nsteps):
        y = step(y, h, tab, k, ctx)
        k += 1
        done += 1
        if k == n_per:
            k = 0
            if not sane(y, bound):
                status = 1
                break
        if (i + 1) % dec == 0 and r < rec:
            for c in range(len(y)):
                out[r, c] = y[c]
            r += 1
    if status == 0 and not sane(y, bound):
        status = 1
    for c in range(len(y)):  # arrays: y is y0 (a no-op copy)
        y0[c] = y[c]
    return status, done, k


@njit(cache=True)
def loop_periods(load, prepare, setup, step, sane, y0, tab, prm, n_per, sched, bound, out):
    """sym_run_periods / gen_run_periods / dl_run_periods written once: len(sched[0]) periods
    of n_per steps from phase 0, period j set up by setup (its speed and torques), every
    state to out (up to its rows), checked at the end of every period.  Returns (status,
    periods_done); y0 gets the final state."""
    y = load(y0)
    work = prepare(prm, y0.shape[0])
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for j in range(sched[0].shape[0]):
        ctx, h = setup(work, sched, j, n_per)
        for k in range(n_per):
            y = step(y, h, tab, k, ctx)
            if r < rec:
                for c in range(len(y)):
                    out[r, c] = y[c]
                r += 1
        if not sane(y, bound):
            status = 1
            break
        done += 1
    for c in range(len(y)):
        y0[c] = y[c]
    return status, done


# ---------------------------------------------------------------------------
# B: the same loops built per model by a closure factory (pieces as freevars)
# ---------------------------------------------------------------------------
def make_loops(load, context, step, sane, prepare, setup, step_periods=None):
    """(run, run_periods) of one model, the bodies of loop_run / loop_periods with the pieces
    as closure variables (numba treats them as globals: inline='always' applies)."""
    step_p = step if step_periods is None else step_periods

    @njit(cache=True)
    def run(y0, tab, prm, n_per, k0, nsteps, dec, bound, out):
        y = load(y0)
        ctx, h = context(prm, n_per, y0.shape[0])
        k = k0
        rec = out.shape[0]
        r = 0
        status = 0
        done = 0
        for i in range(nsteps):
            y = step(y, h, tab, k, ctx)
            k += 1
            done += 1
            if k == n_per:
                k = 0
                if not sane(y, bound):
                    status = 1
                    break
            if (i + 1) % dec == 0 and r < rec:
                for c in range(len(y)):
                    out[r, c] = y[c]
                r += 1
        if status == 0 and not sane(y, bound):
            status = 1
        for c in range(len(y)):
            y0[c] = y[c]
        return status, done, k

    @njit(cache=True)
    def run_periods(y0, tab, prm, n_per, sched, bound, out):
        y = load(y0)
        work = prepare(prm, y0.shape[0])
        rec = out.shape[0]
        r = 0
        status = 0
        done = 0
        for j in range(sched[0].shape[0]):
            ctx, h = setup(work, sched, j, n_per)
            for k in range(n_per):
                y = step_p(y, h, tab, k, ctx)
                if r < rec:
                    for c in range(len(y)):
                        out[r, c] = y[c]
                    r += 1
            if not sane(y, bound):
                status = 1
                break
            done += 1
        for c in range(len(y)):
            y0[c] = y[c]
        return status, done

    return run, run_periods


PIECES = {  # model -> (load, context, step, sane, prepare, setup, step of the periods loop)
    "symmetric": (sym_load, sym_context, sym_step, _sane8, sym_prepare, sym_setup, sym_step),
    "general": (gen_load, gen_context, gen_step, _gen_sane, gen_prepare, gen_setup, gen_step),
    "driveline": (dl_load, dl_context, dl_step, _dl_sane, dl_prepare, dl_setup, dl_step_periods),
}
FACTORY = {name: make_loops(*pc[:6], step_periods=pc[6]) for name, pc in PIECES.items()}


# ---------------------------------------------------------------------------
# the three forms of each loop on common inputs
# ---------------------------------------------------------------------------
def _existing_run(name, y, tab, prm, n, k0, nsteps, dec, bound, out):
    if name == "symmetric":
        return sym_run(y, tab, prm[0], n, k0, nsteps, dec, bound, out)
    kern = gen_run if name == "general" else dl_run
    return kern(y, tab, prm[0], prm[1], n, k0, nsteps, dec, bound, out)


def _existing_periods(name, y, tab, prm, n, sched, bound, out):
    if name == "symmetric":
        return sym_run_periods(y, tab, prm[0], n, *sched, bound, out)
    if name == "general":
        return gen_run_periods(y, tab, prm[0], prm[1], n, *sched, bound, out)
    om, tm, f_ref, a_nom, frozen = sched
    return dl_run_periods(y, tab, prm[0], prm[1], n, om, tm, f_ref, a_nom, bound, out, frozen)


def forms_run(name):
    """{form: f(y, tab, prm, n, k0, nsteps, dec, bound, out)} of the run loop of a model."""
    load, context, step, sane = PIECES[name][:4]
    return {
        "existing": lambda *a: _existing_run(name, *a),
        "A": lambda y, tab, prm, *a: loop_run(load, context, step, sane, y, tab, prm, *a),
        "B": FACTORY[name][0],
    }


def forms_periods(name):
    """{form: f(y, tab, prm, n, sched, bound, out)} of the periods loop of a model."""
    load, _, _, sane, prepare, setup, step_p = PIECES[name]
    return {
        "existing": lambda *a: _existing_periods(name, *a),
        "A": lambda y, tab, prm, *a: loop_periods(load, prepare, setup, step_p, sane, y, tab, prm, *a),
        "B": FACTORY[name][1],
    }


# ---------------------------------------------------------------------------
# inputs, as sim_core's models build them
# ---------------------------------------------------------------------------
MODELS = {"symmetric": MS.SYMMETRIC, "general": MG.GENERAL, "driveline": MD.DRIVELINE}
#: where each model looks up its periods kernel (the module attribute wrapped to capture its arguments)
PERIODS_KERNEL = {"symmetric": (MS, "sym_run_periods"), "general": (MG, "gen_run_periods"),
                  "driveline": (MD, "dl_run_periods")}


def capture(module, attr, call):
    """The arguments ``call()`` passes to module.attr (wrapped for that one call)."""
    orig = getattr(module, attr)
    got = []

    def spy(*a):
        got.append(tuple(np.array(x) if isinstance(x, np.ndarray) else x for x in a))
        return orig(*a)

    setattr(module, attr, spy)
    try:
        call()
    finally:
        setattr(module, attr, orig)
    return got[0]


def run_inputs(name, dyn, op, n):
    """(y0, tab, prm) of Stepper / simulate: parameters, tables, static equilibrium."""
    from sim_core.dynamics.models.equilibrium import static_equilibrium

    mdl = MODELS[name]
    return static_equilibrium(dyn, op, mdl), mdl.tables(dyn, n), mdl.parameters(dyn, op)


def _split_periods(name, args):
    """Captured periods-kernel arguments -> (y0, tab, prm, n_per, sched, bound)."""
    if name == "symmetric":
        y, tab, p, n, om, tm, tw, bound, _out = args
        return y, tab, (p,), n, (om, tm, tw), bound
    if name == "general":
        y, tab, p, q, n, om, tm, tw, bound, _out = args
        return y, tab, (p, q), n, (om, tm, tw), bound
    y, tab, p, d, n, om, tm, f_ref, a_nom, bound, _out, *fr = args
    return y, tab, (p, d), n, (om, tm, f_ref, a_nom, bool(fr[0]) if fr else False), bound


def schedule_inputs(name, dyn, op, n, periods):
    """The kernel arguments of the model's run_schedule on a real OperatingSchedule plan (a
    speed ramp 0.8 -> 1.2 op.omega_m with a torque ramp) of ``periods`` periods."""
    from sim_core.dynamics.params import IntegrationSettings
    from sim_core.dynamics.scaling import scales
    from sim_core.dynamics.schedule import OperatingSchedule

    mdl = MODELS[name]
    s = scales(dyn)
    w0, w1 = (s.sun_speed_rad_s(f * op.omega_m) for f in (0.8, 1.2))
    t_end = 1.1 * periods * TWO_PI / (0.8 * op.omega_m * s.omega_d)
    tq = op.motor_torque_nm
    sched = OperatingSchedule((0.0, t_end), (w0, w1), (0.7 * tq, 1.3 * tq))
    plan = sched.plan(dyn, 0.0, periods)
    assert plan is not None and plan.omega_m.size == periods
    y0, tab, prm = run_inputs(name, dyn, op, n)
    bound = IntegrationSettings().divergence_bound
    out = np.empty((0, y0.size))
    args = capture(*PERIODS_KERNEL[name], lambda: mdl.run_schedule(y0.copy(), tab, prm, n, plan, dyn, bound, out))
    return _split_periods(name, args)


def standstill_inputs(name, dyn, op, n, steps):
    """The kernel arguments of the model's run_standstill (as Stepper.standstill: the frozen
    rows of phase 0, a torque that changes at every step, h of the operating point / 4)."""
    from sim_core.dynamics.params import IntegrationSettings
    from sim_core.dynamics.schedule import rigid_body_balance

    mdl = MODELS[name]
    y0, tab, prm = run_inputs(name, dyn, op, n)
    row = mdl.standstill_rows(tab, 0)
    tm = op.motor_torque_nm * (1.0 + 0.2 * np.sin(np.linspace(0.0, 6.0, steps)))
    tw = rigid_body_balance(dyn).ratio * tm
    h = 0.25 * mdl.step_size(op, n)
    bound = IntegrationSettings().divergence_bound
    out = np.empty((0, y0.size))
    args = capture(*PERIODS_KERNEL[name],
                   lambda: mdl.run_standstill(y0.copy(), row, prm, h, tm, tw, dyn, bound, out))
    return _split_periods(name, args)


# ---------------------------------------------------------------------------
# checks and timings
# ---------------------------------------------------------------------------
def _same(a, b):
    """Bit-equal (NaN-aware, -0.0 != 0.0)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def check_equal(forms, y0, call):
    """Run every form on a copy of y0 via call(f, y) -> (result tuple, out); True when A and B
    match the existing kernel bit for bit (state, out, returned values)."""
    res = {}
    for form, f in forms.items():
        y = y0.copy()
        ret, out = call(f, y)
        res[form] = (tuple(int(v) for v in ret), y, out)
    ref = res["existing"]
    return {form: (r[0] == ref[0] and _same(r[1], ref[1]) and _same(r[2], ref[2]), r[0])
            for form, r in res.items() if form != "existing"}, ref[0]


def time_forms(forms, y0, make_call, reps):
    """Alternating timings (the order of the forms rotated each repetition): {form: [s]}.
    make_call(f, y) -> a function of no argument (its output arrays allocated and touched
    beforehand, so page faults stay out of the timing)."""
    ts = {form: [] for form in forms}
    order = list(forms)
    for it in range(reps):
        for form in order[it % len(order):] + order[:it % len(order)]:
            run = make_call(forms[form], y0.copy())
            t = time.perf_counter()
            run()
            ts[form].append(time.perf_counter() - t)
    return ts


def first_call(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def summary(label, ts, steps, rows):
    med = {f: float(np.median(v)) for f, v in ts.items()}
    ex = np.asarray(ts["existing"])
    line = f"  {label:<22} existing {med['existing'] / steps * 1e9:7.2f} ns/step"
    for form in ("A", "B"):
        r = np.asarray(ts[form]) / ex  # per-repetition ratios (neighbours in time)
        ratio = med[form] / med["existing"]
        line += (f" | {form} {med[form] / steps * 1e9:7.2f} ns/step  ratio {ratio:.3f}"
                 f" [{np.percentile(r, 25):.3f}, {np.percentile(r, 75):.3f}]")
        rows.append((label, form, ratio))
    print(line, flush=True)


# ---------------------------------------------------------------------------
# compile time in a fresh process (cold cache, then the cache it left)
# ---------------------------------------------------------------------------
_COMPILE_CODE = r"""
import sys, time
sys.path.insert(0, {root!r}); sys.path.insert(0, {bench!r})
import numpy as np
t0 = time.perf_counter()
import bench_stepping_loops as B
t_imp = time.perf_counter() - t0
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics
dyn, op, n = ReducerDynamics(), OperatingPoint(), 200
res = []
for name in ("symmetric", "driveline", "general"):
    y0, tab, prm = B.run_inputs(name, dyn, op, n)
    out = np.empty((0, y0.size))
    for form, f in B.forms_run(name).items():
        res.append((name + " run", form, B.first_call(lambda: f(y0.copy(), tab, prm, n, 0, 10, 1, 1e4, out))))
    y0, tab, prm, n_per, sched, bound = B.schedule_inputs(name, dyn, op, n, 2)
    for form, f in B.forms_periods(name).items():
        res.append((name + " periods", form, B.first_call(lambda: f(y0.copy(), tab, prm, n_per, sched, bound, out))))
print("IMPORT", t_imp)
for a, b, t in res:
    print("T", a, b, t)
"""


def compile_times():
    """{(loop, form): (cold s, cached s)} and the import times, in fresh processes with an
    empty NUMBA_CACHE_DIR and then with what the first one left there.  The kernels are
    called in the order existing, A, B per loop: A and B reuse the step functions the
    existing kernel compiled in that process (the cost of the loop itself)."""
    out = {}
    imports = []
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "cache"))
        code = _COMPILE_CODE.format(root=str(HERE.parent), bench=str(HERE))
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            for ln in r.stdout.splitlines():
                w = ln.split()
                if w[0] == "IMPORT":
                    imports.append(float(w[1]))
                elif w[0] == "T":
                    out.setdefault((f"{w[1]} {w[2]}", w[3]), []).append(float(w[4]))
    return out, imports


def out_of_line_steps():
    """{(loop, form): number of call instructions to a step piece} in the LLVM IR of the
    compiled loops (0: the step is inlined into the loop, as in the existing kernels).
    Call after the loops have run (it inspects the signatures compiled in this process)."""
    import re

    steps = {"symmetric": "sym_step", "driveline": "dl_step", "general": "gen_step"}
    res = {}
    for disp, form, kind in ((loop_run, "A", "run"), (loop_periods, "A", "periods")):
        for sig in disp.signatures:
            name = next(nm for nm, st in steps.items() if f"function {st} " in str(sig) or
                        f"function {st}_periods " in str(sig))
            ir = disp.inspect_llvm(sig)
            res[(f"{name} {kind}", form)] = len(re.findall(r"call [^\n]*@\S*" + steps[name], ir))
    for name, (run, run_p) in FACTORY.items():
        for disp, kind in ((run, "run"), (run_p, "periods")):
            for sig in disp.signatures:
                res[(f"{name} {kind}", "B")] = len(re.findall(r"call [^\n]*@\S*" + steps[name], disp.inspect_llvm(sig)))
    return res


def main(argv=None):
    from sim_core.dynamics.params import OperatingPoint, ReducerDynamics

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=1_000_000, help="RK4 steps per timed call (default 1e6)")
    ap.add_argument("--reps", type=int, default=11, help="alternating repetitions per loop (median kept)")
    ap.add_argument("--quick", action="store_true", help="1e5 steps, 3 repetitions, no fresh-process compile")
    ap.add_argument("--no-compile", action="store_true", help="skip the fresh-process compile timings")
    a = ap.parse_args(argv)
    steps, reps = (100_000, 3) if a.quick else (a.steps, a.reps)
    dyn, op, n = ReducerDynamics(), OperatingPoint(), 200
    periods = max(1, steps // n)
    steps_run = periods * n
    dec = 5
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}   cores: {os.cpu_count()}   "
          f"{steps_run} steps per call, {reps} repetitions, median")
    rows, equal, firsts = [], [], []
    for name in ("symmetric", "driveline", "general"):
        # -- run ----------------------------------------------------------------
        y0, tab, prm = run_inputs(name, dyn, op, n)
        m = y0.size
        fr = forms_run(name)
        empty = np.empty((0, m))
        for form, f in fr.items():
            firsts.append((f"{name} run", form, first_call(lambda: f(y0.copy(), tab, prm, n, 0, 10, 1, 1e4, empty))))
        out_rows = steps_run // dec

        def call_run(f, y, nsteps=steps_run, bound=1e4, k0=0):
            out = np.zeros((out_rows, m))  # zero-filled: rows not written compare equal
            return f(y, tab, prm, n, k0, nsteps, dec, bound, out), out

        def timed_run(f, y):
            out = np.full((out_rows, m), 0.0)  # written now: page faults outside the timing
            return lambda: f(y, tab, prm, n, 0, steps_run, dec, 1e4, out)

        ok, ret = check_equal(fr, y0, lambda f, y: call_run(f, y, 20 * n + 37, k0=3))
        ok_div, ret_div = check_equal(fr, y0, lambda f, y: call_run(f, y, 20 * n, bound=1e-6))
        equal.append((f"{name} run", ok, ret, ok_div, ret_div))
        summary(f"{name} run", time_forms(fr, y0, timed_run, reps), steps_run, rows)
        # -- periods: a schedule, then standstill (one-step periods) --------------------------
        fp = forms_periods(name)
        for label, (y0s, tabs, prms, n_per, sched, bound) in (
                ("schedule", schedule_inputs(name, dyn, op, n, periods)),
                ("standstill", standstill_inputs(name, dyn, op, n, steps_run))):
            nst = sched[0].size * n_per
            if label == "schedule":
                for form, f in fp.items():
                    firsts.append((f"{name} periods", form,
                                   first_call(lambda: f(y0s.copy(), tabs, prms, n_per, sched, bound,
                                                        np.empty((0, m))))))

            def call_p(f, y, sch=sched, bnd=bound, rows_=nst):
                out = np.zeros((rows_, m))
                return f(y, tabs, prms, n_per, sch, bnd, out), out

            def timed_p(f, y, sch=sched, bnd=bound, rows_=nst):
                out = np.full((rows_, m), 0.0)
                return lambda: f(y, tabs, prms, n_per, sch, bnd, out)

            short = tuple(x[:max(1, 2000 // n_per)] if isinstance(x, np.ndarray) else x for x in sched)
            ok, ret = check_equal(fp, y0s, lambda f, y: call_p(f, y, short, bound, 2000 + 7))
            ok_div, ret_div = check_equal(fp, y0s, lambda f, y: call_p(f, y, short, 1e-6, 100))
            equal.append((f"{name} {label}", ok, ret, ok_div, ret_div))
            summary(f"{name} {label}", time_forms(fp, y0s, timed_p, reps), nst, rows)

    print("\nbit-equality with the existing kernel (final state, recorded states, returned values):")
    for label, ok, ret, ok_div, ret_div in equal:
        print(f"  {label:<22} returns {ret}: A {'equal' if ok['A'][0] else 'DIFFERENT'}, "
              f"B {'equal' if ok['B'][0] else 'DIFFERENT'}   diverging (bound 1e-6) returns {ret_div}: "
              f"A {'equal' if ok_div['A'][0] else 'DIFFERENT'}, B {'equal' if ok_div['B'][0] else 'DIFFERENT'}")
    print("\ncalls of the step piece left in the compiled loop (LLVM IR; 0 = inlined):")
    for (label, form), nc in sorted(out_of_line_steps().items()):
        print(f"  {label:<22} {form}  {nc}")
    print("\nfirst call in this process (compile, or load from the numba cache) [s]:")
    for label, form, t in firsts:
        print(f"  {label:<22} {form:<9} {t:7.3f}")
    if not (a.quick or a.no_compile):
        ct, imp = compile_times()
        print("\nfresh process, empty NUMBA_CACHE_DIR (cold) / again with its cache (cached) [s]; "
              f"import of sim_core + this module {imp[0]:.2f} / {imp[1]:.2f}; per loop in the order "
              "existing, A, B, so A and B reuse the steps compiled for existing:")
        for (label, form), (cold, warm) in ct.items():
            print(f"  {label:<22} {form:<9} cold {cold:7.3f}   cached {warm:7.3f}")
    print("\nratios (median generic / median existing):")
    for label, form, ratio in rows:
        print(f"  {label:<22} {form}  {ratio:.3f}")
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
