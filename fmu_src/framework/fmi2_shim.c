/* FMI 2.0 co-simulation shim: maps the fmi2* API onto the version-agnostic core. */
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_core.h"

typedef struct {
    fmi2CallbackFunctions callbacks;
} Fmi2Environment;

/* Keeps the importer's callbacks next to the instance without the core knowing FMI 2 types. */
typedef struct {
    ModelInstance *inst;
    Fmi2Environment env;
} Fmi2Component;

static void fmi2_log(ModelInstance *inst, Status status, const char *category, const char *message) {
    Fmi2Environment *env = inst->environment;
    if (env && env->callbacks.logger)
        env->callbacks.logger(env->callbacks.componentEnvironment, inst->instance_name,
                              (fmi2Status)status, category, "%s", message);
}

#define MASK_ALL (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_TERMINATED | MODE_ERROR)

/* Every entry point starts here: a NULL instance is refused rather than dereferenced. */
#define ENTER(c, name, modes)                                                                    \
    if (!(c)) return fmi2Error;                                                                  \
    ModelInstance *inst = ((Fmi2Component *)(c))->inst;                                          \
    if (!core_allowed(inst, name, (modes))) return fmi2Error

static fmi2Status unsupported(fmi2Component c, const char *name) {
    if (!c) return fmi2Error;
    log_error(((Fmi2Component *)c)->inst, "%s is not supported by this FMU.", name);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    ENTER(c, "fmi2SetDebugLogging", MASK_ALL);
    inst->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    const char *name = instanceName ? instanceName : "";
    if (!functions || !functions->logger) return NULL;
    /* Models with continuous states (MODEL_NX > 0) serve Model Exchange from the same binary. */
    if (fmuType != fmi2CoSimulation && !(MODEL_NX > 0 && fmuType == fmi2ModelExchange)) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          MODEL_NX > 0 ? "%s supports co-simulation and model exchange only."
                                       : "%s supports only co-simulation.", MODEL_NAME);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "The GUID '%s' does not match this binary's '%s'.",
                          fmuGUID ? fmuGUID : "(null)", INSTANTIATION_TOKEN);
        return NULL;
    }
    Fmi2Component *comp = calloc(1, sizeof *comp);
    if (!comp) return NULL;
    comp->env.callbacks = *functions;
    comp->inst = core_instantiate(name, loggingOn, fmi2_log, &comp->env);
    if (!comp->inst) {
        free(comp);
        return NULL;
    }
    comp->inst->model_exchange = fmuType == fmi2ModelExchange;
    return comp;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    core_free(((Fmi2Component *)c)->inst);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    ENTER(c, "fmi2SetupExperiment", MODE_INSTANTIATED);
    if (core_check_experiment(inst, "fmi2SetupExperiment", startTime, stopTimeDefined != fmi2False,
                              stopTime) >= ST_ERROR)
        return fmi2Error;
    inst->start_time = inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ENTER(c, "fmi2EnterInitializationMode", MODE_INSTANTIATED);
    return (fmi2Status)core_enter_initialization(inst, inst->start_time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ENTER(c, "fmi2ExitInitializationMode", MODE_INITIALIZATION);
    return (fmi2Status)core_exit_initialization(inst);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ENTER(c, "fmi2Terminate", MODE_STEP | MODE_ERROR);
    return (fmi2Status)core_terminate(inst);
}

fmi2Status fmi2Reset(fmi2Component c) {
    ENTER(c, "fmi2Reset", MASK_ALL);
    return (fmi2Status)core_reset(inst);
}

/* The array getters stop at the first failing element: the core has logged it. */
#define ARRAY_ACCESS(call)                                                                       \
    if (nvr > 0 && (!vr || !value)) {                                                            \
        log_error(inst, "NULL array passed with nvr = %zu.", nvr);                               \
        return fmi2Error;                                                                        \
    }                                                                                            \
    for (size_t i = 0; i < nvr; i++) {                                                           \
        Status s = (call);                                                                       \
        if (s >= ST_ERROR) return (fmi2Status)s;                                                 \
    }                                                                                            \
    return fmi2OK

