#ifndef MODEL_H
#define MODEL_H

#include "geometric_laws.h"

/* A path-following controller (the framework holds the path) with a memoryless law. */
#define MODEL_FOLLOWS_PATH

#endif
