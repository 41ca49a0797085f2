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
 * Neighbour search (near_step): each step the near pairs are filtered from candidate
 * pairs, sorted by (i, j): all n(n-1)/2 pairs below 48 agents, else a Verlet list,
 * the pairs within R + skin (skin = TVS_SKIN R, 0.1) found by a uniform cell grid over
 * the first min(m, 3) coordinates (cell size h >= R + skin, h grows if the bounding
 * box would need more than 2n + 8 cells; counting sort of agents into cells, 3^D
 * neighbour cells per agent: O(n) work at fixed density), rebuilt when an agent has
 * moved more than 0.49 skin since (exact: a pair at r < R now was within R + skin
 * then).  The test sqrt(r^2) < R is r^2 <= near2, the largest double whose sqrt is
 * below R (sqrt is correctly rounded, so monotone): the pairs of a search at every
 * step, bit for bit.  The same pass keeps the failure checks' least r^2 and count of
 * initial pairs.  Each agent's neighbours are handed over in ascending j: a CSR
 * layout of the rows (rebuilt only when the pairs change) and the relative states
 * formed per agent.  The initial pairs are stored once as a CSR adjacency.
 *
 * Integrators (h_k = t_{k+1} - t_k):
 *   TVS_EULER (0): u_k = NAME_control(...) exactly as an embedded agent calls it;
 *                  single x += h u;  double v += h u, x += h v (semi-implicit Euler).
 *                  TVS_FUSED (double controllers, not laws): the harness runs
 *                  NAME_control_gains' own steps (NAME_potential_grad per row, the rows'
 *                  sums from 0 in order, sgn, NAME_phi, NAME_control_assemble), the
 *                  same u bit for bit (tests/test_harness_neighbours.py against
 *                  -DTVS_FUSED=0), so the single integrator's switch counter takes s_i
 *                  and its floor from the same potential_grad calls.
 *   TVS_IMPLICIT_SGN (1): same update, but the set-valued sign is discretised
 *                  implicitly (Acary-Brogliato), in a decoupled per-variable form:
 *     double: for each edge y = v_i - v_j the own sign terms give y' = -2 beta Sgn(y);
 *             implicit Euler of that, y+ = y - 2 beta h s, s in Sgn(y+), has the
 *             unique solution s = proj_[-1,1](y / (2 beta h)), used in place of
 *             sgn(v_i - v_j) (and -s for the reverse direction).
 *     single: s_i = sum_j dV_ij/dx_i; linearising s_i(x_i + h u_i) = s_i + h K_i u_i
 *             with K_i = ds_i/dx_i = sum_j [V'' rr^T + (V'/r)(I - rr^T)] (r = unit rel)
 *             and replacing K_i by kappa_i I, kappa_i = sum_j max(|V''|, |V'|/r)
 *             (an upper bound of ||K_i||_2), the implicit step of s' = -beta kappa Sgn(s)
 *             gives sigma_i = proj_[-1,1](s_i / (beta h kappa_i)) componentwise, used in
 *             place of sgn(s_i).  V'(r) = (dV/dx_i . rel)/r from NAME_potential_grad,
 *             V'' by a central difference of V' in r (relative step
 *             delta = min(1e-5, (R - r)/(2r)) so both points stay below R).
 *             If beta h kappa_i is 0 or not finite, sgn is used.
 *     u is then NAME_control_assemble(NAME_control_sums, sigma, NAME_phi) with the
 *     selection sigma in place of sgn: the generated controller's one copy of the
 *     law (the harness never writes the law's arithmetic itself).
 *   tvs_simulate_gains: the same loop with alpha, beta given at run time.  With
 *     TVS_EULER, u = NAME_control_gains(..., alpha, beta), which NAME_control calls
 *     with the compiled gains, so those reproduce tvs_simulate exactly; the implicit
 *     integrators pass the run-time gains to NAME_control_assemble.
 *   TVS_IMPLICIT_SGN_COUPLED (2): double integrator: the implicit sign step solved for
 *     all pairs at once (the decoupled form above ignores that y_ij is also driven by
 *     the sign terms of the 2(deg-1) adjacent pairs, which dominate on dense graphs):
 *     with the smooth part explicit, z = v + h u_smooth, it solves
 *       v+ = z - h beta D sigma,  sigma in Sgn(D^T v+)   (componentwise)
 *     i.e. v+ = prox_{h beta ||D^T .||_1}(z), by projected Gauss-Seidel (pgs_solve);
 *     u_smooth is NAME_control_assemble with sigma = 0, and the sign term -beta D sigma
 *     is added by NAME_control_assemble too (see pgs_solve); then x += h v+.  Single integrator: identical to TVS_IMPLICIT_SGN.
 *
 * Diagnostics recorded (sim.h):
 *   W  single: 1/2 sum_i sum_{j!=i} V_ij = sum over pairs i<j of V_ij
 *      double: the same + 1/2 e_V^T e_V, e_V = V - mean velocity.
 *      (The paper writes 1/N sum sum V_ij for the double integrator; tvswarm uses the
 *      1/2 of the single-integrator proof, whose derivative matches Eq. dwswarmdbl.)
 *      Near pairs (r < R) contribute NAME_potential(rel, initial); every other pair
 *      contributes the constant V(R) of the non-initial potential, counted as
 *      (n(n-1)/2 - #near pairs) * NAME_potential((R, 0, ..), 0).
 *   W1 single: 1/2 ||sum_j grad f_j(x_j, t)||^2
 *      double: the same + 1/2 ||sum_j v_j - sum_j S_j||^2 with the CORRECTED
 *      S_j = -H_j^-1 (d/dt grad f_j + grad f_j) = -NAME_S (proof of Theorem
 *      theoremswarmdouble; `tvswarm check` refutes the printed +H^-1(...) sign, and with
 *      it W1 climbs on runs that track).  NAME_S stays the printed S_i, so the sum is
 *      1/2 ||sum_j v_j + sum_j NAME_S_j||^2.
 *   max_i ||phi_i||_1 and ||(Pi (x) I) Phi||_2, Pi = I - 11^T/n.
 *   sign switches: a component of a sgn argument (single: s_i; single with law
 *      pairwise: dV_ij/dx_i, double: v_i - v_j, each of a pair i < j that is a neighbour
 *      pair at both steps) whose sign is strictly opposite at
 *      consecutive steps; summed since the previous record.  The same quantity is
 *      counted for every integrator.  For counting only, a value inside a round-off
 *      floor counts as sign 0: |s_id| <= 1e-9 sum_j |dV_ij/dx_i|_d (single),
 *      |g_d| <= 1e-9 ||g||_1 for g = dV_ij/dx_i (pairwise),
 *      |v_id - v_jd| <= 1e-9 (|v_id| + |v_jd| + h beta) (double).  Without it the
 *      coupled implicit scheme, which holds sliding pairs at v_i - v_j = 0 up to
 *      round-off, would count the sign of round-off noise.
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
#ifndef TVS_HEADER
#error "compile sim.c with -DTVS_HEADER='\"<prefix>.h\"'"
#endif

#include TVS_HEADER

#define TVS_CAT_(a, b) a##_##b
#define TVS_CAT(a, b) TVS_CAT_(a, b)
#define TVS_SYM(suffix) TVS_CAT(TVS_NAME, suffix)
#define TVS_STR_(a) #a
#define TVS_STR(a) TVS_STR_(a)

#define TVS_N TVS_SYM(N)
#define TVS_M TVS_SYM(M)
#define TVS_DYN TVS_SYM(DYNAMICS)
#define TVS_ALPHA TVS_SYM(ALPHA)
#define TVS_BETA TVS_SYM(BETA)
#define TVS_R TVS_SYM(R)
#define TVS_D TVS_SYM(D)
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
   struct, tvs_simulate_params) plus the neighbours' agent indices (rel_nb); one
   generated with --constants compiled has the constants folded in.  TVS_P(w) and
   TVS_NB(w) expand to the extra arguments, or to nothing. */
#define TVS_RT TVS_SYM(PARAMS_RUNTIME)
#if TVS_RT
#define TVS_RT_ON 1
typedef TVS_SYM(params) tvs_params;
#define TVS_P(w) (w)->prm,
#define TVS_NB(w) (w)->rel_nb,
#define TVS_PI(w, i) (w)->prm, (i),
#else
#define TVS_RT_ON 0
typedef struct { int unused; } tvs_params;
#define TVS_P(w)
#define TVS_NB(w)
#define TVS_PI(w, i)
#endif

/* Law state (symbolic.law): built with -DTVS_LAW for a controller whose law is not the
   paper's (it has NAME_control_law, NAME_state_init, NAME_LAW_STATE), plus
   -DTVS_LAW_EXT for law extension (the first M entries of z_i are the internal
   velocity; neighbours' rel_v rows are z_i - z_j).  Such a run takes u_i and dz_i/dt
   from NAME_control_law and integrates z_i with explicit Euler, z += h dz, from the
   same step's values as x (TVS_EULER only). */
#ifdef TVS_LAW
#define TVS_Z TVS_SYM(LAW_STATE)
#define tvs_f_control_law TVS_SYM(control_law)
#define tvs_f_state_init TVS_SYM(state_init)
#else
#define TVS_Z 0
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
/* -DTVS_FLOAT: the controller is single precision (tvswarm --scalar float); the plant,
   the integrator and the metrics stay double and every controller call converts at
   the boundary, as on an agent whose float controller reads double sensors. */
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

/* ------------------------------------------------------------------------- */
/* workspace                                                                  */
/* ------------------------------------------------------------------------- */

typedef struct {
    int n, m, D;
    int64_t ecap;
    int ncell_cap;
    int G[3];
    int *cell_coord;       /* n * 3 */
    int *cell_start;       /* ncell_cap + 1 */
    int *cell_items;       /* n */
    int *cell_of;          /* n */
    int *init_ptr;         /* n + 1 */
    int *init_col;         /* 2 * ecap */
    int64_t n_init;
    int *ei, *ej;          /* ecap: near pairs i < j, sorted */
    int *pei, *pej;        /* ecap: previous step's near pairs */
    double *er2;           /* ecap: squared distance r^2 (r = sqrt(r^2) where needed) */
    unsigned char *einit;  /* ecap: initial pair? */
    int64_t best;          /* near_step: first pair of least r^2 (-1: none) */
    int64_t init_found;    /* near_step: initial pairs among the near pairs */
    signed char *esg, *pesg; /* ecap * m: sign of v_i - v_j (double), dV_ij/dx_i (pairwise) */
    int64_t ne, pne;
    /* candidate pairs (i < j, sorted) the near pairs are filtered from each step: all
       pairs below TVS_ALL_PAIRS_N agents (built once), else a Verlet list */
    int *vi, *vj;          /* vcap */
    unsigned char *vinit;  /* vcap: initial pair? */
    int64_t vcap, vn;
    double *xb;            /* n * m: positions at the last Verlet build */
    double vcut;           /* Verlet: candidate radius R + skin (R: no skin) */
    double vtrig2;         /* Verlet: rebuild when some |x_i - xb_i|^2 > vtrig2 */
    int vnoskin;           /* Verlet list overflowed vcap: skin 0 for the rest of the run */
    double near2;          /* sqrt(r2) < R  iff  r2 <= near2 (near2_exact), see sqrt_below */
    int near2_exact;
    double R;
    /* layout of every agent's neighbour rows (CSR over adj_ptr, ascending j), built
       by build_rows when the near pairs change */
    int *adj_ptr;          /* n + 1 */
    int *adj_e;            /* 2 * ecap: edge index */
    int *adj_fill;         /* n */
    int *cinit, *cnb;      /* 2 * ecap: initial flag, agent index j (1-based) */
    int rows_valid;        /* the layout above is that of the pairs pei, pej */
    int same_pairs;        /* build_rows: the near pairs are the previous step's */
    int64_t sw_fused;      /* compute_u: switches of esg vs pesg (same pairs), else -1 */
    int64_t sw_acc;        /* row_view: switches so far this step */
    const double *gv;      /* velocities row_view forms rel_v from (NULL: none) */
    double esg_B[TVS_MM];  /* floor bound of esg this step (build_rows) */
    int *tmp_j;            /* n */
    double *tmp_r2;        /* n: r^2 of tmp_j's pairs */
    int r2_stale;          /* grid search: tmp_r2 to recompute after a heap sort */
    size_t maxdeg;
    /* agent i's rows for the controller calls (row_view) */
    const double *rel_x, *rel_v;
    const int *rel_init, *rel_nb;
    double *rxb, *rvb;     /* maxdeg * m: agent i's x_i - x_j, v_i - v_j (row_view) */
    double *zrow;          /* maxdeg * m zeros: rel_v of the single integrator */
    double *gbuf;          /* maxdeg * m: dV_ij/dx_i of agent i's rows (compute_u) */
    double esg_hb;         /* h beta of the step: the counting floor of esg */
    double dsp;            /* uniform spacing: d of every pair (pair_spacing(1, 2)) */
    double *x, *v, *u, *phi, *zero; /* n * m */
    signed char *ssg, *pssg; /* n * m: sign of s_i (single) */
    int *uf;               /* n */
    double *sig, *psig;    /* ecap * m: implicit sign values of the coupled solve */
    double *z, *wsum;      /* n * m: predictor v + h u_smooth, and (D sigma)_i */
    int64_t sweeps, capped; /* coupled solve: total sweeps, steps that hit the cap */
    int64_t builds;        /* candidate list builds (TVS_IOUT_BUILDS) */
    double *lz, *ldz;      /* n * max(TVS_Z, 1): law state z_i and dz_i/dt */
    tvs_params *prm;       /* the controller's run-time parameters (TVS_RT) */
} tvs_ws;

static void *ws_take(unsigned char *base, size_t cap, size_t *off, size_t bytes)
{
    size_t o = (*off + 15u) & ~(size_t)15u;
    *off = o + bytes;
    if (base == NULL || *off > cap) return NULL;
    return base + o;
}

/* below this many agents the near pairs come from all n(n-1)/2 pairs (no grid: the
   same pairs in the same order, cheaper for small swarms) */
#define TVS_ALL_PAIRS_N 48
/* Verlet skin of the cell-grid search, relative to R (-DTVS_SKIN=0: the grid is
   searched again at every step an agent moved, the list holding only near pairs) */
#ifndef TVS_SKIN
#define TVS_SKIN 0.1
#endif
/* relative velocities in the rows: the double integrator and law extension */
#define TVS_HAS_RV (TVS_DYN == 2 || TVS_EXT)

/* Lays out the workspace at base (NULL: only count); returns the bytes needed. */
static size_t ws_layout(tvs_ws *w, unsigned char *base, size_t cap, int n, int m,
                        int64_t ecap)
{
    size_t off = 0, nm = (size_t)n * (size_t)m, E = (size_t)ecap;
    size_t maxdeg = (size_t)(n > 1 ? n - 1 : 1), V = E;
    if ((size_t)ecap < maxdeg) maxdeg = (size_t)ecap;
    if (n <= TVS_ALL_PAIRS_N && (size_t)n * (size_t)(n > 1 ? n - 1 : 1) / 2u > V)
        V = (size_t)n * (size_t)(n - 1) / 2u; /* all pairs are the candidates */
    w->n = n;
    w->m = m;
    w->D = m < 3 ? m : 3;
    w->ecap = ecap;
    w->vcap = (int64_t)V;
    w->maxdeg = maxdeg;
    w->ncell_cap = 2 * n + 8;
#define TVS_TAKE(ptr, type, count) \
    w->ptr = (type *)ws_take(base, cap, &off, sizeof(type) * (size_t)(count))
    TVS_TAKE(cell_coord, int, 3 * (size_t)n);
    TVS_TAKE(cell_start, int, (size_t)w->ncell_cap + 1);
    TVS_TAKE(cell_items, int, n);
    TVS_TAKE(cell_of, int, n);
    TVS_TAKE(init_ptr, int, (size_t)n + 1);
    TVS_TAKE(init_col, int, 2 * E);
    TVS_TAKE(ei, int, E);
    TVS_TAKE(ej, int, E);
    TVS_TAKE(pei, int, E);
    TVS_TAKE(pej, int, E);
    TVS_TAKE(er2, double, E);
    TVS_TAKE(einit, unsigned char, E);
    TVS_TAKE(esg, signed char, E * (size_t)m);
    TVS_TAKE(pesg, signed char, E * (size_t)m);
    TVS_TAKE(vi, int, V);
    TVS_TAKE(vj, int, V);
    TVS_TAKE(vinit, unsigned char, V);
    TVS_TAKE(xb, double, nm);
    TVS_TAKE(adj_ptr, int, (size_t)n + 1);
    TVS_TAKE(adj_e, int, 2 * E);
    TVS_TAKE(adj_fill, int, n);
    TVS_TAKE(cinit, int, 2 * E);
    TVS_TAKE(cnb, int, 2 * E);
    TVS_TAKE(tmp_j, int, n);
    TVS_TAKE(tmp_r2, double, n);
    TVS_TAKE(rxb, double, maxdeg * (size_t)m);
    TVS_TAKE(rvb, double, maxdeg * (size_t)m);
    TVS_TAKE(zrow, double, maxdeg * (size_t)m);
    TVS_TAKE(gbuf, double, maxdeg * (size_t)m);
    TVS_TAKE(x, double, nm);
    TVS_TAKE(v, double, nm);
    TVS_TAKE(u, double, nm);
    TVS_TAKE(phi, double, nm);
    TVS_TAKE(zero, double, nm);
    TVS_TAKE(ssg, signed char, nm);
    TVS_TAKE(pssg, signed char, nm);
    TVS_TAKE(uf, int, n);
    TVS_TAKE(sig, double, E * (size_t)m);
    TVS_TAKE(psig, double, E * (size_t)m);
    TVS_TAKE(z, double, nm);
    TVS_TAKE(wsum, double, nm);
    TVS_TAKE(lz, double, (size_t)n * (size_t)(TVS_Z > 0 ? TVS_Z : 1));
    TVS_TAKE(ldz, double, (size_t)n * (size_t)(TVS_Z > 0 ? TVS_Z : 1));
    TVS_TAKE(prm, tvs_params, 1);
#undef TVS_TAKE
    return off + 16u; /* slack for aligning the caller's base pointer */
}

/* ------------------------------------------------------------------------- */
/* small helpers                                                              */
/* ------------------------------------------------------------------------- */

/* NAME_potential_grad / NAME_potential of the pair (i, j) (1-based): with run-time
   parameters R and d_ij come from w->prm */
#if TVS_RT
/* a uniform spacing is the scalar field d (codegen/c/params.py: every pair's d_ij, what
   NAME_pair_spacing returns for any pair), a per-pair one the N x N table */
#define TVS_UNIFORM_D (sizeof(((tvs_params *)0)->d) == sizeof(((tvs_params *)0)->alpha))
#endif

static void potgrad_ij(const tvs_ws *w, int i, int j, const double *rel, int initial,
                       double *g)
{
#if TVS_RT
    tvs_f_potgrad(rel, initial, w->prm->R,
                  TVS_UNIFORM_D ? w->dsp : (double)TVS_SYM(pair_spacing)(w->prm, i, j), g);
#else
    (void)w;
    (void)i;
    (void)j;
    tvs_f_potgrad(rel, initial, g);
#endif
}

static double pot_ij(const tvs_ws *w, int i, int j, const double *rel, int initial)
{
#if TVS_RT
    return tvs_f_pot(rel, initial, w->prm->R, TVS_SYM(pair_spacing)(w->prm, i, j));
#else
    (void)w;
    (void)i;
    (void)j;
    return tvs_f_pot(rel, initial);
#endif
}

static double dist(const double *a, const double *b, int m)
{
    double s = 0.0;
    int d;
    for (d = 0; d < m; ++d) {
        double t = a[d] - b[d];
        s += t * t;
    }
    return sqrt(s);
}

/* sgn(a) in {-1, 0, 1}, sgn(0) = sgn(NaN) = 0, branch free (the generated NAME_sgn) */
static double sgn(double a) { return (double)((a > 0.0) - (a < 0.0)); }
/* Relative round-off floor below which a sgn argument counts as 0 for the switch
   counter (never for the control itself). */
#define TVS_SWITCH_FLOOR 1e-9
/* sign for counting switches: 0 inside the round-off floor |a| <= floor */
static signed char sgn_c(double a, double floor_)
{
    return (signed char)((a > floor_) - (a < -floor_)); /* branch free: signs chatter */
}

static double proj1(double a)
{
    if (a > 1.0) return 1.0;
    if (a < -1.0) return -1.0;
    return a; /* NaN propagates */
}

static int is_finite(double a) { return isfinite(a) != 0; }

/* every entry finite: no exponent field all ones (IEEE 754 binary64; branch free) */
static int all_finite(const double *a, size_t len)
{
    const uint64_t expo = (uint64_t)0x7ff00000u << 32;
    uint64_t mx = 0, b;
    size_t k;
    if (sizeof(double) != sizeof(uint64_t) || DBL_MANT_DIG != 53 || DBL_MAX_EXP != 1024) {
        int ok = 1; /* not binary64: by value (|a| <= DBL_MAX fails for inf and NaN) */
        for (k = 0; k < len; ++k) ok &= fabs(a[k]) <= DBL_MAX;
        return ok;
    }
    for (k = 0; k < len; ++k) {
        memcpy(&b, &a[k], sizeof b);
        b &= expo;
        mx = b > mx ? b : mx;
    }
    return mx != expo;
}

/* index of the first non-finite entry, -1 if none */
static int64_t first_nonfinite(const double *a, int64_t len)
{
    int64_t k;
    for (k = 0; k < len; ++k)
        if (!is_finite(a[k])) return k;
    return -1;
}

/* in-place sorts of a neighbour row (no allocation: glibc's qsort may malloc) */
static void insertion_sort(int *a, int len)
{
    int i, j, key;
    for (i = 1; i < len; ++i) {
        key = a[i];
        j = i - 1;
        while (j >= 0 && a[j] > key) {
            a[j + 1] = a[j];
            --j;
        }
        a[j + 1] = key;
    }
}

static void sift_down(int *a, int root, int len)
{
    for (;;) {
        int child = 2 * root + 1, tmp;
        if (child >= len) return;
        if (child + 1 < len && a[child + 1] > a[child]) ++child;
        if (a[root] >= a[child]) return;
        tmp = a[root];
        a[root] = a[child];
        a[child] = tmp;
        root = child;
    }
}

static void sort_ints(int *a, int len)
{
    int k, tmp;
    if (len <= 32) {
        insertion_sort(a, len);
        return;
    }
    for (k = len / 2 - 1; k >= 0; --k) sift_down(a, k, len);
    for (k = len - 1; k > 0; --k) {
        tmp = a[0];
        a[0] = a[k];
        a[k] = tmp;
        sift_down(a, 0, k);
    }
}

static int uf_find(int *p, int a)
{
    while (p[a] != a) {
        p[a] = p[p[a]];
        a = p[a];
    }
    return a;
}

/* ------------------------------------------------------------------------- */
/* neighbour search                                                           */
/* ------------------------------------------------------------------------- */

static void grid_build(tvs_ws *w, const double *x, double R)
{
    int n = w->n, m = w->m, D = w->D, d, i, ncell;
    double lo[3] = {0.0, 0.0, 0.0}, ext[3] = {0.0, 0.0, 0.0}, h = R, total;
    int ok = 1;
    for (d = 0; d < D; ++d) {
        double a = x[d], b = x[d];
        for (i = 1; i < n; ++i) {
            double c = x[(size_t)i * m + d];
            if (c < a) a = c;
            if (c > b) b = c;
        }
        lo[d] = a;
        ext[d] = b - a;
        if (!is_finite(ext[d]) || ext[d] > 1e300) ok = 0;
    }
    if (ok) {
        for (;;) {
            total = 1.0;
            for (d = 0; d < D; ++d) total *= floor(ext[d] / h) + 1.0;
            if (total <= (double)w->ncell_cap) break;
            {
                double grow = pow(total / (double)w->ncell_cap, 1.0 / D);
                h *= grow > 1.1 ? grow : 1.1;
            }
        }
    }
    for (d = 0; d < 3; ++d)
        w->G[d] = (ok && d < D) ? (int)floor(ext[d] / h) + 1 : 1;
    ncell = w->G[0] * w->G[1] * w->G[2];
    for (i = 0; i <= ncell; ++i) w->cell_start[i] = 0;
    for (i = 0; i < n; ++i) {
        int *c = &w->cell_coord[3 * (size_t)i];
        for (d = 0; d < 3; ++d) {
            int cd = 0;
            if (ok && d < D) {
                double q = floor((x[(size_t)i * m + d] - lo[d]) / h);
                cd = q < 0.0 ? 0 : (q > (double)(w->G[d] - 1) ? w->G[d] - 1 : (int)q);
            }
            c[d] = cd;
        }
        w->cell_of[i] = (c[0] * w->G[1] + c[1]) * w->G[2] + c[2];
        w->cell_start[w->cell_of[i] + 1] += 1;
    }
    for (i = 0; i < ncell; ++i) w->cell_start[i + 1] += w->cell_start[i];
    /* stable fill (items of a cell in ascending agent order), cell_start as cursor */
    for (i = 0; i < n; ++i) w->cell_items[w->cell_start[w->cell_of[i]]++] = i;
    for (i = ncell; i > 0; --i) w->cell_start[i] = w->cell_start[i - 1];
    w->cell_start[0] = 0;
}

/* insertion sort of tmp_j[0..len) with tmp_r2 alongside (rows are short; heap sort
   beyond 32, no allocation: glibc's qsort may malloc) */
static void sort_rows(tvs_ws *w, int len)
{
    int i, j, key;
    double kr;
    if (len > 32) { /* rare: sort the indices, then recompute r^2 in emit order */
        sort_ints(w->tmp_j, len);
        w->r2_stale = 1;
        return;
    }
    for (i = 1; i < len; ++i) {
        key = w->tmp_j[i];
        kr = w->tmp_r2[i];
        j = i - 1;
        while (j >= 0 && w->tmp_j[j] > key) {
            w->tmp_j[j + 1] = w->tmp_j[j];
            w->tmp_r2[j + 1] = w->tmp_r2[j];
            --j;
        }
        w->tmp_j[j + 1] = key;
        w->tmp_r2[j + 1] = kr;
    }
}

/* squared distance over the M coordinates, summed over d in order (dist() is its
   sqrt, bit for bit) */
static double dist2(const double *a, const double *b)
{
    double s = 0.0;
    int d;
    for (d = 0; d < TVS_MM; ++d) {
        double t = a[d] - b[d];
        s += t * t;
    }
    return s;
}

/* The largest t >= 0 with sqrt(t) < R.  sqrt is correctly rounded, hence monotone, so
   the neighbour test sqrt(r2) < R of Definition 1 (as the reference evaluates it)
   holds iff r2 <= t: no square root per pair.  *exact = 0 if the search did not
   settle (R^2 in the subnormal range): the test then keeps the sqrt. */
static double sqrt_below(double R, int *exact)
{
    double t = R * R, up;
    int k;
    for (k = 0; k < 64 && t > 0.0 && !(sqrt(t) < R); ++k) t = nextafter(t, 0.0);
    for (k = 0; k < 64; ++k) {
        up = nextafter(t, HUGE_VAL);
        if (!(sqrt(up) < R)) break;
        t = up;
    }
    *exact = sqrt(t) < R && !(sqrt(nextafter(t, HUGE_VAL)) < R);
    return t;
}

/* r = sqrt(r2) < R, the neighbour relation (Definition 1) */
static int is_near(const tvs_ws *w, double r2)
{
    return w->near2_exact ? r2 <= w->near2 : sqrt(r2) < w->R;
}

/* Candidate pairs by the cell grid (cell size >= cut): every pair i < j with
   r^2 <= cut2 (with w->vnoskin: every near pair), sorted by (i, j), and its initial
   flag (have_init: by a merge along i's sorted CSR row of initial pairs; at the start
   every near pair is initial).  Returns 0 or TVS_ERR_CAPACITY (more than vcap). */
static int grid_candidates(tvs_ws *w, const double *x, double cut, double cut2, int have_init)
{
    int n = w->n, i;
    int64_t nc = 0;
    grid_build(w, x, cut);
    for (i = 0; i < n; ++i) {
        const int *c = &w->cell_coord[3 * (size_t)i];
        const double *xi = &x[(size_t)i * TVS_MM];
        int cnt = 0, o0, o1, o2, k, p = w->init_ptr[i], pend = w->init_ptr[i + 1];
        for (o0 = -1; o0 <= 1; ++o0) {
            int c0 = c[0] + o0;
            if (c0 < 0 || c0 >= w->G[0]) continue;
            for (o1 = -1; o1 <= 1; ++o1) {
                int c1 = c[1] + o1;
                if (c1 < 0 || c1 >= w->G[1]) continue;
                for (o2 = -1; o2 <= 1; ++o2) {
                    int c2 = c[2] + o2, cell, q;
                    if (c2 < 0 || c2 >= w->G[2]) continue;
                    cell = (c0 * w->G[1] + c1) * w->G[2] + c2;
                    for (q = w->cell_start[cell]; q < w->cell_start[cell + 1]; ++q) {
                        int j = w->cell_items[q];
                        double r2;
                        if (j <= i) continue;
                        r2 = dist2(xi, &x[(size_t)j * TVS_MM]);
                        /* branch free: the slot is overwritten unless kept */
                        w->tmp_j[cnt] = j;
                        w->tmp_r2[cnt] = r2;
                        cnt += w->vnoskin ? is_near(w, r2) : r2 <= cut2;
                    }
                }
            }
        }
        w->r2_stale = 0;
        sort_rows(w, cnt);
        if (w->r2_stale)
            for (k = 0; k < cnt; ++k) w->tmp_r2[k] = dist2(xi, &x[(size_t)w->tmp_j[k] * TVS_MM]);
        if (nc + cnt > w->vcap) return TVS_ERR_CAPACITY;
        for (k = 0; k < cnt; ++k, ++nc) {
            int j = w->tmp_j[k];
            w->vi[nc] = i;
            w->vj[nc] = j;
            if (have_init) {
                while (p < pend && w->init_col[p] < j) ++p;
                w->vinit[nc] = (unsigned char)(p < pend && w->init_col[p] == j);
            } else
                w->vinit[nc] = (unsigned char)is_near(w, w->tmp_r2[k]);
        }
    }
    w->vn = nc;
    return 0;
}

/* (Re)builds the Verlet list at x: the pairs within vcut = R + skin, skin = TVS_SKIN R,
   and the positions xb it was built at.  A pair near at a later x (r < R) was within
   R + |x_i - xb_i| + |x_j - xb_j| at xb, so the list holds every near pair while no
   agent has moved more than skin/2 (near_step rebuilds at 0.49 skin: the 2% absorb
   the rounding of the distances).  A list that does not fit vcap falls back to skin 0
   (the near pairs only, rebuilt whenever an agent moved) for the rest of the run. */
static int verlet_build(tvs_ws *w, const double *x, int have_init)
{
    for (;;) {
        double skin = w->vnoskin ? 0.0 : TVS_SKIN * w->R, cut = w->R + skin;
        int rc = grid_candidates(w, x, cut, cut * cut, have_init);
        w->builds += 1;
        if (rc == 0) {
            w->vcut = cut;
            w->vtrig2 = (0.49 * skin) * (0.49 * skin);
            memcpy(w->xb, x, (size_t)w->n * TVS_MM * sizeof(double));
            return 0;
        }
        if (w->vnoskin) return rc;
        w->vnoskin = 1;
    }
}

/* some agent moved more than the Verlet trigger since the list was built */
static int verlet_stale(const tvs_ws *w, const double *x)
{
    size_t i, n = (size_t)w->n;
    for (i = 0; i < n; ++i)
        if (dist2(&x[i * TVS_MM], &w->xb[i * TVS_MM]) > w->vtrig2) return 1;
    return 0;
}

/* appends the near pair (i, j) with r^2 and initial flag; keeps best, init_found */
#define TVS_EMIT_PAIR(w, ne, i, j, r2, fl)                          \
    do {                                                            \
        if ((ne) >= (w)->ecap) return TVS_ERR_CAPACITY;             \
        (w)->ei[ne] = (i);                                          \
        (w)->ej[ne] = (j);                                          \
        (w)->er2[ne] = (r2);                                        \
        (w)->einit[ne] = (fl);                                      \
        (w)->init_found += (fl);                                    \
        if ((w)->best < 0 || (r2) < (w)->er2[(w)->best]) (w)->best = (ne); \
        ++(ne);                                                     \
    } while (0)

/* The same, branch free (a candidate is near or not at random), for a list with room
   for every candidate: the pair is written at f->ne, which advances if it is near. */
typedef struct {
    double least; /* r^2 of best (+inf: none yet) */
    int64_t best, found, ne;
} tvs_filter;

static inline void filter_pair(tvs_ws *w, tvs_filter *f, int i, int j, double r2,
                               unsigned char initial)
{
    int near = is_near(w, r2);
    w->ei[f->ne] = i;
    w->ej[f->ne] = j;
    w->er2[f->ne] = r2;
    w->einit[f->ne] = initial;
    f->found += initial & near;
    if (near & (r2 < f->least)) {
        f->least = r2;
        f->best = f->ne;
    }
    f->ne += near;
}

/* Near pairs at x: sorted (i < j), r^2, initial flag (have_init = 0 at the start: every
   near pair is initial), and the first pair of least r^2 (best) and the number of
   initial pairs among them (init_found), the step's failure checks.  The pairs are
   filtered from the candidates: all pairs below TVS_ALL_PAIRS_N agents (the same
   pairs in the same order as a search of all pairs), else the Verlet list (rebuilt
   when stale): the same near pairs in the same order as a cell-grid search at x.
   Returns 0 or TVS_ERR_CAPACITY. */
static int near_step(tvs_ws *w, const double *x, int have_init)
{
    int n = w->n, i, j;
    int64_t ne = 0, c;
    w->best = -1;
    w->init_found = 0;
    if (n <= TVS_ALL_PAIRS_N && have_init && (int64_t)n * (n - 1) / 2 <= w->ecap) {
        tvs_filter f = {HUGE_VAL, -1, 0, 0}; /* all pairs fit the near-pair list */
        for (i = 0, c = 0; i < n; ++i) {
            const double *xi = &x[(size_t)i * TVS_MM];
            for (j = i + 1; j < n; ++j, ++c)
                filter_pair(w, &f, i, j, dist2(xi, &x[(size_t)j * TVS_MM]), w->vinit[c]);
        }
        w->best = f.best;
        w->init_found = f.found;
        w->ne = f.ne;
        return 0;
    }
    if (n <= TVS_ALL_PAIRS_N) {
        for (i = 0, c = 0; i < n; ++i) {
            const double *xi = &x[(size_t)i * TVS_MM];
            for (j = i + 1; j < n; ++j, ++c) {
                double r2 = dist2(xi, &x[(size_t)j * TVS_MM]);
                int near = is_near(w, r2);
                if (!have_init) w->vinit[c] = (unsigned char)near;
                if (near) TVS_EMIT_PAIR(w, ne, i, j, r2, w->vinit[c]);
            }
        }
        w->ne = ne;
        return 0;
    }
    if (!have_init || verlet_stale(w, x)) {
        int rc = verlet_build(w, x, have_init);
        if (rc != 0) return rc;
    }
    {   /* ne <= c < vn <= vcap = ecap: room for every candidate */
        tvs_filter f = {HUGE_VAL, -1, 0, 0};
        for (c = 0; c < w->vn; ++c) {
            i = w->vi[c];
            j = w->vj[c];
            filter_pair(w, &f, i, j, dist2(&x[(size_t)i * TVS_MM], &x[(size_t)j * TVS_MM]),
                        w->vinit[c]);
        }
        w->best = f.best;
        w->init_found = f.found;
        ne = f.ne;
    }
    w->ne = ne;
    return 0;
}
#undef TVS_EMIT_PAIR

/* The layout of every agent's neighbour rows, CSR over adj_ptr (both directions of
   each near pair, each row ascending in j): j (1-based, cnb), the initial flag (cinit)
   and the pair (adj_e).  It depends only on the pair list, so it is kept while the
   near pairs are those of the previous step (same_pairs, the common case).  v (not
   NULL: double integrator, law extension): row_view also forms the switch-counting
   signs of v_i - v_j (esg) with the floor bound B_d of this step, and with the same
   pairs counts their switches against the previous step's (sw_fused). */
static void build_rows(tvs_ws *w, const double *v)
{
    int n = w->n, i, d;
    int64_t e;
    w->same_pairs = w->rows_valid && w->pne == w->ne &&
                    memcmp(w->pei, w->ei, (size_t)w->ne * sizeof(int)) == 0 &&
                    memcmp(w->pej, w->ej, (size_t)w->ne * sizeof(int)) == 0;
    if (!w->same_pairs) {
        for (i = 0; i <= n; ++i) w->adj_ptr[i] = 0;
        for (e = 0; e < w->ne; ++e) {
            w->adj_ptr[w->ei[e] + 1] += 1;
            w->adj_ptr[w->ej[e] + 1] += 1;
        }
        for (i = 0; i < n; ++i) w->adj_ptr[i + 1] += w->adj_ptr[i];
        for (i = 0; i < n; ++i) w->adj_fill[i] = w->adj_ptr[i];
        for (e = 0; e < w->ne; ++e) {
            int a = w->ei[e], b = w->ej[e], pa = w->adj_fill[a]++, pb = w->adj_fill[b]++;
            w->cnb[pa] = b + 1;
            w->cnb[pb] = a + 1;
            w->cinit[pa] = w->cinit[pb] = w->einit[e];
            w->adj_e[pa] = w->adj_e[pb] = (int)e;
        }
        w->rows_valid = 1;
    }
    w->gv = TVS_HAS_RV ? v : NULL;
    w->sw_acc = 0;
    if (w->gv != NULL)
        /* B_d >= every pair's floor 1e-9 (|v_i| + |v_j| + h beta) (rounding is monotone
           and |v_i|, |v_j| <= vmax_d): |v_i - v_j| > B_d decides the sign alone */
        for (d = 0; d < TVS_MM; ++d) {
            double mx = 0.0;
            for (i = 0; i < n; ++i) {
                double c = fabs(v[(size_t)i * TVS_MM + d]);
                mx = c > mx ? c : mx;
            }
            w->esg_B[d] = TVS_SWITCH_FLOOR * (mx + mx + w->esg_hb);
        }
}

/* Agent i's rows for the controller (rel_x, rel_v, rel_init, rel_nb), in ascending j:
   x_i - x_j and (double) v_i - v_j formed into small buffers the calls read at once
   (each difference as written: -(a - b) is -0 where b - a is +0); for j > i the
   switch-counting sign of the pair's v_i - v_j (esg) and, with the same pairs, its
   switch against the previous step.  Returns the count. */
static int row_view(tvs_ws *w, int i, const double *x)
{
    size_t o = (size_t)w->adj_ptr[i];
    int cnt = w->adj_ptr[i + 1] - w->adj_ptr[i], k, d;
    const double *xi = &x[(size_t)i * TVS_MM];
    const int *nb = &w->cnb[o];
    double *rx = w->rxb;
    for (k = 0; k < cnt; ++k, rx += TVS_MM) {
        const double *xj = &x[(size_t)(nb[k] - 1) * TVS_MM];
        for (d = 0; d < TVS_MM; ++d) rx[d] = xi[d] - xj[d];
    }
    if (TVS_HAS_RV && w->gv != NULL) {
        const double *vi = &w->gv[(size_t)i * TVS_MM];
        double *rv = w->rvb;
        int64_t sw = 0;
        for (k = 0; k < cnt; ++k, rv += TVS_MM) {
            int j = nb[k] - 1;
            const double *vj = &w->gv[(size_t)j * TVS_MM];
            for (d = 0; d < TVS_MM; ++d) rv[d] = vi[d] - vj[d];
            if (j > i) { /* pair (i, j), i < j: the sgn argument v_i - v_j */
                size_t e = (size_t)w->adj_e[o + (size_t)k];
                signed char *sg = &w->esg[e * TVS_MM];
                const signed char *psg = &w->pesg[e * TVS_MM];
                for (d = 0; d < TVS_MM; ++d) {
                    double y = rv[d];
                    sg[d] = fabs(y) > w->esg_B[d]
                                ? (signed char)((y > 0.0) - (y < 0.0))
                                : sgn_c(y, TVS_SWITCH_FLOOR * (fabs(vi[d]) + fabs(vj[d]) + w->esg_hb));
                    sw += sg[d] * psg[d] < 0;
                }
            }
        }
        w->sw_acc += sw;
        w->rel_v = w->rvb;
    } else
        w->rel_v = w->zrow;
    w->rel_x = w->rxb;
    w->rel_init = &w->cinit[o];
    w->rel_nb = nb;
    return cnt;
}

/* ------------------------------------------------------------------------- */
/* controls                                                                   */
/* ------------------------------------------------------------------------- */

/* V'(r) from NAME_potential_grad: (dV/dx_i . rel) / r; sabs (if not NULL) += |dV/dx_i| */
static double dV_of(const tvs_ws *w, int i, int j, const double *rel, int initial,
                    double *r_out, double *sabs)
{
    double g[TVS_MM], s = 0.0, r;
    int d;
    potgrad_ij(w, i, j, rel, initial, g);
    r = 0.0;
    for (d = 0; d < TVS_MM; ++d) {
        s += g[d] * rel[d];
        r += rel[d] * rel[d];
        if (sabs) sabs[d] += fabs(g[d]);
    }
    r = sqrt(r);
    *r_out = r;
    return s / r;
}

/* kappa contribution of one neighbour: max(|V''|, |V'|/r), see header comment;
   sabs += |dV/dx_i| at rel (the switch-counting floor) */
static double kappa_term(const tvs_ws *w, int i, int j, const double *rel, int initial,
                         double R, double *sabs)
{
    double r, rp, rm, dv, dvp, dvm, d2, delta, relp[TVS_MM], relm[TVS_MM], a, b;
    int d;
    dv = dV_of(w, i, j, rel, initial, &r, sabs);
    delta = 0.5 * (R - r) / r;
    if (!(delta < 1e-5)) delta = 1e-5;
    for (d = 0; d < TVS_MM; ++d) {
        relp[d] = rel[d] * (1.0 + delta);
        relm[d] = rel[d] * (1.0 - delta);
    }
    dvp = dV_of(w, i, j, relp, initial, &rp, NULL);
    dvm = dV_of(w, i, j, relm, initial, &rm, NULL);
    d2 = (dvp - dvm) / (rp - rm);
    a = fabs(d2);
    b = fabs(dv) / r;
    return a > b ? a : b;
}

#define TVS_PGS_MAX_SWEEPS 1000
#define TVS_PGS_TOL 1e-12

/* Coupled implicit sign step for the double integrator (TVS_IMPLICIT_SGN_COUPLED).
   On entry w->u holds the smooth part of u_i (everything except the sign term).
   With z = v + h u_smooth, solves  v+ = z - h beta D sigma,  sigma_e in Sgn((D^T v+)_e)
   componentwise, i.e. v+ = prox of h beta ||D^T v||_1 at z (unique), by projected
   Gauss-Seidel on the dual (alpha only passes through to NAME_control_assemble): sigma_e <- proj(sigma_e + y_e / (2 h beta)) with
   y_e = v+_i - v+_j at the current sigma.  Warm start: the previous step's sigma for
   pairs that were neighbours then, the decoupled value proj((z_i - z_j)/(2 h beta))
   for new pairs.  Stops when no sigma changes by more than TVS_PGS_TOL. */
static void pgs_solve(tvs_ws *w, double h, double alpha, double beta)
{
    const int m = TVS_MM;
    int n = w->n, i, d, it, converged = 0;
    int64_t e, a = 0, p, nm = (int64_t)n * m;
    const double hb = h * beta;
    for (p = 0; p < nm; ++p) {
        w->z[p] = w->v[p] + h * w->u[p];
        w->wsum[p] = 0.0;
    }
    for (e = 0; e < w->ne; ++e) {
        int i = w->ei[e], j = w->ej[e], warm = 0;
        while (a < w->pne && (w->pei[a] < i || (w->pei[a] == i && w->pej[a] < j))) ++a;
        if (a < w->pne && w->pei[a] == i && w->pej[a] == j) warm = 1;
        for (d = 0; d < m; ++d) {
            double sg = warm ? w->psig[(size_t)a * m + d]
                             : proj1((w->z[(size_t)i * m + d] - w->z[(size_t)j * m + d]) / (2.0 * hb));
            w->sig[(size_t)e * m + d] = sg;
            w->wsum[(size_t)i * m + d] += sg;
            w->wsum[(size_t)j * m + d] -= sg;
        }
    }
    for (it = 0; it < TVS_PGS_MAX_SWEEPS; ++it) {
        double mx = 0.0;
        for (e = 0; e < w->ne; ++e) {
            size_t i = (size_t)w->ei[e] * m, j = (size_t)w->ej[e] * m;
            for (d = 0; d < m; ++d) {
                double y = (w->z[i + d] - hb * w->wsum[i + d]) - (w->z[j + d] - hb * w->wsum[j + d]);
                double old = w->sig[(size_t)e * m + d], sn = proj1(old + y / (2.0 * hb));
                double dl = sn - old;
                w->sig[(size_t)e * m + d] = sn;
                w->wsum[i + d] += dl;
                w->wsum[j + d] -= dl;
                if (fabs(dl) > mx) mx = fabs(dl);
            }
        }
        if (!(mx > TVS_PGS_TOL)) {
            converged = 1;
            ++it;
            break;
        }
    }
    w->sweeps += it;
    if (!converged) w->capped += 1;
    /* u_i = u_smooth_i - beta (D sigma)_i through the law's one copy: with s = w = 0
       and phi = u_smooth_i, NAME_control_assemble computes (-0 - alpha 0 - beta
       (D sigma)_i) + u_smooth_i, which is u_smooth_i - beta (D sigma)_i exactly */
    for (i = 0; i < n; ++i) {
        double *ui = &w->u[(size_t)i * m];
        tvs_f_control_assemble(&w->zero[(size_t)i * m], &w->zero[(size_t)i * m],
                               &w->wsum[(size_t)i * m], ui, alpha, beta, ui);
    }
}

/* u for every agent at (t, x, v); h = step size (for the implicit sgn).
   alpha, beta: the gains (NAME_ALPHA, NAME_BETA for tvs_simulate; the caller's for
   tvs_simulate_gains).  The law itself (Eq. (usingleswarm) / Eq. (uswarm)) is never
   written here: TVS_EULER calls NAME_control (runtime == 0, exactly as an embedded
   agent) or NAME_control_gains (runtime != 0); the implicit integrators compute
   their selection sigma of the set-valued sign and hand it, with NAME_control_sums
   and NAME_phi, to NAME_control_assemble, the generated controller's one copy of
   the law's arithmetic.  Also fills the sgn-argument signs (ssg single; esg double,
   pairwise). */
static void compute_u(tvs_ws *w, int dynamics, int integrator, double t, double h,
                      double R, double alpha, double beta, int runtime)
{
    const int m = TVS_MM;
    int n = w->n, i, d, k;
    const double *vv = dynamics == 2 || TVS_EXT ? w->v : w->zero;
#ifdef TVS_LAW
    if (TVS_EXT) /* the internal velocities: rel_v = z_i - z_j */
        for (i = 0; i < n; ++i)
            for (d = 0; d < m; ++d) w->v[(size_t)i * m + d] = w->lz[(size_t)i * TVS_Z + d];
#endif
    /* every agent's rows at once; double (and law extension): with the
       switch-counting signs of v_i - v_j (esg, counted by count_switches) */
    w->esg_hb = h * beta;
    build_rows(w, dynamics == 2 || TVS_EXT ? vv : NULL);
    for (i = 0; i < n; ++i) {
        int cnt = row_view(w, i, w->x);
        const double *xi = &w->x[(size_t)i * m], *vi = &vv[(size_t)i * m];
        double *ui = &w->u[(size_t)i * m];
        double s[TVS_MM], g[TVS_MM], sabs[TVS_MM], sig[TVS_MM];
        for (d = 0; d < m; ++d) s[d] = sabs[d] = 0.0;
        if (integrator == TVS_EULER) {
#ifdef TVS_LAW
            (void)runtime;
            tvs_f_control_law(TVS_P(w) i + 1, t, xi, vi, &w->lz[(size_t)i * TVS_Z], cnt, w->rel_x,
                              w->rel_v, w->rel_init, w->rel_nb, alpha, beta, ui,
                              &w->ldz[(size_t)i * TVS_Z]);
#else
            if (TVS_FUSED) {
                /* NAME_control_gains, unrolled: s (and w, double) = NAME_control_sums
                   (its loop: rows in order, sums from 0), sigma = sgn(s) (single) or
                   sum_k sgn(rel_v[k]) in row order (double), u =
                   NAME_control_assemble(s, w, sigma, NAME_phi) -- the same operations
                   in the same order, so u is NAME_control's bit for bit
                   (tests/test_harness_fused.py); single: the sgn argument s and the
                   counting floor sum_j |dV_ij/dx_i| come from the same
                   NAME_potential_grad calls instead of a second pass */
                double *ph = &w->phi[(size_t)i * m], *gb = w->gbuf, wv[TVS_MM];
                /* the rows' gradients first, then their sums (in row order, as
                   NAME_control_sums): summing right after each call would load g
                   while its stores are still in flight (a store-forwarding stall) */
                for (k = 0; k < cnt; ++k)
                    potgrad_ij(w, i + 1, w->rel_nb[k], &w->rel_x[(size_t)k * m], w->rel_init[k],
                               &gb[(size_t)k * m]);
                if (dynamics == 1) {
                    for (k = 0; k < cnt; ++k)
                        for (d = 0; d < m; ++d) {
                            s[d] += gb[(size_t)k * m + d];
                            sabs[d] += fabs(gb[(size_t)k * m + d]);
                        }
                    for (d = 0; d < m; ++d) {
                        sig[d] = sgn(s[d]);
                        w->ssg[(size_t)i * m + d] = sgn_c(s[d], TVS_SWITCH_FLOOR * sabs[d]);
                    }
                } else {
                    const double *rv = w->rel_v;
                    for (d = 0; d < m; ++d) wv[d] = sig[d] = 0.0;
                    for (k = 0; k < cnt; ++k)
                        for (d = 0; d < m; ++d) {
                            s[d] += gb[(size_t)k * m + d];
                            wv[d] += rv[(size_t)k * m + d];
                        }
                    for (k = 0; k < cnt; ++k)
                        for (d = 0; d < m; ++d) sig[d] += sgn(rv[(size_t)k * m + d]);
                }
                tvs_f_phi(TVS_P(w) i + 1, t, xi, vi, ph);
                tvs_f_control_assemble(s, dynamics == 2 ? wv : 0, sig, ph,
                                       runtime ? alpha : TVS_CTRL_ALPHA(w),
                                       runtime ? beta : TVS_CTRL_BETA(w), ui);
                continue;
            }
            if (runtime)
                tvs_f_control_gains(TVS_P(w) i + 1, t, xi, vi, cnt, TVS_NB(w) w->rel_x, w->rel_v, w->rel_init,
                                    alpha, beta, ui);
            else
                tvs_f_control(TVS_P(w) i + 1, t, xi, vi, cnt, TVS_NB(w) w->rel_x, w->rel_v, w->rel_init, ui);
#endif
            if (dynamics == 1) { /* s_i only for counting sign switches */
                for (k = 0; k < cnt; ++k) {
                    potgrad_ij(w, i + 1, w->rel_nb[k], &w->rel_x[(size_t)k * m], w->rel_init[k], g);
                    for (d = 0; d < m; ++d) {
                        s[d] += g[d];
                        sabs[d] += fabs(g[d]);
                    }
                    if (TVS_PW && w->rel_nb[k] - 1 > i) { /* pairwise: pair (i, j), i < j */
                        int64_t e = w->adj_e[w->adj_ptr[i] + k];
                        double gabs = 0.0;
                        for (d = 0; d < m; ++d) gabs += fabs(g[d]);
                        for (d = 0; d < m; ++d)
                            w->esg[(size_t)e * m + d] = sgn_c(g[d], TVS_SWITCH_FLOOR * gabs);
                    }
                }
                for (d = 0; d < m; ++d)
                    w->ssg[(size_t)i * m + d] = sgn_c(s[d], TVS_SWITCH_FLOOR * sabs[d]);
            }
        } else if (dynamics == 1) {
            double kappa = 0.0, den;
            double *ph = &w->phi[(size_t)i * m];
            tvs_f_phi(TVS_P(w) i + 1, t, xi, vi, ph);
            tvs_f_control_sums(TVS_PI(w, i + 1) cnt, TVS_NB(w) w->rel_x, w->rel_v, w->rel_init, s, 0);
            for (k = 0; k < cnt; ++k)
                kappa += kappa_term(w, i + 1, w->rel_nb[k], &w->rel_x[(size_t)k * m],
                                    w->rel_init[k], R, sabs);
            den = beta * h * kappa;
            for (d = 0; d < m; ++d) {
                sig[d] = (den > 0.0 && is_finite(den)) ? proj1(s[d] / den) : sgn(s[d]);
                w->ssg[(size_t)i * m + d] = sgn_c(s[d], TVS_SWITCH_FLOOR * sabs[d]);
            }
            tvs_f_control_assemble(s, 0, sig, ph, alpha, beta, ui);
        } else {
            double sv[TVS_MM];
            double *ph = &w->phi[(size_t)i * m];
            tvs_f_phi(TVS_P(w) i + 1, t, xi, vi, ph);
            tvs_f_control_sums(TVS_PI(w, i + 1) cnt, TVS_NB(w) w->rel_x, w->rel_v, w->rel_init, s, sv);
            for (d = 0; d < m; ++d) sig[d] = 0.0;
            /* coupled: sigma = 0 here (the smooth part of u); pgs_solve adds the sign term */
            if (integrator != TVS_IMPLICIT_SGN_COUPLED)
                for (k = 0; k < cnt; ++k) {
                    const double *rv = &w->rel_v[(size_t)k * m];
                    for (d = 0; d < m; ++d) sig[d] += proj1(rv[d] / (2.0 * beta * h));
                }
            tvs_f_control_assemble(s, sv, sig, ph, alpha, beta, ui);
        }
    }
    w->sw_fused = w->same_pairs && w->gv != NULL ? w->sw_acc : -1;
    if (dynamics == 2 && integrator == TVS_IMPLICIT_SGN_COUPLED) pgs_solve(w, h, alpha, beta);
}

/* sign switches between the previous and the current step */
static int64_t count_switches(const tvs_ws *w, int dynamics)
{
    int64_t cnt = 0, a = 0, b = 0;
    const int m = TVS_MM;
    int d;
    if (dynamics == 1) {
        int64_t k, nm = (int64_t)w->n * m;
        for (k = 0; k < nm; ++k) cnt += w->ssg[k] * w->pssg[k] < 0;
        return cnt;
    }
    if (w->sw_fused >= 0) return w->sw_fused; /* counted as row_view formed esg */
    if (w->same_pairs) { /* the same pairs as the previous step: sign by sign */
        int64_t k, len = w->ne * m;
        for (k = 0; k < len; ++k) cnt += w->pesg[k] * w->esg[k] < 0;
        return cnt;
    }
    while (a < w->pne && b < w->ne) { /* merge of two sorted pair lists */
        if (w->pei[a] < w->ei[b] || (w->pei[a] == w->ei[b] && w->pej[a] < w->ej[b])) ++a;
        else if (w->pei[a] == w->ei[b] && w->pej[a] == w->ej[b]) {
            for (d = 0; d < m; ++d)
                cnt += w->pesg[(size_t)a * m + d] * w->esg[(size_t)b * m + d] < 0;
            ++a;
            ++b;
        } else ++b;
    }
    return cnt;
}

static void swap_prev(tvs_ws *w)
{
    int *ti;
    signed char *ts;
    double *td;
    ti = w->pei; w->pei = w->ei; w->ei = ti;
    ti = w->pej; w->pej = w->ej; w->ej = ti;
    ts = w->pesg; w->pesg = w->esg; w->esg = ts;
    ts = w->pssg; w->pssg = w->ssg; w->ssg = ts;
    td = w->psig; w->psig = w->sig; w->sig = td;
    w->pne = w->ne;
}

/* ------------------------------------------------------------------------- */
/* records                                                                    */
/* ------------------------------------------------------------------------- */

typedef struct {
    double *t, *x, *v, *min_dist, *W, *W1, *max_phi_l1, *pi_phi;
    int64_t *edges_lost, *switches, *edges;
    double *z; /* law state, n * TVS_Z per record (may be NULL) */
} tvs_rec;

/* have_nb: neighbour data valid at this state; have_u: u valid; have_phi: w->phi valid */
static void write_record(tvs_ws *w, const tvs_rec *rc, int64_t q, int dynamics, double t,
                         double R, int have_nb, int have_u, int have_phi, int64_t switches)
{
    int n = w->n, m = w->m, i, d;
    size_t nm = (size_t)n * (size_t)m, off = (size_t)q * nm;
    int64_t e, init_found = 0;
    double nan = NAN;
    int x_ok = first_nonfinite(w->x, (int64_t)nm) < 0;
    rc->t[q] = t;
    memcpy(&rc->x[off], w->x, nm * sizeof(double));
    if (rc->z && TVS_Z > 0)
        memcpy(&rc->z[(size_t)q * (size_t)n * (size_t)(TVS_Z > 0 ? TVS_Z : 1)], w->lz,
               (size_t)n * (size_t)TVS_Z * sizeof(double));
    if (rc->v) {
        if (dynamics == 2) memcpy(&rc->v[off], w->v, nm * sizeof(double));
        else if (have_u) memcpy(&rc->v[off], w->u, nm * sizeof(double));
        else for (i = 0; i < (int)nm; ++i) rc->v[off + (size_t)i] = nan;
    }
    for (e = 0; e < w->ne; ++e) init_found += w->einit[e];
    if (rc->min_dist) {
        double mn = HUGE_VAL;
        for (e = 0; e < w->ne; ++e) if (w->er2[e] < mn) mn = w->er2[e];
        mn = sqrt(mn); /* sqrt is monotone: the least distance, bit for bit */
        rc->min_dist[q] = have_nb ? mn : nan;
    }
    if (rc->edges_lost) rc->edges_lost[q] = have_nb ? w->n_init - init_found : -1;
    if (rc->edges) rc->edges[q] = have_nb ? w->ne : -1;
    if (rc->switches) rc->switches[q] = switches;
    if (rc->W) {
        double W = nan;
        if (have_nb) {
            double rel[TVS_MM], relR[TVS_MM] = {0.0}, npairs = 0.5 * (double)n * (double)(n - 1);
            W = 0.0;
            for (e = 0; e < w->ne; ++e) {
                for (d = 0; d < m; ++d)
                    rel[d] = w->x[(size_t)w->ei[e] * m + d] - w->x[(size_t)w->ej[e] * m + d];
                W += pot_ij(w, w->ei[e] + 1, w->ej[e] + 1, rel, w->einit[e]);
            }
            if (npairs > (double)w->ne) {
                for (d = 0; d < m; ++d) relR[d] = d == 0 ? R : 0.0;
#if TVS_RT
                if (sizeof w->prm->d > sizeof(double)) { /* per-pair d_ij: V(R; d_ij) each */
                    int a, b;
                    double far = 0.0;
                    for (a = 1; a <= n; ++a)
                        for (b = a + 1; b <= n; ++b) far += pot_ij(w, a, b, relR, 0);
                    for (e = 0; e < w->ne; ++e)
                        far -= pot_ij(w, w->ei[e] + 1, w->ej[e] + 1, relR, 0);
                    W += far;
                } else
#endif
                /* one spacing d: every far pair has the same V(R) */
                W += (npairs - (double)w->ne) * pot_ij(w, 1, 2, relR, 0);
            }
            if (dynamics == 2) {
                double ev = 0.0;
                for (d = 0; d < m; ++d) {
                    double mean = 0.0;
                    for (i = 0; i < n; ++i) mean += w->v[(size_t)i * m + d];
                    mean /= n;
                    for (i = 0; i < n; ++i) {
                        double c = w->v[(size_t)i * m + d] - mean;
                        ev += c * c;
                    }
                }
                W += 0.5 * ev;
            }
        }
        rc->W[q] = W;
    }
    if (x_ok && !have_phi && (rc->max_phi_l1 || rc->pi_phi)) {
        const double *vv = dynamics == 2 ? w->v : w->zero;
        for (i = 0; i < n; ++i)
            tvs_f_phi(TVS_P(w) i + 1, t, &w->x[(size_t)i * m], &vv[(size_t)i * m], &w->phi[(size_t)i * m]);
        have_phi = 1;
    }
    if (rc->max_phi_l1 || rc->pi_phi) {
        double mx = nan, pn = nan;
        if (have_phi) {
            mx = 0.0;
            pn = 0.0;
            for (i = 0; i < n; ++i) {
                double l1 = 0.0;
                for (d = 0; d < m; ++d) l1 += fabs(w->phi[(size_t)i * m + d]);
                if (!(l1 <= mx)) mx = l1;
            }
            for (d = 0; d < m; ++d) {
                double mean = 0.0;
                for (i = 0; i < n; ++i) mean += w->phi[(size_t)i * m + d];
                mean /= n;
                for (i = 0; i < n; ++i) {
                    double c = w->phi[(size_t)i * m + d] - mean;
                    pn += c * c;
                }
            }
            pn = sqrt(pn);
        }
        if (rc->max_phi_l1) rc->max_phi_l1[q] = mx;
        if (rc->pi_phi) rc->pi_phi[q] = pn;
    }
    if (rc->W1) {
        double W1 = nan;
        if (x_ok) {
            double G[TVS_MM], g[TVS_MM], SV[TVS_MM], SS[TVS_MM];
            const double *vv = dynamics == 2 ? w->v : w->zero;
            for (d = 0; d < m; ++d) G[d] = SV[d] = SS[d] = 0.0;
            for (i = 0; i < n; ++i) {
                tvs_f_grad(TVS_P(w) i + 1, t, &w->x[(size_t)i * m], g);
                for (d = 0; d < m; ++d) G[d] += g[d];
                if (dynamics == 2) {
                    tvs_f_S(TVS_P(w) i + 1, t, &w->x[(size_t)i * m], &vv[(size_t)i * m], g);
                    for (d = 0; d < m; ++d) {
                        SS[d] += g[d];
                        SV[d] += vv[(size_t)i * m + d];
                    }
                }
            }
            W1 = 0.0;
            for (d = 0; d < m; ++d) W1 += 0.5 * G[d] * G[d];
            if (dynamics == 2)
                /* corrected S_j = -NAME_S_j: sum v - sum S = SV + SS */
                for (d = 0; d < m; ++d) W1 += 0.5 * (SV[d] + SS[d]) * (SV[d] + SS[d]);
        }
        rc->W1[q] = W1;
    }
}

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

int64_t tvs_workspace_bytes(int n, int m, int64_t edge_cap)
{
    tvs_ws w;
    if (n < 1 || m < 1 || edge_cap < 1 || edge_cap > ((int64_t)1 << 29)) return -1;
    return (int64_t)ws_layout(&w, NULL, 0, n, m, edge_cap);
}

/* the time loop of tvs_simulate (runtime = 0, compiled gains) and
   tvs_simulate_gains (runtime = 1) */
static int simulate_impl(int n, int m, int dynamics,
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
                         double alpha, double beta, int runtime, double *rec_z,
                         const void *params)
{
    tvs_ws w;
    tvs_rec rc;
    unsigned char *base;
    size_t need, cap, nm;
    int64_t nsteps, k, q = 0, sw = 0, bad, e, next_rec = 0;
    int i, status = TVS_OK, have_nb = 0, have_u = 0, have_phi = 0;
    double tol, t = 0.0;

    if (iout == NULL || dout == NULL) return TVS_ERR_ARGS;
    for (k = 0; k < TVS_IOUT_LEN; ++k) iout[k] = 0;
    for (k = 0; k < TVS_DOUT_LEN; ++k) dout[k] = 0.0;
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
        (dynamics == 2 && v0 == NULL) || work == NULL || rec_t == NULL || rec_x == NULL ||
        !(collision_tol < HUGE_VAL))
        return TVS_ERR_ARGS;
    if (max_records < nsteps / record_every + 2) return TVS_ERR_RECORDS;
    if (edge_cap < 1 || work_bytes < 0) return TVS_ERR_ARGS;
    need = (size_t)tvs_workspace_bytes(n, m, edge_cap);
    if ((int64_t)need < 0) return TVS_ERR_ARGS;
    if ((size_t)work_bytes < need) return TVS_ERR_WORKSPACE;
    {
        uintptr_t raw = (uintptr_t)work, al = (raw + 15u) & ~(uintptr_t)15u;
        base = (unsigned char *)work + (al - raw);
        cap = (size_t)work_bytes - (size_t)(al - raw);
    }
    ws_layout(&w, base, cap, n, m, edge_cap);
#if TVS_RT
    *w.prm = params != NULL ? *(const tvs_params *)params : TVS_SYM(params_default)();
#else
    (void)params;
#endif
    tol = collision_tol > 0.0 ? collision_tol : 1e-9 * (double)TVS_D;
    nm = (size_t)TVS_N * (size_t)TVS_MM; /* n * m (checked above), a constant for the loops */
    rc.t = rec_t; rc.x = rec_x; rc.v = rec_v; rc.min_dist = rec_min_dist;
    rc.W = rec_W; rc.W1 = rec_W1; rc.max_phi_l1 = rec_max_phi_l1; rc.pi_phi = rec_pi_phi;
    rc.edges_lost = rec_edges_lost; rc.switches = rec_switches; rc.edges = rec_edges;
    rc.z = rec_z;

    /* ---- initial state checks --------------------------------------------- */
    bad = first_nonfinite(x0, (int64_t)nm);
    if (bad < 0 && dynamics == 2) {
        bad = first_nonfinite(v0, (int64_t)nm);
        if (bad >= 0) iout[TVS_IOUT_WHAT] = 1;
    }
    if (bad >= 0) {
        iout[TVS_IOUT_AGENT_A] = bad / m + 1;
        return TVS_ERR_NONFINITE_INPUT;
    }
    memcpy(w.x, x0, nm * sizeof(double));
    memset(w.zero, 0, nm * sizeof(double));
    memset(w.zrow, 0, w.maxdeg * (size_t)m * sizeof(double));
    if (dynamics == 2) memcpy(w.v, v0, nm * sizeof(double));
    else memset(w.v, 0, nm * sizeof(double));
    memset(w.u, 0, nm * sizeof(double));
    memset(w.phi, 0, nm * sizeof(double));
#ifdef TVS_LAW
    for (i = 0; i < n; ++i)
        tvs_f_state_init(TVS_P((&w)) i + 1, &w.x[(size_t)i * m], &w.lz[(size_t)i * TVS_Z]);
    if (TVS_EXT) /* v holds the internal velocity (for rel_v and the records) */
        for (i = 0; i < n; ++i)
            for (k = 0; k < m; ++k) w.v[(size_t)i * m + k] = w.lz[(size_t)i * TVS_Z + k];
#endif
    w.n_init = 0;
    for (i = 0; i <= n; ++i) w.init_ptr[i] = 0;
    w.R = R;
    w.near2 = sqrt_below(R, &w.near2_exact);
    w.vnoskin = !(TVS_SKIN > 0.0);
    w.vn = 0;
    w.builds = n <= TVS_ALL_PAIRS_N ? 1 : 0;
#if TVS_RT
    w.dsp = n >= 2 ? (double)TVS_SYM(pair_spacing)(w.prm, 1, 2) : 0.0;
#else
    w.dsp = 0.0;
#endif
    if (near_step(&w, w.x, 0) != 0) return TVS_ERR_CAPACITY;
    /* initial pairs as CSR (rows sorted, as build_rows') */
    w.n_init = w.ne;
    for (e = 0; e < w.ne; ++e) {
        w.init_ptr[w.ei[e] + 1] += 1;
        w.init_ptr[w.ej[e] + 1] += 1;
    }
    for (i = 0; i < n; ++i) w.init_ptr[i + 1] += w.init_ptr[i];
    for (i = 0; i < n; ++i) w.adj_fill[i] = w.init_ptr[i];
    for (e = 0; e < w.ne; ++e) {
        w.init_col[w.adj_fill[w.ei[e]]++] = w.ej[e];
        w.init_col[w.adj_fill[w.ej[e]]++] = w.ei[e];
    }
    iout[TVS_IOUT_N_INIT] = w.n_init;
    {   /* coincident start */
        int64_t best = -1;
        for (e = 0; e < w.ne; ++e)
            if (sqrt(w.er2[e]) <= tol && (best < 0 || sqrt(w.er2[e]) < sqrt(w.er2[best])))
                best = e;
        if (best >= 0) {
            iout[TVS_IOUT_AGENT_A] = w.ei[best] + 1;
            iout[TVS_IOUT_AGENT_B] = w.ej[best] + 1;
            dout[TVS_DOUT_FAIL_VALUE] = sqrt(w.er2[best]);
            return TVS_ERR_COINCIDENT;
        }
    }
    {   /* connectivity of the initial graph */
        int comps = n, r0, other = -1;
        for (i = 0; i < n; ++i) w.uf[i] = i;
        for (e = 0; e < w.ne; ++e) {
            int a = uf_find(w.uf, w.ei[e]), b = uf_find(w.uf, w.ej[e]);
            if (a != b) {
                w.uf[a < b ? b : a] = a < b ? a : b;
                --comps;
            }
        }
        if (comps > 1) {
            r0 = uf_find(w.uf, 0);
            for (i = 1; i < n && other < 0; ++i)
                if (uf_find(w.uf, i) != r0) other = i;
            iout[TVS_IOUT_AGENT_A] = 1;
            iout[TVS_IOUT_AGENT_B] = other + 1;
            iout[TVS_IOUT_WHAT] = comps;
            return TVS_ERR_DISCONNECTED;
        }
    }
    w.pne = 0;
    w.sweeps = w.capped = 0;
    w.rows_valid = w.same_pairs = 0;
    memset(w.esg, 0, (size_t)edge_cap * (size_t)m);
    memset(w.pesg, 0, (size_t)edge_cap * (size_t)m);
    w.sw_fused = -1;

    /* ---- time loop ---------------------------------------------------------- */
    for (k = 0;; ++k) {
        double h, tn;
        t = k == nsteps ? t_end : (double)k * dt;
        tn = k + 1 >= nsteps ? t_end : (double)(k + 1) * dt;
        h = k == nsteps ? dt : tn - t;
        have_nb = have_u = have_phi = 0;
        bad = all_finite(w.x, nm) ? -1 : first_nonfinite(w.x, (int64_t)nm);
        if (bad < 0 && dynamics == 2 && !all_finite(w.v, nm)) {
            bad = first_nonfinite(w.v, (int64_t)nm);
            if (bad >= 0) iout[TVS_IOUT_WHAT] = 1;
        }
        if (bad >= 0) {
            status = TVS_NONFINITE;
            iout[TVS_IOUT_AGENT_A] = bad / m + 1;
            break;
        }
        if (k > 0 && near_step(&w, w.x, 1) != 0) {
            iout[TVS_IOUT_STEPS] = k;
            dout[TVS_DOUT_FAIL_TIME] = t;
            return TVS_ERR_CAPACITY;
        }
        have_nb = 1;
        /* near_step kept the first pair of least r^2; sqrt is monotone, so its r is the
           least distance; the first pair at that distance is the one reported */
        if (w.best >= 0 && sqrt(w.er2[w.best]) <= tol) {
            double rmin = sqrt(w.er2[w.best]);
            for (e = 0; sqrt(w.er2[e]) != rmin; ++e) {}
            status = TVS_COLLISION;
            iout[TVS_IOUT_AGENT_A] = w.ei[e] + 1;
            iout[TVS_IOUT_AGENT_B] = w.ej[e] + 1;
            dout[TVS_DOUT_FAIL_VALUE] = rmin;
            break;
        }
        if (w.init_found < w.n_init) {
            int a, p, found = 0;
            status = TVS_EDGE_LOST;
            for (a = 0; a < n && !found; ++a)
                for (p = w.init_ptr[a]; p < w.init_ptr[a + 1]; ++p) {
                    int b = w.init_col[p];
                    double r;
                    if (b <= a) continue;
                    r = dist(&w.x[(size_t)a * m], &w.x[(size_t)b * m], m);
                    if (!(r < R)) {
                        iout[TVS_IOUT_AGENT_A] = a + 1;
                        iout[TVS_IOUT_AGENT_B] = b + 1;
                        dout[TVS_DOUT_FAIL_VALUE] = r;
                        found = 1;
                        break;
                    }
                }
            break;
        }
        compute_u(&w, dynamics, integrator, t, h, R, alpha, beta, runtime);
        have_phi = integrator != TVS_EULER || TVS_FUSED;
        bad = all_finite(w.u, nm) ? -1 : first_nonfinite(w.u, (int64_t)nm);
        if (bad >= 0) {
            status = TVS_NONFINITE;
            iout[TVS_IOUT_AGENT_A] = bad / m + 1;
            iout[TVS_IOUT_WHAT] = 2;
            break;
        }
        have_u = 1;
        if (k > 0) sw += count_switches(&w, TVS_EXT || TVS_PW ? 2 : dynamics);
        if (k == next_rec || k == nsteps) { /* k % record_every == 0 */
            next_rec += record_every;
            write_record(&w, &rc, q++, dynamics, t, R, 1, 1, have_phi, sw);
            sw = 0;
            /* live progress for a caller polling from another thread */
            ((volatile int64_t *)iout)[TVS_IOUT_STEPS] = k;
        }
        swap_prev(&w); /* this step's pairs/signs become "previous"; ne stays valid */
        if (k == nsteps) break;
#ifdef TVS_LAW
        {
            size_t p, nz = (size_t)n * (size_t)TVS_Z;
            for (p = 0; p < nz; ++p) w.lz[p] += h * w.ldz[p];
        }
#endif
        if (dynamics == 1) {
            size_t p;
            for (p = 0; p < nm; ++p) w.x[p] += h * w.u[p];
        } else {
            size_t p;
            for (p = 0; p < nm; ++p) {
                w.v[p] += h * w.u[p];
                w.x[p] += h * w.v[p];
            }
        }
    }
    iout[TVS_IOUT_STEPS] = k;
    if (status != TVS_OK) {
        dout[TVS_DOUT_FAIL_TIME] = t;
        if (!have_nb) w.ne = 0;
        write_record(&w, &rc, q++, dynamics, t, R, have_nb, have_u, have_phi, sw);
    }
    iout[TVS_IOUT_RECORDS] = q;
    iout[TVS_IOUT_SWEEPS] = w.sweeps;
    iout[TVS_IOUT_CAPPED] = w.capped;
    iout[TVS_IOUT_BUILDS] = w.builds;
    return status;
}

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
                 int64_t *iout, double *dout)
{
    return simulate_impl(n, m, dynamics, x0, v0, t_end, dt, record_every, integrator, R,
                         collision_tol, edge_cap, work, work_bytes, max_records, rec_t,
                         rec_x, rec_v, rec_min_dist, rec_edges_lost, rec_W, rec_W1,
                         rec_max_phi_l1, rec_pi_phi, rec_switches, rec_edges, iout, dout,
                         TVS_ALPHA, TVS_BETA, 0, NULL, NULL);
}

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
                       double alpha, double beta)
{
    int k;
    if (!(alpha >= 0.0) || !is_finite(alpha) || !(beta >= 0.0) || !is_finite(beta) ||
        (integrator != TVS_EULER && !(beta > 0.0))) {
        if (iout != NULL)
            for (k = 0; k < TVS_IOUT_LEN; ++k) iout[k] = 0;
        if (dout != NULL)
            for (k = 0; k < TVS_DOUT_LEN; ++k) dout[k] = 0.0;
        return TVS_ERR_ARGS;
    }
    return simulate_impl(n, m, dynamics, x0, v0, t_end, dt, record_every, integrator, R,
                         collision_tol, edge_cap, work, work_bytes, max_records, rec_t,
                         rec_x, rec_v, rec_min_dist, rec_edges_lost, rec_W, rec_W1,
                         rec_max_phi_l1, rec_pi_phi, rec_switches, rec_edges, iout, dout,
                         alpha, beta, 1, NULL, NULL);
}

