/*
 * float_shim.h -- the double boundary of a single-precision controller (tvswarm
 * --scalar float), included by sim.c when the controller is built in float
 * (-DNAME_FLOAT: its NAME_real is float; sim.c then sets TVS_FLOAT).
 *
 * The plant, the integrator and the metrics of sim.c stay double: they are the
 * simulated world, not the deployed code.  Each tvs_f_* call sim.c makes goes through
 * a wrapper here that rounds its inputs to float (as a float agent reading double
 * sensors would), calls the generated float NAME_* function, and widens its outputs
 * back to double.  Nothing else in sim.c changes.  No allocation: the float copies are
 * fixed-size locals (at most NAME_N neighbour rows, the most any agent can have).
 */
#ifndef TVS_FLOAT_SHIM_H
#define TVS_FLOAT_SHIM_H

enum { TVS_FL_ROWS = TVS_N * TVS_M, TVS_FL_Z = TVS_Z + 1 };

/* the run-time parameters (TVS_RT, codegen/c/params.py) pass through unchanged: the
   workspace's NAME_params already has the controller's float fields; R and d_ij of
   the potential kernels arrive widened to double and are narrowed back exactly */
#if TVS_RT
#define TVS_FL_PD const tvs_params *p,
#define TVS_FL_PC p,
#define TVS_FL_ID int si,
#define TVS_FL_IC si,
#define TVS_FL_RD , double R, double d
#define TVS_FL_RC , (float)R, (float)d
#else
#define TVS_FL_PD
#define TVS_FL_PC
#define TVS_FL_ID
#define TVS_FL_IC
#define TVS_FL_RD
#define TVS_FL_RC
#endif

/* buf[k] = (float)src[k]; NULL in, NULL out */
static const float *tvs_fl_in(float *buf, const double *src, int count)
{
    int k;
    if (!src) return 0;
    for (k = 0; k < count; ++k) buf[k] = (float)src[k];
    return buf;
}

static void tvs_fl_out(double *dst, const float *src, int count)
{
    int k;
    if (!dst) return;
    for (k = 0; k < count; ++k) dst[k] = (double)src[k];
}

static void tvs_fl_nan(double *dst, int count)
{
    int k;
    for (k = 0; k < count; ++k) dst[k] = NAN;
}

static void tvs_fl_grad(TVS_FL_PD int i, double t, const double *x, double *g)
{
    float xf[TVS_MM], gf[TVS_MM];
    TVS_SYM(grad)(TVS_FL_PC i, (float)t, tvs_fl_in(xf, x, TVS_M), gf);
    tvs_fl_out(g, gf, TVS_M);
}

static void tvs_fl_phi(TVS_FL_PD int i, double t, const double *x, const double *v,
                       double *phi)
{
    float xf[TVS_MM], vf[TVS_MM], pf[TVS_MM];
    TVS_SYM(phi)(TVS_FL_PC i, (float)t, tvs_fl_in(xf, x, TVS_M), tvs_fl_in(vf, v, TVS_M), pf);
    tvs_fl_out(phi, pf, TVS_M);
}

static void tvs_fl_S(TVS_FL_PD int i, double t, const double *x, const double *v, double *S)
{
    float xf[TVS_MM], vf[TVS_MM], sf[TVS_MM];
    TVS_SYM(S)(TVS_FL_PC i, (float)t, tvs_fl_in(xf, x, TVS_M), tvs_fl_in(vf, v, TVS_M), sf);
    tvs_fl_out(S, sf, TVS_M);
}

static double tvs_fl_pot(const double *rel, int initial TVS_FL_RD)
{
    float rf[TVS_MM];
    return (double)TVS_SYM(potential)(tvs_fl_in(rf, rel, TVS_M), initial TVS_FL_RC);
}

static void tvs_fl_potgrad(const double *rel, int initial TVS_FL_RD, double *out)
{
    float rf[TVS_MM], of[TVS_MM];
    TVS_SYM(potential_grad)(tvs_fl_in(rf, rel, TVS_M), initial TVS_FL_RC, of);
    tvs_fl_out(out, of, TVS_M);
}

