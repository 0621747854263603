/* FMI-version-agnostic core: state machine, checked variable access, logging. */
#include "fmu_core.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *mode_name(Mode mode) {
    switch (mode) {
    case MODE_INSTANTIATED: return "Instantiated";
    case MODE_INITIALIZATION: return "Initialization Mode";
    case MODE_STEP: return "Step Mode";
    case MODE_TERMINATED: return "Terminated";
    case MODE_ERROR: return "Error";
    }
    return "unknown";
}

void fmu_log(ModelInstance *inst, Status status, const char *category, const char *format, ...) {
    if (!inst || !inst->log) return;
    if (status < ST_ERROR && !inst->logging_on) return;
    char message[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    inst->log(inst, status, category, message);
}

bool core_allowed(ModelInstance *inst, const char *function, unsigned allowed_modes) {
    if (inst->mode & allowed_modes) return true;
    log_error(inst, "%s must not be called in %s.", function, mode_name(inst->mode));
    return false;
}

ModelInstance *core_instantiate(const char *instance_name, bool logging_on, LogFunction log,
                                void *environment) {
    ModelInstance *inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    snprintf(inst->instance_name, sizeof inst->instance_name, "%s",
             instance_name ? instance_name : "");
    inst->logging_on = logging_on;
    inst->log = log;
    inst->environment = environment;
    core_reset(inst);
    return inst;
}

static void *field(ModelInstance *inst, const VarInfo *v);

/* Frees the heap copies of string variables (a start value is a literal, not owned). */
static void free_strings(ModelInstance *inst) {
    for (uint32_t vr = 0; vr < MODEL_NVARS; vr++) {
        const VarInfo *v = &MODEL_VARS[vr];
        if (v->type != VT_STRING) continue;
        const char **value = field(inst, v);
        if (*value != v->start_string) free((char *)*value);
        *value = v->start_string;
    }
}

void core_free(ModelInstance *inst) {
    if (!inst) return;
#ifdef MODEL_HAS_RELEASE
    model_release(inst);
#endif
    free_strings(inst);
    free(inst);
}

Status core_reset(ModelInstance *inst) {
#ifdef MODEL_HAS_RELEASE
    model_release(inst);
#endif
    free_strings(inst);
    model_vars_set_defaults(&inst->data);
    memset(&inst->state, 0, sizeof inst->state);
    inst->mode = MODE_INSTANTIATED;
    inst->time = inst->start_time = 0.0;
    inst->setup_done = false;
    inst->values_stale = true;
    return ST_OK;
}

/* Parameters are applied lazily so that outputs read in Initialization Mode already reflect
 * them, and a parameter set twice is validated once. */
static Status ensure_values(ModelInstance *inst) {
    if (!inst->setup_done) {
        Status s = model_setup(inst);
        if (s >= ST_ERROR) return s;
        inst->setup_done = true;
        inst->values_stale = true;
    }
    if (inst->values_stale) {
        Status s = model_calculate_values(inst);
        if (s >= ST_ERROR) return s;
        inst->values_stale = false;
    }
    return ST_OK;
}

Status core_enter_initialization(ModelInstance *inst, double start_time) {
    if (!isfinite(start_time)) {
        log_error(inst, "The start time %g is not finite.", start_time);
        return ST_ERROR;
    }
    inst->time = inst->start_time = start_time;
    inst->mode = MODE_INITIALIZATION;
    return ST_OK;
}

Status core_exit_initialization(ModelInstance *inst) {
    Status s = ensure_values(inst);
    if (s >= ST_ERROR) {
        inst->mode = MODE_ERROR;
        return s;
    }
    inst->mode = MODE_STEP;
    return ST_OK;
}

Status core_do_step(ModelInstance *inst, double t, double h) {
    if (!isfinite(t) || !isfinite(h) || h <= 0) {
        log_error(inst, "doStep needs a finite time and a positive finite step, got t = %g, h = %g.",
                  t, h);
        return ST_ERROR;
    }
    /* The master computes t from an integer counter; a mismatch beyond rounding means a
     * skipped or repeated step, which would silently shift the disturbance profiles. */
    double tolerance = 1e-9 * fmax(1.0, fabs(t));
    if (fabs(t - inst->time) > tolerance) {
        log_error(inst, "currentCommunicationPoint %.17g does not match the FMU time %.17g.", t,
                  inst->time);
        return ST_ERROR;
    }
    Status s = ensure_values(inst);
    if (s < ST_ERROR) s = model_do_step(inst, t, h);
    if (s >= ST_ERROR) {
        inst->mode = MODE_ERROR;
        return s;
    }
    inst->time = t + h;
    inst->values_stale = true;
    return ST_OK;
}

Status core_terminate(ModelInstance *inst) {
    inst->mode = MODE_TERMINATED;
    return ST_OK;
}

/* ---- variable access ---------------------------------------------------------------------- */

static const char *type_name(VarType type) {
    switch (type) {
    case VT_REAL: return "Real";
    case VT_INTEGER: return "Integer";
    case VT_BOOLEAN: return "Boolean";
    case VT_STRING: return "String";
    }
    return "unknown";
}

static const VarInfo *lookup(ModelInstance *inst, const char *function, uint32_t vr, VarType type) {
    if (vr >= MODEL_NVARS) {
        log_error(inst, "%s: unknown value reference %u.", function, (unsigned)vr);
        return NULL;
    }
    const VarInfo *v = &MODEL_VARS[vr];
    if (v->type != type) {
        log_error(inst, "%s: variable '%s' (value reference %u) is of type %s.", function, v->name,
                  (unsigned)vr, type_name(v->type));
        return NULL;
    }
    return v;
}

static void *field(ModelInstance *inst, const VarInfo *v) { return (char *)&inst->data + v->offset; }

static const unsigned GET_MODES = MODE_INITIALIZATION | MODE_STEP | MODE_TERMINATED | MODE_ERROR;

static Status prepare_get(ModelInstance *inst, const char *function, const VarInfo *v) {
    if (!core_allowed(inst, function, GET_MODES)) return ST_ERROR;
    /* In the Error state the last values are returned for diagnosis, without recomputing. */
    if (v->causality == CAUS_OUTPUT && inst->mode != MODE_ERROR) return ensure_values(inst);
    return ST_OK;
}

Status core_get_real(ModelInstance *inst, const char *function, uint32_t vr, double *value) {
    const VarInfo *v = lookup(inst, function, vr, VT_REAL);
    if (!v) return ST_ERROR;
    Status s = prepare_get(inst, function, v);
    if (s >= ST_ERROR) return s;
    *value = v->causality == CAUS_INDEPENDENT ? inst->time : *(double *)field(inst, v);
    return ST_OK;
}

Status core_get_integer(ModelInstance *inst, const char *function, uint32_t vr, int32_t *value) {
    const VarInfo *v = lookup(inst, function, vr, VT_INTEGER);
    if (!v) return ST_ERROR;
    Status s = prepare_get(inst, function, v);
    if (s >= ST_ERROR) return s;
    *value = *(int32_t *)field(inst, v);
    return ST_OK;
}

Status core_get_boolean(ModelInstance *inst, const char *function, uint32_t vr, bool *value) {
    const VarInfo *v = lookup(inst, function, vr, VT_BOOLEAN);
    if (!v) return ST_ERROR;
    Status s = prepare_get(inst, function, v);
    if (s >= ST_ERROR) return s;
    *value = *(bool *)field(inst, v);
    return ST_OK;
}

Status core_get_string(ModelInstance *inst, const char *function, uint32_t vr, const char **value) {
    const VarInfo *v = lookup(inst, function, vr, VT_STRING);
    if (!v) return ST_ERROR;
    Status s = prepare_get(inst, function, v);
    if (s >= ST_ERROR) return s;
    *value = *(const char **)field(inst, v);
    return ST_OK;
}

/* Checks that v may be set now; marks what the new value invalidates. */
static Status prepare_set(ModelInstance *inst, const char *function, const VarInfo *v) {
    switch (v->causality) {
    case CAUS_PARAMETER:
        if (!core_allowed(inst, function, MODE_INSTANTIATED | MODE_INITIALIZATION)) {
            log_error(inst, "%s: parameter '%s' is fixed after initialization.", function, v->name);
            return ST_ERROR;
        }
        inst->setup_done = false;
        return ST_OK;
    case CAUS_INPUT:
        if (!core_allowed(inst, function, MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP))
            return ST_ERROR;
        inst->values_stale = true;
        return ST_OK;
    default:
        log_error(inst, "%s: variable '%s' is an %s and cannot be set.", function, v->name,
                  v->causality == CAUS_OUTPUT ? "output" : "independent variable");
        return ST_ERROR;
    }
}

static Status check_range(ModelInstance *inst, const char *function, const VarInfo *v, double x) {
    if (v->has_min && x < v->min) {
        log_error(inst, "%s: %s = %.17g is below its minimum %.17g; the value was rejected.",
                  function, v->name, x, v->min);
        return ST_ERROR;
    }
    if (v->has_max && x > v->max) {
        log_error(inst, "%s: %s = %.17g is above its maximum %.17g; the value was rejected.",
                  function, v->name, x, v->max);
        return ST_ERROR;
    }
    return ST_OK;
}

Status core_set_real(ModelInstance *inst, const char *function, uint32_t vr, double value) {
    const VarInfo *v = lookup(inst, function, vr, VT_REAL);
    if (!v) return ST_ERROR;
    if (!isfinite(value)) {
        log_error(inst, "%s: %s = %g is not a finite number; the value was rejected.", function,
                  v->name, value);
        return ST_ERROR;
    }
    if (check_range(inst, function, v, value) >= ST_ERROR) return ST_ERROR;
    if (prepare_set(inst, function, v) >= ST_ERROR) return ST_ERROR;
    *(double *)field(inst, v) = value;
    return ST_OK;
}

Status core_set_integer(ModelInstance *inst, const char *function, uint32_t vr, int32_t value) {
    const VarInfo *v = lookup(inst, function, vr, VT_INTEGER);
    if (!v) return ST_ERROR;
    if (check_range(inst, function, v, (double)value) >= ST_ERROR) return ST_ERROR;
    if (prepare_set(inst, function, v) >= ST_ERROR) return ST_ERROR;
    *(int32_t *)field(inst, v) = value;
    return ST_OK;
}

Status core_set_boolean(ModelInstance *inst, const char *function, uint32_t vr, bool value) {
    const VarInfo *v = lookup(inst, function, vr, VT_BOOLEAN);
    if (!v) return ST_ERROR;
    if (prepare_set(inst, function, v) >= ST_ERROR) return ST_ERROR;
    *(bool *)field(inst, v) = value;
    return ST_OK;
}

Status core_set_string(ModelInstance *inst, const char *function, uint32_t vr, const char *value) {
    const VarInfo *v = lookup(inst, function, vr, VT_STRING);
    if (!v) return ST_ERROR;
    if (!value) {
        log_error(inst, "%s: %s must not be NULL.", function, v->name);
        return ST_ERROR;
    }
    if (prepare_set(inst, function, v) >= ST_ERROR) return ST_ERROR;
    /* Any length: a path document of 1e5 segments is megabytes. */
    size_t n = strlen(value) + 1;
    char *copy = malloc(n);
    if (!copy) {
        log_error(inst, "%s: no memory for the %zu characters of %s; the value was rejected.",
                  function, n - 1, v->name);
        return ST_ERROR;
    }
    memcpy(copy, value, n);
    const char **stored = field(inst, v);
    if (*stored != v->start_string) free((char *)*stored);
    *stored = copy;
    return ST_OK;
}
