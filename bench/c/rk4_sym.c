/* Plain-C reference of the symmetric 8-state RK4 step (same equations and
 * tables as sim_core.model.sym_rhs / sim_core.integrate.sym_run), scalar and
 * batched (structure of arrays, lanes innermost).  Built by
 * bench/bench_dynamics.py with  cc -O3 -march=native -shared -fPIC.
 * p: the 17 parameters of sim_core.scaling.PARAM_NAMES. */
#include <math.h>
#include <stddef.h>

/* dead zone, branch-free: max(x-b,0) + min(x+b,0) written with fabs (bitwise the
 * same values: u + |u| = 2u or 0 exactly), which GCC vectorises without -ffast-math. */
static inline double dz(double x, double b) { double u = x - b, v = x + b; return 0.5 * ((u + fabs(u)) + (v - fabs(v))); }

static inline void rhs(const double *restrict y, double ks, double kr, double ss, double sr,
                       const double *restrict p, double *restrict d) {
    double fms = p[5] * y[0] + p[6] * y[1];
    double fs = ks * dz(y[2], p[11]) + p[9] * y[3];
    double fr = kr * dz(y[4], p[12]) + p[10] * y[5];
    double fcw = p[7] * y[6] + p[8] * y[7];
    double n = p[15], om2 = p[16] * p[16];
    double am = p[0] * (p[13] - fms);
    double as = p[1] * (fms - n * fs);
    double ap = p[2] * (fs - fr);
    double ac = p[3] * (n * (fs + fr) - fcw);
    double aw = p[4] * (fcw - p[14]);
    d[0] = y[1]; d[1] = am - as; d[2] = y[3]; d[3] = as - ap - ac + om2 * ss;
    d[4] = y[5]; d[5] = ap - ac + om2 * sr; d[6] = y[7]; d[7] = ac - aw;
}

/* tab: (2n+1) x 4 row-major.  Advances y (8) nsteps from phase index k0. */
long sym_run_c(double *restrict y, const double *restrict tab, const double *restrict p,
               long n_per, long k0, long nsteps) {
    double h = 2.0 * M_PI / (p[16] * (double)n_per);
    double k1[8], k2[8], k3[8], k4[8], yt[8];
    long k = k0;
    for (long it = 0; it < nsteps; ++it) {
        const double *e0 = tab + 8 * k, *e1 = e0 + 4, *e2 = e0 + 8;
        rhs(y, e0[0], e0[1], e0[2], e0[3], p, k1);
        for (int c = 0; c < 8; ++c) yt[c] = y[c] + 0.5 * h * k1[c];
        rhs(yt, e1[0], e1[1], e1[2], e1[3], p, k2);
        for (int c = 0; c < 8; ++c) yt[c] = y[c] + 0.5 * h * k2[c];
        rhs(yt, e1[0], e1[1], e1[2], e1[3], p, k3);
        for (int c = 0; c < 8; ++c) yt[c] = y[c] + h * k3[c];
        rhs(yt, e2[0], e2[1], e2[2], e2[3], p, k4);
        for (int c = 0; c < 8; ++c) y[c] += h / 6.0 * (k1[c] + 2.0 * (k2[c] + k3[c]) + k4[c]);
        if (++k == n_per) k = 0;
    }
    return k;
}

/* Batched, the loop of sim_core.integrate._block_steps: L = 64 lanes, ys
 * (8 L) and ps (PS_ROWS L) with row c of lane b at c L + b (rows 17-19 of ps:
 * h, h/2, h/6, precomputed per lane as in sim_core.integrate._lane_steps).
 * Written with scalars only so that GCC vectorises the lane loop. */
#define L 64
#define PS_ROWS 21
#define RHS(Y0, Y1, Y2, Y3, Y4, Y5, Y6, Y7, KS, KR, SS, SR, D1, D3, D5, D7) do { \
    double fms_ = p5 * (Y0) + p6 * (Y1), fs_ = (KS) * dz((Y2), p11) + p9 * (Y3); \
    double fr_ = (KR) * dz((Y4), p12) + p10 * (Y5), fcw_ = p7 * (Y6) + p8 * (Y7); \
    double am_ = p0 * (p13 - fms_), as_ = p1 * (fms_ - n * fs_), ap_ = p2 * (fs_ - fr_); \
    double ac_ = p3 * (n * (fs_ + fr_) - fcw_), aw_ = p4 * (fcw_ - p14); \
    D1 = am_ - as_; D3 = as_ - ap_ - ac_ + om2 * (SS); D5 = ap_ - ac_ + om2 * (SR); D7 = ac_ - aw_; } while (0)
