/*
 * tvswarm closed-loop simulation harness: public interface.
 *
 * sim.c is ONE fixed source compiled together with ONE generated controller
 * (NAME.h / NAME.c, C prefix NAME):
 *
 *   cc -std=c99 -O2 -fPIC -shared -DTVS_NAME=NAME -DTVS_UNAME=<NAME upper-cased> \
 *      -DTVS_HEADER='"NAME.h"' -I<gen_dir> sim.c <gen_dir>/NAME.c -o libtvsim_NAME.so -lm
 *
 * sim.c is one translation unit: it #includes sim_workspace.c, sim_neighbours.c,
 * sim_integrators.c and sim_records.c (static helpers, never compiled alone).
 *
 * The whole time loop runs in C (tvs_run).  The caller fills a tvs_run_args, asks
 * tvs_work_size for the workspace, allocates it and the record arrays of a tvs_records,
 * and calls tvs_run.  Nothing is allocated, no global state is kept: the library is
 * reentrant.
 *
 * Agent indices reported to the caller (tvs_records.agent_a, agent_b) are 1-based, as in the paper
 * and in the NAME_* API.
 */
#ifndef TVS_SIM_H
#define TVS_SIM_H

#include <stdint.h>

/* --- outcome of a run (return value of tvs_run, >= 0) ----------------------- */
#define TVS_OK 0            /* reached t_end */
#define TVS_COLLISION 1     /* a pair came closer than collision_tol */
#define TVS_EDGE_LOST 2     /* a pair that were neighbours at t = 0 reached r >= R */
#define TVS_NONFINITE 3     /* non-finite value in x, v or u */

/* --- errors: nothing was simulated (return value < 0) ----------------------- */
#define TVS_ERR_DIMS (-1)          /* n, m differ from NAME_N, NAME_M */
#define TVS_ERR_DYNAMICS (-2)      /* dynamics differs from NAME_DYNAMICS */
#define TVS_ERR_ARGS (-3)          /* dt, t_end, record_every, R, gains, params, NULL pointers */
#define TVS_ERR_WORKSPACE (-4)     /* work_bytes < tvs_work_size(args) */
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

/* info[TVS_INFO_LEN]: N, M, DYNAMICS, ALPHA, BETA, R, D compiled into the library */
#define TVS_INFO_LEN 7
int tvs_info(double *info, int len);

/* Prefix NAME the library was built with (a static string). */
const char *tvs_name(void);

/* Number of integration steps for a run: ceil(t_end/dt - 1e-9).  Steps are
   t_k = k dt for k < n_steps and t_{n_steps} = t_end (last step may be shorter). */
int64_t tvs_num_steps(double t_end, double dt);

/* Doubles of law state per agent (symbolic.law; 0 for the paper's law). */
int tvs_law_state_dim(void);

/* sizeof(NAME_params) of a controller generated with run-time parameters
   (--constants runtime, the default); 0 for a compiled-in controller. */
int64_t tvs_params_bytes(void);

/* --- one run: inputs ---------------------------------------------------------- */
typedef struct {
    int n, m, dynamics;       /* must be NAME_N, NAME_M, NAME_DYNAMICS (1 single, 2 double) */
    int integrator;           /* TVS_EULER, TVS_IMPLICIT_SGN, TVS_IMPLICIT_SGN_COUPLED */
    const double *x0;         /* n*m, row-major */
    const double *v0;         /* n*m (double integrator; may be NULL for single) */
    double t_end, dt;         /* the run is [0, t_end] with step dt (tvs_num_steps) */
    int64_t record_every;     /* a record every this many steps (>= 1) */
    double R;                 /* neighbour radius: NAME_R (params->R) */
    double collision_tol;     /* <= 0: 1e-9 * NAME_D */
    int64_t edge_cap;         /* most near pairs (r < R) at any step, 1 .. 2^29 */
    void *work;               /* workspace of work_bytes >= tvs_work_size(args) bytes */
    int64_t work_bytes;
    /* gains != 0: alpha, beta given at run time instead of the compiled NAME_ALPHA,
       NAME_BETA (or params' alpha, beta): one library serves a gain sweep.  TVS_EULER:
       u = NAME_control_gains(..., alpha, beta), the function NAME_control calls with
       the compiled gains, so those reproduce gains = 0 bit for bit; the implicit
       integrators pass alpha, beta to NAME_control_assemble.  tau is folded into
       NAME_phi.  Requires finite alpha >= 0, beta >= 0 (beta > 0 for the implicit
       integrators), else TVS_ERR_ARGS. */
    int gains;
    double alpha, beta;
    /* run-time parameters: a NAME_params (tvs_params_bytes() bytes) the run takes every
       constant from (alpha, beta when gains = 0, tau, R, d_ij, cost parameters); NULL:
       NAME_params_default().  Must be NULL for a compiled-in controller (TVS_ERR_ARGS). */
    const void *params;
} tvs_run_args;

