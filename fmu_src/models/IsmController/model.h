#ifndef MODEL_H
#define MODEL_H

#include "ism_design.h"
#include "ism_law.h"
#include "path_follower.h"

/* State derived from the parameters at set-up, and the committed nearest point the projection
 * searches around; the control law itself is memoryless. */
typedef struct {
    PathFollower follower;
    IsmDesign design;
} ModelState;

#define MODEL_HAS_RELEASE

#endif
