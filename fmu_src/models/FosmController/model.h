#ifndef MODEL_H
#define MODEL_H

#include "tracking.h"

/* A path-following controller (the framework holds the path). The law has no state of its own:
 * the reference point's arc length is vd (t - t_start), computed from the FMU's time. */
#define MODEL_FOLLOWS_PATH

#endif
