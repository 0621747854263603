/*
 * The practical limit of a master: a plain C program that loads the two extracted FMU
 * binaries (dlopen on POSIX, LoadLibrary on Windows) and runs the Gauss-Seidel closed loop
 * (docs/design.md, "Master: orderings") with nothing else around it.  Compiled and driven by
 * benchmarks/bench_stepping.py, which writes the configuration (FMU binaries, value references,
 * parameters) to a file, and, cross-compiled for each platform the FMUs carry binaries for, by
 * tests/fmus/test_cross.py (Windows under wine, aarch64 under qemu-user):
 *
 *   plain_loop CONFIG      prints, per repetition: steps, loop seconds, total seconds, final x, y;
 *                          with "trace 1" in CONFIG first every recorded row, one line per step:
 *                          the plant's then the controller's outputs as the 16 hex digits of
 *                          their bits (exact, and independent of the C library's printf)
 *
 * Per step it makes exactly the FMI calls of cosim/engine/master.py: GetReal(plant),
 * SetReal(controller), GetReal + GetBoolean(controller), record both rows, SetReal(plant),
 * DoStep(controller), DoStep(plant); it stops at path_done or n_end.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#define MAXV 64
#define MAXP 64

typedef struct {
    int kind; /* 'r' real, 'i' int, 'b' bool, 's' string */
    unsigned vr;
    double real;
    long integer;
    char text[256];
} Param;

typedef struct {
    char lib[4096], guid[256], resource[4096], name[64];
    void *dll;
    void *inst;
    Param params[MAXP];
    int n_params;
    unsigned out_real[MAXV], out_bool[MAXV], in_vr[MAXV], in_src[MAXV];
    int n_real, n_bool, n_in;
    /* FMI 2 */
    fmi2InstantiateTYPE *f2_instantiate;
    fmi2SetupExperimentTYPE *f2_setup;
    fmi2EnterInitializationModeTYPE *f2_enter_init;
    fmi2ExitInitializationModeTYPE *f2_exit_init;
    fmi2GetRealTYPE *f2_get_real;
    fmi2GetBooleanTYPE *f2_get_bool;
    fmi2SetRealTYPE *f2_set_real;
    fmi2SetIntegerTYPE *f2_set_int;
    fmi2SetBooleanTYPE *f2_set_bool;
    fmi2SetStringTYPE *f2_set_string;
    fmi2DoStepTYPE *f2_do_step;
    fmi2TerminateTYPE *f2_terminate;
    fmi2FreeInstanceTYPE *f2_free;
    /* FMI 3 */
    fmi3InstantiateCoSimulationTYPE *f3_instantiate;
    fmi3EnterInitializationModeTYPE *f3_enter_init;
    fmi3ExitInitializationModeTYPE *f3_exit_init;
    fmi3GetFloat64TYPE *f3_get_real;
    fmi3GetBooleanTYPE *f3_get_bool;
    fmi3SetFloat64TYPE *f3_set_real;
    fmi3SetInt32TYPE *f3_set_int;
    fmi3SetBooleanTYPE *f3_set_bool;
    fmi3SetStringTYPE *f3_set_string;
    fmi3DoStepTYPE *f3_do_step;
    fmi3TerminateTYPE *f3_terminate;
    fmi3FreeInstanceTYPE *f3_free;
} Fmu;

static int fmi = 2;
static double h = 1e-3, t0 = 0.0;
static long n_end = 1, reps = 1, trace = 0;
static int done_index = -1;

static void die(const char *what) {
    fprintf(stderr, "plain_loop: %s\n", what);
    exit(2);
}

static void check(int status, const char *what) {
    if (status > 1) { /* above Warning, as the Python master */
        fprintf(stderr, "plain_loop: %s failed with status %d\n", what, status);
        exit(1);
    }
}

#ifdef _WIN32
static double now(void) {
    LARGE_INTEGER count, frequency;
    QueryPerformanceCounter(&count);
    QueryPerformanceFrequency(&frequency);
    return (double)count.QuadPart / (double)frequency.QuadPart;
}

static void *open_library(const char *path) {
    void *dll = (void *)LoadLibraryA(path);
    if (!dll) die("LoadLibrary failed");
    return dll;
}

/* GetProcAddress returns a function pointer of another type; the memcpy below copies it. */
static void (*find_symbol(void *dll, const char *name))(void) {
    return (void (*)(void))GetProcAddress((HMODULE)dll, name);
}
#else
static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void *open_library(const char *path) {
    void *dll = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!dll) die(dlerror());
    return dll;
}

