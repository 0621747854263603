#include "path_follower.h"

#include <stdio.h>
#include <string.h>

bool path_follower_setup(PathFollower *f, const char *text, double R_low, char *message,
                         size_t size) {
    path_follower_release(f);
    char reason[PATH_MESSAGE_SIZE];
    if (!path_parse(text, R_low, &f->path, reason, sizeof reason)) {
        snprintf(message, size, "Invalid path parameter: %s", reason);
        return false;
    }
    return true;
}

const Projection *path_follower_project(PathFollower *f, double x, double y, double theta) {
    path_project(&f->path, &f->hint, x, y, theta, &f->pending);
    f->pending_laps = path_laps(&f->path, &f->hint, &f->pending);
    return &f->pending;
}

void path_follower_outputs(const PathFollower *f, double *s, double *path_length, int32_t *laps,
                           bool *path_done, double *y_tilde, double *theta_tilde) {
    const Projection *pr = &f->pending;
    *s = pr->s;
    *path_length = f->path.length;
    *laps = f->pending_laps;
    *path_done = !f->path.closed && pr->s >= f->path.length;
    *y_tilde = pr->y_tilde;
    *theta_tilde = pr->theta_tilde;
}

void path_follower_commit(PathFollower *f) {
    f->hint.valid = true;
    f->hint.segment = f->pending.segment;
    f->hint.u = f->pending.u;
    f->hint.s = f->path.segments[f->pending.segment].s0 + f->pending.u;
    f->hint.s_wrapped = f->pending.s;
    f->hint.laps = f->pending_laps;
}

void path_follower_release(PathFollower *f) {
    path_free(&f->path);
    memset(&f->hint, 0, sizeof f->hint);
    memset(&f->pending, 0, sizeof f->pending);
    f->pending_laps = 0;
}
