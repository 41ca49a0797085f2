/*
 * tvswarm closed-loop simulation harness: public interface.
 *
 * sim.c is ONE fixed source compiled together with ONE generated controller
 * (NAME.h / NAME.c, C prefix NAME):
 *
 *   cc -std=c99 -O2 -fPIC -shared -DTVS_NAME=NAME -DTVS_HEADER='"NAME.h"' \
 *      -I<gen_dir> sim.c <gen_dir>/NAME.c -o libtvsim_NAME.so -lm
 *
 * The whole time loop runs in C (tvs_simulate).  The caller owns every buffer:
 * a workspace of tvs_workspace_bytes(n, m, edge_cap) bytes and the record arrays.
 * Nothing is allocated, no global state is kept: the library is reentrant.
 *
 * Agent indices reported to the caller (fail_agents) are 1-based, as in the paper
 * and in the NAME_* API.
 */
#ifndef TVS_SIM_H
#define TVS_SIM_H

#include <stdint.h>

/* --- outcome of a run (return value of tvs_simulate, >= 0) ------------------ */
#define TVS_OK 0            /* reached t_end */
#define TVS_COLLISION 1     /* a pair came closer than collision_tol */
#define TVS_EDGE_LOST 2     /* a pair that were neighbours at t = 0 reached r >= R */
#define TVS_NONFINITE 3     /* non-finite value in x, v or u */

/* --- errors: nothing was simulated (return value < 0) ----------------------- */
#define TVS_ERR_DIMS (-1)          /* n, m differ from NAME_N, NAME_M */
#define TVS_ERR_DYNAMICS (-2)      /* dynamics differs from NAME_DYNAMICS */
#define TVS_ERR_ARGS (-3)          /* dt, t_end, record_every, R, NULL pointers */
#define TVS_ERR_WORKSPACE (-4)     /* work_bytes < tvs_workspace_bytes(...) */
#define TVS_ERR_CAPACITY (-5)      /* more near pairs than edge_cap (retry bigger) */
#define TVS_ERR_COINCIDENT (-6)    /* two agents start closer than collision_tol */
#define TVS_ERR_DISCONNECTED (-7)  /* initial neighbour graph not connected */
#define TVS_ERR_NONFINITE_INPUT (-8) /* x0 or v0 not finite */
#define TVS_ERR_INTEGRATOR (-9)    /* unknown integrator id */
#define TVS_ERR_RECORDS (-10)      /* max_records too small */

/* --- integrators ------------------------------------------------------------ */
#define TVS_EULER 0         /* explicit Euler (single) / semi-implicit Euler (double),
                               u from NAME_control exactly as an embedded agent */
#define TVS_IMPLICIT_SGN 1  /* same scheme, sgn replaced by its implicit (projected)
                               discretisation in decoupled form, u from
                               NAME_control_assemble with that sign selection */
#define TVS_IMPLICIT_SGN_COUPLED 2 /* double: the implicit sign step solved jointly for
                               all pairs (projected Gauss-Seidel); single: as 1 */

/* layout of the int64 array iout[TVS_IOUT_LEN] */
#define TVS_IOUT_RECORDS 0  /* number of records written */
#define TVS_IOUT_STEPS 1    /* number of integration steps taken */
#define TVS_IOUT_AGENT_A 2  /* failure / error: first agent (1-based), 0 if none */
#define TVS_IOUT_AGENT_B 3  /* failure / error: second agent (1-based), 0 if none */
#define TVS_IOUT_WHAT 4     /* nonfinite: 0 = x, 1 = v, 2 = u; disconnected: #components */
#define TVS_IOUT_N_INIT 5   /* number of initial neighbour pairs */
#define TVS_IOUT_SWEEPS 6   /* coupled implicit sign: total Gauss-Seidel sweeps */
#define TVS_IOUT_CAPPED 7   /* coupled implicit sign: steps that hit the sweep cap */
#define TVS_IOUT_BUILDS 8   /* builds of the neighbour candidate list (cell grid searches;
                               1 below 48 agents: all pairs) */