static inline __attribute__((always_inline)) void lane(double *restrict ys, long b, double p0, double p1, double p2, double p3, double p4,
                        double p5, double p6, double p7, double p8, double p9, double p10, double p11, double p12,
                        double p13, double p14, double n, double om, double h, double hh, double h6,
                        double a0, double b0, double c0, double d0, double a1, double b1, double c1, double d1,
                        double a2, double b2, double c2, double d2) {
    const double om2 = om * om;
    const double y0 = ys[b], y1 = ys[L + b], y2 = ys[2 * L + b], y3 = ys[3 * L + b];
    const double y4 = ys[4 * L + b], y5 = ys[5 * L + b], y6 = ys[6 * L + b], y7 = ys[7 * L + b];
    double q1, q3, q5, q7, r1, r3, r5, r7, s1, s3, s5, s7, t1, t3, t5, t7;
    RHS(y0, y1, y2, y3, y4, y5, y6, y7, a0, b0, c0, d0, q1, q3, q5, q7);
    RHS(y0 + hh * y1, y1 + hh * q1, y2 + hh * y3, y3 + hh * q3, y4 + hh * y5, y5 + hh * q5, y6 + hh * y7,
        y7 + hh * q7, a1, b1, c1, d1, r1, r3, r5, r7);
    RHS(y0 + hh * (y1 + hh * q1), y1 + hh * r1, y2 + hh * (y3 + hh * q3), y3 + hh * r3,
        y4 + hh * (y5 + hh * q5), y5 + hh * r5, y6 + hh * (y7 + hh * q7), y7 + hh * r7,
        a1, b1, c1, d1, s1, s3, s5, s7);
    RHS(y0 + h * (y1 + hh * r1), y1 + h * s1, y2 + h * (y3 + hh * r3), y3 + h * s3,
        y4 + h * (y5 + hh * r5), y5 + h * s5, y6 + h * (y7 + hh * r7), y7 + h * s7,
        a2, b2, c2, d2, t1, t3, t5, t7);
    /* position rates of the stages are the stage velocities */
    ys[b] = y0 + h6 * (y1 + 2.0 * ((y1 + hh * q1) + (y1 + hh * r1)) + (y1 + h * s1));
    ys[L + b] = y1 + h6 * (q1 + 2.0 * (r1 + s1) + t1);
    ys[2 * L + b] = y2 + h6 * (y3 + 2.0 * ((y3 + hh * q3) + (y3 + hh * r3)) + (y3 + h * s3));
    ys[3 * L + b] = y3 + h6 * (q3 + 2.0 * (r3 + s3) + t3);
    ys[4 * L + b] = y4 + h6 * (y5 + 2.0 * ((y5 + hh * q5) + (y5 + hh * r5)) + (y5 + h * s5));
    ys[5 * L + b] = y5 + h6 * (q5 + 2.0 * (r5 + s5) + t5);
    ys[6 * L + b] = y6 + h6 * (y7 + 2.0 * ((y7 + hh * q7) + (y7 + hh * r7)) + (y7 + h * s7));
    ys[7 * L + b] = y7 + h6 * (q7 + 2.0 * (r7 + s7) + t7);
}

#define TABLE_ROWS \
        const double *e0 = tab + 8 * k, *e1 = e0 + 4, *e2 = e0 + 8; \
        const double a0 = e0[0], b0 = e0[1], c0 = e0[2], d0 = e0[3]; \
        const double a1 = e1[0], b1 = e1[1], c1 = e1[2], d1 = e1[3]; \
        const double a2 = e2[0], b2 = e2[1], c2 = e2[2], d2 = e2[3];
#define LANE_STEPS ps[17 * L + b], ps[18 * L + b], ps[19 * L + b], a0, b0, c0, d0, a1, b1, c1, d1, a2, b2, c2, d2

/* every parameter per lane (sim_core.integrate._block_steps) */
long sym_block_c(double *restrict ys, const double *restrict ps, const double *restrict tab,
                 long n_per, long k0, long nsteps) {
    long k = k0;
    for (long it = 0; it < nsteps; ++it) {
        TABLE_ROWS
        for (long b = 0; b < L; ++b)
            lane(ys, b, ps[b], ps[L + b], ps[2 * L + b], ps[3 * L + b], ps[4 * L + b], ps[5 * L + b], ps[6 * L + b],
                 ps[7 * L + b], ps[8 * L + b], ps[9 * L + b], ps[10 * L + b], ps[11 * L + b], ps[12 * L + b],
                 ps[13 * L + b], ps[14 * L + b], ps[15 * L + b], ps[16 * L + b], LANE_STEPS);
        if (++k == n_per) k = 0;
    }
    return k;
}

/* rows 0-10 and 15 shared by the lanes (sim_core.integrate._block_steps_shared) */
long sym_block_shared_c(double *restrict ys, const double *restrict ps, const double *restrict tab,
                        long n_per, long k0, long nsteps) {
    const double u0 = ps[0], u1 = ps[L], u2 = ps[2 * L], u3 = ps[3 * L], u4 = ps[4 * L], u5 = ps[5 * L];
    const double u6 = ps[6 * L], u7 = ps[7 * L], u8 = ps[8 * L], u9 = ps[9 * L], u10 = ps[10 * L], u15 = ps[15 * L];
    long k = k0;
    for (long it = 0; it < nsteps; ++it) {
        TABLE_ROWS
        for (long b = 0; b < L; ++b)
            lane(ys, b, u0, u1, u2, u3, u4, u5, u6, u7, u8, u9, u10, ps[11 * L + b], ps[12 * L + b],
                 ps[13 * L + b], ps[14 * L + b], u15, ps[16 * L + b], LANE_STEPS);
        if (++k == n_per) k = 0;
    }
    return k;
}

/* Many blocks one after the other (one core): blocks of ys/ps contiguous. */
void sym_blocks_c(double *restrict ys, const double *restrict ps, const double *restrict tab,
                  long n_per, long nblocks, long nsteps) {
    for (long i = 0; i < nblocks; ++i) sym_block_c(ys + 8 * L * i, ps + PS_ROWS * L * i, tab, n_per, 0, nsteps);
}
