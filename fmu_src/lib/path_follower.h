/* What every path-following controller does with its path (IsmController, BalluchiController,
 * FosmController, SosmController, LqdgController, and the rivals of docs/rivals.md): build it from the `path` parameter, project
 * the vehicle with the committed hint (docs/design.md, Paths: projection), commit at doStep, and
 * write the path outputs s, path_length, laps, path_done, y_tilde, theta_tilde. Python reference:
 * ism_controller/path_follower.py. */
#ifndef PATH_FOLLOWER_H
#define PATH_FOLLOWER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "path_geometry.h"
#include "path_format.h"

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef struct {
    Path path;
    PathHint hint;         /* committed at the last doStep */
    Projection pending;    /* the projection the current outputs come from */
    int pending_laps;
} PathFollower;

/* (Re)builds the path from the parameter text, freeing the previous one; R_low is what
 * "radius": "R_low" stands for. The hint is cleared, so the next projection is global. On
 * failure writes "Invalid path parameter: <message>" into `message` and leaves the path empty. */
bool path_follower_setup(PathFollower *f, const char *text, double R_low, char *message,
                         size_t size);

/* Projection of the pose with the committed hint (global before the first commit); it becomes
 * the pending projection that path_follower_commit commits. */
const Projection *path_follower_project(PathFollower *f, double x, double y, double theta);

/* Writes the path outputs of the pending projection. */
void path_follower_outputs(const PathFollower *f, double *s, double *path_length, int32_t *laps,
                           bool *path_done, double *y_tilde, double *theta_tilde);

/* At doStep: the pending projection becomes the hint of the next one. */
void path_follower_commit(PathFollower *f);

/* Frees the path (when the FMU is freed or reset, and before a rebuild). */
void path_follower_release(PathFollower *f);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
