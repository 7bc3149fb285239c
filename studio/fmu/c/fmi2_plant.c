/* FMI 2.0 Model Exchange + Co-Simulation wrapper of the multirotor plant (plant.c).
 *
 * All variables are Reals kept in r[NVR] at their value reference; config.h (generated
 * from the design by the studio) gives N_ROTORS, NVR, the group offsets VR_* and the
 * start values. Co-Simulation sub-steps each communication step with classical RK4 at
 * the parameter internal_step (a last, shorter step takes any remainder).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "plant.h"
#include "start_values.h"

typedef enum {
    MODE_INSTANTIATED, MODE_INIT, MODE_EVENT, MODE_CONTINUOUS, MODE_STEP, MODE_TERMINATED,
    MODE_ERROR
} Mode;

typedef struct {
    double r[NVR];
    double time;
    int mode;
} Snapshot;

/* dirty bits: which calculated groups are out of date */
#define DIRTY_EULER 1
#define DIRTY_WRENCH 2
#define DIRTY_DER 4
#define DIRTY_ALL 7

typedef struct {
    Snapshot s;
    fmi2Type type;
    int logging;
    int dirty;
    char name[128];
    fmi2CallbackFunctions cb;
    PlantParams P;
} Instance;

static void logf_(Instance *c, fmi2Status status, const char *category, const char *fmt, ...) {
    char buffer[512];
    va_list ap;
    if (!c || !c->cb.logger) return;
    if (status == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buffer, sizeof buffer, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", buffer);
}

static void *alloc_(Instance *c, size_t n, size_t size) {
    if (c && c->cb.allocateMemory) return c->cb.allocateMemory(n, size);
    return calloc(n, size);
}

static void free_(Instance *c, void *p) {
    if (c && c->cb.freeMemory) c->cb.freeMemory(p);
    else free(p);
}

static fmi2Status fail(Instance *c, const char *fmt, const char *what) {
    logf_(c, fmi2Error, "logStatusError", fmt, what);
    return fmi2Error;
}

/* Build the plant parameters from r; returns 0 (and logs) when a value is not usable. */
static int load_params(Instance *c) {
    const double *r = c->s.r;
    PlantParams *P = &c->P;
    int i, k;
    P->mass = r[VR_MASS];
    for (k = 0; k < 9; ++k) P->J[k] = r[VR_INERTIA + k];
    P->gravity = r[VR_GRAVITY];
    for (k = 0; k < 3; ++k) P->cog[k] = r[VR_COG + k];
    P->b = r[VR_ROTOR_MODEL + 0];
    P->d = r[VR_ROTOR_MODEL + 1];
    P->omega_max = r[VR_ROTOR_MODEL + 2];
    P->time_constant = r[VR_ROTOR_MODEL + 3];
    P->rotor_inertia = r[VR_ROTOR_MODEL + 4];
    for (i = 0; i < N_ROTORS; ++i) {
        for (k = 0; k < 3; ++k) {
            P->pos[i][k] = r[VR_ROTOR_POS + 3 * i + k];
            P->axis[i][k] = r[VR_ROTOR_AXIS + 3 * i + k];
        }
        P->spin[i] = r[VR_ROTOR_SPIN + i];
    }
    for (k = 0; k < VR_CMD; ++k) {
        if (!isfinite(r[k])) {
            fail(c, "parameter %s is not finite", VARIABLE_NAMES[k]);
            return 0;
        }
    }
    if (!(P->mass > 0)) { fail(c, "%s must be > 0", "mass"); return 0; }
    if (!(P->time_constant > 0)) { fail(c, "%s must be > 0", "time_constant"); return 0; }
    if (!(P->omega_max > 0)) { fail(c, "%s must be > 0", "omega_max"); return 0; }
    if (!(r[VR_STEP] > 0)) { fail(c, "%s must be > 0", "internal_step"); return 0; }
    if (!plant_prepare(P)) { fail(c, "%s is singular", "the inertia J"); return 0; }
    return 1;
}

static void initial_state(Instance *c) {
    double *r = c->s.r;
    plant_initial_state(r + VR_INIT, r + VR_INIT + 3, r + VR_INIT + 6, r + VR_INIT + 9,
                        r + VR_INIT + 12, r + VR_STATE);
    c->dirty = DIRTY_ALL;
}

/* Bring the calculated group holding value reference vr up to date (Euler angles, rotor
 * wrench or derivatives, from the current state and inputs). */
static void update_for(Instance *c, fmi2ValueReference vr) {
    double *r = c->s.r;
    if (vr >= VR_DER) {
        if (c->dirty & DIRTY_DER)
            plant_derivative(&c->P, r + VR_STATE, r + VR_CMD, r + VR_DIST, r + VR_DER);
        c->dirty &= ~DIRTY_DER;
    } else if (vr >= VR_WRENCH) {
        if (c->dirty & DIRTY_WRENCH) plant_wrench(&c->P, r + VR_STATE, r + VR_WRENCH);
        c->dirty &= ~DIRTY_WRENCH;
    } else if (vr >= VR_EULER) {
        if (c->dirty & DIRTY_EULER) plant_euler(r + VR_STATE, r + VR_EULER);
        c->dirty &= ~DIRTY_EULER;
    }
}

#define INSTANCE(fn)                                               \
    Instance *c = (Instance *)comp;                                \
    if (!c) return fmi2Error;                                      \
    if (c->s.mode == MODE_ERROR) return fail(c, "%s called after an error", fn)

/* ---------------------------------------------------------------- common */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[]) {
    (void)n; (void)categories;
    if (!comp) return fmi2Error;
    ((Instance *)comp)->logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance tmp, *c;
    (void)location; (void)visible;
    memset(&tmp, 0, sizeof tmp);
    if (functions) tmp.cb = *functions;
    snprintf(tmp.name, sizeof tmp.name, "%s", instanceName ? instanceName : "plant");
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        tmp.logging = 1;
        logf_(&tmp, fmi2Error, "logStatusError", "GUID %s does not match " MODEL_GUID,
              guid ? guid : "(null)");
        return NULL;
    }
    c = (Instance *)alloc_(&tmp, 1, sizeof(Instance));
    if (!c) return NULL;
    *c = tmp;
    c->type = fmuType;
    c->logging = loggingOn ? 1 : 0;
    memcpy(c->s.r, START_VALUES, sizeof c->s.r);
    c->s.mode = MODE_INSTANTIATED;
    c->dirty = DIRTY_ALL;
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!c) return;
    free_(c, c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    INSTANCE("fmi2SetupExperiment");
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    c->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    INSTANCE("fmi2EnterInitializationMode");
    c->s.mode = MODE_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    INSTANCE("fmi2ExitInitializationMode");
    if (!load_params(c)) { c->s.mode = MODE_ERROR; return fmi2Error; }
    initial_state(c);
    c->s.mode = c->type == fmi2CoSimulation ? MODE_STEP : MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    INSTANCE("fmi2Terminate");
    c->s.mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    memcpy(c->s.r, START_VALUES, sizeof c->s.r);
    c->s.time = 0.0;
    c->s.mode = MODE_INSTANTIATED;
    c->dirty = DIRTY_ALL;
    return fmi2OK;
}

