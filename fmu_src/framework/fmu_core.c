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
    if (status < ST_WARNING && !inst->logging_on) return;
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
    return s; /* ST_OK, or ST_WARNING after a warning the model logged */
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

/* ---- FMU state: get, set, serialise ------------------------------------------------------
 * An FMU state is its serialised image (docs/design.md, "FMU framework: FMU state image"), so
 * that getting, setting, copying and serialising one are the same code, and a state holds no
 * pointer into the instance: the path is rebuilt from the `path` string on restore, never
 * shared. */

struct CoreState {
    size_t size;
    unsigned char bytes[]; /* the image */
};

static const unsigned char STATE_MAGIC[4] = {'I', 'S', 'M', 'S'};
#define STATE_FORMAT_VERSION 1u
/* magic, format version, token length | token | payload length | payload | checksum */
#define STATE_HEADER_SIZE (4 + 4 + 4)
#define STATE_TRAILER_SIZE 8

/* FNV-1a, 64 bits: the FMU links nothing beyond the C library, which has no checksum, and these
 * few lines catch the truncations and flipped bits of an image kept in a file. It is no defence
 * against a forged image: the decoder below checks every value it takes as well. */
static uint64_t fnv1a(const unsigned char *bytes, size_t n) {
    uint64_t h = 14695981039346656037u;
    for (size_t i = 0; i < n; i++) {
        h ^= bytes[i];
        h *= 1099511628211u;
    }
    return h;
}

/* Writes into `bytes` up to `capacity`, counting past it: a first pass with no buffer sizes
 * the image. Numbers are written little-endian byte by byte, so an image is the same on every
 * platform the FMUs are built for. */
typedef struct {
    unsigned char *bytes;
    size_t capacity, n;
} Writer;

static void put_u64(Writer *w, uint64_t x, int n_bytes) {
    for (int i = 0; i < n_bytes; i++, w->n++)
        if (w->bytes && w->n < w->capacity) w->bytes[w->n] = (unsigned char)(x >> (8 * i));
}
static void put_u8(Writer *w, unsigned x) { put_u64(w, x, 1); }
static void put_u32(Writer *w, uint32_t x) { put_u64(w, x, 4); }
static void put_f64(Writer *w, double x) {
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    put_u64(w, bits, 8);
}
static void put_bytes(Writer *w, const void *data, size_t n) {
    if (w->bytes && w->n + n <= w->capacity) memcpy(w->bytes + w->n, data, n);
    w->n += n;
}

typedef struct {
    const unsigned char *bytes;
    size_t size, pos;
    bool ok; /* false once a read ran past the end */
} Reader;

static uint64_t get_u64(Reader *r, int n_bytes) {
    if (!r->ok || r->size - r->pos < (size_t)n_bytes) {
        r->ok = false;
        return 0;
    }
    uint64_t x = 0;
    for (int i = 0; i < n_bytes; i++) x |= (uint64_t)r->bytes[r->pos++] << (8 * i);
    return x;
}
static unsigned get_u8(Reader *r) { return (unsigned)get_u64(r, 1); }
static uint32_t get_u32(Reader *r) { return (uint32_t)get_u64(r, 4); }
static double get_f64(Reader *r) {
    uint64_t bits = get_u64(r, 8);
    double x;
    memcpy(&x, &bits, sizeof x);
    return x;
}
static const unsigned char *get_bytes(Reader *r, size_t n) {
    if (!r->ok || r->size - r->pos < n) {
        r->ok = false;
        return NULL;
    }
    const unsigned char *p = r->bytes + r->pos;
    r->pos += n;
    return p;
}

/* The payload: what a doStep, a read or an event update depends on, field by field. Derived
 * data (the parsed path, a design, the disturbance profiles' coefficients and caches) is not in
 * it: set-up rebuilds it from the parameters, which are. */
