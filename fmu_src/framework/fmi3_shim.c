/* FMI 3.0 co-simulation shim: maps the fmi3* API onto the version-agnostic core. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_core.h"

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
} Fmi3Environment;

typedef struct {
    ModelInstance *inst;
    Fmi3Environment env;
} Fmi3Component;

static void fmi3_log(ModelInstance *inst, Status status, const char *category, const char *message) {
    Fmi3Environment *env = inst->environment;
    if (env && env->log_message) env->log_message(env->environment, (fmi3Status)status, category, message);
}

#define MASK_ALL (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_TERMINATED | MODE_ERROR)

#define ENTER(c, name, modes)                                                                    \
    if (!(c)) return fmi3Error;                                                                  \
    ModelInstance *inst = ((Fmi3Component *)(c))->inst;                                          \
    if (!core_allowed(inst, name, (modes))) return fmi3Error

static fmi3Status unsupported(fmi3Instance c, const char *name) {
    if (!c) return fmi3Error;
    log_error(((Fmi3Component *)c)->inst, "%s is not supported by this FMU.", name);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    ENTER(c, "fmi3SetDebugLogging", MASK_ALL);
    inst->logging_on = loggingOn;
    return fmi3OK;
}

static fmi3Instance new_component(fmi3String instanceName, fmi3String instantiationToken,
                                  fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                  fmi3LogMessageCallback logMessage, bool model_exchange);

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath;
    (void)visible;
    (void)eventModeUsed;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    return new_component(instanceName, instantiationToken, loggingOn, instanceEnvironment,
                         logMessage, false);
}

/* One instance of either interface (model_exchange), once the token matches this binary. */
static fmi3Instance new_component(fmi3String instanceName, fmi3String instantiationToken,
                                  fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                  fmi3LogMessageCallback logMessage, bool model_exchange) {
    if (!instantiationToken || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "The instantiation token does not match this binary.");
        return NULL;
    }
    Fmi3Component *comp = calloc(1, sizeof *comp);
    if (!comp) return NULL;
    comp->env.environment = instanceEnvironment;
    comp->env.log_message = logMessage;
    comp->inst = core_instantiate(instanceName, loggingOn, fmi3_log, &comp->env);
    if (!comp->inst) {
        free(comp);
        return NULL;
    }
    comp->inst->model_exchange = model_exchange;
    return comp;
}

static fmi3Instance refuse_interface(fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                     const char *interface_name) {
    char message[160];
    snprintf(message, sizeof message, "%s implements %s, not %s.", MODEL_NAME,
             MODEL_NX > 0 ? "co-simulation and model exchange" : "co-simulation only",
             interface_name);
    if (log) log(env, fmi3Error, "logStatusError", message);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
#if MODEL_NX > 0 /* the same binary serves Model Exchange (fmu_me.c) */
    return new_component(instanceName, instantiationToken, loggingOn, instanceEnvironment,
                         logMessage, true);
#else
    (void)instanceName;
    (void)instantiationToken;
    (void)loggingOn;
    return refuse_interface(instanceEnvironment, logMessage, "model exchange");
#endif
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return refuse_interface(instanceEnvironment, logMessage, "scheduled execution");
}

