/*
 * tvswarm closed-loop simulation harness (see sim.h for the interface).
 *
 * Model (paper Sections III-IV):
 *   single:  x_i' = u_i,             u_i from Eq. (usingleswarm)
 *   double:  x_i' = v_i, v_i' = u_i, u_i from Eq. (uswarm)
 * Neighbours (Definition 1, docs/design.md): j is a neighbour of i when ||x_i - x_j|| < R.
 * Pairs with ||x_i(0) - x_j(0)|| < R are "initial" pairs: they are always passed with
 * initial = 1 (barrier potential) and must stay at r < R; one reaching r >= R stops
 * the run (TVS_EDGE_LOST).
 *
 * One translation unit in five files (each #included here, after the configuration
 * macros below, so every helper stays static and inlinable):
 *   sim_workspace.c    the workspace layout (tvs_ws) and small numeric helpers
 *   sim_neighbours.c   neighbour search (all pairs / Verlet list over a cell grid),
 *                      the neighbour rows handed to the controller
 *   sim_integrators.c  u from the generated controller, the implicit sign steps
 *                      (decoupled, coupled Gauss-Seidel), sign-switch counting
 *   sim_records.c      the records and their diagnostics (W, W1, phi norms)
 *   sim.c              configuration, the exported API (sim.h) and the time loop
 *
 * Failure detection each step, in this order: non-finite x/v; a neighbour pair with
 * r <= collision_tol; an initial pair with r >= R; non-finite u.  The failing state is
 * written as the last record (diagnostics that cannot be evaluated are NaN).
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "sim.h"

#ifndef TVS_NAME
#error "compile sim.c with -DTVS_NAME=<prefix of the generated controller>"
#endif
#ifndef TVS_UNAME
#error "compile sim.c with -DTVS_UNAME=<prefix of the generated macros, the name upper-cased>"
#endif
#ifndef TVS_HEADER
#error "compile sim.c with -DTVS_HEADER='\"<prefix>.h\"'"
#endif

#include TVS_HEADER

#define TVS_CAT_(a, b) a##_##b
#define TVS_CAT(a, b) TVS_CAT_(a, b)
#define TVS_SYM(suffix) TVS_CAT(TVS_NAME, suffix)   /* functions and types: name_x */
#define TVS_MAC(suffix) TVS_CAT(TVS_UNAME, suffix)  /* macros: NAME_X */
#define TVS_STR_(a) #a
#define TVS_STR(a) TVS_STR_(a)

#define TVS_N TVS_MAC(N)
#define TVS_M TVS_MAC(M)
#define TVS_DYN TVS_MAC(DYNAMICS)
#define TVS_ALPHA TVS_MAC(ALPHA)
#define TVS_BETA TVS_MAC(BETA)
#define TVS_R TVS_MAC(R)
#define TVS_D TVS_MAC(D)
#define tvs_f_grad TVS_SYM(grad)
#define tvs_f_phi TVS_SYM(phi)
#define tvs_f_S TVS_SYM(S)
#define tvs_f_pot TVS_SYM(potential)
#define tvs_f_potgrad TVS_SYM(potential_grad)
#define tvs_f_control TVS_SYM(control)
#define tvs_f_control_gains TVS_SYM(control_gains)
#define tvs_f_control_sums TVS_SYM(control_sums)
#define tvs_f_control_assemble TVS_SYM(control_assemble)

enum { TVS_MM = TVS_M }; /* compile-time state dimension, for small stack arrays */

/* Run-time parameters (codegen/c/params.py): a controller generated with
   --constants runtime (the default) defines NAME_PARAMS_RUNTIME and takes a
   const NAME_params * (the workspace's prm: NAME_params_default() or the caller's
   struct, tvs_run_args.params), and NAME_control_sums the agent index (for d_ij);
   one generated with --constants compiled has the constants folded in.  TVS_P(w)
   and TVS_PI(w, i) expand to the extra arguments, or to nothing. */