/* ---------------------------------------------------------------- get / set */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    size_t i;
    INSTANCE("fmi2GetReal");
    if (nvr == 0) return fmi2OK;
    if (c->s.mode == MODE_INSTANTIATED || c->s.mode == MODE_INIT) {
        if (!load_params(c)) return fmi2Error;
        initial_state(c);
    }
    for (i = 0; i < nvr; ++i) {
        if (vr[i] >= NVR) return fail(c, "fmi2GetReal: %s", "unknown value reference");
        if (c->dirty) update_for(c, vr[i]);
        value[i] = c->s.r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    size_t i;
    INSTANCE("fmi2SetReal");
    for (i = 0; i < nvr; ++i) {
        fmi2ValueReference v = vr[i];
        if (v >= VR_STATE) return fail(c, "fmi2SetReal: %s", "only parameters and inputs can be set");
        if (v < VR_CMD && c->s.mode != MODE_INSTANTIATED && c->s.mode != MODE_INIT)
            return fail(c, "fmi2SetReal: %s", "parameters are fixed after initialization");
        c->s.r[v] = value[i];
    }
    c->dirty = DIRTY_ALL;
    return fmi2OK;
}

static fmi2Status no_variables(Instance *c, size_t nvr, const char *fn) {
    return nvr == 0 ? fmi2OK : fail(c, "%s: this FMU has only Real variables", fn);
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    INSTANCE("fmi2GetInteger"); (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2GetInteger");
}
fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    INSTANCE("fmi2GetBoolean"); (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2GetBoolean");
}
fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    INSTANCE("fmi2GetString"); (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2GetString");
}
fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    INSTANCE("fmi2SetInteger"); (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2SetInteger");
}
fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    INSTANCE("fmi2SetBoolean"); (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2SetBoolean");
}
fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    INSTANCE("fmi2SetString"); (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2SetString");
}

/* ---------------------------------------------------------------- FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    INSTANCE("fmi2GetFMUstate");
    if (!*state) *state = alloc_(c, 1, sizeof(Snapshot));
    if (!*state) return fail(c, "%s", "out of memory");
    memcpy(*state, &c->s, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    INSTANCE("fmi2SetFMUstate");
    if (!state) return fail(c, "%s", "fmi2SetFMUstate: null state");
    memcpy(&c->s, state, sizeof(Snapshot));
    c->dirty = DIRTY_ALL;
    if (c->s.mode != MODE_INSTANTIATED && c->s.mode != MODE_INIT && !load_params(c))
        return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    INSTANCE("fmi2FreeFMUstate");
    if (state && *state) { free_(c, *state); *state = NULL; }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    INSTANCE("fmi2SerializedFMUstateSize"); (void)state;
    *size = sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    INSTANCE("fmi2SerializeFMUstate");
    if (!state || size < sizeof(Snapshot)) return fail(c, "%s", "fmi2SerializeFMUstate: bad size");
    memcpy(bytes, state, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    INSTANCE("fmi2DeSerializeFMUstate");
    if (size != sizeof(Snapshot)) return fail(c, "%s", "fmi2DeSerializeFMUstate: bad size");
    if (!*state) *state = alloc_(c, 1, sizeof(Snapshot));
    if (!*state) return fail(c, "%s", "out of memory");
    memcpy(*state, bytes, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[]) {
    INSTANCE("fmi2GetDirectionalDerivative");
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    return fail(c, "%s", "directional derivatives are not provided (providesDirectionalDerivative=false)");
}

/* ---------------------------------------------------------------- Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    INSTANCE("fmi2EnterEventMode");
    c->s.mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    INSTANCE("fmi2NewDiscreteStates");
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    INSTANCE("fmi2EnterContinuousTimeMode");
    c->s.mode = MODE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    INSTANCE("fmi2CompletedIntegratorStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) {
    INSTANCE("fmi2SetTime");
    c->s.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    INSTANCE("fmi2SetContinuousStates");
    if (nx != PLANT_NX) return fail(c, "fmi2SetContinuousStates: %s", "wrong number of states");
    memcpy(c->s.r + VR_STATE, x, PLANT_NX * sizeof(double));
    c->dirty = DIRTY_ALL;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real derivatives[], size_t nx) {
    INSTANCE("fmi2GetDerivatives");
    if (nx != PLANT_NX) return fail(c, "fmi2GetDerivatives: %s", "wrong number of states");
    update_for(c, VR_DER);
    memcpy(derivatives, c->s.r + VR_DER, PLANT_NX * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real indicators[], size_t ni) {
    INSTANCE("fmi2GetEventIndicators"); (void)indicators;
    return ni == 0 ? fmi2OK : fail(c, "%s", "this FMU has no event indicators");
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    INSTANCE("fmi2GetContinuousStates");
    if (nx != PLANT_NX) return fail(c, "fmi2GetContinuousStates: %s", "wrong number of states");
    memcpy(x, c->s.r + VR_STATE, PLANT_NX * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real nominal[], size_t nx) {
    size_t i;
    INSTANCE("fmi2GetNominalsOfContinuousStates");
    for (i = 0; i < nx; ++i) nominal[i] = i >= 13 ? (c->P.omega_max > 0 ? c->P.omega_max : 1.0) : 1.0;
    return fmi2OK;
}

/* ---------------------------------------------------------------- Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    INSTANCE("fmi2SetRealInputDerivatives"); (void)vr; (void)nvr; (void)order; (void)value;
    return fail(c, "%s", "inputs are held over a step (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[]) {
    INSTANCE("fmi2GetRealOutputDerivatives"); (void)vr; (void)nvr; (void)order; (void)value;
    return fail(c, "%s", "output derivatives are not provided (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    double *r, h, *x;
    long steps, k;
    INSTANCE("fmi2DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c->s.mode != MODE_STEP) return fail(c, "%s", "fmi2DoStep outside step mode");
    if (communicationStepSize < 0) return fail(c, "%s", "negative communication step size");
    r = c->s.r;
    x = r + VR_STATE;
    h = r[VR_STEP];
    steps = (long)floor(communicationStepSize / h + 1e-9);
    for (k = 0; k < steps; ++k) plant_rk4_step(&c->P, x, r + VR_CMD, r + VR_DIST, h);
    h = communicationStepSize - (double)steps * h;
    if (h > 1e-9 * r[VR_STEP]) plant_rk4_step(&c->P, x, r + VR_CMD, r + VR_DIST, h);
    c->s.time = currentCommunicationPoint + communicationStepSize;
    c->dirty = DIRTY_ALL;
    for (k = 0; k < PLANT_NX; ++k) {
        if (!isfinite(x[k])) {
            c->s.mode = MODE_ERROR;
            logf_(c, fmi2Error, "logStatusError", "state diverged (not finite) at t = %g", c->s.time);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    INSTANCE("fmi2CancelStep");
    return fail(c, "%s", "fmi2DoStep always completes synchronously; nothing to cancel");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    INSTANCE("fmi2GetStatus");
    if (s != fmi2DoStepStatus) return fmi2Discard;
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    INSTANCE("fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = c->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    INSTANCE("fmi2GetIntegerStatus"); (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    INSTANCE("fmi2GetBooleanStatus");
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    INSTANCE("fmi2GetStringStatus"); (void)s; (void)value;
    return fmi2Discard;
}
