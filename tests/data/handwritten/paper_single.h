/*
 * HAND-WRITTEN test fixture (not generated): the paper's first example, Section V,
 * Eq. (costfunc1), controller Eq. (usingleswarm), single-integrator dynamics.
 * f_i = (rx - i sin(0.2 t))^2 + (ry - i cos(0.2 t))^2, i = 1..6
 * alpha = 2, beta = 5, tau = 1, R = 5, d = 0.5, default barrier potential (docs/design.md).
 * It implements the API the code generator emits, so tests/test_harness.py can
 * exercise verify/harness/sim.c before the generator exists.
 */
#ifndef PAPER_SINGLE_H
#define PAPER_SINGLE_H

#define PAPER_SINGLE_N 6
#define PAPER_SINGLE_M 2
#define PAPER_SINGLE_DYNAMICS 1
#define PAPER_SINGLE_ALPHA 2.0
#define PAPER_SINGLE_BETA 5.0
#define PAPER_SINGLE_TAU 1.0
#define PAPER_SINGLE_R 5.0
#define PAPER_SINGLE_D 0.5

void paper_single_grad(int i, double t, const double *x, double *grad);
void paper_single_hessian(int i, double t, const double *x, double *hess);
void paper_single_phi(int i, double t, const double *x, const double *v, double *phi);
void paper_single_S(int i, double t, const double *x, const double *v, double *S);
double paper_single_potential(const double *rel, int initial);
void paper_single_potential_grad(const double *rel, int initial, double *out);
/* the control functions' arguments (the structs the generator emits) */
typedef struct {
    int i;            /* agent index 1..PAPER_SINGLE_N */
    double t;         /* time */
    const double *x;  /* [M] position x_i */
    const double *v;  /* [M] velocity v_i (double integrator; single: may be NULL) */
} paper_single_agent;
typedef struct {
    int n;                /* neighbour rows (n <= 0: none) */
    const int *ids;       /* [n] agent index j of row k (unused here: may be NULL) */
    const double *rel_x;  /* [n*M] x_i - x_j */
    const double *rel_v;  /* [n*M] v_i - v_j */
    const int *initial;   /* [n] 1 if (i, j) were neighbours at t = 0 */
} paper_single_neighbours;
void paper_single_control_sums(const paper_single_neighbours *nb, double *s, double *w);
void paper_single_control_assemble(const double *s, const double *w, const double *sigma,
                           const double *phi, double alpha, double beta, double *u);
void paper_single_control_gains(const paper_single_agent *ag, const paper_single_neighbours *nb, double alpha,
                        double beta, double *u);
void paper_single_control(const paper_single_agent *ag, const paper_single_neighbours *nb, double *u);

#endif