#define TVS_RT TVS_MAC(PARAMS_RUNTIME)
#if TVS_RT
#define TVS_RT_ON 1
typedef TVS_SYM(params) tvs_params;
#define TVS_P(w) (w)->prm,
#define TVS_PI(w, i) (w)->prm, (i),
#else
#define TVS_RT_ON 0
typedef struct { int unused; } tvs_params;
#define TVS_P(w)
#define TVS_PI(w, i)
#endif

/* Law state (symbolic.law): built with -DTVS_LAW for a controller whose law is not the
   paper's (it has NAME_control_law, NAME_state_init, NAME_LAW_STATE), plus
   -DTVS_LAW_EXT for law extension (the first M entries of z_i are the internal
   velocity; neighbours' rel_v rows are z_i - z_j).  Such a run takes u_i and dz_i/dt
   from NAME_control_law and integrates z_i with explicit Euler, z += h dz, from the
   same step's values as x (TVS_EULER only). */
#ifdef TVS_LAW
#define TVS_Z TVS_MAC(LAW_STATE)
#define tvs_f_control_law TVS_SYM(control_law)
#define tvs_f_state_init TVS_SYM(state_init)
#else
#define TVS_Z 0
#endif
/* -DTVS_LAW_EST (law estimator): every agent's estimate yhat_i (NAME_estimate, TVS_Q =
   NAME_EST_DIM reals) is computed first at each step; agent i's neighbour rows carry
   the neighbours' estimates (nb.est), as the agents send them. */
#ifdef TVS_LAW_EST
#define TVS_Q TVS_MAC(EST_DIM)
#define tvs_f_estimate TVS_SYM(estimate)
#else
#define TVS_Q 1
#endif
#ifdef TVS_LAW_EXT
#define TVS_EXT 1
#else
#define TVS_EXT 0
#endif
/* -DTVS_LAW_PAIRWISE (law pairwise, single integrator): sign switches are counted on the
   per-pair sign arguments the law uses, dV_ij/dx_i of each unordered pair i < j. */
#ifdef TVS_LAW_PAIRWISE
#define TVS_PW 1
#else
#define TVS_PW 0
#endif
/* A controller built in float (-DNAME_FLOAT, tvswarm --scalar float: its NAME_real is
   float) sets TVS_FLOAT: the plant, the integrator and the metrics stay double and
   every controller call converts at the boundary, as on an agent whose float
   controller reads double sensors. */
#if TVS_MAC(FLOAT)
#define TVS_FLOAT 1
#elif defined(TVS_FLOAT)
#error "TVS_FLOAT is set from the controller's header: compile with -D<NAME>_FLOAT instead"
#endif
/* The control functions' argument structs, NAME_agent (i, t, x_i, v_i) and
   NAME_neighbours (n rows: ids, rel_x, rel_v, initial): the generated types, or for a
   float controller the same fields in double (float_shim.h narrows them at the call,
   as it does every other argument). */
#ifdef TVS_FLOAT
typedef struct { int i; double t; const double *x; const double *v; } tvs_agent;
typedef struct {
    int n;
    const int *ids;
    const double *rel_x, *rel_v;
    const int *initial;
#ifdef TVS_LAW_EST
    const double *est;    /* the neighbours' estimates (law estimator) */
#endif
} tvs_nbrs;
#else
typedef TVS_SYM(agent) tvs_agent;
typedef TVS_SYM(neighbours) tvs_nbrs;
#endif
static tvs_agent tvs_make_agent(int i, double t, const double *x, const double *v)
{
    tvs_agent a;
    a.i = i;
    a.t = t;
    a.x = x;
    a.v = v;
    return a;
}
static tvs_nbrs tvs_make_nbrs(int n, const int *ids, const double *rel_x,
                              const double *rel_v, const int *initial)
{
    tvs_nbrs b;
    b.n = n;
    b.ids = ids;
    b.rel_x = rel_x;
    b.rel_v = rel_v;
    b.initial = initial;
    return b;
}
#ifdef TVS_FLOAT
#include "float_shim.h"
#endif
/* TVS_FUSED: TVS_EULER evaluates NAME_control_gains' steps itself (compute_u), so the
   single integrator's sgn argument s_i and its counting floor come from the control's
   own NAME_potential_grad calls, the gradients are summed after the calls (no
   store-forwarding stall) and d_ij of a uniform spacing is read once; off for a float
   controller (its s is float) and for laws (NAME_control_law), which keep the call
   plus a counting pass. */