#define TVS_IOUT_LEN 9

/* layout of the double array dout[TVS_DOUT_LEN] */
#define TVS_DOUT_FAIL_TIME 0   /* t at which the failure was detected */
#define TVS_DOUT_FAIL_VALUE 1  /* collision / edge lost / coincident: the distance */
#define TVS_DOUT_LEN 4

/* info[TVS_INFO_LEN]: N, M, DYNAMICS, ALPHA, BETA, R, D compiled into the library */
#define TVS_INFO_LEN 7
int tvs_info(double *info, int len);

/* Prefix NAME the library was built with (a static string). */
const char *tvs_name(void);

/* Number of integration steps for a run: ceil(t_end/dt - 1e-9).  Steps are
   t_k = k dt for k < n_steps and t_{n_steps} = t_end (last step may be shorter). */
int64_t tvs_num_steps(double t_end, double dt);

/* Workspace size in bytes for n agents, state dim m, at most edge_cap near pairs
   (pairs with ||x_i - x_j|| < R at any one step); -1 if the arguments are invalid. */
int64_t tvs_workspace_bytes(int n, int m, int64_t edge_cap);

/*
 * Run the closed loop from x0 (n*m, row-major), v0 (n*m, double integrator only;
 * may be NULL for single) over [0, t_end] with step dt.
 *
 * Records (index q = 0 .. iout[TVS_IOUT_RECORDS]-1) are written at step 0, every
 * record_every steps, at the final step, and at the step where a failure is
 * detected:
 *   rec_t[q]            time
 *   rec_x[q*n*m ..]     positions X
 *   rec_v[q*n*m ..]     velocities V (double) / commanded velocity u (single)
 *   rec_min_dist[q]     min ||x_i - x_j|| over neighbour pairs (r < R), +inf if none
 *   rec_edges_lost[q]   initial pairs with r >= R
 *   rec_W[q], rec_W1[q] Lyapunov functions of the proofs (see sim.c)
 *   rec_max_phi_l1[q]   max_i ||phi_i||_1
 *   rec_pi_phi[q]       ||(Pi (x) I_m) Phi||_2
 *   rec_switches[q]     sign switches of the sgn arguments since the previous record
 *   rec_edges[q]        number of neighbour pairs (r < R)
 * Any rec_* pointer except rec_t/rec_x may be NULL (not recorded).
 * collision_tol <= 0 selects 1e-9 * NAME_D.
 */
int tvs_simulate(int n, int m, int dynamics,
                 const double *x0, const double *v0,
                 double t_end, double dt, int64_t record_every, int integrator,
                 double R, double collision_tol,
                 int64_t edge_cap, void *work, int64_t work_bytes,
                 int64_t max_records,
                 double *rec_t, double *rec_x, double *rec_v,
                 double *rec_min_dist, int64_t *rec_edges_lost,
                 double *rec_W, double *rec_W1,
                 double *rec_max_phi_l1, double *rec_pi_phi,
                 int64_t *rec_switches, int64_t *rec_edges,
                 int64_t *iout, double *dout);

/*
 * tvs_simulate with the gains alpha, beta given at run time instead of the
 * NAME_ALPHA, NAME_BETA compiled into NAME_control (one library serves a whole gain
 * sweep).  Integrator TVS_EULER: u = NAME_control_gains(..., alpha, beta), the
 * function NAME_control calls with NAME_ALPHA, NAME_BETA, so those gains reproduce
 * tvs_simulate bit for bit.  The implicit integrators pass alpha, beta to
 * NAME_control_assemble in place of NAME_ALPHA, NAME_BETA.  tau is folded into NAME_phi: a
 * different tau needs another generated controller.  Requires finite alpha >= 0 and
 * beta >= 0 (beta > 0 for the implicit integrators), else TVS_ERR_ARGS.
 */