static void write_payload(Writer *w, ModelInstance *inst) {
    put_u32(w, (uint32_t)inst->mode);
    put_f64(w, inst->time);
    put_f64(w, inst->start_time);
    put_u8(w, inst->setup_done);
    put_u8(w, inst->model_exchange);
    put_u8(w, inst->event_mode);
    put_u32(w, MODEL_NVARS);
    for (uint32_t vr = 1; vr < MODEL_NVARS; vr++) {
        const VarInfo *v = &MODEL_VARS[vr];
        const void *p = field(inst, v);
        switch (v->type) {
        case VT_REAL: put_f64(w, *(const double *)p); break;
        case VT_INTEGER: put_u32(w, (uint32_t)*(const int32_t *)p); break;
        case VT_BOOLEAN: put_u8(w, *(const bool *)p); break;
        case VT_STRING: {
            const char *s = *(const char *const *)p;
            size_t n = strlen(s);
            put_u64(w, n, 8);
            put_bytes(w, s, n);
            break;
        }
        }
    }
#ifdef MODEL_STATE_IMAGE
#define PUT_BOOL(name) put_u8(w, inst->state.name);
#define PUT_REAL(name) put_f64(w, inst->state.name);
#define PUT_REALS(name, n)                                                                       \
    for (size_t i = 0; i < (n); i++) put_f64(w, inst->state.name[i]);
    MODEL_STATE_IMAGE(PUT_BOOL, PUT_REAL, PUT_REALS)
#undef PUT_BOOL
#undef PUT_REAL
#undef PUT_REALS
#endif
#ifdef MODEL_FOLLOWS_PATH
    const PathHint *hint = &inst->follower.hint;
    put_u8(w, hint->valid);
    put_u32(w, (uint32_t)hint->segment);
    put_f64(w, hint->u);
    put_f64(w, hint->s);
    put_f64(w, hint->s_wrapped);
    put_u32(w, (uint32_t)hint->laps);
#endif
}

static void write_image(Writer *w, ModelInstance *inst) {
    put_bytes(w, STATE_MAGIC, sizeof STATE_MAGIC);
    put_u32(w, STATE_FORMAT_VERSION);
    put_u32(w, (uint32_t)strlen(INSTANTIATION_TOKEN));
    put_bytes(w, INSTANTIATION_TOKEN, strlen(INSTANTIATION_TOKEN));
    Writer sizing = {NULL, 0, 0};
    write_payload(&sizing, inst);
    put_u64(w, sizing.n, 8);
    write_payload(w, inst);
    if (w->bytes && w->n <= w->capacity) put_u64(w, fnv1a(w->bytes, w->n), 8);
    else w->n += STATE_TRAILER_SIZE;
}

/* Checks an image's frame (magic, format, model, length, checksum); logs why it is refused. */
static bool check_frame(ModelInstance *inst, const char *function, const unsigned char *bytes,
                        size_t size, Reader *payload) {
    size_t token_n = strlen(INSTANTIATION_TOKEN);
    if (!bytes || size < STATE_HEADER_SIZE + STATE_TRAILER_SIZE) {
        log_error(inst, "%s: %zu bytes are no FMU state image of this FMU.", function,
                  bytes ? size : 0);
        return false;
    }
    Reader r = {bytes, size, 0, true};
    if (memcmp(get_bytes(&r, sizeof STATE_MAGIC), STATE_MAGIC, sizeof STATE_MAGIC) != 0) {
        log_error(inst, "%s: the bytes are no FMU state image (wrong magic number).", function);
        return false;
    }
    uint32_t format = get_u32(&r);
    if (format != STATE_FORMAT_VERSION) {
        log_error(inst, "%s: the image has format version %u; this FMU reads version %u.",
                  function, (unsigned)format, STATE_FORMAT_VERSION);
        return false;
    }
    uint32_t n = get_u32(&r);
    const unsigned char *token = get_bytes(&r, n);
    if (!token || n != token_n || memcmp(token, INSTANTIATION_TOKEN, n) != 0) {
        log_error(inst, "%s: the image is the state of another model or build, not of %s (%s).",
                  function, MODEL_NAME, INSTANTIATION_TOKEN);
        return false;
    }
    uint64_t payload_n = get_u64(&r, 8);
    if (!r.ok || size - r.pos < STATE_TRAILER_SIZE ||
        payload_n != size - r.pos - STATE_TRAILER_SIZE) {
        log_error(inst, "%s: the image is %zu bytes, not the length its header gives "
                  "(truncated or extended).", function, size);
        return false;
    }
    size_t body = size - STATE_TRAILER_SIZE;
    Reader trailer = {bytes + body, STATE_TRAILER_SIZE, 0, true};
    if (get_u64(&trailer, 8) != fnv1a(bytes, body)) {
        log_error(inst, "%s: the image's checksum does not match its contents (corrupted).",
                  function);
        return false;
    }
    *payload = (Reader){bytes + r.pos, (size_t)payload_n, 0, true};
    return true;
}

static Status refuse_value(ModelInstance *inst, const char *function, const char *what) {
    log_error(inst, "%s: the image holds an invalid %s; the state was not set.", function, what);
    return ST_ERROR;
}

/* Decodes a payload into `out` (a fresh instance: strings it reads are its own copies) and
 * rebuilds what set-up derives. Every value is checked as a setter or the model would. */
