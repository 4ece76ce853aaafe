/* Plain-C reference of the general N-planet RK4 step (sim_core.model.gen_rhs).
 * State (2 (3 + N)): X_ms, V_ms, S, V_S, X_cw, V_cw, X_sp_j, V_sp_j.
 * tab: (2n+1) x 6 x N; q: 4 x N (c_sp, c_rp, b_sp, b_rp); p: 17 parameters. */
#include <math.h>
#include <stddef.h>

/* dead zone, branch-free: max(x-b,0) + min(x+b,0) written with fabs (bitwise the
 * same values: u + |u| = 2u or 0 exactly), which GCC vectorises without -ffast-math. */
static inline double dz(double x, double b) { double u = x - b, v = x + b; return 0.5 * ((u + fabs(u)) + (v - fabs(v))); }

static void rhs(const double *restrict y, const double *restrict ex, const double *restrict p,
                const double *restrict q, long n, double *restrict dy) {
    double om = p[16], om2 = om * om;
    double fms = p[5] * y[0] + p[6] * y[1], fcw = p[7] * y[4] + p[8] * y[5];
    double ss = 0.0, ssr = 0.0;
    for (long j = 0; j < n; ++j) {
        double xs = y[6 + 2 * j], vs = y[7 + 2 * j];
        double xr = y[2] - xs - ex[2 * n + j] - ex[4 * n + j];
        double vr = y[3] - vs - om * (ex[3 * n + j] + ex[5 * n + j]);
        double fs = ex[j] * dz(xs, q[2 * n + j]) + q[j] * vs;
        double fr = ex[n + j] * dz(xr, q[3 * n + j]) + q[n + j] * vr;
        ss += fs; ssr += fs + fr;
        dy[7 + 2 * j] = p[2] * (fs - fr);
    }
    double am = p[0] * (p[13] - fms), as = p[1] * (fms - ss), ac = p[3] * (ssr - fcw), aw = p[4] * (fcw - p[14]);
    dy[0] = y[1]; dy[1] = am - as; dy[2] = y[3]; dy[3] = as - 2.0 * ac; dy[4] = y[5]; dy[5] = ac - aw;
    for (long j = 0; j < n; ++j) { dy[6 + 2 * j] = y[7 + 2 * j]; dy[7 + 2 * j] = as - dy[7 + 2 * j] - ac + om2 * ex[2 * n + j]; }
}

long gen_run_c(double *restrict y, const double *restrict tab, const double *restrict p, const double *restrict q,
               long n, long n_per, long k0, long nsteps) {
    long m = 2 * (3 + n);
    double k1[64], k2[64], k3[64], k4[64], yt[64];
    double h = 2.0 * M_PI / (p[16] * (double)n_per);
    long k = k0, row = 6 * n;
    for (long it = 0; it < nsteps; ++it) {
        const double *e0 = tab + 2 * k * row, *e1 = e0 + row, *e2 = e0 + 2 * row;
        rhs(y, e0, p, q, n, k1);
        for (long c = 0; c < m; ++c) yt[c] = y[c] + 0.5 * h * k1[c];
        rhs(yt, e1, p, q, n, k2);
        for (long c = 0; c < m; ++c) yt[c] = y[c] + 0.5 * h * k2[c];
        rhs(yt, e1, p, q, n, k3);
        for (long c = 0; c < m; ++c) yt[c] = y[c] + h * k3[c];
        rhs(yt, e2, p, q, n, k4);
        for (long c = 0; c < m; ++c) y[c] += h / 6.0 * (k1[c] + 2.0 * (k2[c] + k3[c]) + k4[c]);
        if (++k == n_per) k = 0;
    }
    return k;
}
