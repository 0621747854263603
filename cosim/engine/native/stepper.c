/*
 * Native stepping loop of the closed-loop master (docs/design.md, "Master: native stepper"; issue
 * "co-simulation speed").
 *
 * fmpy loads, instantiates, initialises and terminates the two FMUs; this file only runs the
 * communication steps between two points where Python is needed (progress, end of run).  It
 * calls the FMUs' own FMI functions through the pointers fmpy resolved and records the outputs
 * into the master's preallocated numpy arrays.  It is the same algorithm, call for call, as the
 * loop in cosim/engine/master.py (the readable reference), so results are bit-identical:
 *
 *   step k, t_k = t0 + k*h (integer counter, never accumulated):
 *     plant outputs(t_k)                                  GetReal / GetFloat64
 *     Gauss-Seidel: controller inputs <- plant(t_k); controller outputs (feedthrough)
 *     Jacobi:       controller outputs (from the inputs of step k-1)
 *     record every record_every-th step and the last one; stop on path_done / n_end / terminate
 *     Jacobi:       controller inputs <- plant(t_k)
 *     plant inputs <- controller outputs; DoStep(controller, t_k, h); DoStep(plant, t_k, h)
 *
 * Written by hand because no library runs an FMI master loop in C for a Python caller: fmpy's
 * own loop is Python, and libcosim's C API cannot share instances that fmpy initialised.
 *
 * Compiled with -ffp-contract=off: t0 + k*h must not become a fused multiply-add, or the
 * communication points would differ in the last bit from Python's.
 */
#include <stddef.h>
#include <stdint.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#if defined(_WIN32)
#define ISM_EXPORT __declspec(dllexport)
#else
#define ISM_EXPORT __attribute__((visibility("default")))
#endif

#ifndef ISM_STEPPER_SOURCE_DIGEST
#define ISM_STEPPER_SOURCE_DIGEST "unknown"
#endif

/* Layout version of the structs below; cosim/engine/native/__init__.py checks it. */
#define ISM_STEPPER_ABI 2

/* Bound so that every buffer can live on the stack. */
#define ISM_MAX_VARS 64

/* Which FMI call failed (ism_state.error_call). */
enum { ISM_CALL_NONE = 0, ISM_CALL_GET_REAL, ISM_CALL_GET_BOOLEAN, ISM_CALL_SET_REAL, ISM_CALL_DO_STEP,
       ISM_CALL_GET_INTEGER };

/* Why the run stopped (ism_state.stopped). */
enum { ISM_RUNNING = 0, ISM_STOPPED_PATH_DONE, ISM_STOPPED_T_END, ISM_STOPPED_FMU_TERMINATED,
       ISM_STOPPED_ERROR };

/* FMI functions of either version; fmi_major says which member is valid. Python fills them with
 * the addresses fmpy resolved (unions keep ISO C free of object-to-function pointer casts). */
typedef union { fmi2GetRealTYPE *fmi2; fmi3GetFloat64TYPE *fmi3; } ism_get_real;
typedef union { fmi2GetBooleanTYPE *fmi2; fmi3GetBooleanTYPE *fmi3; } ism_get_boolean;
typedef union { fmi2GetIntegerTYPE *fmi2; fmi3GetInt32TYPE *fmi3; } ism_get_integer;
typedef union { fmi2SetRealTYPE *fmi2; fmi3SetFloat64TYPE *fmi3; } ism_set_real;
typedef union { fmi2DoStepTYPE *fmi2; fmi3DoStepTYPE *fmi3; } ism_do_step;

/* One FMU: its FMI functions (as resolved by fmpy), instance and value references. */
typedef struct {
    int32_t fmi_major;                 /* 2 or 3 */
    void *instance;                    /* fmi2Component / fmi3Instance */
    ism_get_real get_real;             /* fmi2GetReal / fmi3GetFloat64 */
    ism_get_boolean get_boolean;       /* fmi2GetBoolean / fmi3GetBoolean */
    ism_set_real set_real;             /* fmi2SetReal / fmi3SetFloat64 */
    ism_do_step do_step;               /* fmi2DoStep / fmi3DoStep */
    uint32_t n_outputs;                /* columns of this FMU's record row */
    uint32_t n_real;                   /* real outputs: value references and record columns */
    const uint32_t *real_vr;
    const uint32_t *real_col;
    uint32_t n_boolean;                /* Boolean outputs, recorded as 0.0 / 1.0 */
    const uint32_t *boolean_vr;
    const uint32_t *boolean_col;
    ism_get_integer get_integer;       /* fmi2GetInteger / fmi3GetInt32 */
    uint32_t n_integer;                /* Integer outputs (laps), recorded as doubles */
    const uint32_t *integer_vr;
    const uint32_t *integer_col;
    uint32_t n_inputs;                 /* real inputs fed from the other FMU */
    const uint32_t *input_vr;
    const uint32_t *input_src_col;     /* column of the OTHER FMU's row that feeds each input */
} ism_fmu;

