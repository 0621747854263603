#ifndef MODEL_H
#define MODEL_H

#include "design.h"
#include "control_law.h"

/* A path-following controller (the framework holds the path) with a memoryless law. */
#define MODEL_FOLLOWS_PATH

#endif
