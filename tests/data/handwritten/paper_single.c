/*
 * HAND-WRITTEN test fixture, see paper_single.h.  Derivation (by hand):
 *   g(t) = (i sin(0.2t), i cos(0.2t)),  g'(t) = (0.2 i cos(0.2t), -0.2 i sin(0.2t))
 *   grad f_i = 2 (x - g),  H_i = 2 I,  d/dt grad f_i = -2 g'
 *   phi_i = -H^{-1} (tau grad f_i + d/dt grad f_i) = -tau (x - g) + g'
 *   S_i = 0 (single integrator)
 */
#include <math.h>

#include "paper_single.h"

#define R_ paper_single_R
#define D_ paper_single_D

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
    phi[0] = -paper_single_TAU * (x[0] - i * s) + 0.2 * i * c;
    phi[1] = -paper_single_TAU * (x[1] - i * c) - 0.2 * i * s;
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

void paper_single_control(int i, double t, const double *x, const double *v,
                          int n, const double *rel_x, const double *rel_v,
                          const int *initial, double *u)
{
    double s[2] = {0.0, 0.0}, g[2], phi[2];
    int k;
    (void)rel_v;
    for (k = 0; k < n; ++k) {
        paper_single_potential_grad(&rel_x[2 * k], initial[k], g);
        s[0] += g[0];
        s[1] += g[1];
    }
    paper_single_phi(i, t, x, v, phi);
    u[0] = -paper_single_ALPHA * s[0] - paper_single_BETA * sgn(s[0]) + phi[0];
    u[1] = -paper_single_ALPHA * s[1] - paper_single_BETA * sgn(s[1]) + phi[1];
}