void fmi3FreeInstance(fmi3Instance c) {
    if (!c) return;
    core_free(((Fmi3Component *)c)->inst);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    ENTER(c, "fmi3EnterInitializationMode", MODE_INSTANTIATED);
    if (core_check_experiment(inst, "fmi3EnterInitializationMode", startTime,
                              stopTimeDefined != fmi3False, stopTime) >= ST_ERROR)
        return fmi3Error;
    return (fmi3Status)core_enter_initialization(inst, startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    ENTER(c, "fmi3ExitInitializationMode", MODE_INITIALIZATION);
    return (fmi3Status)core_exit_initialization(inst);
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    ENTER(c, "fmi3Terminate", MODE_STEP | MODE_ERROR);
    return (fmi3Status)core_terminate(inst);
}

fmi3Status fmi3Reset(fmi3Instance c) {
    ENTER(c, "fmi3Reset", MASK_ALL);
    return (fmi3Status)core_reset(inst);
}

/* The checks of every array getter and setter. All variables are scalars, so nValues must
 * equal nValueReferences. */
#define CHECK_ARRAYS(name)                                                                       \
    if (nValues != nValueReferences) {                                                           \
        log_error(inst, "%s: nValues = %zu differs from nValueReferences = %zu (all variables "   \
                  "are scalars).", name, nValues, nValueReferences);                             \
        return fmi3Error;                                                                        \
    }                                                                                            \
    if (nValueReferences > 0 && (!valueReferences || !values)) {                                 \
        log_error(inst, "%s: NULL array passed.", name);                                         \
        return fmi3Error;                                                                        \
    }

/* fmi3Get<T> and fmi3Set<T> on the core's accessors of `kind` (core_get_<kind>,
 * core_check_<kind>, core_set_<kind>), whose C types are fmi3's. A getter stops at the first
 * failing element (the core has logged it); a setter is all or nothing: every element is checked
 * before any is applied, so a call that fails on one element leaves all variables as they were. */
#define GET_SET(T, kind)                                                                         \
    fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference valueReferences[],           \
                          size_t nValueReferences, fmi3##T values[], size_t nValues) {           \
        ENTER(c, "fmi3Get" #T, MASK_ALL);                                                        \
        CHECK_ARRAYS("fmi3Get" #T);                                                              \
        for (size_t i = 0; i < nValueReferences; i++) {                                          \
            Status s = core_get_##kind(inst, "fmi3Get" #T, valueReferences[i], &values[i]);      \
            if (s >= ST_ERROR) return (fmi3Status)s;                                             \
        }                                                                                        \
        return fmi3OK;                                                                           \
    }                                                                                            \
    fmi3Status fmi3Set##T(fmi3Instance c, const fmi3ValueReference valueReferences[],           \
                          size_t nValueReferences, const fmi3##T values[], size_t nValues) {     \
        ENTER(c, "fmi3Set" #T, MASK_ALL);                                                        \
        CHECK_ARRAYS("fmi3Set" #T);                                                              \
        for (size_t i = 0; i < nValueReferences; i++)                                            \
            if (core_check_##kind(inst, "fmi3Set" #T, valueReferences[i], values[i]) >= ST_ERROR) \
                return fmi3Error;                                                                \
        for (size_t i = 0; i < nValueReferences; i++) {                                          \
            Status s = core_set_##kind(inst, "fmi3Set" #T, valueReferences[i], values[i]);       \
            if (s >= ST_ERROR) return (fmi3Status)s;                                             \
        }                                                                                        \
        return fmi3OK;                                                                           \
    }

GET_SET(Float64, real)
GET_SET(Int32, integer)
GET_SET(Boolean, boolean)
GET_SET(String, string)

/* No variable has these types: any value reference is an error, an empty request is fine. */
#define NO_VARIABLES_OF_TYPE(T)                                                                  \
    fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference valueReferences[],            \
                          size_t nValueReferences, fmi3##T values[], size_t nValues) {           \
        (void)valueReferences;                                                                   \
        (void)values;                                                                            \
        (void)nValues;                                                                           \
        ENTER(c, "fmi3Get" #T, MASK_ALL);                                                        \
        if (nValueReferences == 0) return fmi3OK;                                                \
        log_error(inst, "fmi3Get" #T ": this FMU has no variables of type " #T ".");             \
        return fmi3Error;                                                                        \
    }                                                                                            \
    fmi3Status fmi3Set##T(fmi3Instance c, const fmi3ValueReference valueReferences[],            \
                          size_t nValueReferences, const fmi3##T values[], size_t nValues) {     \
        (void)valueReferences;                                                                   \
        (void)values;                                                                            \
        (void)nValues;                                                                           \
        ENTER(c, "fmi3Set" #T, MASK_ALL);                                                        \
        if (nValueReferences == 0) return fmi3OK;                                                \
        log_error(inst, "fmi3Set" #T ": this FMU has no variables of type " #T ".");             \
        return fmi3Error;                                                                        \
    }

NO_VARIABLES_OF_TYPE(Float32)
NO_VARIABLES_OF_TYPE(Int8)
NO_VARIABLES_OF_TYPE(UInt8)
NO_VARIABLES_OF_TYPE(Int16)
NO_VARIABLES_OF_TYPE(UInt16)
NO_VARIABLES_OF_TYPE(UInt32)
NO_VARIABLES_OF_TYPE(Int64)
NO_VARIABLES_OF_TYPE(UInt64)

fmi3Status fmi3EnterStepMode(fmi3Instance c) { return unsupported(c, "fmi3EnterStepMode"); }

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    ENTER(c, "fmi3DoStep", MODE_STEP);
    Status s = core_do_step(inst, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->time;
    return (fmi3Status)s;
}

/* ---- everything below belongs to interfaces or capabilities this FMU does not declare ---- */
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) { return unsupported(c, "fmi3GetBinary"); }
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    return unsupported(c, "fmi3SetBinary");
}
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    return unsupported(c, "fmi3GetClock");
}
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    return unsupported(c, "fmi3SetClock");
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    return unsupported(c, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    return unsupported(c, "fmi3GetVariableDependencies");
}
/* FMU state: the core owns the state and its image; an fmi3FMUState is a CoreState. */
#define STATE_ENTER(c)                                                                           \
    if (!(c)) return fmi3Error;                                                                  \
    ModelInstance *inst = ((Fmi3Component *)(c))->inst

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState) {
    STATE_ENTER(c);
    return (fmi3Status)core_get_state(inst, "fmi3GetFMUState", (CoreState **)FMUState);
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState) {
    STATE_ENTER(c);
    return (fmi3Status)core_set_state(inst, "fmi3SetFMUState", FMUState);
}
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState) {
    STATE_ENTER(c);
    return (fmi3Status)core_free_state(inst, "fmi3FreeFMUState", (CoreState **)FMUState);
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size) {
    STATE_ENTER(c);
    return (fmi3Status)core_state_size(inst, "fmi3SerializedFMUStateSize", FMUState, size);
}
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    STATE_ENTER(c);
    return (fmi3Status)core_serialize_state(inst, "fmi3SerializeFMUState", FMUState,
                                            serializedState, size);
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    STATE_ENTER(c);
    return (fmi3Status)core_deserialize_state(inst, "fmi3DeserializeFMUState", serializedState,
                                              size, (CoreState **)FMUState);
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    return unsupported(c, "fmi3GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    return unsupported(c, "fmi3GetAdjointDerivative");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterConfigurationMode");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    return unsupported(c, "fmi3ExitConfigurationMode");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    return unsupported(c, "fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    return unsupported(c, "fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    return unsupported(c, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    return unsupported(c, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    return unsupported(c, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    return unsupported(c, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    return unsupported(c, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    return unsupported(c, "fmi3SetShiftFraction");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    return unsupported(c, "fmi3EvaluateDiscreteStates");
}
#if MODEL_NX > 0
/* ---- Model Exchange (fmu_me.c) ----------------------------------------------------------- */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    ENTER(c, "fmi3UpdateDiscreteStates", MASK_ALL);
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged ||
        !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime) {
        log_error(inst, "fmi3UpdateDiscreteStates: NULL argument passed.");
        return fmi3Error;
    }
    bool next_defined = false;
    double next_time = 0.0;
    Status s = core_me_update_discrete_states(inst, "fmi3UpdateDiscreteStates", &next_defined,
                                              &next_time);
    if (s >= ST_ERROR) return (fmi3Status)s;
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = next_defined ? fmi3True : fmi3False;
    *nextEventTime = next_time;
    return fmi3OK;
}
fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    ENTER(c, "fmi3EnterEventMode", MASK_ALL);
    return (fmi3Status)core_me_enter_event_mode(inst, "fmi3EnterEventMode");
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    ENTER(c, "fmi3EnterContinuousTimeMode", MASK_ALL);
    return (fmi3Status)core_me_enter_continuous_time_mode(inst, "fmi3EnterContinuousTimeMode");
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    ENTER(c, "fmi3CompletedIntegratorStep", MASK_ALL);
    if (!enterEventMode || !terminateSimulation) {
        log_error(inst, "fmi3CompletedIntegratorStep: NULL argument passed.");
        return fmi3Error;
    }
    Status s = core_me_completed_integrator_step(inst, "fmi3CompletedIntegratorStep");
    if (s >= ST_ERROR) return (fmi3Status)s;
    *enterEventMode = fmi3False; /* no step events: every event is a time event */
    *terminateSimulation = fmi3False;
    return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) {
    ENTER(c, "fmi3SetTime", MASK_ALL);
    return (fmi3Status)core_me_set_time(inst, "fmi3SetTime", time);
}
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    ENTER(c, "fmi3SetContinuousStates", MASK_ALL);
    return (fmi3Status)core_me_set_states(inst, "fmi3SetContinuousStates", continuousStates,
                                          nContinuousStates);
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    ENTER(c, "fmi3GetContinuousStateDerivatives", MASK_ALL);
    return (fmi3Status)core_me_get_derivatives(inst, "fmi3GetContinuousStateDerivatives",
                                               derivatives, nContinuousStates);
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    ENTER(c, "fmi3GetEventIndicators", MASK_ALL);
    return (fmi3Status)core_me_check_event_indicators(inst, "fmi3GetEventIndicators",
                                                      nEventIndicators);
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    ENTER(c, "fmi3GetContinuousStates", MASK_ALL);
    return (fmi3Status)core_me_get_states(inst, "fmi3GetContinuousStates", continuousStates,
                                          nContinuousStates);
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    ENTER(c, "fmi3GetNominalsOfContinuousStates", MASK_ALL);
    return (fmi3Status)core_me_get_nominals(inst, "fmi3GetNominalsOfContinuousStates", nominals,
                                            nContinuousStates);
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *nEventIndicators) {
    ENTER(c, "fmi3GetNumberOfEventIndicators", MASK_ALL);
    if (!nEventIndicators) {
        log_error(inst, "fmi3GetNumberOfEventIndicators: NULL argument passed.");
        return fmi3Error;
    }
    *nEventIndicators = 0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *nContinuousStates) {
    ENTER(c, "fmi3GetNumberOfContinuousStates", MASK_ALL);
    if (!nContinuousStates) {
        log_error(inst, "fmi3GetNumberOfContinuousStates: NULL argument passed.");
        return fmi3Error;
    }
    *nContinuousStates = MODEL_NX;
    return fmi3OK;
}
#else
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    return unsupported(c, "fmi3UpdateDiscreteStates");
}
fmi3Status fmi3EnterEventMode(fmi3Instance c) { return unsupported(c, "fmi3EnterEventMode"); }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    return unsupported(c, "fmi3EnterContinuousTimeMode");
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    return unsupported(c, "fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) { return unsupported(c, "fmi3SetTime"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    return unsupported(c, "fmi3SetContinuousStates");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    return unsupported(c, "fmi3GetContinuousStateDerivatives");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    return unsupported(c, "fmi3GetEventIndicators");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    return unsupported(c, "fmi3GetContinuousStates");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    return unsupported(c, "fmi3GetNominalsOfContinuousStates");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *nEventIndicators) {
    return unsupported(c, "fmi3GetNumberOfEventIndicators");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *nContinuousStates) {
    return unsupported(c, "fmi3GetNumberOfContinuousStates");
}
#endif
fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    return unsupported(c, "fmi3GetOutputDerivatives");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    return unsupported(c, "fmi3ActivateModelPartition");
}

#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
