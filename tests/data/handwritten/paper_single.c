/*
 * HAND-WRITTEN test fixture, see paper_single.h.  Derivation (by hand):
 *   g(t) = (i sin(0.2t), i cos(0.2t)),  g'(t) = (0.2 i cos(0.2t), -0.2 i sin(0.2t))
 *   grad f_i = 2 (x - g),  H_i = 2 I,  d/dt grad f_i = -2 g'
 *   phi_i = -H^{-1} (tau grad f_i + d/dt grad f_i) = -tau (x - g) + g'
 *   S_i = 0 (single integrator)
 */
#include <math.h>

#include "paper_single.h"

#define R_ PAPER_SINGLE_R
#define D_ PAPER_SINGLE_D

void paper_single_grad(int i, double t, const double *x, double *grad)
{
    grad[0] = 2.0 * (x[0] - i * sin(0.2 * t));
    grad[1] = 2.0 * (x[1] - i * cos(0.2 * t));
}

void paper_single_hessian(int i, double t, const double *x, double *hess)
{
    (void)i;
    (void)t;
    (void)x;
    hess[0] = 2.0;
    hess[1] = 0.0;
    hess[2] = 0.0;
    hess[3] = 2.0;
}

void paper_single_phi(int i, double t, const double *x, const double *v, double *phi)
{
    double s = sin(0.2 * t), c = cos(0.2 * t);
    (void)v;
    phi[0] = -PAPER_SINGLE_TAU * (x[0] - i * s) + 0.2 * i * c;
    phi[1] = -PAPER_SINGLE_TAU * (x[1] - i * c) - 0.2 * i * s;
}

void paper_single_S(int i, double t, const double *x, const double *v, double *S)
{
    (void)i;
    (void)t;
    (void)x;
    (void)v;
    S[0] = 0.0;
    S[1] = 0.0;
}

static double prim(double r)
{
    return r * r / 2.0 - (2.0 * R_ + D_) * r + (R_ * R_ + 2.0 * D_ * R_) * log(r) + D_ * R_ * R_ / r;
}

double paper_single_potential(const double *rel, int initial)
{
    double r = sqrt(rel[0] * rel[0] + rel[1] * rel[1]);
    if (initial) {
        if (r >= R_) return HUGE_VAL;
        return (r - D_) * (r - D_) / (r * (R_ - r));
    }
    if (r >= R_) r = R_;
    return prim(r) - prim(D_);
}

void paper_single_potential_grad(const double *rel, int initial, double *out)
{
    double r = sqrt(rel[0] * rel[0] + rel[1] * rel[1]), dv;
    if (initial) {
        dv = (r - D_) * (R_ * (r + D_) - 2.0 * D_ * r) / (r * r * (R_ - r) * (R_ - r));
    } else if (r < R_) {
        dv = (r - D_) * (R_ - r) * (R_ - r) / (r * r);
    } else {
        dv = 0.0;
    }
    out[0] = dv * rel[0] / r;
    out[1] = dv * rel[1] / r;
}

static double sgn(double a) { return a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0); }

/* Hand-written control layer (the API of codegen/c's shared templates). */
void paper_single_control_sums(const paper_single_neighbours *nb, double *s, double *w)
{
    const int n = nb->n;
    const double *rel_x = nb->rel_x, *rel_v = nb->rel_v;
    const int *initial = nb->initial;
    double g[PAPER_SINGLE_M];
    int k, d;
    for (d = 0; d < PAPER_SINGLE_M; ++d) {
        s[d] = 0.0;
        if (PAPER_SINGLE_DYNAMICS == 2) w[d] = 0.0;
    }
    for (k = 0; k < n; ++k) {
        paper_single_potential_grad(&rel_x[PAPER_SINGLE_M * k], initial[k], g);
        for (d = 0; d < PAPER_SINGLE_M; ++d) {
            s[d] += g[d];
            if (PAPER_SINGLE_DYNAMICS == 2) w[d] += rel_v[PAPER_SINGLE_M * k + d];
        }
    }
}

void paper_single_control_assemble(const double *s, const double *w, const double *sigma,
                           const double *phi, double alpha, double beta, double *u)
{
    int d;
    for (d = 0; d < PAPER_SINGLE_M; ++d) {
#if PAPER_SINGLE_DYNAMICS == 1
        (void)w;
        u[d] = -alpha * s[d] - beta * sigma[d] + phi[d];
#else
        u[d] = -s[d] - alpha * w[d] - beta * sigma[d] + phi[d];
#endif
    }
}

void paper_single_control_gains(const paper_single_agent *ag, const paper_single_neighbours *nb, double alpha,
                        double beta, double *u)
{
    double s[PAPER_SINGLE_M], w[PAPER_SINGLE_M], ss[PAPER_SINGLE_M], phi[PAPER_SINGLE_M];
    int k, d;
    paper_single_control_sums(nb, s, w);
    for (d = 0; d < PAPER_SINGLE_M; ++d) {
#if PAPER_SINGLE_DYNAMICS == 1
        ss[d] = sgn(s[d]);
#else
        ss[d] = 0.0;
        for (k = 0; k < nb->n; ++k) ss[d] += sgn(nb->rel_v[PAPER_SINGLE_M * k + d]);
#endif
    }
    (void)k;
    paper_single_phi(ag->i, ag->t, ag->x, ag->v, phi);
    paper_single_control_assemble(s, w, ss, phi, alpha, beta, u);
}

void paper_single_control(const paper_single_agent *ag, const paper_single_neighbours *nb, double *u)
{
    paper_single_control_gains(ag, nb, PAPER_SINGLE_ALPHA, PAPER_SINGLE_BETA, u);
}
