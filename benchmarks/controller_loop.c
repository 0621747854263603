/*
 * The IsmController FMU alone in a C loop (benchmarks/bench_controller_path.py builds and runs
 * it): per step it sets the vehicle pose x, y, theta, reads the outputs omega and s, and calls
 * fmi2DoStep, which commits the nearest point. No plant and no Python in the loop, so the time
 * per step is the controller's, projection included.
 *
 *   controller_loop LIB GUID PATH_FILE POSES_FILE N_STEPS VR_X VR_Y VR_THETA VR_PATH VR_OMEGA VR_S
 *
 * PATH_FILE holds the `path` parameter string, POSES_FILE N_STEPS x 3 doubles (x, y, theta);
 * the value references come from the modelDescription.xml.
 * Prints "<nanoseconds per step> <checksum of omega + s>".
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    (void)category;
    if (status >= fmi2Error) fprintf(stderr, "%s: %s\n", name, message);
}

static char *read_all(const char *file, size_t *size) {
    FILE *f = fopen(file, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    if (buf) buf[n] = '\0';
    *size = (size_t)n;
    return buf;
}

#define LOAD(var, type, name)                                                                    \
    type *var = (type *)dlsym(dll, name);                                                        \
    if (!var) return fprintf(stderr, "missing %s\n", name), 2

int main(int argc, char **argv) {
    if (argc != 12) return fprintf(stderr, "usage: controller_loop LIB GUID PATH POSES N VRs\n"), 1;
    void *dll = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!dll) return fprintf(stderr, "%s\n", dlerror()), 2;
    LOAD(instantiate, fmi2InstantiateTYPE, "fmi2Instantiate");
    LOAD(enter_init, fmi2EnterInitializationModeTYPE, "fmi2EnterInitializationMode");
    LOAD(exit_init, fmi2ExitInitializationModeTYPE, "fmi2ExitInitializationMode");
    LOAD(set_string, fmi2SetStringTYPE, "fmi2SetString");
    LOAD(set_real, fmi2SetRealTYPE, "fmi2SetReal");
    LOAD(get_real, fmi2GetRealTYPE, "fmi2GetReal");
    LOAD(do_step, fmi2DoStepTYPE, "fmi2DoStep");
    LOAD(free_instance, fmi2FreeInstanceTYPE, "fmi2FreeInstance");
    size_t size, pose_bytes;
    char *path = read_all(argv[3], &size);
    double *poses = (double *)read_all(argv[4], &pose_bytes);
    long n = atol(argv[5]);
    if (!path || !poses || pose_bytes < (size_t)n * 3 * sizeof(double)) return 3;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("bench", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2False);
    const fmi2ValueReference vr_pose[3] = {(fmi2ValueReference)atol(argv[6]),
                                           (fmi2ValueReference)atol(argv[7]),
                                           (fmi2ValueReference)atol(argv[8])};
    const fmi2ValueReference vr_path = (fmi2ValueReference)atol(argv[9]);
    const fmi2ValueReference vr_out[2] = {(fmi2ValueReference)atol(argv[10]),
                                          (fmi2ValueReference)atol(argv[11])};
    fmi2String text = path;
    if (!c || enter_init(c) > fmi2Warning || set_string(c, &vr_path, 1, &text) > fmi2Warning ||
        set_real(c, vr_pose, 3, poses) > fmi2Warning || exit_init(c) > fmi2Warning)
        return fprintf(stderr, "initialisation failed\n"), 4;
    double h = 1e-3, out[2], checksum = 0.0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < n; k++) {
        if (set_real(c, vr_pose, 3, poses + 3 * k) > fmi2Warning ||
            get_real(c, vr_out, 2, out) > fmi2Warning || do_step(c, k * h, h, fmi2True) > fmi2Warning)
            return fprintf(stderr, "step %ld failed\n", k), 5;
        checksum += out[0] + out[1];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)n;
    printf("%.1f %.17g\n", ns, checksum);
    free_instance(c);
    free(path);
    free(poses);
    return 0;
}