#if defined(TVS_FLOAT) || defined(TVS_LAW)
#undef TVS_FUSED
#define TVS_FUSED 0
#elif !defined(TVS_FUSED) /* -DTVS_FUSED=0: the NAME_control call (tests compare) */
#define TVS_FUSED 1
#endif
#if TVS_RT
#define TVS_CTRL_ALPHA(w) ((w)->prm->alpha)
#define TVS_CTRL_BETA(w) ((w)->prm->beta)
#else
#define TVS_CTRL_ALPHA(w) TVS_ALPHA
#define TVS_CTRL_BETA(w) TVS_BETA
#endif

/* the parts of this translation unit (see the header comment) */
#define TVS_SIM_UNIT 1
#include "sim_workspace.c"
#include "sim_neighbours.c"
#include "sim_integrators.c"
#include "sim_records.c"

/* ------------------------------------------------------------------------- */
/* exported                                                                   */
/* ------------------------------------------------------------------------- */

int tvs_info(double *info, int len)
{
    double vals[TVS_INFO_LEN];
    int k;
    vals[0] = (double)TVS_N;
    vals[1] = (double)TVS_M;
    vals[2] = (double)TVS_DYN;
    vals[3] = (double)TVS_ALPHA;
    vals[4] = (double)TVS_BETA;
    vals[5] = (double)TVS_R;
    vals[6] = (double)TVS_D;
    if (info == NULL) return TVS_INFO_LEN;
    for (k = 0; k < len && k < TVS_INFO_LEN; ++k) info[k] = vals[k];
    return TVS_INFO_LEN;
}

const char *tvs_name(void) { return TVS_STR(TVS_NAME); }

int64_t tvs_num_steps(double t_end, double dt)
{
    double q;
    if (!(dt > 0.0) || !(t_end > 0.0) || !is_finite(dt) || !is_finite(t_end)) return -1;
    q = ceil(t_end / dt - 1e-9);
    if (q < 1.0) q = 1.0;
    if (q > 9.0e15) return -1;
    return (int64_t)q;
}

/* workspace bytes for n agents, state dim m, edge_cap near pairs; -1 if invalid */
static int64_t work_bytes_for(int n, int m, int64_t edge_cap)
{
    tvs_ws w;
    if (n < 1 || m < 1 || edge_cap < 1 || edge_cap > ((int64_t)1 << 29)) return -1;
    return (int64_t)ws_layout(&w, NULL, 0, n, m, edge_cap);
}

int64_t tvs_work_size(const tvs_run_args *args)
{
    return args == NULL ? -1 : work_bytes_for(args->n, args->m, args->edge_cap);
}

int tvs_law_state_dim(void) { return TVS_Z; }

/* A run between its steps: what tvs_run's time loop carries from one step to the next
   (tvs_start / tvs_step_to step it from outside, sim.h) */
typedef struct {
    tvs_ws w;
    tvs_records *out;
    int n, m, dynamics, integrator, runtime, status, have_nb, have_u, have_phi, ended;
    int search_all;  /* search the pairs at every step (stepped from outside: every step
                        may be observed), never reusing the previous step's */
    double alpha, beta, t_end, dt, R, tol, t, h;
    int64_t nsteps, k, q, sw, next_rec, record_every;
    size_t nm;
} tvs_state;

/* the start of tvs_run: alpha, beta the gains of the run (compiled, params' or
   run-time), runtime != 0 when they were given at run time (args->gains); checks the
   arguments and the start, lays out the workspace; step 0 is then evaluated by
   run_eval.  0 or an error < 0. */
