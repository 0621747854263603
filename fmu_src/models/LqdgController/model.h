#ifndef MODEL_H
#define MODEL_H

#include "path_follower.h"

/* The path, built from the `path` parameter at set-up; the controller itself is memoryless. */
typedef struct {
    PathFollower follower; /* the path and the committed nearest point of the projection */
} ModelState;

#define MODEL_HAS_RELEASE

#endif
