/*
 * tvswarm closed-loop simulation harness: the workspace and small numeric helpers.
 * Part of sim.c's one translation unit (sim.c #includes it after its configuration
 * macros; the helpers stay static), never compiled alone.
 *
 * The caller's workspace (tvs_work_size bytes) is carved into the arrays of tvs_ws
 * (ws_layout); nothing is allocated.
 */
#ifndef TVS_SIM_UNIT
#error "sim_workspace.c is #included by sim.c, not compiled on its own"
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
    double tol;            /* collision tolerance of the run */
    /* near_step may be skipped (all-pairs search only): while every pair's distance has
       moved by less than skip_margin since the last search, no pair crossed R or the
       collision tolerance (moved: a bound of twice the largest displacement since) */
    double skip_margin, moved;
    int skipped;           /* this step's pairs are the previous step's, not searched */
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
    int64_t builds;        /* candidate list builds (tvs_records.builds) */
    double *lz, *ldz;      /* n * max(TVS_Z, 1): law state z_i and dz_i/dt */
    double *est, *erow;    /* n * TVS_Q, maxdeg * TVS_Q: every agent's estimate yhat_i and
                              agent i's neighbours' rows (law estimator) */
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
    TVS_TAKE(est, double, (size_t)n * (size_t)TVS_Q);
    TVS_TAKE(erow, double, maxdeg * (size_t)TVS_Q);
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
