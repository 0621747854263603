#ifndef MODEL_H
#define MODEL_H

#include "ism_design.h"
#include "ism_law.h"
#include "path.h"

/* The path, built from the `path` parameter at set-up; the controller itself is memoryless. */
typedef struct {
    Path path;
} ModelState;

#endif