/* the controller's float NAME_neighbours of the double rows b: rx, rv hold the float
   copies of rel_x, rel_v (at most NAME_N rows; the caller checks b->n) */
static TVS_SYM(neighbours) tvs_fl_nbrs(const tvs_nbrs *b, float *rx, float *rv)
{
    TVS_SYM(neighbours) f;
    int rows = b->n > 0 ? b->n * TVS_M : 0;
    f.n = b->n;
    f.ids = b->ids;
    f.rel_x = tvs_fl_in(rx, b->rel_x, rows);
    f.rel_v = tvs_fl_in(rv, b->rel_v, rows);
    f.initial = b->initial;
    return f;
}

/* the controller's float NAME_agent of the double agent a: xf, vf hold x, v */
static TVS_SYM(agent) tvs_fl_agent(const tvs_agent *a, float *xf, float *vf)
{
    TVS_SYM(agent) f;
    f.i = a->i;
    f.t = (float)a->t;
    f.x = tvs_fl_in(xf, a->x, TVS_M);
    f.v = tvs_fl_in(vf, a->v, TVS_M);
    return f;
}

static void tvs_fl_control_sums(TVS_FL_PD TVS_FL_ID const tvs_nbrs *nb, double *s, double *w)
{
    float rx[TVS_FL_ROWS], rv[TVS_FL_ROWS], sf[TVS_MM], wf[TVS_MM];
    TVS_SYM(neighbours) fnb;
    if (nb->n > TVS_N) {
        tvs_fl_nan(s, TVS_M);
        if (w) tvs_fl_nan(w, TVS_M);
        return;
    }
    fnb = tvs_fl_nbrs(nb, rx, rv);
    TVS_SYM(control_sums)(TVS_FL_PC TVS_FL_IC &fnb, sf, w ? wf : 0);
    tvs_fl_out(s, sf, TVS_M);
    tvs_fl_out(w, wf, TVS_M);
}

static void tvs_fl_control_assemble(const double *s, const double *w, const double *sigma,
                                    const double *phi, double alpha, double beta, double *u)
{
    float sf[TVS_MM], wf[TVS_MM], gf[TVS_MM], pf[TVS_MM], uf[TVS_MM];
    TVS_SYM(control_assemble)(tvs_fl_in(sf, s, TVS_M), tvs_fl_in(wf, w, TVS_M),
                              tvs_fl_in(gf, sigma, TVS_M), tvs_fl_in(pf, phi, TVS_M),
                              (float)alpha, (float)beta, uf);
    tvs_fl_out(u, uf, TVS_M);
}

#ifndef TVS_LAW   /* a law's loop calls NAME_control_law instead */
static void tvs_fl_control_gains(TVS_FL_PD const tvs_agent *ag, const tvs_nbrs *nb,
                                 double alpha, double beta, double *u)
{
    float xf[TVS_MM], vf[TVS_MM], rx[TVS_FL_ROWS], rv[TVS_FL_ROWS], uf[TVS_MM];
    TVS_SYM(agent) fag;
    TVS_SYM(neighbours) fnb;
    if (nb->n > TVS_N) {
        tvs_fl_nan(u, TVS_M);
        return;
    }
    fag = tvs_fl_agent(ag, xf, vf);
    fnb = tvs_fl_nbrs(nb, rx, rv);
    TVS_SYM(control_gains)(TVS_FL_PC &fag, &fnb, (float)alpha, (float)beta, uf);
    tvs_fl_out(u, uf, TVS_M);
}

