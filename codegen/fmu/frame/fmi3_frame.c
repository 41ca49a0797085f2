/*
 * tvswarm FMI 3.0 Co-Simulation frame: the fmi3* functions of an FMU whose model is
 * one of tvswarm's (codegen/fmu): the closed-loop swarm (verify/sim/fmu.py, on the
 * simulation harness's stepped run) or one agent's controller (codegen/fmu/
 * controller.py).  The model supplies tvs_fmu_model.h (generated: the variables, their
 * start values and causalities) and the hooks declared below; this file is the same for
 * every FMU.
 *
 * Variables are Float64 (value references 0 .. TVS_NF64-1) and Int32 (TVS_NF64 ..
 * TVS_NF64+TVS_NI32-1), all scalar.  Parameters (kind TVS_FIXED) are set before
 * fmi3ExitInitializationMode; inputs (TVS_INPUT) at any time; outputs are computed by the
 * model (tvs_model_update) when read after an input changed, and by tvs_model_step.
 * The functions of Model Exchange, Scheduled Execution, FMU states, clocks and the other
 * variable types are present (every FMI 3.0 function is exported) and answer fmi3Error
 * with a logged message.
 *
 * One translation unit with the model: the model's C file #includes this file last.
 *
 * The standard headers (fmi3Functions.h, fmi3FunctionTypes.h, fmi3PlatformTypes.h) are
 * the Modelica Association's FMI 3.0 headers, 2-Clause BSD (codegen/fmu/include/README).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "tvs_fmu_model.h"

/* variable kinds (tvs_fmu_kind) */
#define TVS_FIXED 1      /* parameter: set until fmi3ExitInitializationMode */
#define TVS_INPUT 2      /* input: set at any time */
#define TVS_OUTPUT 3
#define TVS_CONST 4      /* constant / structural: never set */
#define TVS_TIME 5       /* the independent variable: the current time */

/* the model's hooks (defined by the model's C file): ``model`` is tvs_model_bytes()
   zeroed bytes owned by the frame; msg receives a message on failure (0 / nonzero) */
size_t tvs_model_bytes(void);
int tvs_model_start(void *model, double *f64, int32_t *i32, double start, double stop,
                    int stop_defined, char *msg, size_t len);
int tvs_model_update(void *model, double *f64, int32_t *i32, double t, char *msg, size_t len);
int tvs_model_step(void *model, double *f64, int32_t *i32, double t, double h, char *msg,
                   size_t len);
void tvs_model_free(void *model);

enum { TVS_INSTANTIATED, TVS_INITIALIZING, TVS_STEPPING, TVS_TERMINATED };

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int logging, mode, dirty;
    double start, stop, time;
    int stop_defined;
    double f64[TVS_NF64 > 0 ? TVS_NF64 : 1];
    int32_t i32[TVS_NI32 > 0 ? TVS_NI32 : 1];
    void *model;
} tvs_fmu;

static void say(tvs_fmu *c, fmi3Status status, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    if (c == NULL || c->log == NULL || (!c->logging && status == fmi3OK)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->log(c->env, status, status == fmi3OK ? "logAll" : "logStatusError", buf);
}

static fmi3Status unsupported(fmi3Instance instance, const char *fn)
{
    say((tvs_fmu *)instance, fmi3Error, "%s: not supported by this tvswarm FMU (Co-Simulation, "
        "Float64 and Int32 variables only)", fn);
    return fmi3Error;
}

static void reset_values(tvs_fmu *c)
{
    int k;
    for (k = 0; k < TVS_NF64; ++k) c->f64[k] = tvs_fmu_f64_start[k];
    for (k = 0; k < TVS_NI32; ++k) c->i32[k] = tvs_fmu_i32_start[k];
    c->dirty = 1;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    (void)nCategories;
    (void)categories;
    if (instance == NULL) return fmi3Error;
    ((tvs_fmu *)instance)->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
    fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
    fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    tvs_fmu *c;
    (void)instanceName;
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (instantiationToken == NULL || strcmp(instantiationToken, TVS_FMU_TOKEN) != 0) {
        if (logMessage != NULL)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "instantiationToken does not match this FMU's " TVS_FMU_TOKEN);
        return NULL;
    }
    if (eventModeUsed) {
        if (logMessage != NULL)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "eventModeUsed: this FMU has no events");
        return NULL;
    }
    c = (tvs_fmu *)calloc(1, sizeof *c);
    if (c == NULL) return NULL;
    c->model = calloc(1, tvs_model_bytes());
    if (c->model == NULL) {
        free(c);
        return NULL;
    }
    c->env = instanceEnvironment;
    c->log = logMessage;
    c->logging = loggingOn;
    c->mode = TVS_INSTANTIATED;
    reset_values(c);
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
    fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
    fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    if (logMessage != NULL)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "this tvswarm FMU is Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
    fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return fmi3InstantiateModelExchange(instanceName, instantiationToken, resourcePath,
                                        visible, loggingOn, instanceEnvironment, logMessage);
}