static int run_begin(tvs_state *s, const tvs_run_args *args, tvs_records *out, double alpha,
                     double beta, int runtime)
{
    const int n = args->n, m = args->m, dynamics = args->dynamics, integrator = args->integrator;
    const double *x0 = args->x0, *v0 = args->v0;
    const double t_end = args->t_end, dt = args->dt, R = args->R, collision_tol = args->collision_tol;
    const int64_t record_every = args->record_every, edge_cap = args->edge_cap;
    const int64_t work_bytes = args->work_bytes;
    void *work = args->work;
    tvs_ws *w = &s->w;
    unsigned char *base;
    size_t need, cap, nm;
    int64_t nsteps, bad, e;
    int i;

    if (n != TVS_N || m != TVS_M) return TVS_ERR_DIMS;
    if (dynamics != TVS_DYN || (dynamics != 1 && dynamics != 2)) return TVS_ERR_DYNAMICS;
    if (integrator != TVS_EULER && integrator != TVS_IMPLICIT_SGN &&
        integrator != TVS_IMPLICIT_SGN_COUPLED)
        return TVS_ERR_INTEGRATOR;
#ifdef TVS_LAW
    if (integrator != TVS_EULER) return TVS_ERR_INTEGRATOR; /* laws: Euler only */
#endif
    nsteps = tvs_num_steps(t_end, dt);
    if (nsteps < 1 || record_every < 1 || !(R > 0.0) || !is_finite(R) || x0 == NULL ||
        (dynamics == 2 && v0 == NULL) || work == NULL || out->t == NULL || out->x == NULL ||
        !(collision_tol < HUGE_VAL))
        return TVS_ERR_ARGS;
    if (out->max_records < nsteps / record_every + 2) return TVS_ERR_RECORDS;
    if (edge_cap < 1 || work_bytes < 0) return TVS_ERR_ARGS;
    need = (size_t)work_bytes_for(n, m, edge_cap);
    if ((int64_t)need < 0) return TVS_ERR_ARGS;
    if ((size_t)work_bytes < need) return TVS_ERR_WORKSPACE;
    {
        uintptr_t raw = (uintptr_t)work, al = (raw + 15u) & ~(uintptr_t)15u;
        base = (unsigned char *)work + (al - raw);
        cap = (size_t)work_bytes - (size_t)(al - raw);
    }
    ws_layout(w, base, cap, n, m, edge_cap);
#if TVS_RT
    *w->prm = args->params != NULL ? *(const tvs_params *)args->params : TVS_SYM(params_default)();
#else
#endif
    s->out = out;
    s->n = n;
    s->m = m;
    s->dynamics = dynamics;
    s->integrator = integrator;
    s->runtime = runtime;
    s->alpha = alpha;
    s->beta = beta;
    s->t_end = t_end;
    s->dt = dt;
    s->R = R;
    s->nsteps = nsteps;
    s->record_every = record_every;
    s->tol = collision_tol > 0.0 ? collision_tol : 1e-9 * (double)TVS_D;
    w->tol = s->tol;
    s->nm = nm = (size_t)TVS_N * (size_t)TVS_MM; /* n * m (checked above), a constant for the loops */
    s->k = s->q = s->sw = s->next_rec = 0;
    s->search_all = 0;
    s->status = TVS_OK;
    s->have_nb = s->have_u = s->have_phi = s->ended = 0;
    s->t = s->h = 0.0;

    /* ---- initial state checks --------------------------------------------- */
    bad = first_nonfinite(x0, (int64_t)nm);
    if (bad < 0 && dynamics == 2) {
        bad = first_nonfinite(v0, (int64_t)nm);
        if (bad >= 0) out->what = 1;
    }
    if (bad >= 0) {
        out->agent_a = bad / m + 1;
        return TVS_ERR_NONFINITE_INPUT;
    }
    memcpy(w->x, x0, nm * sizeof(double));
    memset(w->zero, 0, nm * sizeof(double));
    memset(w->zrow, 0, w->maxdeg * (size_t)m * sizeof(double));
    if (dynamics == 2) memcpy(w->v, v0, nm * sizeof(double));
    else memset(w->v, 0, nm * sizeof(double));
    memset(w->u, 0, nm * sizeof(double));
    memset(w->phi, 0, nm * sizeof(double));
#ifdef TVS_LAW
    for (i = 0; i < n; ++i)
        tvs_f_state_init(TVS_P(w) i + 1, &w->x[(size_t)i * m], &w->lz[(size_t)i * TVS_Z]);
    if (TVS_EXT) /* v holds the internal velocity (for rel_v and the records) */
        for (i = 0; i < n; ++i) {
            int d;
            for (d = 0; d < m; ++d) w->v[(size_t)i * m + d] = w->lz[(size_t)i * TVS_Z + d];
        }
#endif
    w->n_init = 0;
    for (i = 0; i <= n; ++i) w->init_ptr[i] = 0;
    w->R = R;
    w->near2 = sqrt_below(R, &w->near2_exact);
    w->vnoskin = !(TVS_SKIN > 0.0);
    w->vn = 0;
    w->builds = n <= TVS_ALL_PAIRS_N ? 1 : 0;
#if TVS_RT
    w->dsp = n >= 2 ? (double)TVS_SYM(pair_spacing)(w->prm, 1, 2) : 0.0;
#else
    w->dsp = 0.0;
#endif
    if (near_step(w, w->x, 0) != 0) return TVS_ERR_CAPACITY;
    /* initial pairs as CSR (rows sorted, as build_rows') */
    w->n_init = w->ne;
    for (e = 0; e < w->ne; ++e) {
        w->init_ptr[w->ei[e] + 1] += 1;
        w->init_ptr[w->ej[e] + 1] += 1;
    }
    for (i = 0; i < n; ++i) w->init_ptr[i + 1] += w->init_ptr[i];
    for (i = 0; i < n; ++i) w->adj_fill[i] = w->init_ptr[i];
    for (e = 0; e < w->ne; ++e) {
        w->init_col[w->adj_fill[w->ei[e]]++] = w->ej[e];
        w->init_col[w->adj_fill[w->ej[e]]++] = w->ei[e];
    }
    out->n_init = w->n_init;
    {   /* coincident start */
        int64_t best = -1;
        for (e = 0; e < w->ne; ++e)
            if (sqrt(w->er2[e]) <= s->tol && (best < 0 || sqrt(w->er2[e]) < sqrt(w->er2[best])))
                best = e;
        if (best >= 0) {
            out->agent_a = w->ei[best] + 1;
            out->agent_b = w->ej[best] + 1;
            out->fail_value = sqrt(w->er2[best]);
            return TVS_ERR_COINCIDENT;
        }
    }
    {   /* connectivity of the initial graph */
        int comps = n, r0, other = -1;
        for (i = 0; i < n; ++i) w->uf[i] = i;
        for (e = 0; e < w->ne; ++e) {
            int a = uf_find(w->uf, w->ei[e]), b = uf_find(w->uf, w->ej[e]);
            if (a != b) {
                w->uf[a < b ? b : a] = a < b ? a : b;
                --comps;
            }
        }
        if (comps > 1) {
            r0 = uf_find(w->uf, 0);
            for (i = 1; i < n && other < 0; ++i)
                if (uf_find(w->uf, i) != r0) other = i;
            out->agent_a = 1;
            out->agent_b = other + 1;
            out->what = comps;
            return TVS_ERR_DISCONNECTED;
        }
    }
    w->pne = 0;
    w->sweeps = w->capped = 0;
    w->rows_valid = w->same_pairs = 0;
    memset(w->esg, 0, (size_t)edge_cap * (size_t)m);
    memset(w->pesg, 0, (size_t)edge_cap * (size_t)m);
    w->sw_fused = -1;
    return 0;
}

