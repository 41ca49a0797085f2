/*
 * tvswarm closed-loop simulation harness: the neighbour graph (search, rows, initial pairs).
 * Part of sim.c's one translation unit (sim.c #includes it after its configuration
 * macros; the helpers stay static), never compiled alone.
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
 * initial pairs.  Below 48 agents a step is not searched at all while no distance can
 * have crossed R or the collision tolerance since the last search (the time loop
 * bounds the displacements, skip_margin_of the distances' room; never at a record
 * step): the same pairs, and no pair-list compare.  Each agent's neighbours are handed
 * over in ascending j: a CSR
 * layout of the rows (rebuilt only when the pairs change) and the relative states
 * formed per agent.  The initial pairs are stored once as a CSR adjacency.
 */
#ifndef TVS_SIM_UNIT
#error "sim_neighbours.c is #included by sim.c, not compiled on its own"
#endif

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
    double most, far; /* largest near r^2 (-1: none), least r^2 of the other pairs */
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
    f->most = near && r2 > f->most ? r2 : f->most;
    f->far = !near && r2 < f->far ? r2 : f->far;
    f->ne += near;
}

/* The distance every pair may still move by with no pair crossing R or the collision
   tolerance, from a search of all pairs (f): min(R - largest near r, least near r - tol,
   least other r - R), less a relative 1e-9 and 1e-12 R for the rounding of the
   distances; 0 (never skip) if it is not positive or not finite. */
static double skip_margin_of(const tvs_ws *w, const tvs_filter *f)
{
    double a = f->most >= 0.0 ? w->R - sqrt(f->most) : HUGE_VAL;
    double b = f->best >= 0 ? sqrt(f->least) - w->tol : HUGE_VAL;
    double c = f->far < HUGE_VAL ? sqrt(f->far) - w->R : HUGE_VAL;
    double mg = a < b ? a : b;
    mg = (mg < c ? mg : c) * (1.0 - 1e-9) - 1e-12 * w->R;
    return mg > 0.0 && mg < HUGE_VAL ? mg : 0.0;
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
    w->skip_margin = w->moved = 0.0;
    w->skipped = 0;
    if (n <= TVS_ALL_PAIRS_N && have_init && (int64_t)n * (n - 1) / 2 <= w->ecap) {
        tvs_filter f = {HUGE_VAL, -1, 0, 0, -1.0, HUGE_VAL}; /* all pairs fit the list */
        for (i = 0, c = 0; i < n; ++i) {
            const double *xi = &x[(size_t)i * TVS_MM];
            for (j = i + 1; j < n; ++j, ++c)
                filter_pair(w, &f, i, j, dist2(xi, &x[(size_t)j * TVS_MM]), w->vinit[c]);
        }
        w->best = f.best;
        w->init_found = f.found;
        w->ne = f.ne;
        w->skip_margin = skip_margin_of(w, &f);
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
        tvs_filter f = {HUGE_VAL, -1, 0, 0, -1.0, HUGE_VAL};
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
    w->same_pairs = w->rows_valid &&
                    (w->skipped || (w->pne == w->ne &&
                                    memcmp(w->pei, w->ei, (size_t)w->ne * sizeof(int)) == 0 &&
                                    memcmp(w->pej, w->ej, (size_t)w->ne * sizeof(int)) == 0));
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
