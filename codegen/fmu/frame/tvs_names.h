/*
 * The generated controller's names in an FMU model's C file (fmu_controller.c, and the
 * harness's fmu_swarm.c): compiled with -DTVS_NAME=NAME -DTVS_UNAME=<NAME upper-cased>
 * -DTVS_HEADER='"NAME.h"', as the simulation harness is (verify/sim/harness/sim.c).
 */
#ifndef TVS_NAMES_H
#define TVS_NAMES_H
#include TVS_HEADER
#define TVS_CAT_(a, b) a##_##b
#define TVS_CAT(a, b) TVS_CAT_(a, b)
#define TVS_SYM(suffix) TVS_CAT(TVS_NAME, suffix)   /* functions and types: name_x */
#define TVS_MAC(suffix) TVS_CAT(TVS_UNAME, suffix)  /* macros: NAME_X */
#define N_ TVS_MAC(N)
#define M_ TVS_MAC(M)
#endif