static Status read_payload(ModelInstance *inst, const char *function, Reader *r,
                           ModelInstance *out) {
    uint32_t mode = get_u32(r);
    out->time = get_f64(r);
    out->start_time = get_f64(r);
    unsigned setup_done = get_u8(r), model_exchange = get_u8(r), event_mode = get_u8(r);
    uint32_t nvars = get_u32(r);
    if (!r->ok) return refuse_value(inst, function, "header");
    if (mode != MODE_INSTANTIATED && mode != MODE_INITIALIZATION && mode != MODE_STEP &&
        mode != MODE_TERMINATED)
        return refuse_value(inst, function, "interface state");
    if (!(fabs(out->time) <= TIME_HORIZON) || !(fabs(out->start_time) <= TIME_HORIZON))
        return refuse_value(inst, function, "time");
    if (setup_done > 1 || model_exchange > 1 || event_mode > 1 || nvars != MODEL_NVARS)
        return refuse_value(inst, function, "flag");
    if ((bool)model_exchange != inst->model_exchange) {
        log_error(inst, "%s: the image is the state of a %s instance, this one is %s.", function,
                  model_exchange ? "Model Exchange" : "co-simulation",
                  inst->model_exchange ? "Model Exchange" : "co-simulation");
        return ST_ERROR;
    }
    out->mode = (Mode)mode;
    out->setup_done = setup_done;
    out->model_exchange = model_exchange;
    out->event_mode = event_mode;
    for (uint32_t vr = 1; vr < MODEL_NVARS; vr++) {
        const VarInfo *v = &MODEL_VARS[vr];
        void *p = field(out, v);
        double x = 0.0;
        switch (v->type) {
        case VT_REAL: x = *(double *)p = get_f64(r); break;
        case VT_INTEGER: x = *(int32_t *)p = (int32_t)get_u32(r); break;
        case VT_BOOLEAN: {
            unsigned b = get_u8(r);
            if (b > 1) return refuse_value(inst, function, v->name);
            *(bool *)p = b;
            break;
        }
        case VT_STRING: {
            uint64_t n = get_u64(r, 8);
            const unsigned char *s = n < r->size ? get_bytes(r, (size_t)n) : NULL;
            if (!s || memchr(s, '\0', (size_t)n)) return refuse_value(inst, function, v->name);
            char *copy = malloc((size_t)n + 1);
            if (!copy) {
                log_error(inst, "%s: no memory for the %zu characters of %s.", function,
                          (size_t)n, v->name);
                return ST_ERROR;
            }
            memcpy(copy, s, (size_t)n);
            copy[n] = '\0';
            *(const char **)p = copy;
            break;
        }
        }
        if (!r->ok) return refuse_value(inst, function, "length (it ends early)");
        /* What a setter would refuse (a range applies to what the importer sets). */
        bool settable_kind = v->causality == CAUS_PARAMETER || v->causality == CAUS_INPUT;
        if (!isfinite(x) || (settable_kind && check_range(inst, function, v, x) >= ST_ERROR))
            return refuse_value(inst, function, v->name);
    }
    if (setup_done) {
        /* Set-up rebuilds the path, the design and the profiles from the parameters and may
         * write outputs (a plant's pose from its start pose): the decoded values are put back. */
        ModelData decoded = out->data;
        if (model_setup(out) >= ST_ERROR) return ST_ERROR;
        out->data = decoded;
    }
#ifdef MODEL_STATE_IMAGE
#define GET_BOOL(name)                                                                           \
    {                                                                                            \
        unsigned b = get_u8(r);                                                                  \
        if (b > 1) return refuse_value(inst, function, #name);                                   \
        out->state.name = b;                                                                     \
    }
#define GET_REAL(name)                                                                           \
    out->state.name = get_f64(r);                                                                \
    if (r->ok && !isfinite(out->state.name)) return refuse_value(inst, function, #name);
#define GET_REALS(name, n)                                                                       \
    for (size_t i = 0; i < (n) && r->ok; i++) {                                                  \
        out->state.name[i] = get_f64(r);                                                         \
        if (r->ok && !isfinite(out->state.name[i])) return refuse_value(inst, function, #name);  \
    }
    MODEL_STATE_IMAGE(GET_BOOL, GET_REAL, GET_REALS)
#undef GET_BOOL
#undef GET_REAL
#undef GET_REALS
#ifdef MODEL_STATE_INVALID
    if (r->ok) {
        const char *invalid = MODEL_STATE_INVALID(&out->state);
        if (invalid) return refuse_value(inst, function, invalid);
    }
#endif
#endif
#ifdef MODEL_FOLLOWS_PATH
    PathHint hint;
    unsigned valid = get_u8(r);
    hint.valid = valid;
    hint.segment = (int)(int32_t)get_u32(r);
    hint.u = get_f64(r);
    hint.s = get_f64(r);
    hint.s_wrapped = get_f64(r);
    hint.laps = (int)(int32_t)get_u32(r);
    if (r->ok && valid > 1) return refuse_value(inst, function, "projection hint");
    if (r->ok && valid && setup_done) {
        /* The hint is what the windowed projection searches around: it must lie on the path. */
        const Path *path = &out->follower.path;
        if (hint.segment < 0 || hint.segment >= path->n_segments || hint.laps < 0 ||
            hint.laps == INT32_MAX)
            return refuse_value(inst, function, "projection hint");
        const PathSegment *seg = &path->segments[hint.segment];
        if (!(hint.u >= 0 && hint.u <= seg->length) || hint.s != seg->s0 + hint.u ||
            !(hint.s_wrapped >= 0 && hint.s_wrapped <= path->length))
            return refuse_value(inst, function, "projection hint");
        out->follower.hint = hint;
    }
#endif
    if (!r->ok) return refuse_value(inst, function, "length (it ends early)");
    if (r->pos != r->size) return refuse_value(inst, function, "length (bytes left over)");
    /* The outputs are recomputed from what was restored, on the next read or step: the same
     * values, as the laws are deterministic. */
    out->values_stale = true;
    return ST_OK;
}

static const unsigned STATE_MODES = MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP |
                                    MODE_TERMINATED;

Status core_get_state(ModelInstance *inst, const char *function, CoreState **state) {
    if (!core_allowed(inst, function, STATE_MODES)) return ST_ERROR;
    if (!state) {
        log_error(inst, "%s: NULL state pointer passed.", function);
        return ST_ERROR;
    }
    Writer sizing = {NULL, 0, 0};
    write_image(&sizing, inst);
    /* A state passed back in is reused (FMI allows it): resized, not leaked. */
    CoreState *s = realloc(*state, sizeof *s + sizing.n);
    if (!s) {
        log_error(inst, "%s: no memory for an FMU state of %zu bytes.", function, sizing.n);
        return ST_ERROR;
    }
    Writer w = {s->bytes, sizing.n, 0};
    write_image(&w, inst);
    s->size = sizing.n;
    *state = s;
    return ST_OK;
}

Status core_set_state(ModelInstance *inst, const char *function, const CoreState *state) {
    if (!core_allowed(inst, function, STATE_MODES)) return ST_ERROR;
    Reader payload;
    if (!state) {
        log_error(inst, "%s: NULL state passed.", function);
        return ST_ERROR;
    }
    if (!check_frame(inst, function, state->bytes, state->size, &payload)) return ST_ERROR;
    /* Decoded into a scratch instance and swapped in only when complete: a refused image
     * leaves the instance as it was. */
    ModelInstance *fresh = calloc(1, sizeof *fresh);
    if (!fresh) {
        log_error(inst, "%s: no memory to restore the state.", function);
        return ST_ERROR;
    }
    memcpy(fresh->instance_name, inst->instance_name, sizeof fresh->instance_name);
    fresh->logging_on = inst->logging_on;
    fresh->log = inst->log;
    fresh->environment = inst->environment;
    model_vars_set_defaults(&fresh->data);
    if (read_payload(inst, function, &payload, fresh) >= ST_ERROR) {
        core_free(fresh);
        return ST_ERROR;
    }
    release(inst);
    *inst = *fresh; /* takes over the strings and the path */
    free(fresh);
    return ST_OK;
}

Status core_free_state(ModelInstance *inst, const char *function, CoreState **state) {
    (void)inst;
    (void)function;
    if (state) {
        free(*state);
        *state = NULL;
    }
    return ST_OK;
}

Status core_state_size(ModelInstance *inst, const char *function, const CoreState *state,
                       size_t *size) {
    if (!state || !size) {
        log_error(inst, "%s: NULL state or size pointer passed.", function);
        return ST_ERROR;
    }
    *size = state->size;
    return ST_OK;
}

Status core_serialize_state(ModelInstance *inst, const char *function, const CoreState *state,
                            unsigned char *bytes, size_t size) {
    if (!state || !bytes) {
        log_error(inst, "%s: NULL state or buffer passed.", function);
        return ST_ERROR;
    }
    if (size != state->size) {
        log_error(inst, "%s: the buffer holds %zu bytes; the state needs %zu (its serialized "
                  "size).", function, size, state->size);
        return ST_ERROR;
    }
    memcpy(bytes, state->bytes, size);
    return ST_OK;
}

Status core_deserialize_state(ModelInstance *inst, const char *function,
                              const unsigned char *bytes, size_t size, CoreState **state) {
    Reader payload;
    if (!state) {
        log_error(inst, "%s: NULL state pointer passed.", function);
        return ST_ERROR;
    }
    if (!check_frame(inst, function, bytes, size, &payload)) return ST_ERROR;
    CoreState *s = malloc(sizeof *s + size);
    if (!s) {
        log_error(inst, "%s: no memory for an FMU state of %zu bytes.", function, size);
        return ST_ERROR;
    }
    s->size = size;
    memcpy(s->bytes, bytes, size);
    *state = s;
    return ST_OK;
}