void fmi3FreeInstance(fmi3Instance instance)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    if (c == NULL) return;
    tvs_model_free(c->model);
    free(c->model);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
    fmi3Float64 tolerance, fmi3Float64 startTime, fmi3Boolean stopTimeDefined,
    fmi3Float64 stopTime)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    (void)toleranceDefined;
    (void)tolerance;
    if (c == NULL || c->mode != TVS_INSTANTIATED) return fmi3Error;
    c->start = c->time = startTime;
    c->stop = stopTime;
    c->stop_defined = stopTimeDefined;
    c->mode = TVS_INITIALIZING;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    char msg[400] = "";
    if (c == NULL || c->mode != TVS_INITIALIZING) return fmi3Error;
    if (tvs_model_start(c->model, c->f64, c->i32, c->start, c->stop, c->stop_defined, msg,
                        sizeof msg) != 0) {
        say(c, fmi3Error, "fmi3ExitInitializationMode: %s", msg);
        return fmi3Error;
    }
    c->dirty = 0;
    c->mode = TVS_STEPPING;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterEventMode"); }

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    if (c == NULL) return fmi3Error;
    c->mode = TVS_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    if (c == NULL) return fmi3Error;
    tvs_model_free(c->model);
    memset(c->model, 0, tvs_model_bytes());
    reset_values(c);
    c->mode = TVS_INSTANTIATED;
    return fmi3OK;
}

/* the current outputs: recomputed after an input changed (stepping mode) */
static fmi3Status refresh(tvs_fmu *c)
{
    char msg[400] = "";
    if (c->mode != TVS_STEPPING || !c->dirty) return fmi3OK;
    if (tvs_model_update(c->model, c->f64, c->i32, c->time, msg, sizeof msg) != 0) {
        say(c, fmi3Error, "outputs at t = %g: %s", c->time, msg);
        return fmi3Error;
    }
    c->dirty = 0;
    return fmi3OK;
}

