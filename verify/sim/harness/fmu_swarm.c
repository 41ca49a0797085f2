/*
 * The closed-loop swarm as an FMI 3.0 Co-Simulation model (verify/sim/fmu.py): the
 * hooks of codegen/fmu/frame/fmi3_frame.c on the harness's stepped run (sim.h:
 * tvs_start, tvs_step_to, tvs_observe), so an FMU run is tvs_run's time loop at the
 * spec's fixed step dt, the same steps in the same order as `tvswarm simulate`.
 *
 * Compiled with sim.c and the generated controller under the harness's flags
 * (-DTVS_NAME, -DTVS_UNAME, -DTVS_HEADER, the law's -D macros) and the generated
 * tvs_fmu_model.h (the variables; TVS_FMU_DT, TVS_FMU_T_END, TVS_FMU_INTEGRATOR; the
 * value references TVS_VR_*; tvs_fmu_read_params).  Parameters: every field of
 * NAME_params (gains, tau, R, d or d_ij, the law's epsilon and gamma, the cost
 * parameters) and the initial state; outputs: positions, velocities (single integrator:
 * the commanded u_i, as the harness records), x*(t), the centre error
 * ||(1/N) sum_i x_i - x*(t)|| and the least neighbour distance.
 *
 * x*(t) = argmin sum_i f_i(x, t) (Eq. xstar1) by Newton's method on sum_i grad f_i = 0
 * with the generated NAME_grad and NAME_hessian (the FMU's cost parameters), warm-started
 * from the previous communication point, with step halving on ||sum_i grad f_i||.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim.h"
#include "tvs_names.h"
typedef TVS_SYM(params) tvs_params;

#include "tvs_fmu_model.h"

typedef struct {
    void *state, *work;
    tvs_params prm;
    tvs_run_args a;
    tvs_records rec, obs;
    double rec_t[3], rec_x[3 * N_ * M_], rec_v[3 * N_ * M_];
    double obs_t, obs_x[N_ * M_], obs_v[N_ * M_], obs_min;
    double x0[N_ * M_], v0[N_ * M_], xstar[M_];
    int64_t nsteps;
} tvs_model;

size_t tvs_model_bytes(void) { return sizeof(tvs_model); }

void tvs_model_free(void *model)
{
    tvs_model *s = (tvs_model *)model;
    free(s->state);
    free(s->work);
    s->state = s->work = NULL;
}

/* x <- x + step for the Newton step of sum_i grad f_i (Gaussian elimination with
   partial pivoting on the M x M sum of Hessians); returns ||sum_i grad f_i||_2 at x */
static double grad_sum(const tvs_params *p, double t, const double *x, double *F, double *J)
{
    /* the kernels' real type (float for a -DNAME_FLOAT controller: x* is then found to
       float accuracy); the sums and the solve stay double */
    TVS_SYM(real) xr[M_], g[M_], H[M_ * M_];
    double norm = 0.0;
    int i, k;
    for (k = 0; k < M_; ++k) {
        F[k] = 0.0;
        xr[k] = (TVS_SYM(real))x[k];
    }
    if (J != NULL)
        for (k = 0; k < M_ * M_; ++k) J[k] = 0.0;
    for (i = 1; i <= N_; ++i) {
        TVS_SYM(grad)(p, i, (TVS_SYM(real))t, xr, g);
        for (k = 0; k < M_; ++k) F[k] += (double)g[k];
        if (J != NULL) {
            TVS_SYM(hessian)(p, i, (TVS_SYM(real))t, xr, H);
            for (k = 0; k < M_ * M_; ++k) J[k] += (double)H[k];
        }
    }
    for (k = 0; k < M_; ++k) norm += F[k] * F[k];
    return sqrt(norm);
}

