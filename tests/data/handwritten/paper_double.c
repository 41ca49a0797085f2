/*
 * HAND-WRITTEN test fixture, see paper_double.h.  Derivation (by hand), with
 * g(t) = (2 i sin(0.5t)/(t+1), i sin(0.1t)) so that grad f_i = 2 (x + g):
 *   g1'  = 2i (0.5 cos(0.5t)/(t+1) - sin(0.5t)/(t+1)^2)
 *   g1'' = 2i (-0.25 sin(0.5t)/(t+1) - cos(0.5t)/(t+1)^2 + 2 sin(0.5t)/(t+1)^3)
 *   g2'  = 0.1 i cos(0.1t),   g2'' = -0.01 i sin(0.1t)
 *   H = 2 I (constant, so dH/dt = 0 and the last term of phi vanishes)
 *   d/dt grad f (partial) = 2 g',   d grad f/dt = H v + 2 g' = 2 (v + g')
 *   partial_t (d grad f/dt) = 2 g''
 *   phi_i = -H^{-1}(2 g'' + 2 (v + g')) - H grad f = -(g'' + v + g') - 4 (x + g)
 *   S_i   =  H^{-1}(2 g' + 2 (x + g)) = g' + x + g   (literally as in the paper)
 */
#include <math.h>

#include "paper_double.h"

#define R_ PAPER_DOUBLE_R
#define D_ PAPER_DOUBLE_D

static void gfun(int i, double t, double *g, double *g1, double *g2)
{
    double s5 = sin(0.5 * t), c5 = cos(0.5 * t), s1 = sin(0.1 * t), c1 = cos(0.1 * t);
    double b = t + 1.0;
    g[0] = 2.0 * i * s5 / b;
    g[1] = i * s1;
    g1[0] = 2.0 * i * (0.5 * c5 / b - s5 / (b * b));
    g1[1] = 0.1 * i * c1;
    g2[0] = 2.0 * i * (-0.25 * s5 / b - c5 / (b * b) + 2.0 * s5 / (b * b * b));
    g2[1] = -0.01 * i * s1;
}

void paper_double_grad(int i, double t, const double *x, double *grad)
{
    double g[2], g1[2], g2[2];
    gfun(i, t, g, g1, g2);
    grad[0] = 2.0 * (x[0] + g[0]);
    grad[1] = 2.0 * (x[1] + g[1]);
}

void paper_double_hessian(int i, double t, const double *x, double *hess)
{
    (void)i;
    (void)t;
    (void)x;
    hess[0] = 2.0;
    hess[1] = 0.0;
    hess[2] = 0.0;
    hess[3] = 2.0;
}

void paper_double_phi(int i, double t, const double *x, const double *v, double *phi)
{
    double g[2], g1[2], g2[2];
    int d;
    gfun(i, t, g, g1, g2);
    for (d = 0; d < 2; ++d) phi[d] = -(g2[d] + v[d] + g1[d]) - 4.0 * (x[d] + g[d]);
}

void paper_double_S(int i, double t, const double *x, const double *v, double *S)
{
    double g[2], g1[2], g2[2];
    int d;
    (void)v;
    gfun(i, t, g, g1, g2);
    for (d = 0; d < 2; ++d) S[d] = g1[d] + x[d] + g[d];
}

static double prim(double r)
{
    return r * r / 2.0 - (2.0 * R_ + D_) * r + (R_ * R_ + 2.0 * D_ * R_) * log(r) + D_ * R_ * R_ / r;
}

double paper_double_potential(const double *rel, int initial)
{
    double r = sqrt(rel[0] * rel[0] + rel[1] * rel[1]);
    if (initial) {
        if (r >= R_) return HUGE_VAL;
        return (r - D_) * (r - D_) / (r * (R_ - r));
    }
    if (r >= R_) r = R_;
    return prim(r) - prim(D_);
}

void paper_double_potential_grad(const double *rel, int initial, double *out)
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
void paper_double_control_sums(const paper_double_neighbours *nb, double *s, double *w)
{
    const int n = nb->n;
    const double *rel_x = nb->rel_x, *rel_v = nb->rel_v;
    const int *initial = nb->initial;
    double g[PAPER_DOUBLE_M];
    int k, d;
    for (d = 0; d < PAPER_DOUBLE_M; ++d) {
        s[d] = 0.0;
        if (PAPER_DOUBLE_DYNAMICS == 2) w[d] = 0.0;
    }
    for (k = 0; k < n; ++k) {
        paper_double_potential_grad(&rel_x[PAPER_DOUBLE_M * k], initial[k], g);
        for (d = 0; d < PAPER_DOUBLE_M; ++d) {
            s[d] += g[d];
            if (PAPER_DOUBLE_DYNAMICS == 2) w[d] += rel_v[PAPER_DOUBLE_M * k + d];
        }
    }
}

void paper_double_control_assemble(const double *s, const double *w, const double *sigma,
                           const double *phi, double alpha, double beta, double *u)
{
    int d;
    for (d = 0; d < PAPER_DOUBLE_M; ++d) {
#if PAPER_DOUBLE_DYNAMICS == 1
        (void)w;
        u[d] = -alpha * s[d] - beta * sigma[d] + phi[d];
#else
        u[d] = -s[d] - alpha * w[d] - beta * sigma[d] + phi[d];
#endif
    }
}

void paper_double_control_gains(const paper_double_agent *ag, const paper_double_neighbours *nb, double alpha,
                        double beta, double *u)
{
    double s[PAPER_DOUBLE_M], w[PAPER_DOUBLE_M], ss[PAPER_DOUBLE_M], phi[PAPER_DOUBLE_M];
    int k, d;
    paper_double_control_sums(nb, s, w);
    for (d = 0; d < PAPER_DOUBLE_M; ++d) {
#if PAPER_DOUBLE_DYNAMICS == 1
        ss[d] = sgn(s[d]);
#else
        ss[d] = 0.0;
        for (k = 0; k < nb->n; ++k) ss[d] += sgn(nb->rel_v[PAPER_DOUBLE_M * k + d]);
#endif
    }
    (void)k;
    paper_double_phi(ag->i, ag->t, ag->x, ag->v, phi);
    paper_double_control_assemble(s, w, ss, phi, alpha, beta, u);
}

void paper_double_control(const paper_double_agent *ag, const paper_double_neighbours *nb, double *u)
{
    paper_double_control_gains(ag, nb, PAPER_DOUBLE_ALPHA, PAPER_DOUBLE_BETA, u);
}