int tvs_simulate_gains(int n, int m, int dynamics,
                       const double *x0, const double *v0,
                       double t_end, double dt, int64_t record_every, int integrator,
                       double R, double collision_tol,
                       int64_t edge_cap, void *work, int64_t work_bytes,
                       int64_t max_records,
                       double *rec_t, double *rec_x, double *rec_v,
                       double *rec_min_dist, int64_t *rec_edges_lost,
                       double *rec_W, double *rec_W1,
                       double *rec_max_phi_l1, double *rec_pi_phi,
                       int64_t *rec_switches, int64_t *rec_edges,
                       int64_t *iout, double *dout,
                       double alpha, double beta);

/*
 * Laws (symbolic.law; sim.c built with -DTVS_LAW [-DTVS_LAW_EXT]): tvs_simulate_gains
 * with u_i and dz_i/dt from NAME_control_law and the law state z_i (NAME_state_init
 * at t = 0, explicit Euler z += h dz), TVS_EULER only.  rec_z (may be NULL) receives
 * n * tvs_law_state_dim() doubles per record.  Without -DTVS_LAW it runs the paper's
 * law exactly as tvs_simulate_gains (state dim 0).
 */
int tvs_law_state_dim(void);
int tvs_simulate_law(int n, int m, int dynamics,
                     const double *x0, const double *v0,
                     double t_end, double dt, int64_t record_every, int integrator,
                     double R, double collision_tol,
                     int64_t edge_cap, void *work, int64_t work_bytes,
                     int64_t max_records,
                     double *rec_t, double *rec_x, double *rec_v,
                     double *rec_min_dist, int64_t *rec_edges_lost,
                     double *rec_W, double *rec_W1,
                     double *rec_max_phi_l1, double *rec_pi_phi,
                     int64_t *rec_switches, int64_t *rec_edges,
                     int64_t *iout, double *dout,
                     double alpha, double beta, double *rec_z);

/*
 * Run-time parameters (a controller generated with --constants runtime, the default):
 * tvs_params_bytes() is sizeof(NAME_params) (0 for a compiled-in controller), and
 * tvs_simulate_params runs tvs_simulate with the given NAME_params (NULL: the spec's,
 * NAME_params_default()), its alpha and beta as the gains; rec_z as tvs_simulate_law.
 */
int64_t tvs_params_bytes(void);
int tvs_simulate_params(int n, int m, int dynamics,
                        const double *x0, const double *v0,
                        double t_end, double dt, int64_t record_every, int integrator,
                        double R, double collision_tol,
                        int64_t edge_cap, void *work, int64_t work_bytes,
                        int64_t max_records,
                        double *rec_t, double *rec_x, double *rec_v,
                        double *rec_min_dist, int64_t *rec_edges_lost,
                        double *rec_W, double *rec_W1,
                        double *rec_max_phi_l1, double *rec_pi_phi,
                        int64_t *rec_switches, int64_t *rec_edges,
                        int64_t *iout, double *dout, double *rec_z, const void *params);

/*
 * Controller-only loop (the limit bench.harness compares the harness with): NAME_control
 * for every agent at (t + r dt, x, v), r = 0 .. reps-1, the spec's parameters, agent i's neighbour
 * rows ptr[i] .. ptr[i+1]-1 of nbr (1-based j), rel_x, rel_v (m per row), initial;
 * u (n*m) gets the last results.  0, TVS_ERR_DIMS, TVS_ERR_ARGS, TVS_ERR_INTEGRATOR
 * (law build: no NAME_control).
 */
int tvs_control_loop(int n, int m, double t, double dt, const double *x, const double *v,
                     const int *ptr, const int *nbr, const double *rel_x,
                     const double *rel_v, const int *initial, int64_t reps, double *u);

#endif /* TVS_SIM_H */
