/* The tuning workflow for cost parameters: examples/weighted_params.toml declares a
 * per-agent weight w and the frequency omega in [parameters]; they are fields of
 * weighted_params_params, changed at run time without regenerating.
 *
 *   tvswarm codegen examples/weighted_params.toml -o build/weighted_params
 *   make -C build/weighted_params
 *   cc -std=c99 -O2 -Ibuild/weighted_params examples/c_user/weights/tune_weights.c \
 *      -Lbuild/weighted_params -lweighted_params -lm -o tune && ./tune
 *
 * (A folder of its own: the C files directly in examples/c_user make one program,
 * agent.c, which tests/test_arm.py also cross-compiles.)  Agent 3 at x = (0.2, -1.0),
 * t = 1.5: grad f_3 with the spec's w_3 and with w_3 doubled, phi_3 with the spec's
 * omega and with omega = 0.3. */
#include <stdio.h>
#include "weighted_params.h"

int main(void) {
    const weighted_params_real x[WEIGHTED_PARAMS_M] = {0.2, -1.0};
    weighted_params_real g[WEIGHTED_PARAMS_M], phi[WEIGHTED_PARAMS_M];
    weighted_params_params p = weighted_params_params_default();

    weighted_params_grad(&p, 3, 1.5, x, g);
    printf("grad = %.17g %.17g\n", g[0], g[1]);
    p.w[3 - 1] *= 2.0;                  /* agent 3's weight, at run time */
    weighted_params_grad(&p, 3, 1.5, x, g);
    printf("grad(2 w_3) = %.17g %.17g\n", g[0], g[1]);
    weighted_params_phi(&p, 3, 1.5, x, NULL, phi);
    printf("phi = %.17g %.17g\n", phi[0], phi[1]);
    p.omega = 0.3;
    weighted_params_phi(&p, 3, 1.5, x, NULL, phi);
    printf("phi(omega=0.3) = %.17g %.17g\n", phi[0], phi[1]);
    return 0;
}
