/*
 * HAND-WRITTEN test fixture, see swarm3d.h.  With grad f_i = 2 (x - c), H = 2 I:
 *   single: phi = -H^{-1}(tau grad f - 2 c') = -tau (x - c) + c'
 *   double: d grad f/dt = 2 (v - c'), partial_t of it = -2 c''
 *           phi = -H^{-1}(-2 c'' + 2 (v - c')) - H grad f = c'' - v + c' - 4 (x - c)
 *           S   = H^{-1}(-2 c' + 2 (x - c)) = x - c - c'
 */
#include <math.h>

#include "swarm3d.h"

#define R_ SWARM3D_R
#define D_ SWARM3D_D

static void cfun(int i, double t, double *c, double *c1, double *c2)
{
    c[0] = 0.5 * sin(t) + 0.001 * i;
    c[1] = 0.5 * cos(t);
    c[2] = 0.1 * sin(2.0 * t);
    c1[0] = 0.5 * cos(t);
    c1[1] = -0.5 * sin(t);
    c1[2] = 0.2 * cos(2.0 * t);
    c2[0] = -0.5 * sin(t);
    c2[1] = -0.5 * cos(t);
    c2[2] = -0.4 * sin(2.0 * t);
}

void swarm3d_grad(int i, double t, const double *x, double *grad)
{
    double c[3], c1[3], c2[3];
    int d;
    cfun(i, t, c, c1, c2);
    for (d = 0; d < 3; ++d) grad[d] = 2.0 * (x[d] - c[d]);
}

void swarm3d_hessian(int i, double t, const double *x, double *hess)
{
    int k;
    (void)i;
    (void)t;
    (void)x;
    for (k = 0; k < 9; ++k) hess[k] = (k % 4 == 0) ? 2.0 : 0.0;
}

void swarm3d_phi(int i, double t, const double *x, const double *v, double *phi)
{
    double c[3], c1[3], c2[3];
    int d;
    cfun(i, t, c, c1, c2);
    for (d = 0; d < 3; ++d) {
#if SWARM3D_DYNAMICS == 1
        (void)v;
        phi[d] = -SWARM3D_TAU * (x[d] - c[d]) + c1[d];
#else
        phi[d] = c2[d] - v[d] + c1[d] - 4.0 * (x[d] - c[d]);
#endif
    }
}

void swarm3d_S(int i, double t, const double *x, const double *v, double *S)
{
    double c[3], c1[3], c2[3];
    int d;
    (void)v;
    cfun(i, t, c, c1, c2);
    for (d = 0; d < 3; ++d) {
#if SWARM3D_DYNAMICS == 1
        (void)x;
        S[d] = 0.0;
#else
        S[d] = x[d] - c[d] - c1[d];
#endif
    }
}

static double prim(double r)
{
    return r * r / 2.0 - (2.0 * R_ + D_) * r + (R_ * R_ + 2.0 * D_ * R_) * log(r) + D_ * R_ * R_ / r;
}

static double norm3(const double *a) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

double swarm3d_potential(const double *rel, int initial)
{
    double r = norm3(rel);
    if (initial) {
        if (r >= R_) return HUGE_VAL;
        return (r - D_) * (r - D_) / (r * (R_ - r));
    }
    if (r >= R_) r = R_;
    return prim(r) - prim(D_);
}

void swarm3d_potential_grad(const double *rel, int initial, double *out)
{
    double r = norm3(rel), dv;
    int d;
    if (initial) {
        dv = (r - D_) * (R_ * (r + D_) - 2.0 * D_ * r) / (r * r * (R_ - r) * (R_ - r));
    } else if (r < R_) {
        dv = (r - D_) * (R_ - r) * (R_ - r) / (r * r);
    } else {
        dv = 0.0;
    }
    for (d = 0; d < 3; ++d) out[d] = dv * rel[d] / r;
}

static double sgn(double a) { return a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0); }

/* Hand-written control layer (the API of codegen/c's shared templates). */
void swarm3d_control_sums(const swarm3d_neighbours *nb, double *s, double *w)
{
    const int n = nb->n;
    const double *rel_x = nb->rel_x, *rel_v = nb->rel_v;
    const int *initial = nb->initial;
    double g[SWARM3D_M];
    int k, d;
    for (d = 0; d < SWARM3D_M; ++d) {
        s[d] = 0.0;
        if (SWARM3D_DYNAMICS == 2) w[d] = 0.0;
    }
    for (k = 0; k < n; ++k) {
        swarm3d_potential_grad(&rel_x[SWARM3D_M * k], initial[k], g);
        for (d = 0; d < SWARM3D_M; ++d) {
            s[d] += g[d];
            if (SWARM3D_DYNAMICS == 2) w[d] += rel_v[SWARM3D_M * k + d];
        }
    }
}

void swarm3d_control_assemble(const double *s, const double *w, const double *sigma,
                           const double *phi, double alpha, double beta, double *u)
{
    int d;
    for (d = 0; d < SWARM3D_M; ++d) {
#if SWARM3D_DYNAMICS == 1
        (void)w;
        u[d] = -alpha * s[d] - beta * sigma[d] + phi[d];
#else
        u[d] = -s[d] - alpha * w[d] - beta * sigma[d] + phi[d];
#endif
    }
}

void swarm3d_control_gains(const swarm3d_agent *ag, const swarm3d_neighbours *nb, double alpha,
                        double beta, double *u)
{
    double s[SWARM3D_M], w[SWARM3D_M], ss[SWARM3D_M], phi[SWARM3D_M];
    int k, d;
    swarm3d_control_sums(nb, s, w);
    for (d = 0; d < SWARM3D_M; ++d) {
#if SWARM3D_DYNAMICS == 1
        ss[d] = sgn(s[d]);
#else
        ss[d] = 0.0;
        for (k = 0; k < nb->n; ++k) ss[d] += sgn(nb->rel_v[SWARM3D_M * k + d]);
#endif
    }
    (void)k;
    swarm3d_phi(ag->i, ag->t, ag->x, ag->v, phi);
    swarm3d_control_assemble(s, w, ss, phi, alpha, beta, u);
}

void swarm3d_control(const swarm3d_agent *ag, const swarm3d_neighbours *nb, double *u)
{
    swarm3d_control_gains(ag, nb, SWARM3D_ALPHA, SWARM3D_BETA, u);
}