/* step k of the time loop at t_k: failure checks, u, the record; 1 when the run ends
   here (a failure, s->status, or the last step), else 0 (run_move goes on) */
static int run_eval(tvs_state *s)
{
    tvs_ws *w = &s->w;
    tvs_records *out = s->out;
    const int n = s->n, m = s->m, dynamics = s->dynamics;
    const int64_t k = s->k, nsteps = s->nsteps;
    const size_t nm = s->nm;
    const double R = s->R;
    int64_t bad, e;
    double tn, t;
    t = s->t = k == nsteps ? s->t_end : (double)k * s->dt;
    tn = k + 1 >= nsteps ? s->t_end : (double)(k + 1) * s->dt;
    s->h = k == nsteps ? s->dt : tn - t;
    s->have_nb = s->have_u = s->have_phi = 0;
    bad = all_finite(w->x, nm) ? -1 : first_nonfinite(w->x, (int64_t)nm);
    if (bad < 0 && dynamics == 2 && !all_finite(w->v, nm)) {
        bad = first_nonfinite(w->v, (int64_t)nm);
        if (bad >= 0) out->what = 1;
    }
    if (bad >= 0) {
        s->status = TVS_NONFINITE;
        out->agent_a = bad / m + 1;
        return 1;
    }
    if (k > 0 && !s->search_all && k != s->next_rec && k != nsteps &&
        2.0 * w->moved < w->skip_margin) {
        /* no pair can have crossed R or the collision tolerance since the last search
           (sim_neighbours.c, skip_margin): the same pairs, not searched; into this
           step's buffers, which swap_prev swapped with the previous */
        memcpy(w->ei, w->pei, (size_t)w->pne * sizeof(int));
        memcpy(w->ej, w->pej, (size_t)w->pne * sizeof(int));
        w->ne = w->pne;
        w->skipped = 1;
    } else if (k > 0 && near_step(w, w->x, 1) != 0) {
        out->steps = k;
        out->fail_time = t;
        s->status = TVS_ERR_CAPACITY;
        return 1;
    }
    s->have_nb = 1;
    /* near_step kept the first pair of least r^2; sqrt is monotone, so its r is the
       least distance; the first pair at that distance is the one reported */
    if (w->best >= 0 && sqrt(w->er2[w->best]) <= s->tol) {
        double rmin = sqrt(w->er2[w->best]);
        for (e = 0; sqrt(w->er2[e]) != rmin; ++e) {}
        s->status = TVS_COLLISION;
        out->agent_a = w->ei[e] + 1;
        out->agent_b = w->ej[e] + 1;
        out->fail_value = rmin;
        return 1;
    }
    if (w->init_found < w->n_init) {
        int a, p, found = 0;
        s->status = TVS_EDGE_LOST;
        for (a = 0; a < n && !found; ++a)
            for (p = w->init_ptr[a]; p < w->init_ptr[a + 1]; ++p) {
                int b = w->init_col[p];
                double r;
                if (b <= a) continue;
                r = dist(&w->x[(size_t)a * m], &w->x[(size_t)b * m], m);
                if (!(r < R)) {
                    out->agent_a = a + 1;
                    out->agent_b = b + 1;
                    out->fail_value = r;
                    found = 1;
                    break;
                }
            }
        return 1;
    }
    compute_u(w, dynamics, s->integrator, t, s->h, R, s->alpha, s->beta, s->runtime);
    s->have_phi = s->integrator != TVS_EULER || TVS_FUSED;
    bad = all_finite(w->u, nm) ? -1 : first_nonfinite(w->u, (int64_t)nm);
    if (bad >= 0) {
        s->status = TVS_NONFINITE;
        out->agent_a = bad / m + 1;
        out->what = 2;
        if (w->skipped) near_step(w, w->x, 1); /* the failure record's distances */
        return 1;
    }
    s->have_u = 1;
    if (k > 0) s->sw += count_switches(w, TVS_EXT || TVS_PW ? 2 : dynamics);
    if (k == s->next_rec || k == nsteps) { /* k % record_every == 0 */
        s->next_rec += s->record_every;
        write_record(w, out, s->q++, dynamics, t, R, 1, 1, s->have_phi, s->sw);
        s->sw = 0;
        /* live progress for a caller polling from another thread */
        *(volatile int64_t *)&out->steps = k;
    }
    swap_prev(w); /* this step's pairs/signs become "previous"; ne stays valid */
    return k == nsteps;
}

