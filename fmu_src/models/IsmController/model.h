#ifndef MODEL_H
#define MODEL_H

#include "ism_design.h"
#include "ism_law.h"
#include "path.h"

/* State derived from the parameters at set-up; the controller itself is memoryless. */
typedef struct {
    Path path;
    IsmDesign design;
} ModelState;

#endif