/* dlsym returns an object pointer; ISO C has no conversion to function pointers, POSIX
 * guarantees this memcpy works. */
static void (*find_symbol(void *dll, const char *name))(void) {
    void (*f)(void);
    void *p = dlsym(dll, name);
    memcpy(&f, &p, sizeof f);
    return f;
}
#endif

#define LOAD(f, fieldname, symbol)                                         \
    do {                                                                   \
        void (*p_)(void) = find_symbol((f)->dll, symbol);                  \
        if (!p_) die("missing symbol " symbol);                            \
        memcpy(&(f)->fieldname, &p_, sizeof p_);                           \
    } while (0)

static void load(Fmu *f) {
    f->dll = open_library(f->lib);
    if (fmi == 2) {
        LOAD(f, f2_instantiate, "fmi2Instantiate");
        LOAD(f, f2_setup, "fmi2SetupExperiment");
        LOAD(f, f2_enter_init, "fmi2EnterInitializationMode");
        LOAD(f, f2_exit_init, "fmi2ExitInitializationMode");
        LOAD(f, f2_get_real, "fmi2GetReal");
        LOAD(f, f2_get_bool, "fmi2GetBoolean");
        LOAD(f, f2_set_real, "fmi2SetReal");
        LOAD(f, f2_set_int, "fmi2SetInteger");
        LOAD(f, f2_set_bool, "fmi2SetBoolean");
        LOAD(f, f2_set_string, "fmi2SetString");
        LOAD(f, f2_do_step, "fmi2DoStep");
        LOAD(f, f2_terminate, "fmi2Terminate");
        LOAD(f, f2_free, "fmi2FreeInstance");
    } else {
        LOAD(f, f3_instantiate, "fmi3InstantiateCoSimulation");
        LOAD(f, f3_enter_init, "fmi3EnterInitializationMode");
        LOAD(f, f3_exit_init, "fmi3ExitInitializationMode");
        LOAD(f, f3_get_real, "fmi3GetFloat64");
        LOAD(f, f3_get_bool, "fmi3GetBoolean");
        LOAD(f, f3_set_real, "fmi3SetFloat64");
        LOAD(f, f3_set_int, "fmi3SetInt32");
        LOAD(f, f3_set_bool, "fmi3SetBoolean");
        LOAD(f, f3_set_string, "fmi3SetString");
        LOAD(f, f3_do_step, "fmi3DoStep");
        LOAD(f, f3_terminate, "fmi3Terminate");
        LOAD(f, f3_free, "fmi3FreeInstance");
    }
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", (int)status, category, message);
}

static const fmi2CallbackFunctions callbacks2 = {logger2, calloc, free, NULL, NULL};

static void instantiate(Fmu *f) {
    int i;
    if (fmi == 2) {
        f->inst = f->f2_instantiate(f->name, fmi2CoSimulation, f->guid, f->resource, &callbacks2,
                                    fmi2False, fmi2False);
        if (!f->inst) die("fmi2Instantiate failed");
        check(f->f2_setup(f->inst, fmi2False, 0.0, t0, fmi2False, 0.0), "fmi2SetupExperiment");
        check(f->f2_enter_init(f->inst), "fmi2EnterInitializationMode");
    } else {
        f->inst = f->f3_instantiate(f->name, f->guid, f->resource, fmi3False, fmi3False, fmi3False,
                                    fmi3False, NULL, 0, NULL, logger3, NULL);
        if (!f->inst) die("fmi3InstantiateCoSimulation failed");
        check(f->f3_enter_init(f->inst, fmi3False, 0.0, t0, fmi3False, 0.0),
              "fmi3EnterInitializationMode");
    }
    for (i = 0; i < f->n_params; i++) {
        Param *p = &f->params[i];
        if (fmi == 2) {
            fmi2Integer iv = (fmi2Integer)p->integer;
            fmi2Boolean bv = p->integer != 0;
            fmi2String sv = p->text;
            if (p->kind == 'r') check(f->f2_set_real(f->inst, &p->vr, 1, &p->real), "set real");
            if (p->kind == 'i') check(f->f2_set_int(f->inst, &p->vr, 1, &iv), "set integer");
            if (p->kind == 'b') check(f->f2_set_bool(f->inst, &p->vr, 1, &bv), "set boolean");
            if (p->kind == 's') check(f->f2_set_string(f->inst, &p->vr, 1, &sv), "set string");
        } else {
            fmi3Int32 iv = (fmi3Int32)p->integer;
            fmi3Boolean bv = p->integer != 0;
            fmi3String sv = p->text;
            if (p->kind == 'r') check(f->f3_set_real(f->inst, &p->vr, 1, &p->real, 1), "set real");
            if (p->kind == 'i') check(f->f3_set_int(f->inst, &p->vr, 1, &iv, 1), "set integer");
            if (p->kind == 'b') check(f->f3_set_bool(f->inst, &p->vr, 1, &bv, 1), "set boolean");
            if (p->kind == 's') check(f->f3_set_string(f->inst, &p->vr, 1, &sv, 1), "set string");
        }
    }
}