/* --- one run: outputs --------------------------------------------------------- */
typedef struct {
    /* Records (index q = 0 .. records-1) are written at step 0, every record_every
       steps, at the final step, and at the step where a failure is detected:
         t[q]             time
         x[q*n*m ..]      positions X
         v[q*n*m ..]      velocities V (double) / commanded velocity u (single)
         min_dist[q]      min ||x_i - x_j|| over neighbour pairs (r < R), +inf if none
         edges_lost[q]    initial pairs with r >= R
         W[q], W1[q]      Lyapunov functions of the proofs (sim_records.c)
         max_phi_l1[q]    max_i ||phi_i||_1
         pi_phi[q]        ||(Pi (x) I_m) Phi||_2
         switches[q]      sign switches of the sgn arguments since the previous record
         edges[q]         number of neighbour pairs (r < R)
         z[q*n*Z ..]      law state z (Z = tvs_law_state_dim(); -DTVS_LAW builds)
       Every pointer except t and x may be NULL (not recorded).  Each array holds
       max_records >= tvs_num_steps / record_every + 2 records (else TVS_ERR_RECORDS). */
    int64_t max_records;
    double *t, *x, *v, *min_dist;
    int64_t *edges_lost;
    double *W, *W1, *max_phi_l1, *pi_phi;
    int64_t *switches, *edges;
    double *z;
    /* status, written by tvs_run (zeroed first, also on an error) */
    int64_t records;          /* number of records written */
    int64_t steps;            /* integration steps taken; written at every record too
                                 (live progress for a caller polling from another thread) */
    int64_t agent_a, agent_b; /* failure / error: the agents (1-based), 0 if none */
    int64_t what;             /* nonfinite: 0 = x, 1 = v, 2 = u; disconnected: #components */
    int64_t n_init;           /* number of initial neighbour pairs */
    int64_t sweeps, capped;   /* coupled implicit sign: Gauss-Seidel sweeps, steps at the cap */
    int64_t builds;           /* builds of the neighbour candidate list (cell grid searches;
                                 1 below 48 agents: all pairs) */
    double fail_time;         /* t at which the failure was detected */
    double fail_value;        /* collision / edge lost / coincident: the distance */
} tvs_records;

/* Workspace size in bytes for args->n agents, state dim args->m and at most
   args->edge_cap near pairs (the other fields are not read); -1 if they are invalid. */
int64_t tvs_work_size(const tvs_run_args *args);

/*
 * Run the closed loop: a status >= 0 (TVS_OK, TVS_COLLISION, TVS_EDGE_LOST,
 * TVS_NONFINITE) with the records written, or an error < 0 (nothing simulated; the
 * status fields of *rec say where, e.g. agent_a/agent_b of TVS_ERR_COINCIDENT).
 * Laws (sim.c built with -DTVS_LAW [-DTVS_LAW_EXT]): u_i and dz_i/dt from
 * NAME_control_law and the law state z_i (NAME_state_init at t = 0, explicit Euler
 * z += h dz), TVS_EULER only.
 */
int tvs_run(const tvs_run_args *args, tvs_records *rec);

/*
 * A run stepped from outside (an FMU's doStep, codegen/fmu): the same time loop as
 * tvs_run, one step at a time, in a caller-allocated state of tvs_state_bytes() bytes
 * (plus the workspace and records of args, kept alive until the run ends).
 *   tvs_start    as tvs_run up to the evaluation of step 0 (u at t = 0, record 0):
 *                an error < 0, else the status (TVS_OK while the run goes on)
 *   tvs_step_to  integrate until step k (t_k = k dt, t_{n_steps} = t_end) or the end:
 *                the status (a failure ends the run, as in tvs_run)
 *   tvs_observe  the current state as record 0 of rec (t and x required, every other
 *                pointer may be NULL): the status
 */
int64_t tvs_state_bytes(void);
int tvs_start(void *state, const tvs_run_args *args, tvs_records *rec);
int tvs_step_to(void *state, int64_t k);
int tvs_observe(void *state, tvs_records *rec);

/* sizeof(tvs_run_args), sizeof(tvs_records): a caller mirroring the structs (the
   ctypes loader) checks its layout against these */
int64_t tvs_run_args_bytes(void);
int64_t tvs_records_bytes(void);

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
