#ifndef MODEL_H
#define MODEL_H

#include "path.h"
#include "tracking.h"

/* The path, built from the `path` parameter at set-up. The law has no state of its own: the
 * reference point's arc length is vd (t - t_start), computed from the FMU's time. */
typedef struct {
    Path path;
} ModelState;

#endif
