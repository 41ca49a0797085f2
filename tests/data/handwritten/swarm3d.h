/*
 * HAND-WRITTEN test fixture (not generated): a larger 3-D swarm to exercise the
 * harness's cell-grid neighbour search (D = 3 grid dimensions, changing neighbour
 * sets) against the all-pairs NumPy reference.  Not from the paper.
 *   f_i = ||x - c_i(t)||^2,  c_i(t) = (0.5 sin t + 0.001 i, 0.5 cos t, 0.1 sin 2t)
 *   alpha = 1, beta = 0.5, tau = 1, R = 1, d = 0.3, default barrier potential.
 * N and the dynamics can be overridden at compile time (-DSWARM3D_N=...,
 * -DSWARM3D_DYNAMICS=2) so one fixture serves both dynamics and large-N checks.
 */
#ifndef SWARM3D_H
#define SWARM3D_H

#ifndef SWARM3D_N
#define SWARM3D_N 294
#endif
#define SWARM3D_M 3
#ifndef SWARM3D_DYNAMICS
#define SWARM3D_DYNAMICS 1
#endif
#define SWARM3D_ALPHA 1.0
#define SWARM3D_BETA 0.5
#define SWARM3D_TAU 1.0
#define SWARM3D_R 1.0
#define SWARM3D_D 0.3

void swarm3d_grad(int i, double t, const double *x, double *grad);
void swarm3d_hessian(int i, double t, const double *x, double *hess);
void swarm3d_phi(int i, double t, const double *x, const double *v, double *phi);
void swarm3d_S(int i, double t, const double *x, const double *v, double *S);
double swarm3d_potential(const double *rel, int initial);
void swarm3d_potential_grad(const double *rel, int initial, double *out);
/* the control functions' arguments (the structs the generator emits) */
typedef struct {
    int i;            /* agent index 1..SWARM3D_N */
    double t;         /* time */
    const double *x;  /* [M] position x_i */
    const double *v;  /* [M] velocity v_i (double integrator; single: may be NULL) */
} swarm3d_agent;
typedef struct {
    int n;                /* neighbour rows (n <= 0: none) */
    const int *ids;       /* [n] agent index j of row k (unused here: may be NULL) */
    const double *rel_x;  /* [n*M] x_i - x_j */
    const double *rel_v;  /* [n*M] v_i - v_j */
    const int *initial;   /* [n] 1 if (i, j) were neighbours at t = 0 */
} swarm3d_neighbours;
void swarm3d_control_sums(const swarm3d_neighbours *nb, double *s, double *w);
void swarm3d_control_assemble(const double *s, const double *w, const double *sigma,
                           const double *phi, double alpha, double beta, double *u);
void swarm3d_control_gains(const swarm3d_agent *ag, const swarm3d_neighbours *nb, double alpha,
                        double beta, double *u);
void swarm3d_control(const swarm3d_agent *ag, const swarm3d_neighbours *nb, double *u);

#endif