int tvs_law_state_dim(void) { return TVS_Z; }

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
                     double alpha, double beta, double *rec_z)
{
    int k;
    if (!(alpha >= 0.0) || !is_finite(alpha) || !(beta >= 0.0) || !is_finite(beta)) {
        if (iout != NULL)
            for (k = 0; k < TVS_IOUT_LEN; ++k) iout[k] = 0;
        if (dout != NULL)
            for (k = 0; k < TVS_DOUT_LEN; ++k) dout[k] = 0.0;
        return TVS_ERR_ARGS;
    }
    return simulate_impl(n, m, dynamics, x0, v0, t_end, dt, record_every, integrator, R,
                         collision_tol, edge_cap, work, work_bytes, max_records, rec_t,
                         rec_x, rec_v, rec_min_dist, rec_edges_lost, rec_W, rec_W1,
                         rec_max_phi_l1, rec_pi_phi, rec_switches, rec_edges, iout, dout,
                         alpha, beta, 1, rec_z, NULL);
}

/* The controller-only loop, the limit bench.harness measures the harness against:
   NAME_control (exactly as tvs_simulate's TVS_EULER with the spec's parameters) for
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
    struct { tvs_params *prm; const int *rel_nb; } c;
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
            c.rel_nb = nbr + o;
            tvs_f_control(TVS_P((&c)) i + 1, t + (double)r * dt, &x[(size_t)i * m], &v[(size_t)i * m],
                          ptr[i + 1] - ptr[i], TVS_NB((&c)) &rel_x[om], &rel_v[om],
                          &initial[o], &u[(size_t)i * m]);
        }
    (void)c; /* compiled-in controllers take neither prm nor rel_nb */
    return 0;
#endif
}

int64_t tvs_params_bytes(void) { return TVS_RT_ON ? (int64_t)sizeof(tvs_params) : 0; }

/* tvs_simulate with the controller's run-time parameters given (a NAME_params, see
   tvs_params_bytes; NULL: NAME_params_default()); the gains are params' alpha, beta.
   rec_z as tvs_simulate_law (may be NULL).  Compiled-in controllers: params must be
   NULL. */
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
                        int64_t *iout, double *dout, double *rec_z, const void *params)
{
    double alpha = TVS_ALPHA, beta = TVS_BETA;
#if TVS_RT
    if (params != NULL) {
        alpha = ((const tvs_params *)params)->alpha;
        beta = ((const tvs_params *)params)->beta;
    }
#else
    if (params != NULL) return TVS_ERR_ARGS;
#endif
    return simulate_impl(n, m, dynamics, x0, v0, t_end, dt, record_every, integrator, R,
                         collision_tol, edge_cap, work, work_bytes, max_records, rec_t,
                         rec_x, rec_v, rec_min_dist, rec_edges_lost, rec_W, rec_W1,
                         rec_max_phi_l1, rec_pi_phi, rec_switches, rec_edges, iout, dout,
                         alpha, beta, 0, rec_z, params);
}
