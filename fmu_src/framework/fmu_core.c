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

/* Frees what set-up allocated: the framework's path, and the string copies. */
static void release(ModelInstance *inst) {
#ifdef MODEL_FOLLOWS_PATH
    path_follower_release(&inst->follower);
#endif
    free_strings(inst);
}

void core_free(ModelInstance *inst) {
    if (!inst) return;
    release(inst);
    free(inst);
}

Status core_reset(ModelInstance *inst) {
    release(inst);
    model_vars_set_defaults(&inst->data);
    memset(&inst->state, 0, sizeof inst->state);
    inst->mode = MODE_INSTANTIATED;
    inst->time = inst->start_time = 0.0;
    inst->setup_done = false;
    inst->values_stale = true;
    return ST_OK;
}

/* The rule of every FMU: an output is a finite number or the call that computed it fails. The
 * declared ranges keep the laws finite; this catches whatever they do not, naming the output. */
static Status check_outputs_finite(ModelInstance *inst) {
    for (uint32_t vr = 0; vr < MODEL_NVARS; vr++) {
        const VarInfo *v = &MODEL_VARS[vr];
        if (v->type != VT_REAL || (v->causality != CAUS_OUTPUT && v->causality != CAUS_LOCAL))
            continue;
        double value = *(const double *)((const char *)&inst->data + v->offset);
        if (!isfinite(value)) {
            log_error(inst, "The output %s = %g is not finite at t = %.17g; the inputs or "
                      "parameters are outside what %s can evaluate.", v->name, value, inst->time,
                      MODEL_NAME);
            return ST_ERROR;
        }
    }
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
        if (s < ST_ERROR) s = check_outputs_finite(inst);
        if (s >= ST_ERROR) return s;
        inst->values_stale = false;
    }
    return ST_OK;
}

Status core_check_experiment(ModelInstance *inst, const char *function, double start_time,
                             bool stop_time_defined, double stop_time) {
    if (!(fabs(start_time) <= TIME_HORIZON)) {
        log_error(inst, "%s: the start time %g is outside the time horizon [-%g, %g] s.", function,
                  start_time, TIME_HORIZON, TIME_HORIZON);
        return ST_ERROR;
    }
    if (stop_time_defined && !(stop_time >= start_time && stop_time <= TIME_HORIZON)) {
        log_error(inst, "%s: the stop time %g must lie between the start time %g and the time "
                  "horizon %g s.", function, stop_time, start_time, TIME_HORIZON);
        return ST_ERROR;
    }
    return ST_OK;
}

Status core_enter_initialization(ModelInstance *inst, double start_time) {
    if (core_check_experiment(inst, "EnterInitializationMode", start_time, false, 0.0) >= ST_ERROR)
        return ST_ERROR;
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
    inst->event_mode = inst->model_exchange; /* Model Exchange starts in Event Mode */
    return ST_OK;
}

Status core_do_step(ModelInstance *inst, double t, double h) {
    if (inst->model_exchange) {
        log_error(inst, "doStep: this instance was instantiated for Model Exchange, which has no "
                  "doStep; the importer integrates its states.");
        return ST_ERROR;
    }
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
    if (!(t + h <= TIME_HORIZON)) {
        log_error(inst, "doStep from t = %g with h = %g would end beyond the time horizon %g s.", t,
                  h, TIME_HORIZON);
        return ST_ERROR;
    }
    Status s = ensure_values(inst);
#ifdef MODEL_HAS_DO_STEP
    if (s < ST_ERROR) s = model_do_step(inst, t, h);
#endif
#ifdef MODEL_FOLLOWS_PATH
    /* The nearest point of this step's projection is the next step's search hint. */
    if (s < ST_ERROR) path_follower_commit(&inst->follower);
#endif
    if (s >= ST_ERROR) {
        inst->mode = MODE_ERROR;
        return s;
    }
    inst->time = t + h;
    inst->values_stale = true;
    return ST_OK;
}

#ifdef MODEL_FOLLOWS_PATH
Status core_setup_path(ModelInstance *inst, double R_low) {
    char message[PATH_MESSAGE_SIZE + 64];
    if (!path_follower_setup(&inst->follower, inst->data.path, R_low, message, sizeof message)) {
        log_error(inst, "%s", message);
        return ST_ERROR;
    }
    return ST_OK;
}

const Projection *core_project_path(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const Projection *pr = path_follower_project(&inst->follower, d->x, d->y, d->theta);
    path_follower_outputs(&inst->follower, &d->s, &d->path_length, &d->laps, &d->path_done,
                          &d->y_tilde, &d->theta_tilde);
    return pr;
}
#endif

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
    if ((v->causality == CAUS_OUTPUT || v->causality == CAUS_LOCAL) && inst->mode != MODE_ERROR)
        return ensure_values(inst);
    return ST_OK;
}

Status core_get_real(ModelInstance *inst, const char *function, uint32_t vr, double *value) {
    const VarInfo *v = lookup(inst, function, vr, VT_REAL);
    if (!v) return ST_ERROR;
    Status s = prepare_get(inst, function, v);
    if (s >= ST_ERROR) return s;
    double x = v->causality == CAUS_INDEPENDENT ? inst->time : *(double *)field(inst, v);
    if (!isfinite(x)) { /* only reachable in the Error state, after a failed calculation */
        log_error(inst, "%s: %s = %g is not finite (its last calculation failed).", function,
                  v->name, x);
        return ST_ERROR;
    }
    *value = x;
    return ST_OK;
}