static int solve(double *J, double *b)
{
    int r, c, k, piv;
    for (c = 0; c < M_; ++c) {
        piv = c;
        for (r = c + 1; r < M_; ++r)
            if (fabs(J[r * M_ + c]) > fabs(J[piv * M_ + c])) piv = r;
        if (!(J[piv * M_ + c] != 0.0)) return -1;
        if (piv != c) {
            for (k = 0; k < M_; ++k) {
                double q = J[c * M_ + k];
                J[c * M_ + k] = J[piv * M_ + k];
                J[piv * M_ + k] = q;
            }
            {
                double q = b[c];
                b[c] = b[piv];
                b[piv] = q;
            }
        }
        for (r = c + 1; r < M_; ++r) {
            double f = J[r * M_ + c] / J[c * M_ + c];
            for (k = c; k < M_; ++k) J[r * M_ + k] -= f * J[c * M_ + k];
            b[r] -= f * b[c];
        }
    }
    for (r = M_ - 1; r >= 0; --r) {
        for (k = r + 1; k < M_; ++k) b[r] -= J[r * M_ + k] * b[k];
        b[r] /= J[r * M_ + r];
    }
    return 0;
}

/* x*(t) from the warm start s->xstar (Newton, at most 100 steps) */
static void optimum(tvs_model *s, double t)
{
    double F[M_], J[M_ * M_], d[M_], y[M_], Fy[M_], res;
    int it, k, half;
    res = grad_sum(&s->prm, t, s->xstar, F, J);
    for (it = 0; it < 100 && res > 0.0; ++it) {
        double step = 0.0, scale = 0.0;
        for (k = 0; k < M_; ++k) d[k] = -F[k];
        if (solve(J, d) != 0) break;
        for (half = 0; half < 40; ++half) {
            double ry;
            for (k = 0; k < M_; ++k) y[k] = s->xstar[k] + d[k];
            ry = grad_sum(&s->prm, t, y, Fy, NULL);
            if (ry < res || half == 39) break;
            for (k = 0; k < M_; ++k) d[k] *= 0.5;
        }
        for (k = 0; k < M_; ++k) {
            step = fmax(step, fabs(d[k]));
            scale = fmax(scale, fabs(y[k]));
            s->xstar[k] = y[k];
        }
        res = grad_sum(&s->prm, t, s->xstar, F, J);
        if (step <= 1e-15 * (1.0 + scale)) break;
    }
}

/* the current state of the run into the outputs */
static int publish(tvs_model *s, double *f64)
{
    double c[M_], e = 0.0;
    int i, k, st = tvs_observe(s->state, &s->obs);
    optimum(s, s->obs_t);
    for (k = 0; k < M_; ++k) c[k] = 0.0;
    for (i = 0; i < N_; ++i)
        for (k = 0; k < M_; ++k) {
            f64[TVS_VR_X + i * M_ + k] = s->obs_x[i * M_ + k];
            f64[TVS_VR_V + i * M_ + k] = s->obs_v[i * M_ + k];
            c[k] += s->obs_x[i * M_ + k];
        }
    for (k = 0; k < M_; ++k) {
        double q = c[k] / N_ - s->xstar[k];
        f64[TVS_VR_XSTAR + k] = s->xstar[k];
        e += q * q;
    }
    f64[TVS_VR_CENTRE] = sqrt(e);
    f64[TVS_VR_MIN] = s->obs_min;
    return st;
}

static int failed(tvs_model *s, int rc, char *msg, size_t len)
{
    static const char *const what[] = {"ok", "collision", "an initial neighbour pair reached "
                                       "r >= R (edge lost)", "a non-finite value"};
    const tvs_records *r = &s->rec;
    if (rc > 0 && rc <= 3)
        snprintf(msg, len, "the run stopped at t = %.17g: %s (agents %lld, %lld; value "
                 "%.17g)", r->fail_time, what[rc], (long long)r->agent_a,
                 (long long)r->agent_b, r->fail_value);
    else
        snprintf(msg, len, "the harness refused the run (tvs_run error %d, sim.h; agents "
                 "%lld, %lld)", rc, (long long)r->agent_a, (long long)r->agent_b);
    return -1;
}

