/*
 * tvswarm closed-loop simulation harness: records and metrics.
 * Part of sim.c's one translation unit (sim.c #includes it after its configuration
 * macros; the helpers stay static), never compiled alone.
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
 */
#ifndef TVS_SIM_UNIT
#error "sim_records.c is #included by sim.c, not compiled on its own"
#endif

/* have_nb: neighbour data valid at this state; have_u: u valid; have_phi: w->phi valid */
static void write_record(tvs_ws *w, const tvs_records *rc, int64_t q, int dynamics, double t,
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