/* from t_k to t_{k+1}: z += h dz (laws), then x (and v) by the step's scheme */
static void run_move(tvs_state *s)
{
    tvs_ws *w = &s->w;
    const double h = s->h;
#ifdef TVS_LAW
    {
        size_t p, nz = (size_t)s->n * (size_t)TVS_Z;
        for (p = 0; p < nz; ++p) w->lz[p] += h * w->ldz[p];
    }
#endif
    w->moved += euler_move(w, s->n, s->dynamics, h);
    s->k += 1;
}

/* the end of a run at step s->k: the failing state as the last record, the status
   outputs; the run's status (an error < 0 for a capacity overflow) */
static int run_end(tvs_state *s)
{
    tvs_ws *w = &s->w;
    tvs_records *out = s->out;
    s->ended = 1;
    if (s->status == TVS_ERR_CAPACITY) return s->status;
    out->steps = s->k;
    if (s->status != TVS_OK) {
        out->fail_time = s->t;
        if (!s->have_nb) w->ne = 0;
        write_record(w, out, s->q++, s->dynamics, s->t, s->R, s->have_nb, s->have_u,
                     s->have_phi, s->sw);
    }
    out->records = s->q;
    out->sweeps = w->sweeps;
    out->capped = w->capped;
    out->builds = w->builds;
    return s->status;
}