int tvs_model_start(void *model, double *f64, int32_t *i32, double start, double stop,
                    int stop_defined, char *msg, size_t len)
{
    tvs_model *s = (tvs_model *)model;
    int64_t npairs = (int64_t)N_ * (N_ - 1) / 2, bytes;
    int i, rc;
    (void)i32;
    if (start != 0.0) {
        snprintf(msg, len, "startTime = %.17g: the run starts at t = 0", start);
        return -1;
    }
    s->prm = TVS_SYM(params_default)();
    tvs_fmu_read_params(f64, &s->prm);
    for (i = 0; i < N_ * M_; ++i) {
        s->x0[i] = f64[TVS_VR_X0 + i];
        s->v0[i] = TVS_VR_V0 >= 0 ? f64[TVS_VR_V0 + i] : 0.0;
    }
    memset(&s->a, 0, sizeof s->a);
    s->a.n = N_;
    s->a.m = M_;
    s->a.dynamics = TVS_MAC(DYNAMICS);
    s->a.integrator = TVS_FMU_INTEGRATOR;
    s->a.x0 = s->x0;
    s->a.v0 = TVS_VR_V0 >= 0 ? s->v0 : NULL;
    s->a.t_end = stop_defined ? stop : TVS_FMU_T_END;
    s->a.dt = TVS_FMU_DT;
    s->nsteps = tvs_num_steps(s->a.t_end, s->a.dt);
    if (s->nsteps < 1) {
        snprintf(msg, len, "stopTime = %.17g: need a stop time > 0", s->a.t_end);
        return -1;
    }
    s->a.record_every = s->nsteps;
    s->a.R = s->prm.R;
    s->a.edge_cap = npairs < 1 ? 1 : npairs;
    s->a.params = &s->prm;
    bytes = tvs_work_size(&s->a);
    s->work = bytes > 0 ? malloc((size_t)bytes) : NULL;
    s->state = malloc((size_t)tvs_state_bytes());
    if (s->work == NULL || s->state == NULL) {
        snprintf(msg, len, "out of memory (%lld bytes of workspace)", (long long)bytes);
        return -1;
    }
    s->a.work = s->work;
    s->a.work_bytes = bytes;
    memset(&s->rec, 0, sizeof s->rec);
    s->rec.max_records = 3;
    s->rec.t = s->rec_t;
    s->rec.x = s->rec_x;
    s->rec.v = s->rec_v;
    memset(&s->obs, 0, sizeof s->obs);
    s->obs.max_records = 1;
    s->obs.t = &s->obs_t;
    s->obs.x = s->obs_x;
    s->obs.v = s->obs_v;
    s->obs.min_dist = &s->obs_min;
    for (i = 0; i < M_; ++i) s->xstar[i] = 0.0;
    rc = tvs_start(s->state, &s->a, &s->rec);
    if (rc != TVS_OK) return failed(s, rc, msg, len);
    publish(s, f64);
    return 0;
}

int tvs_model_update(void *model, double *f64, int32_t *i32, double t, char *msg, size_t len)
{
    (void)model;
    (void)f64;
    (void)i32;
    (void)t;
    (void)msg;
    (void)len;
    return 0; /* no inputs: the outputs change only in tvs_model_step */
}

int tvs_model_step(void *model, double *f64, int32_t *i32, double t, double h, char *msg,
                   size_t len)
{
    tvs_model *s = (tvs_model *)model;
    double target = t + h, q = target / s->a.dt;
    int64_t k = (int64_t)floor(q + 0.5);
    int rc;
    (void)i32;
    if (fabs(target - s->a.t_end) <= 1e-9 * s->a.dt) k = s->nsteps;
    else if (fabs(q - (double)k) > 1e-6 || k > s->nsteps) {
        snprintf(msg, len, "the communication point %.17g is not a multiple of the step "
                 "dt = %.17g within the stop time %.17g", target, s->a.dt, s->a.t_end);
        return -1;
    }
    rc = tvs_step_to(s->state, k);
    if (rc != TVS_OK) return failed(s, rc, msg, len);
    publish(s, f64);
    return 0;
}

#include "fmi3_frame.c"
