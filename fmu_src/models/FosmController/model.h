#ifndef MODEL_H
#define MODEL_H

#include "path_follower.h"
#include "tracking.h"

/* The path, built from the `path` parameter at set-up. The law has no state of its own: the
 * reference point's arc length is vd (t - t_start), computed from the FMU's time. */
typedef struct {
    PathFollower follower; /* the path and the committed nearest point of the projection */
} ModelState;

#define MODEL_HAS_RELEASE

#endif
