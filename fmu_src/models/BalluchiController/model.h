#ifndef MODEL_H
#define MODEL_H

#include "ism_design.h"
#include "ism_law.h"

/* A path-following controller (the framework holds the path) with a memoryless law. */
#define MODEL_FOLLOWS_PATH

#endif