/* The loop's fixed settings and the master's preallocated records (C-contiguous numpy). */
typedef struct {
    double h;
    double t0;
    int64_t n_end;                     /* stop when k >= n_end */
    int32_t gauss_seidel;              /* 1: Gauss-Seidel, 0: Jacobi */
    int32_t done_col;                  /* controller column of path_done, -1: do not stop on it */
    int64_t record_every;
    int64_t n_rows;                    /* rows allocated in the records */
    int64_t *steps;                    /* [n_rows] step index k of each recorded row */
    double *controller_rec;            /* [n_rows][controller.n_outputs] */
    double *plant_rec;                 /* [n_rows][plant.n_outputs] */
} ism_loop;

/* What survives between two calls (chunks) and what the caller reads back. */
typedef struct {
    int64_t k;                         /* next step to take */
    int64_t row;                       /* rows recorded so far */
    int32_t fmu_terminated;            /* an FMU asked to end at the last DoStep (FMI 3) */
    int32_t stopped;                   /* ISM_RUNNING or why the run stopped */
    int32_t error_fmu;                 /* 0 controller, 1 plant */
    int32_t error_call;                /* ISM_CALL_* */
    int32_t error_status;              /* FMI status returned */
    double error_time;                 /* t_k of the failing call */
} ism_state;

ISM_EXPORT int ism_stepper_abi(void) { return ISM_STEPPER_ABI; }

ISM_EXPORT const char *ism_stepper_source_digest(void) { return ISM_STEPPER_SOURCE_DIGEST; }

ISM_EXPORT size_t ism_stepper_sizeof(int which) {
    switch (which) {
    case 0: return sizeof(ism_fmu);
    case 1: return sizeof(ism_loop);
    case 2: return sizeof(ism_state);
    default: return 0;
    }
}

/* fmpy raises on any status above Warning (fmi2/fmi3 Warning = 1); so does this loop. */
static int failed(int status) { return status > 1; }

static int fail(ism_state *st, int which, int call, int status, double t) {
    st->stopped = ISM_STOPPED_ERROR;
    st->error_fmu = which;
    st->error_call = call;
    st->error_status = status;
    st->error_time = t;
    return -1;
}

/* One array call of FMU f through fn (a get_* or set_* union): the FMI 2.0 and 3.0 functions
 * differ only in FMI 3.0's trailing nValues, which equals n (all variables are scalars), and in
 * the element type of Booleans, hence one buffer per version (v2, v3; the same for the others). */
#define ARRAY_CALL(f, fn, vr, n, v2, v3)                                                         \
    ((f)->fmi_major == 2 ? (int)(f)->fn.fmi2((f)->instance, (vr), (n), (v2))                     \
                         : (int)(f)->fn.fmi3((f)->instance, (vr), (n), (v3), (n)))

/* Read all outputs of one FMU into row[] (reals, Booleans, then Integers, as the Python reader). */
static int read_outputs(const ism_fmu *f, double *row, ism_state *st, int which, double t) {
    double real[ISM_MAX_VARS];
    uint32_t i;
    int status;
    if (f->n_real > 0) {
        status = ARRAY_CALL(f, get_real, f->real_vr, f->n_real, real, real);
        if (failed(status)) return fail(st, which, ISM_CALL_GET_REAL, status, t);
        for (i = 0; i < f->n_real; i++) row[f->real_col[i]] = real[i];
    }
    if (f->n_boolean > 0) {
        fmi2Boolean b2[ISM_MAX_VARS]; /* an int */
        fmi3Boolean b3[ISM_MAX_VARS]; /* a bool */
        status = ARRAY_CALL(f, get_boolean, f->boolean_vr, f->n_boolean, b2, b3);
        if (failed(status)) return fail(st, which, ISM_CALL_GET_BOOLEAN, status, t);
        for (i = 0; i < f->n_boolean; i++)
            row[f->boolean_col[i]] = f->fmi_major == 2 ? (double)b2[i] : (double)b3[i];
    }
    if (f->n_integer > 0) {
        int32_t n[ISM_MAX_VARS];
        status = ARRAY_CALL(f, get_integer, f->integer_vr, f->n_integer, n, n);
        if (failed(status)) return fail(st, which, ISM_CALL_GET_INTEGER, status, t);
        for (i = 0; i < f->n_integer; i++) row[f->integer_col[i]] = (double)n[i];
    }
    return 0;
}