/* core_get_<kind> of the types whose every stored value is valid (a Real may not be: above). */
#define GET_STORED(kind, VT, C_type)                                                             \
    Status core_get_##kind(ModelInstance *inst, const char *function, uint32_t vr,               \
                           C_type *value) {                                                      \
        const VarInfo *v = lookup(inst, function, vr, VT);                                       \
        if (!v) return ST_ERROR;                                                                 \
        Status s = prepare_get(inst, function, v);                                               \
        if (s >= ST_ERROR) return s;                                                             \
        *value = *(C_type *)field(inst, v);                                                      \
        return ST_OK;                                                                            \
    }
GET_STORED(integer, VT_INTEGER, int32_t)
GET_STORED(boolean, VT_BOOLEAN, bool)
GET_STORED(string, VT_STRING, const char *)

/* Checks that v may be set now; changes nothing. */
static Status settable(ModelInstance *inst, const char *function, const VarInfo *v) {
    switch (v->causality) {
    case CAUS_PARAMETER:
        if (!core_allowed(inst, function, MODE_INSTANTIATED | MODE_INITIALIZATION)) {
            log_error(inst, "%s: parameter '%s' is fixed after initialization.", function, v->name);
            return ST_ERROR;
        }
        return ST_OK;
    case CAUS_INPUT:
        if (!core_allowed(inst, function, MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP))
            return ST_ERROR;
        return ST_OK;
    default:
        log_error(inst, "%s: variable '%s' is an %s and cannot be set.", function, v->name,
                  v->causality == CAUS_OUTPUT  ? "output"
                  : v->causality == CAUS_LOCAL ? "calculated local variable"
                                               : "independent variable");
        return ST_ERROR;
    }
}

/* Marks what a new value of v invalidates. */
static void mark_set(ModelInstance *inst, const VarInfo *v) {
    if (v->causality == CAUS_PARAMETER) inst->setup_done = false;
    inst->values_stale = true;
}

/* settable() then mark_set(): the single-value path of the setters below. */
static Status prepare_set(ModelInstance *inst, const char *function, const VarInfo *v) {
    if (settable(inst, function, v) >= ST_ERROR) return ST_ERROR;
    mark_set(inst, v);
    return ST_OK;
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

Status core_check_real(ModelInstance *inst, const char *function, uint32_t vr, double value) {
    const VarInfo *v = lookup(inst, function, vr, VT_REAL);
    if (!v) return ST_ERROR;
    if (!isfinite(value)) {
        log_error(inst, "%s: %s = %g is not a finite number; the value was rejected.", function,
                  v->name, value);
        return ST_ERROR;
    }
    if (check_range(inst, function, v, value) >= ST_ERROR) return ST_ERROR;
    return settable(inst, function, v);
}

Status core_check_integer(ModelInstance *inst, const char *function, uint32_t vr, int32_t value) {
    const VarInfo *v = lookup(inst, function, vr, VT_INTEGER);
    if (!v) return ST_ERROR;
    if (check_range(inst, function, v, (double)value) >= ST_ERROR) return ST_ERROR;
    return settable(inst, function, v);
}

Status core_check_boolean(ModelInstance *inst, const char *function, uint32_t vr, bool value) {
    (void)value;
    const VarInfo *v = lookup(inst, function, vr, VT_BOOLEAN);
    if (!v) return ST_ERROR;
    return settable(inst, function, v);
}

/* core_set_<kind> of the types stored by value: stores a value core_check_<kind> accepted (the
 * shims check every element first, so checking again here would double the work of every
 * set). (A String is copied: core_set_string below.) */
#define SET_BY_VALUE(kind, C_type)                                                               \
    Status core_set_##kind(ModelInstance *inst, const char *function, uint32_t vr,               \
                           C_type value) {                                                       \
        (void)function;                                                                          \
        const VarInfo *v = &MODEL_VARS[vr];                                                      \
        mark_set(inst, v);                                                                       \
        *(C_type *)field(inst, v) = value;                                                       \
        return ST_OK;                                                                            \
    }
SET_BY_VALUE(real, double)
SET_BY_VALUE(integer, int32_t)
SET_BY_VALUE(boolean, bool)

Status core_check_string(ModelInstance *inst, const char *function, uint32_t vr, const char *value) {
    const VarInfo *v = lookup(inst, function, vr, VT_STRING);
    if (!v) return ST_ERROR;
    if (!value) {
        log_error(inst, "%s: %s must not be NULL.", function, v->name);
        return ST_ERROR;
    }
    return settable(inst, function, v);
}

Status core_set_string(ModelInstance *inst, const char *function, uint32_t vr, const char *value) {
    const VarInfo *v = &MODEL_VARS[vr];
    /* Any length: a path document of 1e5 segments is megabytes. The copy is made before the
     * parameters are marked for a new set-up, so a failed allocation changes nothing. */
    size_t n = strlen(value) + 1;
    char *copy = malloc(n);
    if (!copy) {
        log_error(inst, "%s: no memory for the %zu characters of %s; the value was rejected.",
                  function, n - 1, v->name);
        return ST_ERROR;
    }
    memcpy(copy, value, n);
    if (prepare_set(inst, function, v) >= ST_ERROR) {
        free(copy);
        return ST_ERROR;
    }
    const char **stored = field(inst, v);
    if (*stored != v->start_string) free((char *)*stored);
    *stored = copy;
    return ST_OK;
}
