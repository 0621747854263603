/* Model Exchange core, version-agnostic: compiled into the FMUs of models with continuous
 * states (MODEL_NX > 0) only, next to fmu_core.c, whose state machine and checked variable
 * access it reuses. The importer owns time and the states; the FMU gives derivatives and time
 * events. After initialization the instance is in MODE_STEP, with inst->event_mode telling
 * Event Mode from Continuous-Time Mode. */
#include "fmu_core.h"

static bool is_me(ModelInstance *inst, const char *function) {
    if (inst->model_exchange) return true;
    log_error(inst, "%s: this instance was instantiated for co-simulation, which has no %s.",
              function, function);
    return false;
}

/* After initialization, in Event Mode (event) and/or Continuous-Time Mode (continuous). */
static bool me_allowed(ModelInstance *inst, const char *function, bool event, bool continuous) {
    if (!is_me(inst, function)) return false;
    if (!core_allowed(inst, function, MODE_STEP)) return false;
    if (inst->event_mode ? event : continuous) return true;
    log_error(inst, "%s must not be called in %s.", function,
              inst->event_mode ? "Event Mode" : "Continuous-Time Mode");
    return false;
}

static bool check_nx(ModelInstance *inst, const char *function, const void *array, size_t nx) {
    if (nx != MODEL_NX) {
        log_error(inst, "%s: %s has %d continuous states, not %zu.", function, MODEL_NAME,
                  MODEL_NX, nx);
        return false;
    }
    if (!array) {
        log_error(inst, "%s: NULL array passed.", function);
        return false;
    }
    return true;
}

static double *state_field(ModelInstance *inst, size_t i) {
    return (double *)((char *)&inst->data + MODEL_VARS[MODEL_STATE_VRS[i]].offset);
}

Status core_me_set_time(ModelInstance *inst, const char *function, double time) {
    if (!me_allowed(inst, function, true, true)) return ST_ERROR;
    if (!(fabs(time) <= TIME_HORIZON)) {
        log_error(inst, "%s: the time %g is outside the time horizon [-%g, %g] s.", function, time,
                  TIME_HORIZON, TIME_HORIZON);
        return ST_ERROR;
    }
    inst->time = time;
    inst->values_stale = true;
    return ST_OK;
}

Status core_me_set_states(ModelInstance *inst, const char *function, const double x[], size_t nx) {
    if (!me_allowed(inst, function, false, true) || !check_nx(inst, function, x, nx))
        return ST_ERROR;
    for (size_t i = 0; i < nx; i++) /* all or nothing, as the variable setters */
        if (!isfinite(x[i])) {
            log_error(inst, "%s: the state %s = %g is not finite; no state was set.", function,
                      MODEL_VARS[MODEL_STATE_VRS[i]].name, x[i]);
            return ST_ERROR;
        }
    for (size_t i = 0; i < nx; i++) *state_field(inst, i) = x[i];
    inst->values_stale = true;
    return ST_OK;
}

/* Reads through the checked getters: they compute (and check) what is stale. */
static Status get_all(ModelInstance *inst, const char *function, const uint32_t vrs[], double out[],
                      size_t nx) {
    for (size_t i = 0; i < nx; i++) {
        Status s = core_get_real(inst, function, vrs[i], &out[i]);
        if (s >= ST_ERROR) return s;
    }
    return ST_OK;
}

Status core_me_get_states(ModelInstance *inst, const char *function, double x[], size_t nx) {
    if (!is_me(inst, function) || !check_nx(inst, function, x, nx)) return ST_ERROR;
    return get_all(inst, function, MODEL_STATE_VRS, x, nx);
}

Status core_me_get_derivatives(ModelInstance *inst, const char *function, double dx[], size_t nx) {
    if (!is_me(inst, function) || !check_nx(inst, function, dx, nx)) return ST_ERROR;
    return get_all(inst, function, MODEL_DERIVATIVE_VRS, dx, nx);
}

Status core_me_get_nominals(ModelInstance *inst, const char *function, double nominals[], size_t nx) {
    if (!is_me(inst, function) || !check_nx(inst, function, nominals, nx)) return ST_ERROR;
    for (size_t i = 0; i < nx; i++) nominals[i] = 1.0; /* metres and radians of order one */
    return ST_OK;
}

Status core_me_check_event_indicators(ModelInstance *inst, const char *function, size_t nz) {
    if (!is_me(inst, function)) return ST_ERROR;
    if (nz != 0) {
        log_error(inst, "%s: %s has no event indicators (its events are time events), not %zu.",
                  function, MODEL_NAME, nz);
        return ST_ERROR;
    }
    return ST_OK;
}

Status core_me_enter_event_mode(ModelInstance *inst, const char *function) {
    if (!me_allowed(inst, function, true, true)) return ST_ERROR;
    inst->event_mode = true;
    return ST_OK;
}

Status core_me_enter_continuous_time_mode(ModelInstance *inst, const char *function) {
    if (!me_allowed(inst, function, true, false)) return ST_ERROR;
    inst->event_mode = false;
    return ST_OK;
}

Status core_me_update_discrete_states(ModelInstance *inst, const char *function,
                                      bool *next_defined, double *next_time) {
    if (!me_allowed(inst, function, true, false)) return ST_ERROR;
    Status s = model_event_update(inst);
    if (s >= ST_ERROR) {
        inst->mode = MODE_ERROR;
        return s;
    }
    inst->values_stale = true;
    double next = model_next_time_event(inst);
    *next_defined = isfinite(next);
    *next_time = *next_defined ? next : 0.0;
    return ST_OK;
}

Status core_me_completed_integrator_step(ModelInstance *inst, const char *function) {
    return me_allowed(inst, function, false, true) ? ST_OK : ST_ERROR;
}
