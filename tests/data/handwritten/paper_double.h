/*
 * HAND-WRITTEN test fixture (not generated): the paper's second example, Section V,
 * Eq. (costfunc3), controller Eq. (uswarm), double-integrator dynamics.
 * f_i = (rx + 2 i sin(0.5 t)/(t + 1))^2 + (ry + i sin(0.1 t))^2, i = 1..6
 * alpha = 10, beta = 20, R = 5, d = 0.5, default barrier potential (docs/design.md).
 * It implements the API the code generator emits, so tests/test_harness.py can
 * exercise verify/harness/sim.c before the generator exists.
 */
#ifndef PAPER_DOUBLE_H
#define PAPER_DOUBLE_H

#define paper_double_N 6
#define paper_double_M 2
#define paper_double_DYNAMICS 2
#define paper_double_ALPHA 10.0
#define paper_double_BETA 20.0
#define paper_double_R 5.0
#define paper_double_D 0.5

void paper_double_grad(int i, double t, const double *x, double *grad);
void paper_double_hessian(int i, double t, const double *x, double *hess);
void paper_double_phi(int i, double t, const double *x, const double *v, double *phi);
void paper_double_S(int i, double t, const double *x, const double *v, double *S);
double paper_double_potential(const double *rel, int initial);
void paper_double_potential_grad(const double *rel, int initial, double *out);
void paper_double_control_sums(int n, const double *rel_x, const double *rel_v,
                       const int *initial, double *s, double *w);
void paper_double_control_assemble(const double *s, const double *w, const double *sigma,
                           const double *phi, double alpha, double beta, double *u);
void paper_double_control_gains(int i, double t, const double *x, const double *v, int n, const double *rel_x, const double *rel_v, const int *initial, double alpha, double beta, double *u);
void paper_double_control(int i, double t, const double *x, const double *v,
                          int n, const double *rel_x, const double *rel_v,
                          const int *initial, double *u);

#endif
