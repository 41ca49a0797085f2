/* Benchmark driver: ns per NAME_phi and NAME_control call in a C loop (process CPU time).
 * Compiled with -DNAME=<prefix> -DUNAME=<prefix upper-cased, the prefix of the macros>
 * -DHEADER='"<prefix>.h"' (and -DRUNTIME for a controller
 * generated with run-time parameters: the calls take &params from NAME_params_default();
 * NAME_control reads d_ij by the rows' agent indices nb.ids).  Inputs vary per call so that nothing is hoisted
 * out of the loop; a checksum keeps the results live. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define M CAT(UNAME, _M)
#define NAGENTS CAT(UNAME, _N)
#define NNB 4
#ifdef RUNTIME
#define PARGS &prm,
#else
#define PARGS
#endif

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);   /* CPU time: a shared machine's waits excluded */
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv) {
    long iters = argc > 1 ? atol(argv[1]) : 200000;
    double x[M], v[M], out[M], relx[NNB * M], relv[NNB * M], sum = 0.0;
    int init[NNB] = {1, 0, 1, 0};
    long k;
    int j;
    double t0, t1, t2;
    int nbr[NNB];
    CAT(NAME, _agent) ag;
    CAT(NAME, _neighbours) nb;
#ifdef RUNTIME
    CAT(NAME, _params) prm = CAT(NAME, _params_default)();
#endif
    for (j = 0; j < NNB; ++j) nbr[j] = j % NAGENTS + 1;
    ag.x = x;
    ag.v = v;
    nb.n = NNB;
    nb.ids = nbr;
    nb.rel_x = relx;
    nb.rel_v = relv;
    nb.initial = init;
    for (j = 0; j < M; ++j) { x[j] = 0.1 * (j + 1); v[j] = -0.05 * j; }
    for (j = 0; j < NNB * M; ++j) { relx[j] = 0.3 + 0.1 * (j % 5); relv[j] = 0.01 * (j % 3) - 0.01; }
    t0 = now();
    for (k = 0; k < iters; ++k) {
        x[k % M] += 1e-9;
        CAT(NAME, _phi)(PARGS (int)(k % NAGENTS) + 1, 1e-6 * (double)k, x, v, out);
        sum += out[0];
    }
    t1 = now();
    for (k = 0; k < iters; ++k) {
        x[k % M] += 1e-9;
        ag.i = (int)(k % NAGENTS) + 1;
        ag.t = 1e-6 * (double)k;
        CAT(NAME, _control)(PARGS &ag, &nb, out);
        sum += out[0];
    }
    t2 = now();
    printf("%.3f %.3f %.17g\n", 1e9 * (t1 - t0) / iters, 1e9 * (t2 - t1) / iters, sum);
    return 0;
}
