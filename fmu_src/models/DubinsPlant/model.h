#ifndef MODEL_H
#define MODEL_H

#include "disturbance.h"

typedef struct {
    DisturbanceChannel d1, d2;
} ModelState;

#endif
