#ifndef MODEL_H
#define MODEL_H

#include "path_follower.h"
#include "tracking.h"

/* The path, built from the `path` parameter at set-up; the super-twisting integrals z_v, z_w
 * are outputs (ModelData) and advance in model_do_step. */
typedef struct {
    PathFollower follower; /* the path and the committed nearest point of the projection */
} ModelState;

#define MODEL_HAS_RELEASE

#endif
