/*
 * One agent's controller as an FMI 3.0 Co-Simulation model (codegen/fmu/controller.py):
 * the hooks of fmi3_frame.c on the generated C API.  Inputs: the agent's own state
 * (x, v), the neighbour count n and the padded neighbour rows (id j, x_i - x_j,
 * v_i - v_j, initial flag); parameters: the agent index i and every field of
 * NAME_params; outputs: u_i (and the law state z_i).  u_i has direct feedthrough: it is
 * recomputed from the current inputs whenever they change.  A law with state
 * (-DTVS_LAW: NAME_control_law) integrates z_i over a communication step by explicit
 * Euler with the inputs held, z += h dz (the harness's scheme); the paper's law calls
 * NAME_control.
 *
 * Compiled with -DTVS_NAME=NAME -DTVS_UNAME=<NAME upper-cased> -DTVS_HEADER='"NAME.h"'
 * and the generated tvs_fmu_model.h (TVS_VR_* value references, tvs_fmu_read_params).
 */
#include <stdio.h>
#include <string.h>

#include "tvs_names.h"
#define NMAX_ (N_ > 1 ? N_ - 1 : 1)
#ifdef TVS_LAW
#define Z_ TVS_MAC(LAW_STATE)
#else
#define Z_ 0
#endif

#include "tvs_fmu_model.h"

#ifdef TVS_LAW_EST
#define Q_ TVS_MAC(EST_DIM)
#else
#define Q_ 1
#endif

/* the controller's real type: double, or float for a controller compiled with
   -DNAME_FLOAT (--scalar float); the FMU's variables stay Float64 and are converted
   at the call, as on an agent whose float controller reads double sensors */
typedef TVS_SYM(real) tvs_r;

typedef struct {
    TVS_SYM(params) prm;
    int i;
    tvs_r z[Z_ > 0 ? Z_ : 1], dz[Z_ > 0 ? Z_ : 1];
    tvs_r x[M_], v[M_], rel_x[NMAX_ * M_], rel_v[NMAX_ * M_], est[NMAX_ * Q_], yhat[Q_];
    int ids[NMAX_], initial[NMAX_];
} tvs_model;

static void tvs_in(tvs_r *dst, const double *src, int count)
{
    int k;
    for (k = 0; k < count; ++k) dst[k] = (tvs_r)src[k];
}

static void tvs_out(double *dst, const tvs_r *src, int count)
{
    int k;
    for (k = 0; k < count; ++k) dst[k] = (double)src[k];
}

size_t tvs_model_bytes(void) { return sizeof(tvs_model); }

void tvs_model_free(void *model) { (void)model; }

/* u_i (and dz_i/dt) at t from the current inputs */
int tvs_model_update(void *model, double *f64, int32_t *i32, double t, char *msg, size_t len)
{
    tvs_model *s = (tvs_model *)model;
    TVS_SYM(agent) ag;
    TVS_SYM(neighbours) nb;
    tvs_r u[M_];
    int k, n = i32[TVS_VR_N - TVS_NF64];
    if (n < 0 || n > NMAX_) {
        snprintf(msg, len, "n = %d: the neighbour count must be in 0..%d", n, NMAX_);
        return -1;
    }
    tvs_in(s->rel_x, &f64[TVS_VR_REL_X], NMAX_ * M_);
    tvs_in(s->rel_v, &f64[TVS_VR_REL_V], NMAX_ * M_);
    tvs_in(s->x, &f64[TVS_VR_X], M_);
    tvs_in(s->v, &f64[TVS_VR_V], M_);
    for (k = 0; k < NMAX_; ++k) {
        s->ids[k] = i32[TVS_VR_IDS - TVS_NF64 + k];
        s->initial[k] = i32[TVS_VR_INITIAL - TVS_NF64 + k] != 0;
        if (k < n && (s->ids[k] < 1 || s->ids[k] > N_ || s->ids[k] == s->i)) {
            snprintf(msg, len, "nb[%d].id = %d: a neighbour's agent index must be in 1..%d "
                     "and not i = %d", k + 1, s->ids[k], N_, s->i);
            return -1;
        }
    }
    ag.i = s->i;
    ag.t = (tvs_r)t;
    ag.x = s->x;
    ag.v = s->v;
    nb.n = n;
    nb.ids = s->ids;
    nb.rel_x = s->rel_x;
    nb.rel_v = s->rel_v;
    nb.initial = s->initial;
#ifdef TVS_LAW_EST
    tvs_in(s->est, &f64[TVS_VR_EST], NMAX_ * Q_);
    nb.est = s->est;             /* the neighbours' estimates, row k = yhat_j */
    TVS_SYM(estimate)(&s->prm, &ag, s->z, s->yhat);
    tvs_out(&f64[TVS_VR_YHAT], s->yhat, Q_);
#endif
#ifdef TVS_LAW
    TVS_SYM(control_law)(&s->prm, &ag, s->z, &nb, s->prm.alpha, s->prm.beta, u, s->dz);
    tvs_out(&f64[TVS_VR_Z], s->z, Z_);
#else
    TVS_SYM(control)(&s->prm, &ag, &nb, u);
#endif
    tvs_out(&f64[TVS_VR_U], u, M_);
    return 0;
}

int tvs_model_start(void *model, double *f64, int32_t *i32, double start, double stop,
                    int stop_defined, char *msg, size_t len)
{
    tvs_model *s = (tvs_model *)model;
    (void)stop;
    (void)stop_defined;
    s->i = i32[TVS_VR_I - TVS_NF64];
    if (s->i < 1 || s->i > N_) {
        snprintf(msg, len, "i = %d: the agent index must be in 1..%d", s->i, N_);
        return -1;
    }
    s->prm = TVS_SYM(params_default)();
    tvs_fmu_read_params(f64, &s->prm);
#ifdef TVS_LAW
    tvs_in(s->x, &f64[TVS_VR_X], M_);
    TVS_SYM(state_init)(&s->prm, s->i, s->x, s->z);
#endif
    return tvs_model_update(model, f64, i32, start, msg, len);
}

int tvs_model_step(void *model, double *f64, int32_t *i32, double t, double h, char *msg,
                   size_t len)
{
#ifdef TVS_LAW
    tvs_model *s = (tvs_model *)model;
    int k;
    for (k = 0; k < Z_; ++k) s->z[k] += (tvs_r)h * s->dz[k];
#endif
    return tvs_model_update(model, f64, i32, t + h, msg, len);
}

#include "fmi3_frame.c"