/* Real outputs into row[0..n_real), Booleans after them as 0.0 / 1.0. */
static void get_outputs(Fmu *f, double *row) {
    int i;
    if (fmi == 2) {
        fmi2Boolean b[MAXV];
        check(f->f2_get_real(f->inst, f->out_real, (size_t)f->n_real, row), "GetReal");
        if (f->n_bool) {
            check(f->f2_get_bool(f->inst, f->out_bool, (size_t)f->n_bool, b), "GetBoolean");
            for (i = 0; i < f->n_bool; i++) row[f->n_real + i] = (double)b[i];
        }
    } else {
        fmi3Boolean b[MAXV];
        check(f->f3_get_real(f->inst, f->out_real, (size_t)f->n_real, row, (size_t)f->n_real),
              "GetFloat64");
        if (f->n_bool) {
            check(f->f3_get_bool(f->inst, f->out_bool, (size_t)f->n_bool, b, (size_t)f->n_bool),
                  "GetBoolean");
            for (i = 0; i < f->n_bool; i++) row[f->n_real + i] = (double)b[i];
        }
    }
}

static void set_inputs(Fmu *f, const double *src_row) {
    double v[MAXV];
    int i;
    for (i = 0; i < f->n_in; i++) v[i] = src_row[f->in_src[i]];
    if (fmi == 2)
        check(f->f2_set_real(f->inst, f->in_vr, (size_t)f->n_in, v), "SetReal");
    else
        check(f->f3_set_real(f->inst, f->in_vr, (size_t)f->n_in, v, (size_t)f->n_in), "SetFloat64");
}

static void do_step(Fmu *f, double t) {
    if (fmi == 2) {
        check(f->f2_do_step(f->inst, t, h, fmi2True), "fmi2DoStep");
    } else {
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        check(f->f3_do_step(f->inst, t, h, fmi3True, &event, &terminate, &early, &last),
              "fmi3DoStep");
    }
}

static void finish(Fmu *f) {
    if (fmi == 2) {
        check(f->f2_terminate(f->inst), "fmi2Terminate");
        f->f2_free(f->inst);
    } else {
        check(f->f3_terminate(f->inst), "fmi3Terminate");
        f->f3_free(f->inst);
    }
}

