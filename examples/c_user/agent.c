/* A complete user program: one embedded agent's control step with the generated
 * paper_single controller (Eq. usingleswarm).
 *
 *   tvswarm codegen examples/paper_single.toml -o build/paper_single
 *   make -C build/paper_single                       # builds libpaper_single.a
 *   cc -std=c99 -O2 -Ibuild/paper_single examples/c_user/agent.c \
 *      -Lbuild/paper_single -lpaper_single -lm -o agent
 *   ./agent
 *
 * Agent 3 sits at x = (0.2, -1.0) at t = 1.5 and senses two neighbours: agent 1 at
 * relative position x_3 - x_1 = (1.0, 0.5), a neighbour since t = 0, and agent 5 at
 * x_3 - x_5 = (-2.0, 0.3), which came within R later.  It prints u_3 and phi_3. */
#include <stdio.h>
#include "paper_single.h"

int main(void) {
    const double x[paper_single_M] = {0.2, -1.0};
    const double rel_x[2 * paper_single_M] = {1.0, 0.5, -2.0, 0.3};
    const int initial[2] = {1, 0};
    double u[paper_single_M], phi[paper_single_M];
    paper_single_control(3, 1.5, x, NULL, 2, rel_x, NULL, initial, u);
    paper_single_phi(3, 1.5, x, NULL, phi);
    printf("u = %.17g %.17g\n", u[0], u[1]);
    printf("phi = %.17g %.17g\n", phi[0], phi[1]);
    return 0;
}
