/* FMI-version-agnostic core shared by every FMU of this project.
 *
 * The FMI 2.0 and 3.0 shims (fmi2_shim.c, fmi3_shim.c) translate their API onto the
 * functions declared here; models implement only the three model_* hooks at the bottom.
 * Variable metadata comes from the generated model_vars.h/.c (build_fmu.py), so the
 * defaults, ranges and causalities checked here are the ones in modelDescription.xml.
 */
#ifndef FMU_CORE_H
#define FMU_CORE_H

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Only the FMI functions leave the binary (their headers mark them visibility "default").
 * Everything declared from here on is hidden, in what build_fmu.py builds and in what an
 * importer builds from sources/ (fmpy compile) alike: with default visibility, an importer that
 * loads two FMUs with RTLD_GLOBAL binds the second FMU's core_* and model_* calls to the first
 * FMU's code. The C library headers above are included first so that their declarations keep
 * default visibility (a hidden extern `cos` cannot be linked from libm). */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef enum { ST_OK = 0, ST_WARNING = 1, ST_DISCARD = 2, ST_ERROR = 3, ST_FATAL = 4 } Status;

/* Interface states of the FMI state machine; one bit each so a call can list where it is allowed. */
typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_STEP = 1 << 2,
    MODE_TERMINATED = 1 << 3,
    MODE_ERROR = 1 << 4
} Mode;

typedef enum { VT_REAL, VT_INTEGER, VT_BOOLEAN, VT_STRING } VarType;
/* CAUS_LOCAL: calculated like an output but not one (the state derivatives der(x) of Model
 * Exchange); readable, never settable. */
typedef enum { CAUS_INDEPENDENT, CAUS_PARAMETER, CAUS_INPUT, CAUS_OUTPUT, CAUS_LOCAL } Causality;

/* String variables are held in ModelData as `const char *`: the start value (a literal of
 * MODEL_VARS) until set, then a heap copy of any length that the core owns and frees. */

/* The time horizon: start time, communication points and t + h must lie in
 * [-TIME_HORIZON, TIME_HORIZON] seconds (about 32 years). Within it every law and profile is
 * evaluated with a finite, bounded cost and finite results (docs/manual/fmus.md, "What the FMUs refuse");
 * beyond it a double no longer resolves a millisecond step (ulp(1e9) = 1.2e-7 s). */
#define TIME_HORIZON 1e9

typedef struct {
    const char *name;
    VarType type;
    Causality causality;
    size_t offset; /* into ModelData; unused for the independent variable */
    double start;
    const char *start_string;
    bool has_min, has_max;
    double min, max;
} VarInfo;

#include "model_vars.h" /* generated: ModelData, VR_* enum, MODEL_VARS[], MODEL_NAME, INSTANTIATION_TOKEN */
#include "model.h"      /* per model: the MODEL_* options below and, with MODEL_HAS_STATE, ModelState */

/* Options a model.h may define, so that a model writes only its physics or control law:
 *   MODEL_HAS_STATE    it defines ModelState (private, non-variable state); without it the
 *                      framework gives a placeholder, for models whose state is all in ModelData.
 *   MODEL_STATE_IMAGE(BOOL, REAL, REALS)  with MODEL_HAS_STATE: the ModelState fields that
 *                      set-up does not derive from the parameters, as BOOL(name) REAL(name)
 *                      REALS(array, length) ...; an FMU state image carries them (and, of
 *                      ModelState, nothing else). Every Real must be finite.
 *   MODEL_STATE_INVALID(state)  with MODEL_STATE_IMAGE, optional: NULL if the restored fields
 *                      are consistent, else the name of the first that is not (the image is
 *                      then refused).
 *   MODEL_HAS_DO_STEP  it advances a state in model_do_step; without it a step only advances
 *                      the time (a memoryless law recomputes its outputs from the inputs).
 *   MODEL_FOLLOWS_PATH it is a path-following controller: the framework holds the path built from
 *                      the `path` parameter (ModelInstance.follower; core_setup_path), commits the
 *                      nearest point at every doStep as the next projection's search hint
 *                      (docs/design.md, Paths: projection) and frees the path. */
