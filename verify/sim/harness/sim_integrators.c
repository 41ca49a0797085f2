/*
 * tvswarm closed-loop simulation harness: controls and integrators.
 * Part of sim.c's one translation unit (sim.c #includes it after its configuration
 * macros; the helpers stay static), never compiled alone.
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
 *   Run-time gains (tvs_run_args.gains): the same loop with alpha, beta given at run
 *     time.  With TVS_EULER, u = NAME_control_gains(..., alpha, beta), which
 *     NAME_control calls with the compiled gains, so those reproduce a run without
 *     them exactly; the implicit integrators pass the run-time gains to
 *     NAME_control_assemble.
 *   TVS_IMPLICIT_SGN_COUPLED (2): double integrator: the implicit sign step solved for
 *     all pairs at once (the decoupled form above ignores that y_ij is also driven by
 *     the sign terms of the 2(deg-1) adjacent pairs, which dominate on dense graphs):
 *     with the smooth part explicit, z = v + h u_smooth, it solves
 *       v+ = z - h beta D sigma,  sigma in Sgn(D^T v+)   (componentwise)
 *     i.e. v+ = prox_{h beta ||D^T .||_1}(z), by projected Gauss-Seidel (pgs_solve);
 *     u_smooth is NAME_control_assemble with sigma = 0, and the sign term -beta D sigma
 *     is added by NAME_control_assemble too (see pgs_solve); then x += h v+.  Single integrator: identical to TVS_IMPLICIT_SGN.
 *
 */
#ifndef TVS_SIM_UNIT
#error "sim_integrators.c is #included by sim.c, not compiled on its own"
#endif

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
   alpha, beta: the gains (NAME_ALPHA, NAME_BETA or params' by default; the caller's
   with tvs_run_args.gains).  The law itself (Eq. (usingleswarm) / Eq. (uswarm)) is never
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
#ifdef TVS_LAW_EST
    for (i = 0; i < n; ++i) { /* every agent's estimate, before any agent's control */
        const tvs_agent ag = tvs_make_agent(i + 1, t, &w->x[(size_t)i * m], &vv[(size_t)i * m]);
        tvs_f_estimate(TVS_P(w) &ag, &w->lz[(size_t)i * TVS_Z], &w->est[(size_t)i * TVS_Q]);
    }
#endif
    for (i = 0; i < n; ++i) {
        int cnt = row_view(w, i, w->x);
        const double *xi = &w->x[(size_t)i * m], *vi = &vv[(size_t)i * m];
        const tvs_agent ag = tvs_make_agent(i + 1, t, xi, vi);
#ifdef TVS_LAW_EST
        tvs_nbrs nb = tvs_make_nbrs(cnt, w->rel_nb, w->rel_x, w->rel_v, w->rel_init);
        for (k = 0; k < cnt; ++k) /* the neighbours' estimates, as they send them */
            memcpy(&w->erow[(size_t)k * TVS_Q], &w->est[(size_t)(w->rel_nb[k] - 1) * TVS_Q],
                   sizeof(double) * (size_t)TVS_Q);
        nb.est = w->erow;
#else
        const tvs_nbrs nb = tvs_make_nbrs(cnt, w->rel_nb, w->rel_x, w->rel_v, w->rel_init);
#endif
        double *ui = &w->u[(size_t)i * m];
        double s[TVS_MM], g[TVS_MM], sabs[TVS_MM], sig[TVS_MM];
        for (d = 0; d < m; ++d) s[d] = sabs[d] = 0.0;
        if (integrator == TVS_EULER) {
#ifdef TVS_LAW
            (void)runtime;
            tvs_f_control_law(TVS_P(w) &ag, &w->lz[(size_t)i * TVS_Z], &nb, alpha, beta, ui,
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
                tvs_f_control_gains(TVS_P(w) &ag, &nb, alpha, beta, ui);
            else
                tvs_f_control(TVS_P(w) &ag, &nb, ui);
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
            tvs_f_control_sums(TVS_PI(w, i + 1) &nb, s, 0);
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
            tvs_f_control_sums(TVS_PI(w, i + 1) &nb, s, sv);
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

/* x (and v) from t_k to t_{k+1} by explicit Euler (semi-implicit for the double
   integrator: v first, then x with the new v); returns 2 max_i sum_d |h dx_id|, a bound
   on how far any agent moved (|fl(x + a) - x| <= 2 |a| when rounding to nearest, and
   the 1-norm bounds the Euclidean one), for the skipped pair search (sim_neighbours.c) */
static double euler_move(tvs_ws *w, int n, int dynamics, double h)
{
    double most = 0.0;
    int i, d;
    for (i = 0; i < n; ++i) {
        double sum = 0.0;
        for (d = 0; d < TVS_MM; ++d) {
            const size_t p = (size_t)i * TVS_MM + (size_t)d;
            double a;
            if (dynamics == 1) {
                a = h * w->u[p];
            } else {
                w->v[p] += h * w->u[p];
                a = h * w->v[p];
            }
            w->x[p] += a;
            sum += fabs(a);
        }
        most = sum > most ? sum : most;
    }
    return 2.0 * most;
}