/* the time loop of tvs_run (run_begin, then run_eval / run_move to the end) */
static int simulate_impl(const tvs_run_args *args, tvs_records *out, double alpha, double beta,
                         int runtime)
{
    tvs_state s;
    int rc = run_begin(&s, args, out, alpha, beta, runtime);
    if (rc < 0) return rc;
    while (!run_eval(&s)) run_move(&s);
    return run_end(&s);
}


/* the gains (alpha, beta) of a run into gain_a, gain_b (compiled, params' or args'): 0,
   or TVS_ERR_ARGS */
static int run_gains(const tvs_run_args *args, tvs_records *out, double *gain_a, double *gain_b)
{
    *gain_a = TVS_ALPHA;
    *gain_b = TVS_BETA;
    if (out == NULL) return TVS_ERR_ARGS;
    out->records = out->steps = out->agent_a = out->agent_b = out->what = out->n_init = 0;
    out->sweeps = out->capped = out->builds = 0;
    out->fail_time = out->fail_value = 0.0;
    if (args == NULL) return TVS_ERR_ARGS;
#if TVS_RT
    if (args->params != NULL) { /* the run's constants, the gains among them */
        *gain_a = ((const tvs_params *)args->params)->alpha;
        *gain_b = ((const tvs_params *)args->params)->beta;
    }
#else
    if (args->params != NULL) return TVS_ERR_ARGS; /* compiled-in: no NAME_params */
#endif
    if (args->gains) {
        if (!(args->alpha >= 0.0) || !is_finite(args->alpha) || !(args->beta >= 0.0) ||
            !is_finite(args->beta) || (args->integrator != TVS_EULER && !(args->beta > 0.0)))
            return TVS_ERR_ARGS;
        *gain_a = args->alpha;
        *gain_b = args->beta;
    }
    return 0;
}

int tvs_run(const tvs_run_args *args, tvs_records *out)
{
    double alpha, beta;
    int rc = run_gains(args, out, &alpha, &beta);
    return rc < 0 ? rc : simulate_impl(args, out, alpha, beta, args->gains != 0);
}

/* --- a run stepped from outside (sim.h) ------------------------------------ */

int64_t tvs_state_bytes(void) { return (int64_t)sizeof(tvs_state); }