#ifndef MODEL_HAS_STATE
typedef struct {
    char unused; /* ISO C has no empty struct */
} ModelState;
#endif
#ifdef MODEL_FOLLOWS_PATH
#include "path_follower.h"
#endif

struct ModelInstance;
typedef void (*LogFunction)(struct ModelInstance *inst, Status status, const char *category,
                            const char *message);

typedef struct ModelInstance {
    char instance_name[128];
    Mode mode;
    bool logging_on;
    LogFunction log;      /* set by the shim: forwards to the importer's logger */
    void *environment;    /* the shim's callback data */
    double time;
    double start_time;
    bool setup_done;      /* model_setup succeeded for the current parameters */
    bool values_stale;    /* inputs changed since the last model_calculate_values */
    ModelData data;
    ModelState state;
#ifdef MODEL_FOLLOWS_PATH
    PathFollower follower; /* the path and the committed nearest point of the projection */
#endif
    /* Model Exchange (fmu_me.c): the instance was created for it, and, after initialization,
     * whether it is in Event Mode (else Continuous-Time Mode). MODE_STEP stands for both. */
    bool model_exchange;
    bool event_mode;
} ModelInstance;

/* Lifecycle. */
ModelInstance *core_instantiate(const char *instance_name, bool logging_on, LogFunction log,
                                void *environment);
void core_free(ModelInstance *inst);
Status core_reset(ModelInstance *inst);
/* Checks an experiment's start time (and stop time, if defined) against the time horizon. */
Status core_check_experiment(ModelInstance *inst, const char *function, double start_time,
                             bool stop_time_defined, double stop_time);
Status core_enter_initialization(ModelInstance *inst, double start_time);
Status core_exit_initialization(ModelInstance *inst);
Status core_do_step(ModelInstance *inst, double t, double h);
Status core_terminate(ModelInstance *inst);

/* Returns false (and logs) if `function` must not be called in the current mode. */
bool core_allowed(ModelInstance *inst, const char *function, unsigned allowed_modes);

/* Typed access by value reference; each checks type, causality, mode, finiteness and range. */
Status core_get_real(ModelInstance *inst, const char *function, uint32_t vr, double *value);
Status core_get_integer(ModelInstance *inst, const char *function, uint32_t vr, int32_t *value);
Status core_get_boolean(ModelInstance *inst, const char *function, uint32_t vr, bool *value);
Status core_get_string(ModelInstance *inst, const char *function, uint32_t vr, const char **value);
/* core_check_<type> checks a value without applying anything; core_set_<type> applies a value
 * that core_check_<type> accepted (only a String's copy can still fail). The shims check every
 * element of a multi-value set before applying any (all or nothing). */
Status core_check_real(ModelInstance *inst, const char *function, uint32_t vr, double value);
Status core_check_integer(ModelInstance *inst, const char *function, uint32_t vr, int32_t value);
/* (Every bool is in range: `value` is taken for a signature like the other types'.) */
Status core_check_boolean(ModelInstance *inst, const char *function, uint32_t vr, bool value);
Status core_check_string(ModelInstance *inst, const char *function, uint32_t vr, const char *value);
Status core_set_real(ModelInstance *inst, const char *function, uint32_t vr, double value);
Status core_set_integer(ModelInstance *inst, const char *function, uint32_t vr, int32_t value);
Status core_set_boolean(ModelInstance *inst, const char *function, uint32_t vr, bool value);
Status core_set_string(ModelInstance *inst, const char *function, uint32_t vr, const char *value);

/* FMU state (FMI get/set/free/serialise): a state is a flat byte image of everything a step,
 * a read or an event update depends on (docs/design.md, "FMU framework: FMU state image"), with
 * no pointer into an instance, so one may be restored into another instance of the same FMU or
 * in another process. Get and set are allowed from instantiation to termination; setting a state refused
 * (another model or build, a truncated or corrupted image, a value a setter would refuse)
 * logs why and leaves the instance unchanged. */
typedef struct CoreState CoreState;
Status core_get_state(ModelInstance *inst, const char *function, CoreState **state);
Status core_set_state(ModelInstance *inst, const char *function, const CoreState *state);
Status core_free_state(ModelInstance *inst, const char *function, CoreState **state);
Status core_state_size(ModelInstance *inst, const char *function, const CoreState *state,
                       size_t *size);