/* the check of one value reference of a get (set: the kind allows it now) */
static int vr_ok(tvs_fmu *c, fmi3ValueReference vr, size_t lo, size_t n, int set)
{
    int kind;
    if (vr < lo || vr >= lo + n) {
        say(c, fmi3Error, "value reference %u is not a %s variable of this FMU", (unsigned)vr,
            lo == 0 ? "Float64" : "Int32");
        return 0;
    }
    if (!set) return 1;
    kind = tvs_fmu_kind[vr];
    if (kind == TVS_INPUT || (kind == TVS_FIXED && c->mode != TVS_STEPPING &&
                              c->mode != TVS_TERMINATED))
        return 1;
    say(c, fmi3Error, "value reference %u (%s) cannot be set %s", (unsigned)vr,
        tvs_fmu_name[vr], kind == TVS_FIXED ? "after initialization (a fixed parameter)"
                                            : "(not a parameter or input)");
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    size_t k;
    if (c == NULL || nValues < nValueReferences || refresh(c) != fmi3OK) return fmi3Error;
    for (k = 0; k < nValueReferences; ++k) {
        if (!vr_ok(c, valueReferences[k], 0, TVS_NF64, 0)) return fmi3Error;
        values[k] = tvs_fmu_kind[valueReferences[k]] == TVS_TIME ? c->time
                                                              : c->f64[valueReferences[k]];
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    size_t k;
    if (c == NULL || nValues < nValueReferences) return fmi3Error;
    for (k = 0; k < nValueReferences; ++k)
        if (!vr_ok(c, valueReferences[k], 0, TVS_NF64, 1)) return fmi3Error;
    for (k = 0; k < nValueReferences; ++k) c->f64[valueReferences[k]] = values[k];
    c->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    size_t k;
    if (c == NULL || nValues < nValueReferences || refresh(c) != fmi3OK) return fmi3Error;
    for (k = 0; k < nValueReferences; ++k) {
        if (!vr_ok(c, valueReferences[k], TVS_NF64, TVS_NI32, 0)) return fmi3Error;
        values[k] = c->i32[valueReferences[k] - TVS_NF64];
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    size_t k;
    if (c == NULL || nValues < nValueReferences) return fmi3Error;
    for (k = 0; k < nValueReferences; ++k)
        if (!vr_ok(c, valueReferences[k], TVS_NF64, TVS_NI32, 1)) return fmi3Error;
    for (k = 0; k < nValueReferences; ++k) c->i32[valueReferences[k] - TVS_NF64] = values[k];
    c->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    tvs_fmu *c = (tvs_fmu *)instance;
    char msg[400] = "";
    (void)noSetFMUStatePriorToCurrentPoint;
    if (eventHandlingNeeded != NULL) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL) *terminateSimulation = fmi3False;
    if (earlyReturn != NULL) *earlyReturn = fmi3False;
    if (c == NULL || c->mode != TVS_STEPPING) return fmi3Error;
    if (lastSuccessfulTime != NULL) *lastSuccessfulTime = c->time;
    if (refresh(c) != fmi3OK) return fmi3Error;
    if (tvs_model_step(c->model, c->f64, c->i32, currentCommunicationPoint,
                       communicationStepSize, msg, sizeof msg) != 0) {
        say(c, fmi3Error, "fmi3DoStep(%g, %g): %s", currentCommunicationPoint,
            communicationStepSize, msg);
        if (terminateSimulation != NULL) *terminateSimulation = fmi3True;
        return fmi3Error;
    }
    c->time = currentCommunicationPoint + communicationStepSize;
    c->dirty = 0;
    if (lastSuccessfulTime != NULL) *lastSuccessfulTime = c->time;
    return fmi3OK;
}

/* --- every other function of FMI 3.0: present, unsupported ----------------------- */

#define TVS_NO_ACCESS(fn, T, Q)                                                          \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference valueReferences[],   \
                  size_t nValueReferences, Q T values[], size_t nValues)               \
    {                                                                                   \
        (void)valueReferences;                                                          \
        (void)nValueReferences;                                                         \
        (void)values;                                                                   \
        (void)nValues;                                                                  \
        return unsupported(instance, #fn);                                              \
    }
#define TVS_NOTHING /* an empty qualifier */
TVS_NO_ACCESS(fmi3GetFloat32, fmi3Float32, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetInt8, fmi3Int8, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetUInt8, fmi3UInt8, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetInt16, fmi3Int16, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetUInt16, fmi3UInt16, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetUInt32, fmi3UInt32, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetInt64, fmi3Int64, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetUInt64, fmi3UInt64, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetBoolean, fmi3Boolean, TVS_NOTHING)
TVS_NO_ACCESS(fmi3GetString, fmi3String, TVS_NOTHING)
TVS_NO_ACCESS(fmi3SetFloat32, fmi3Float32, const)
TVS_NO_ACCESS(fmi3SetInt8, fmi3Int8, const)
TVS_NO_ACCESS(fmi3SetUInt8, fmi3UInt8, const)
TVS_NO_ACCESS(fmi3SetInt16, fmi3Int16, const)
TVS_NO_ACCESS(fmi3SetUInt16, fmi3UInt16, const)
TVS_NO_ACCESS(fmi3SetUInt32, fmi3UInt32, const)
TVS_NO_ACCESS(fmi3SetInt64, fmi3Int64, const)
TVS_NO_ACCESS(fmi3SetUInt64, fmi3UInt64, const)
TVS_NO_ACCESS(fmi3SetBoolean, fmi3Boolean, const)
TVS_NO_ACCESS(fmi3SetString, fmi3String, const)

#include "fmi3_unsupported.c"
