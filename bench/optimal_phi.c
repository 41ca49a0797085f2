/* Hand-written phi_i for bench.specs.dense(m) (f_i = x^T Q x + sum_k x_k sin(w_k t + i),
 * w_k = k + 1, H = 2 Q constant), s_k = sin(w_k t + i), c_k = cos(w_k t + i), W = diag(w):
 *
 *   double integrator, Eq. (uswarm):       phi_i = -v - H^2 x - (H - H^{-1} W^2) s - H^{-1} W c
 *   single integrator, Eq. (usingleswarm): phi_i = -tau x - tau H^{-1} s - H^{-1} W c
 *                                                = -tau x - G u,  G = tau H^{-1},
 *                                                  u_k = s_k + (w_k / tau) c_k    (-DOPT_SINGLE)
 *
 * with the matrices precomputed by bench/structure.py (NumPy, from Q alone: an
 * independent derivation) and included from OPT_DATA as column-major arrays
 * (AT[c][r] = A[r][c], so each column is an axpy over the rows).  The timing loop is
 * driver.c's phi loop: same inputs, same agent cycle, a checksum keeps results live.
 * Compiled with -DOPT_DATA='"optimal_data.h"'; prints ns per call and the checksum.
 *
 * -DOPT_SMOOTH=1 (log-cosh) or 2 (softplus): phi_i for bench.structure's separable
 * non-quadratic costs f_i = sum_k g(u_k) + x_k^2/4, u_k = x_k - s_k (H_i diagonal,
 * h_k = g''(u_k) + 1/2, s'_k = w_k c_k, s''_k = -w_k^2 s_k), written from the scalar
 * derivatives of g alone (an independent derivation, checked against NumericTerms):
 *   log-cosh:  g' = T = tanh u,        g'' = 1 - T^2,   g''' = -2 T g''
 *   softplus:  g' = L = e/(1 + e),     g'' = L - L^2,   g''' = g'' (1 - 2 L)
 *   single, Eq. (usingleswarm): phi_k = -(tau grad_k + gt_k) / h_k,  gt_k = -g'' s'_k
 *   double, Eq. (uswarm), cancelled form (symbolic.derive.phi_double_terms):
 *     phi_k = -v_k + (hdot_k S_k - gtt_k - gt_k) / h_k - h_k grad_k,
 *     S_k = (gt_k + grad_k) / h_k, hdot_k = g''' (v_k - s'_k),
 *     gtt_k = g''' s'_k (s'_k - v_k) - g'' s''_k
 * (-DOPT_SINGLE selects the single integrator, with opt_tau). */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include OPT_DATA   /* OPT_M, OPT_N, opt_w[OPT_M], opt_AT, opt_BsT, opt_BcT [OPT_M][OPT_M];
                        single: opt_mtau = -tau, opt_q[OPT_M], opt_GT = -G^T [OPT_M][OPT_M];
                        OPT_SMOOTH: opt_w (and opt_tau if OPT_SINGLE) */

#if defined(OPT_SMOOTH)
static void optimal_phi(int i, double t, const double *x, const double *v, double *phi)
{
    int k;
#ifdef OPT_SINGLE
    (void)v;
#endif
    for (k = 0; k < OPT_M; ++k) {
        const double a = opt_w[k] * t + (double)i;
        const double s = sin(a), ds = opt_w[k] * cos(a);
        const double u = x[k] - s;
#if OPT_SMOOTH == 1
        const double d1 = tanh(u), d2 = 1.0 - d1 * d1;
#else
        const double e = exp(u), d1 = e / (1.0 + e), d2 = d1 - d1 * d1;
#endif
        const double grad = d1 + 0.5 * x[k], h = d2 + 0.5, gt = -d2 * ds;
#ifdef OPT_SINGLE
        phi[k] = -(opt_tau * grad + gt) / h;
#else
#if OPT_SMOOTH == 1
        const double d3 = -2.0 * d1 * d2;
#else
        const double d3 = d2 * (1.0 - 2.0 * d1);
#endif
        const double S = (gt + grad) / h;
        const double hdot = d3 * (v[k] - ds);
        const double gtt = d3 * ds * (ds - v[k]) + d2 * opt_w[k] * opt_w[k] * s;
        phi[k] = -v[k] + (hdot * S - gtt - gt) / h - h * grad;
#endif
    }
}
#elif defined(OPT_SINGLE)
static void optimal_phi(int i, double t, const double *x, const double *v, double *phi)
{
    double acc[OPT_M], u[OPT_M];
    int r, k;
    (void)v;
    for (k = 0; k < OPT_M; ++k) {
        const double a = opt_w[k] * t + (double)i;
        u[k] = sin(a) + opt_q[k] * cos(a);
    }
    for (r = 0; r < OPT_M; ++r) acc[r] = opt_mtau * x[r];
    for (k = 0; k < OPT_M; ++k) {
        const double uk = u[k];
        for (r = 0; r < OPT_M; ++r)
            acc[r] += opt_GT[k][r] * uk;
    }
    for (r = 0; r < OPT_M; ++r) phi[r] = acc[r];
}
#else
static void optimal_phi(int i, double t, const double *x, const double *v, double *phi)
{
    double acc[OPT_M], s[OPT_M], c[OPT_M];
    int r, k;
    for (k = 0; k < OPT_M; ++k) {
        const double a = opt_w[k] * t + (double)i;
        s[k] = sin(a);
        c[k] = cos(a);
    }
    for (r = 0; r < OPT_M; ++r) acc[r] = -v[r];
    for (k = 0; k < OPT_M; ++k) {
        const double xk = x[k], sk = s[k], ck = c[k];
        for (r = 0; r < OPT_M; ++r)
            acc[r] += opt_AT[k][r] * xk + opt_BsT[k][r] * sk + opt_BcT[k][r] * ck;
    }
    for (r = 0; r < OPT_M; ++r) phi[r] = acc[r];
}
#endif

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);   /* CPU time: a shared machine's waits excluded */
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv) {
    long iters = argc > 1 ? atol(argv[1]) : 200000;
    double x[OPT_M], v[OPT_M], out[OPT_M], sum = 0.0, t0, t1;
    long k;
    int j;
    if (argc > 2) {   /* one evaluation: argv[2] = agent, then t, x, v; prints phi */
        int i = atoi(argv[2]);
        double t = atof(argv[3]);
        for (j = 0; j < OPT_M; ++j) { x[j] = atof(argv[4 + j]); v[j] = atof(argv[4 + OPT_M + j]); }
        optimal_phi(i, t, x, v, out);
        for (j = 0; j < OPT_M; ++j) printf("%.17g\n", out[j]);
        return 0;
    }
    for (j = 0; j < OPT_M; ++j) { x[j] = 0.1 * (j + 1); v[j] = -0.05 * j; }
    t0 = now();
    for (k = 0; k < iters; ++k) {
        x[k % OPT_M] += 1e-9;
        optimal_phi((int)(k % OPT_N) + 1, 1e-6 * (double)k, x, v, out);
        sum += out[0];
    }
    t1 = now();
    printf("%.3f %.17g\n", 1e9 * (t1 - t0) / iters, sum);
    return 0;
}
