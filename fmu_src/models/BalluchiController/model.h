#ifndef MODEL_H
#define MODEL_H

#include "ism_design.h"
#include "ism_law.h"
#include "path_follower.h"

/* The path, built from the `path` parameter at set-up, and the committed nearest point the
 * projection searches around; the control law itself is memoryless. */
typedef struct {
    PathFollower follower;
} ModelState;

#define MODEL_HAS_RELEASE

#endif