Status core_serialize_state(ModelInstance *inst, const char *function, const CoreState *state,
                            unsigned char *bytes, size_t size);
/* Checks the image's frame (magic, format, model and build, length, checksum) and copies it;
 * its contents are checked when the state is set. */
Status core_deserialize_state(ModelInstance *inst, const char *function,
                              const unsigned char *bytes, size_t size, CoreState **state);

/* printf-style logging; warnings and errors are always forwarded (a call that returns a Warning
 * or an Error has logged why, as FMI requires), the rest only with debug logging on. */
void fmu_log(ModelInstance *inst, Status status, const char *category, const char *format, ...)
#if defined(__MINGW_PRINTF_FORMAT)
    /* MinGW: the C99 printf of its ANSI stdio (-D__USE_MINGW_ANSI_STDIO=1), which has %zu */
    __attribute__((format(__MINGW_PRINTF_FORMAT, 4, 5)))
#elif defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
#define log_error(inst, ...) fmu_log((inst), ST_ERROR, "logStatusError", __VA_ARGS__)

/* Model hooks (model.c). model_setup validates the parameters and prepares the state from
 * them; model_calculate_values computes outputs from inputs and state; model_do_step (optional,
 * MODEL_HAS_DO_STEP) advances the state from t to t + h with inputs held. Each returns ST_ERROR
 * after logging why; model_do_step may return ST_WARNING after logging a warning, which doStep
 * passes on. After model_calculate_values the core refuses (with an error naming it) any
 * Real output that is not finite, so no importer ever reads a NaN or infinity with status OK. */
Status model_setup(ModelInstance *inst);
Status model_calculate_values(ModelInstance *inst);
#ifdef MODEL_HAS_DO_STEP
Status model_do_step(ModelInstance *inst, double t, double h);
#endif

#ifdef MODEL_FOLLOWS_PATH
/* For model_setup: (re)builds the path from the `path` parameter, R_low standing for
 * "radius": "R_low"; logs why and returns ST_ERROR if the parameter is not a valid path. */
Status core_setup_path(ModelInstance *inst, double R_low);
/* For model_calculate_values: projects the pose inputs x, y, theta onto the path with the
 * committed hint and writes the path outputs s, path_length, laps, path_done, y_tilde,
 * theta_tilde, whose names every path-following controller's variables.toml shares. */
const Projection *core_project_path(ModelInstance *inst);
#endif

#if MODEL_NX > 0
/* ---- Model Exchange (fmu_me.c; models with continuous states, MODEL_NX > 0) --------------
 * The states are output variables (MODEL_STATE_VRS), their derivatives local variables
 * (MODEL_DERIVATIVE_VRS) that model_calculate_values computes at inst->time. The shims map
 * fmi2/fmi3 Model Exchange calls onto these; each checks the mode and logs what it refuses. */
Status core_me_set_time(ModelInstance *inst, const char *function, double time);
Status core_me_set_states(ModelInstance *inst, const char *function, const double x[], size_t nx);
Status core_me_get_states(ModelInstance *inst, const char *function, double x[], size_t nx);
Status core_me_get_derivatives(ModelInstance *inst, const char *function, double dx[], size_t nx);
Status core_me_get_nominals(ModelInstance *inst, const char *function, double nominals[], size_t nx);
Status core_me_check_event_indicators(ModelInstance *inst, const char *function, size_t nz);
Status core_me_enter_event_mode(ModelInstance *inst, const char *function);
Status core_me_enter_continuous_time_mode(ModelInstance *inst, const char *function);
/* The event update of Event Mode: applies the discrete changes at inst->time and tells the next
 * time event (*next_defined false if there is none). */
Status core_me_update_discrete_states(ModelInstance *inst, const char *function,
                                      bool *next_defined, double *next_time);
Status core_me_completed_integrator_step(ModelInstance *inst, const char *function);

/* Model hooks for Model Exchange. model_event_update takes the discrete changes at inst->time
 * (the instant of a time event, or the end of initialization); model_next_time_event gives the
 * first time event after inst->time, INFINITY if there is none. */
Status model_event_update(ModelInstance *inst);
double model_next_time_event(ModelInstance *inst);
#endif

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
