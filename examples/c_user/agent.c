/* A complete user program: one embedded agent's control step with the generated
 * paper_single controller (Eq. usingleswarm), and the tuning workflow: the spec's
 * constants are run-time parameters (paper_single_params), so beta and tau change
 * without regenerating.
 *
 *   tvswarm codegen examples/paper_single.toml -o build/paper_single
 *   make -C build/paper_single                       # builds libpaper_single.a
 *   cc -std=c99 -O2 -Ibuild/paper_single examples/c_user/agent.c \
 *      -Lbuild/paper_single -lpaper_single -lm -o agent
 *   ./agent
 *
 * Agent 3 sits at x = (0.2, -1.0) at t = 1.5 and senses two neighbours: agent 1 at
 * relative position x_3 - x_1 = (1.0, 0.5), a neighbour since t = 0, and agent 5 at
 * x_3 - x_5 = (-2.0, 0.3), which came within R later.  It prints u_3 and phi_3 with
 * the spec's values, then u_3 with beta = 3 and phi_3 with tau = 2 (tuned at run
 * time).  Its reals are paper_single_real: double, or float when this file and the
 * library are both compiled with -DPAPER_SINGLE_FLOAT (tvswarm codegen --scalar float
 * writes that into the Makefile). */
#include <stdio.h>
#include "paper_single.h"

int main(void) {
    const paper_single_real x[PAPER_SINGLE_M] = {0.2, -1.0};
    const paper_single_real rel_x[2 * PAPER_SINGLE_M] = {1.0, 0.5, -2.0, 0.3};
    const int initial[2] = {1, 0};
    const int nbr[2] = {1, 5};          /* the neighbours' agent indices j (for d_ij) */
    paper_single_real u[PAPER_SINGLE_M], phi[PAPER_SINGLE_M];
    paper_single_params p = paper_single_params_default();   /* the spec's values */
    paper_single_agent me;              /* agent 3 at t = 1.5 (v: unused, single integrator) */
    paper_single_neighbours nb;         /* its two neighbour rows */
    me.i = 3;
    me.t = 1.5;
    me.x = x;
    me.v = NULL;
    nb.n = 2;
    nb.ids = nbr;
    nb.rel_x = rel_x;
    nb.rel_v = NULL;                    /* unused by the single integrator */
    nb.initial = initial;

    paper_single_control(&p, &me, &nb, u);
    paper_single_phi(&p, 3, 1.5, x, NULL, phi);
    printf("u = %.17g %.17g\n", u[0], u[1]);
    printf("phi = %.17g %.17g\n", phi[0], phi[1]);

    p.beta = 3.0;                       /* tuning on the robot: no regeneration */
    paper_single_control(&p, &me, &nb, u);
    printf("u(beta=3) = %.17g %.17g\n", u[0], u[1]);
    p.tau = 2.0;
    paper_single_phi(&p, 3, 1.5, x, NULL, phi);
    printf("phi(tau=2) = %.17g %.17g\n", phi[0], phi[1]);
    return 0;
}