/* The array setters are all or nothing: every element is checked before any is applied, so a
 * call that fails on one element leaves all variables as they were. */
#define ARRAY_SET(check, apply)                                                                  \
    if (nvr > 0 && (!vr || !value)) {                                                            \
        log_error(inst, "NULL array passed with nvr = %zu.", nvr);                               \
        return fmi2Error;                                                                        \
    }                                                                                            \
    for (size_t i = 0; i < nvr; i++)                                                             \
        if ((check) >= ST_ERROR) return fmi2Error;                                               \
    for (size_t i = 0; i < nvr; i++) {                                                           \
        Status s = (apply);                                                                      \
        if (s >= ST_ERROR) return (fmi2Status)s;                                                 \
    }                                                                                            \
    return fmi2OK

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    ENTER(c, "fmi2GetReal", MASK_ALL);
    ARRAY_ACCESS(core_get_real(inst, "fmi2GetReal", vr[i], &value[i]));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    ENTER(c, "fmi2GetInteger", MASK_ALL);
    ARRAY_ACCESS(core_get_integer(inst, "fmi2GetInteger", vr[i], (int32_t *)&value[i]));
}

static Status get_boolean2(ModelInstance *inst, fmi2ValueReference vr, fmi2Boolean *value) {
    bool b = false;
    Status s = core_get_boolean(inst, "fmi2GetBoolean", vr, &b);
    *value = b ? fmi2True : fmi2False;
    return s;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    ENTER(c, "fmi2GetBoolean", MASK_ALL);
    ARRAY_ACCESS(get_boolean2(inst, vr[i], &value[i]));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    ENTER(c, "fmi2GetString", MASK_ALL);
    ARRAY_ACCESS(core_get_string(inst, "fmi2GetString", vr[i], &value[i]));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    ENTER(c, "fmi2SetReal", MASK_ALL);
    ARRAY_SET(core_check_real(inst, "fmi2SetReal", vr[i], value[i]),
              core_set_real(inst, "fmi2SetReal", vr[i], value[i]));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    ENTER(c, "fmi2SetInteger", MASK_ALL);
    ARRAY_SET(core_check_integer(inst, "fmi2SetInteger", vr[i], value[i]),
              core_set_integer(inst, "fmi2SetInteger", vr[i], value[i]));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    ENTER(c, "fmi2SetBoolean", MASK_ALL);
    ARRAY_SET(core_check_boolean(inst, "fmi2SetBoolean", vr[i], value[i] != fmi2False),
              core_set_boolean(inst, "fmi2SetBoolean", vr[i], value[i] != fmi2False));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    ENTER(c, "fmi2SetString", MASK_ALL);
    ARRAY_SET(core_check_string(inst, "fmi2SetString", vr[i], value[i]),
              core_set_string(inst, "fmi2SetString", vr[i], value[i]));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(c, "fmi2DoStep", MODE_STEP);
    return (fmi2Status)core_do_step(inst, currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStatus");
}

/* fmi2Get<T>Status: no asynchronous doStep, so there is no status to ask for. */
#define UNSUPPORTED_STATUS(T)                                                                    \
    fmi2Status fmi2Get##T##Status(fmi2Component c, const fmi2StatusKind s, fmi2##T *value) {    \
        (void)s;                                                                                 \
        (void)value;                                                                             \
        return unsupported(c, "fmi2Get" #T "Status");                                            \
    }
UNSUPPORTED_STATUS(Real)
UNSUPPORTED_STATUS(Integer)
UNSUPPORTED_STATUS(Boolean)
UNSUPPORTED_STATUS(String)

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

/* FMU state: the core owns the state and its image; an fmi2FMUstate is a CoreState. */
#define STATE_ENTER(c)                                                                           \
    if (!(c)) return fmi2Error;                                                                  \
    ModelInstance *inst = ((Fmi2Component *)(c))->inst

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    STATE_ENTER(c);
    return (fmi2Status)core_get_state(inst, "fmi2GetFMUstate", (CoreState **)state);
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    STATE_ENTER(c);
    return (fmi2Status)core_set_state(inst, "fmi2SetFMUstate", state);
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    STATE_ENTER(c);
    return (fmi2Status)core_free_state(inst, "fmi2FreeFMUstate", (CoreState **)state);
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    STATE_ENTER(c);
    return (fmi2Status)core_state_size(inst, "fmi2SerializedFMUstateSize", state, size);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    STATE_ENTER(c);
    return (fmi2Status)core_serialize_state(inst, "fmi2SerializeFMUstate", state,
                                            (unsigned char *)bytes, size);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    STATE_ENTER(c);
    return (fmi2Status)core_deserialize_state(inst, "fmi2DeSerializeFMUstate",
                                              (const unsigned char *)bytes, size,
                                              (CoreState **)state);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown;
    (void)nUnknown;
    (void)vKnown;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

#if MODEL_NX > 0
/* ---- Model Exchange (fmu_me.c) ----------------------------------------------------------- */

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    ENTER(c, "fmi2SetTime", MASK_ALL);
    return (fmi2Status)core_me_set_time(inst, "fmi2SetTime", time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    ENTER(c, "fmi2SetContinuousStates", MASK_ALL);
    return (fmi2Status)core_me_set_states(inst, "fmi2SetContinuousStates", x, nx);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    ENTER(c, "fmi2GetContinuousStates", MASK_ALL);
    return (fmi2Status)core_me_get_states(inst, "fmi2GetContinuousStates", x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    ENTER(c, "fmi2GetDerivatives", MASK_ALL);
    return (fmi2Status)core_me_get_derivatives(inst, "fmi2GetDerivatives", derivatives, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    ENTER(c, "fmi2GetNominalsOfContinuousStates", MASK_ALL);
    return (fmi2Status)core_me_get_nominals(inst, "fmi2GetNominalsOfContinuousStates", x_nominal, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    ENTER(c, "fmi2GetEventIndicators", MASK_ALL);
    return (fmi2Status)core_me_check_event_indicators(inst, "fmi2GetEventIndicators", ni);
}

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ENTER(c, "fmi2EnterEventMode", MASK_ALL);
    return (fmi2Status)core_me_enter_event_mode(inst, "fmi2EnterEventMode");
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    ENTER(c, "fmi2NewDiscreteStates", MASK_ALL);
    if (!eventInfo) {
        log_error(inst, "fmi2NewDiscreteStates: NULL eventInfo passed.");
        return fmi2Error;
    }
    bool next_defined = false;
    double next_time = 0.0;
    Status s = core_me_update_discrete_states(inst, "fmi2NewDiscreteStates", &next_defined,
                                              &next_time);
    if (s >= ST_ERROR) return (fmi2Status)s;
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = next_defined ? fmi2True : fmi2False;
    eventInfo->nextEventTime = next_time;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ENTER(c, "fmi2EnterContinuousTimeMode", MASK_ALL);
    return (fmi2Status)core_me_enter_continuous_time_mode(inst, "fmi2EnterContinuousTimeMode");
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(c, "fmi2CompletedIntegratorStep", MASK_ALL);
    if (!enterEventMode || !terminateSimulation) {
        log_error(inst, "fmi2CompletedIntegratorStep: NULL argument passed.");
        return fmi2Error;
    }
    Status s = core_me_completed_integrator_step(inst, "fmi2CompletedIntegratorStep");
    if (s >= ST_ERROR) return (fmi2Status)s;
    *enterEventMode = fmi2False; /* no step events: every event is a time event */
    *terminateSimulation = fmi2False;
    return fmi2OK;
}
#endif
