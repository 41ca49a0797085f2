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

#define PAPER_DOUBLE_N 6
#define PAPER_DOUBLE_M 2
#define PAPER_DOUBLE_DYNAMICS 2
#define PAPER_DOUBLE_ALPHA 10.0
#define PAPER_DOUBLE_BETA 20.0
#define PAPER_DOUBLE_R 5.0
#define PAPER_DOUBLE_D 0.5

void paper_double_grad(int i, double t, const double *x, double *grad);
void paper_double_hessian(int i, double t, const double *x, double *hess);
void paper_double_phi(int i, double t, const double *x, const double *v, double *phi);
void paper_double_S(int i, double t, const double *x, const double *v, double *S);
double paper_double_potential(const double *rel, int initial);
void paper_double_potential_grad(const double *rel, int initial, double *out);
/* the control functions' arguments (the structs the generator emits) */
typedef struct {
    int i;            /* agent index 1..PAPER_DOUBLE_N */
    double t;         /* time */
    const double *x;  /* [M] position x_i */
    const double *v;  /* [M] velocity v_i (double integrator; single: may be NULL) */
} paper_double_agent;
typedef struct {
    int n;                /* neighbour rows (n <= 0: none) */
    const int *ids;       /* [n] agent index j of row k (unused here: may be NULL) */
    const double *rel_x;  /* [n*M] x_i - x_j */
    const double *rel_v;  /* [n*M] v_i - v_j */
    const int *initial;   /* [n] 1 if (i, j) were neighbours at t = 0 */
} paper_double_neighbours;
void paper_double_control_sums(const paper_double_neighbours *nb, double *s, double *w);
void paper_double_control_assemble(const double *s, const double *w, const double *sigma,
                           const double *phi, double alpha, double beta, double *u);
void paper_double_control_gains(const paper_double_agent *ag, const paper_double_neighbours *nb, double alpha,
                        double beta, double *u);
void paper_double_control(const paper_double_agent *ag, const paper_double_neighbours *nb, double *u);

#endif
