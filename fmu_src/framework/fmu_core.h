/* FMI-version-agnostic core shared by every FMU of this project.
 *
 * The FMI 2.0 and 3.0 shims (fmi2_shim.c, fmi3_shim.c) translate their API onto the
 * functions declared here; models implement only the three model_* hooks at the bottom.
 * Variable metadata comes from the generated model_vars.h/.c (build_fmu.py), so the
 * defaults, ranges and causalities checked here are the ones in modelDescription.xml.
 */
#ifndef FMU_CORE_H
#define FMU_CORE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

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
typedef enum { CAUS_INDEPENDENT, CAUS_PARAMETER, CAUS_INPUT, CAUS_OUTPUT } Causality;

/* String variables are held in ModelData as `const char *`: the start value (a literal of
 * MODEL_VARS) until set, then a heap copy of any length that the core owns and frees. */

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
#include "model.h"      /* per model: ModelState (private, non-variable state) */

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
} ModelInstance;

/* Lifecycle. */
ModelInstance *core_instantiate(const char *instance_name, bool logging_on, LogFunction log,
                                void *environment);
void core_free(ModelInstance *inst);
Status core_reset(ModelInstance *inst);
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
Status core_set_real(ModelInstance *inst, const char *function, uint32_t vr, double value);
Status core_set_integer(ModelInstance *inst, const char *function, uint32_t vr, int32_t value);
Status core_set_boolean(ModelInstance *inst, const char *function, uint32_t vr, bool value);
Status core_set_string(ModelInstance *inst, const char *function, uint32_t vr, const char *value);

/* printf-style logging; errors are always forwarded, the rest only with debug logging on. */
void fmu_log(ModelInstance *inst, Status status, const char *category, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
#define log_error(inst, ...) fmu_log((inst), ST_ERROR, "logStatusError", __VA_ARGS__)

/* Model hooks (model.c). model_setup validates the parameters and prepares the state from
 * them; model_calculate_values computes outputs from inputs and state; model_do_step
 * advances the state from t to t + h with inputs held. Each returns ST_ERROR after logging why. */
Status model_setup(ModelInstance *inst);
Status model_calculate_values(ModelInstance *inst);
Status model_do_step(ModelInstance *inst, double t, double h);

#ifdef MODEL_HAS_RELEASE
/* Optional hook (a model defines MODEL_HAS_RELEASE in model.h): frees what model_setup
 * allocated in ModelState. Called by core_free and core_reset; must accept a zeroed state. */
void model_release(ModelInstance *inst);
#endif

#endif
