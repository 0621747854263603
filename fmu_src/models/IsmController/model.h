#ifndef MODEL_H
#define MODEL_H

#include "design.h"
#include "control_law.h"

/* A path-following controller (the framework holds the path) with a memoryless law; what it
 * derives from the parameters at set-up is the design the checks and in_S use. */
typedef struct {
    IsmDesign design;
} ModelState;

#define MODEL_HAS_STATE
#define MODEL_FOLLOWS_PATH

#endif