/* Set the inputs of f from the other FMU's output row src[]. */
static int write_inputs(const ism_fmu *f, const double *src, ism_state *st, int which, double t) {
    double value[ISM_MAX_VARS];
    uint32_t i;
    int status;
    if (f->n_inputs == 0) return 0;
    for (i = 0; i < f->n_inputs; i++) value[i] = src[f->input_src_col[i]];
    status = ARRAY_CALL(f, set_real, f->input_vr, f->n_inputs, value, value);
    if (failed(status)) return fail(st, which, ISM_CALL_SET_REAL, status, t);
    return 0;
}

/* One DoStep; *terminated is set if the FMU asked to end the simulation (FMI 3 only). */
static int do_step(const ism_fmu *f, double t, double h, int *terminated, ism_state *st, int which) {
    int status;
    if (f->fmi_major == 2) {
        status = f->do_step.fmi2(f->instance, t, h, fmi2True);
    } else {
        fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
        fmi3Float64 last = t;
        status = f->do_step.fmi3(f->instance, t, h, fmi3True, &event, &terminate,
                                               &early, &last);
        if (!failed(status) && terminate) *terminated = 1;
    }
    if (failed(status)) return fail(st, which, ISM_CALL_DO_STEP, status, t);
    return 0;
}

static int counts_ok(const ism_fmu *f) {
    return f->n_outputs <= ISM_MAX_VARS && f->n_real <= ISM_MAX_VARS
        && f->n_boolean <= ISM_MAX_VARS && f->n_integer <= ISM_MAX_VARS && f->n_inputs <= ISM_MAX_VARS
        && f->n_real + f->n_boolean + f->n_integer == f->n_outputs && (f->fmi_major == 2 || f->fmi_major == 3);
}

/*
 * Run steps from st->k until the run stops (return 1) or until k reaches k_stop (return 0, the
 * caller may report progress and call again).  Returns -1 on an FMI error (details in *st) and
 * -2 on inconsistent arguments.
 */
ISM_EXPORT int ism_run_steps(const ism_fmu *controller, const ism_fmu *plant, const ism_loop *loop,
                             ism_state *st, int64_t k_stop) {
    const uint32_t nc = controller->n_outputs, np = plant->n_outputs;
    if (!counts_ok(controller) || !counts_ok(plant) || loop->record_every < 1 || loop->h <= 0.0
        || loop->steps == NULL || loop->controller_rec == NULL || loop->plant_rec == NULL
        || st->stopped != ISM_RUNNING || st->row < 0 || st->row >= loop->n_rows)
        return -2;
    for (;;) {
        const int64_t k = st->k;
        const double t = loop->t0 + (double)k * loop->h;
        const int record_now = (k % loop->record_every) == 0;
        /* Outputs go straight into the next free record row; if this step is not kept, the row is
         * simply overwritten later.  Rows are never short: at most n_end/record_every + 2 are
         * used, as the master allocates. */
        double *c_row, *p_row;
        int done, last, terminated = 0;
        if (st->row >= loop->n_rows) return -2;
        c_row = loop->controller_rec + (size_t)st->row * nc;
        p_row = loop->plant_rec + (size_t)st->row * np;

        if (read_outputs(plant, p_row, st, 1, t)) return -1;          /* plant(t_k) */
        if (loop->gauss_seidel && write_inputs(controller, p_row, st, 0, t)) return -1;
        if (read_outputs(controller, c_row, st, 0, t)) return -1;

        done = loop->done_col >= 0 && c_row[loop->done_col] != 0.0;
        last = done || k >= loop->n_end || st->fmu_terminated;
        if (last || record_now) {
            loop->steps[st->row] = k;
            st->row++;
        }
        if (last) {
            st->stopped = done ? ISM_STOPPED_PATH_DONE
                               : (st->fmu_terminated ? ISM_STOPPED_FMU_TERMINATED : ISM_STOPPED_T_END);
            return 1;
        }
        if (!loop->gauss_seidel && write_inputs(controller, p_row, st, 0, t)) return -1;
        if (write_inputs(plant, c_row, st, 1, t)) return -1;      /* held over [t_k, t_k+1) */
        /* Both FMUs step even if the controller asks to terminate, as in the Python master. */
        if (do_step(controller, t, loop->h, &terminated, st, 0)) return -1;
        if (do_step(plant, t, loop->h, &terminated, st, 1)) return -1;
        st->fmu_terminated = terminated;
        st->k = k + 1;
        if (st->k >= k_stop) return 0;
    }
}