int tvs_start(void *state, const tvs_run_args *args, tvs_records *rec)
{
    tvs_state *s = (tvs_state *)state;
    double alpha, beta;
    int rc;
    if (s == NULL) return TVS_ERR_ARGS;
    s->ended = 1;
    s->status = TVS_ERR_ARGS;
    rc = run_gains(args, rec, &alpha, &beta);
    if (rc == 0) rc = run_begin(s, args, rec, alpha, beta, args->gains != 0);
    if (rc < 0) {
        s->ended = 1;
        s->status = rc;
        return rc;
    }
    s->search_all = 1;
    return run_eval(s) ? run_end(s) : TVS_OK;
}

int tvs_step_to(void *state, int64_t k)
{
    tvs_state *s = (tvs_state *)state;
    if (s == NULL) return TVS_ERR_ARGS;
    while (!s->ended && s->k < k) {
        run_move(s);
        if (run_eval(s)) return run_end(s);
    }
    return s->status;
}

int tvs_observe(void *state, tvs_records *rec)
{
    tvs_state *s = (tvs_state *)state;
    if (s == NULL || rec == NULL || rec->t == NULL || rec->x == NULL || rec->max_records < 1)
        return TVS_ERR_ARGS;
    write_record(&s->w, rec, 0, s->dynamics, s->t, s->R, s->have_nb, s->have_u, s->have_phi, 0);
    return s->status;
}

/* The controller-only loop, the limit bench.harness measures the harness against:
   NAME_control (exactly as tvs_run's TVS_EULER with the spec's parameters) for
   every agent i at (t + r dt, x, v) for r = 0 .. reps-1 (the time moves as in a run),
   with agent i's neighbour rows given as CSR:
   rows ptr[i] .. ptr[i+1]-1 of nbr (1-based j), rel_x, rel_v (n*m rows), initial.
   u (n*m) receives the last results.  No neighbour search, no records: only the calls.
   Returns 0, TVS_ERR_DIMS, TVS_ERR_ARGS, or TVS_ERR_INTEGRATOR for a law build
   (no NAME_control). */
int tvs_control_loop(int n, int m, double t, double dt, const double *x, const double *v,
                     const int *ptr, const int *nbr, const double *rel_x,
                     const double *rel_v, const int *initial, int64_t reps, double *u)
{
#ifdef TVS_LAW
    (void)n; (void)m; (void)t; (void)dt; (void)x; (void)v; (void)ptr; (void)nbr; (void)rel_x;
    (void)rel_v; (void)initial; (void)reps; (void)u;
    return TVS_ERR_INTEGRATOR;
#else
    struct { tvs_params *prm; } c;
    tvs_params prm;
    int64_t r;
    int i;
    if (n != TVS_N || m != TVS_M) return TVS_ERR_DIMS;
    if (x == NULL || v == NULL || ptr == NULL || nbr == NULL || rel_x == NULL ||
        rel_v == NULL || initial == NULL || u == NULL || reps < 1)
        return TVS_ERR_ARGS;
#if TVS_RT
    prm = TVS_SYM(params_default)();
#else
    prm.unused = 0;
#endif
    c.prm = &prm;
    for (r = 0; r < reps; ++r)
        for (i = 0; i < n; ++i) {
            size_t o = (size_t)ptr[i], om = o * (size_t)m;
            const tvs_agent ag = tvs_make_agent(i + 1, t + (double)r * dt, &x[(size_t)i * m],
                                                &v[(size_t)i * m]);
            const tvs_nbrs nb = tvs_make_nbrs(ptr[i + 1] - ptr[i], nbr + o, &rel_x[om],
                                              &rel_v[om], &initial[o]);
            tvs_f_control(TVS_P((&c)) &ag, &nb, &u[(size_t)i * m]);
        }
    (void)c; /* compiled-in controllers take no prm */
    return 0;
#endif
}

int64_t tvs_params_bytes(void) { return TVS_RT_ON ? (int64_t)sizeof(tvs_params) : 0; }

/* sizeof the two structs of tvs_run, for a caller that mirrors them (ctypes) to check
   its layout against */
int64_t tvs_run_args_bytes(void) { return (int64_t)sizeof(tvs_run_args); }
int64_t tvs_records_bytes(void) { return (int64_t)sizeof(tvs_records); }