static void tvs_fl_control(TVS_FL_PD const tvs_agent *ag, const tvs_nbrs *nb, double *u)
{
    float xf[TVS_MM], vf[TVS_MM], rx[TVS_FL_ROWS], rv[TVS_FL_ROWS], uf[TVS_MM];
    TVS_SYM(agent) fag;
    TVS_SYM(neighbours) fnb;
    if (nb->n > TVS_N) {
        tvs_fl_nan(u, TVS_M);
        return;
    }
    fag = tvs_fl_agent(ag, xf, vf);
    fnb = tvs_fl_nbrs(nb, rx, rv);
    TVS_SYM(control)(TVS_FL_PC &fag, &fnb, uf);
    tvs_fl_out(u, uf, TVS_M);
}

#endif

#ifdef TVS_LAW
static void tvs_fl_state_init(TVS_FL_PD int i, const double *x, double *z)
{
    float xf[TVS_MM], zf[TVS_FL_Z];
    TVS_SYM(state_init)(TVS_FL_PC i, tvs_fl_in(xf, x, TVS_M), zf);
    tvs_fl_out(z, zf, TVS_Z);
}

static void tvs_fl_control_law(TVS_FL_PD const tvs_agent *ag, const double *z,
                               const tvs_nbrs *nb, double alpha, double beta,
                               double *u, double *dz)
{
    float xf[TVS_MM], vf[TVS_MM], zf[TVS_FL_Z], rx[TVS_FL_ROWS], rv[TVS_FL_ROWS];
    float uf[TVS_MM], dzf[TVS_FL_Z];
#ifdef TVS_LAW_EST
    float ef[TVS_N * TVS_Q];
#endif
    TVS_SYM(agent) fag;
    TVS_SYM(neighbours) fnb;
    if (nb->n > TVS_N) {
        tvs_fl_nan(u, TVS_M);
        tvs_fl_nan(dz, TVS_Z);
        return;
    }
    fag = tvs_fl_agent(ag, xf, vf);
    fnb = tvs_fl_nbrs(nb, rx, rv);
#ifdef TVS_LAW_EST
    fnb.est = tvs_fl_in(ef, nb->est, nb->n > 0 ? nb->n * TVS_Q : 0);
#endif
    TVS_SYM(control_law)(TVS_FL_PC &fag, tvs_fl_in(zf, z, TVS_Z), &fnb, (float)alpha,
                         (float)beta, uf, dzf);
    tvs_fl_out(u, uf, TVS_M);
    tvs_fl_out(dz, dzf, TVS_Z);
}
#undef tvs_f_state_init
#undef tvs_f_control_law
#define tvs_f_state_init tvs_fl_state_init
#define tvs_f_control_law tvs_fl_control_law
#ifdef TVS_LAW_EST
/* the estimate yhat_i of the float controller, in double */
static void tvs_fl_estimate(TVS_FL_PD const tvs_agent *ag, const double *z, double *yhat)
{
    float xf[TVS_MM], vf[TVS_MM], zf[TVS_FL_Z], yf[TVS_Q];
    TVS_SYM(agent) fag = tvs_fl_agent(ag, xf, vf);
    TVS_SYM(estimate)(TVS_FL_PC &fag, tvs_fl_in(zf, z, TVS_Z), yf);
    tvs_fl_out(yhat, yf, TVS_Q);
}
#undef tvs_f_estimate
#define tvs_f_estimate tvs_fl_estimate
#endif
#endif

#undef tvs_f_grad
#undef tvs_f_phi
#undef tvs_f_S
#undef tvs_f_pot
#undef tvs_f_potgrad
#undef tvs_f_control_sums
#undef tvs_f_control_assemble
#define tvs_f_grad tvs_fl_grad
#define tvs_f_phi tvs_fl_phi
#define tvs_f_S tvs_fl_S
#define tvs_f_pot tvs_fl_pot
#define tvs_f_potgrad tvs_fl_potgrad
#define tvs_f_control_sums tvs_fl_control_sums
#define tvs_f_control_assemble tvs_fl_control_assemble
#ifndef TVS_LAW
#undef tvs_f_control
#undef tvs_f_control_gains
#define tvs_f_control tvs_fl_control
#define tvs_f_control_gains tvs_fl_control_gains
#endif

#endif /* TVS_FLOAT_SHIM_H */