static void read_config(const char *path, Fmu *c, Fmu *p) {
    char key[64], who[64];
    FILE *in = fopen(path, "r");
    if (!in) die("cannot open the configuration file");
    while (fscanf(in, "%63s", key) == 1) {
        Fmu *f;
        int i, n;
        if (!strcmp(key, "fmi")) { if (fscanf(in, "%d", &fmi) != 1) die("fmi"); continue; }
        if (!strcmp(key, "h")) { if (fscanf(in, "%lf", &h) != 1) die("h"); continue; }
        if (!strcmp(key, "t0")) { if (fscanf(in, "%lf", &t0) != 1) die("t0"); continue; }
        if (!strcmp(key, "n_end")) { if (fscanf(in, "%ld", &n_end) != 1) die("n_end"); continue; }
        if (!strcmp(key, "reps")) { if (fscanf(in, "%ld", &reps) != 1) die("reps"); continue; }
        if (!strcmp(key, "trace")) { if (fscanf(in, "%ld", &trace) != 1) die("trace"); continue; }
        if (!strcmp(key, "done")) { if (fscanf(in, "%d", &done_index) != 1) die("done"); continue; }
        if (fscanf(in, "%63s", who) != 1) die("truncated configuration");
        f = !strcmp(who, "controller") ? c : p;
        if (!strcmp(key, "fmu")) {
            if (fscanf(in, "%4095s %255s %4095s %63s", f->lib, f->guid, f->resource, f->name) != 4)
                die("fmu");
        } else if (!strcmp(key, "param")) {
            char kind[16];
            Param *q = &f->params[f->n_params];
            if (f->n_params >= MAXP || fscanf(in, "%15s %u", kind, &q->vr) != 2) die("param");
            q->kind = kind[0];
            if (q->kind == 'r' && fscanf(in, "%lf", &q->real) != 1) die("param real");
            if ((q->kind == 'i' || q->kind == 'b') && fscanf(in, "%ld", &q->integer) != 1)
                die("param int");
            if (q->kind == 's' && fscanf(in, "%255s", q->text) != 1) die("param string");
            f->n_params++;
        } else if (!strcmp(key, "real") || !strcmp(key, "bool")) {
            unsigned *vr = key[0] == 'r' ? f->out_real : f->out_bool;
            if (fscanf(in, "%d", &n) != 1 || n > MAXV) die("outputs");
            for (i = 0; i < n; i++) if (fscanf(in, "%u", &vr[i]) != 1) die("outputs");
            if (key[0] == 'r') f->n_real = n; else f->n_bool = n;
        } else if (!strcmp(key, "inputs")) {
            if (fscanf(in, "%d", &n) != 1 || n > MAXV) die("inputs");
            for (i = 0; i < n; i++) if (fscanf(in, "%u %u", &f->in_vr[i], &f->in_src[i]) != 2) die("inputs");
            f->n_in = n;
        } else {
            die("unknown configuration key");
        }
    }
    fclose(in);
}

static void print_rows(const double *rec, long n_rows, size_t width) {
    long k;
    size_t i;
    for (k = 0; k < n_rows; k++)
        for (i = 0; i < width; i++) {
            uint64_t bits;
            memcpy(&bits, &rec[(size_t)k * width + i], sizeof bits);
            printf("%08lx%08lx%c", (unsigned long)(bits >> 32), (unsigned long)(bits & 0xffffffffu),
                   i + 1 < width ? ' ' : '\n');
        }
}

int main(int argc, char **argv) {
    static Fmu controller, plant;
    double *rec;
    size_t nc, np, width;
    long rep;
    if (argc != 2) die("usage: plain_loop CONFIG");
    read_config(argv[1], &controller, &plant);
    load(&controller);
    load(&plant);
    nc = (size_t)(controller.n_real + controller.n_bool);
    np = (size_t)(plant.n_real + plant.n_bool);
    width = nc + np;
    /* every step is recorded, as the master does with record_every = 1 */
    rec = malloc(sizeof(double) * width * (size_t)(n_end + 2));
    if (!rec) die("out of memory");
    for (rep = 0; rep < reps; rep++) {
        double start = now(), loop_start, loop_end, *p_row = rec, *c_row = rec + np;
        long k;
        instantiate(&controller);
        instantiate(&plant);
        /* initialisation as cosim/engine/master.py: controller <- plant(t0), plant <- controller */
        get_outputs(&plant, p_row);
        set_inputs(&controller, p_row);
        get_outputs(&controller, c_row);
        set_inputs(&plant, c_row);
        if (fmi == 2) {
            check(plant.f2_exit_init(plant.inst), "exit init");
            check(controller.f2_exit_init(controller.inst), "exit init");
        } else {
            check(plant.f3_exit_init(plant.inst), "exit init");
            check(controller.f3_exit_init(controller.inst), "exit init");
        }
        loop_start = now();
        for (k = 0;; k++) {
            double t = t0 + (double)k * h;
            p_row = rec + (size_t)k * width;
            c_row = p_row + np;
            get_outputs(&plant, p_row);
            set_inputs(&controller, p_row);
            get_outputs(&controller, c_row);
            if ((done_index >= 0 && c_row[controller.n_real + done_index] != 0.0) || k >= n_end)
                break;
            set_inputs(&plant, c_row);
            do_step(&controller, t);
            do_step(&plant, t);
        }
        loop_end = now();
        finish(&plant);
        finish(&controller);
        if (trace) print_rows(rec, k + 1, width);
        printf("steps %ld loop_s %.9f total_s %.9f x %.17g y %.17g\n", k, loop_end - loop_start,
               now() - start, p_row[0], p_row[1]);
        fflush(stdout);
    }
    free(rec);
    return 0;
}
