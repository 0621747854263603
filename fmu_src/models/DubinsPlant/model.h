#ifndef MODEL_H
#define MODEL_H

#include "disturbance.h"

/* The most RK4 steps one doStep may take: its sub-steps of at most max_step plus the splits at
 * telegraph switches (disturbance_max_splits). About 0.1 s of computing, so that no call
 * blocks an importer for long; a longer step is refused with a message, not truncated. */
#define PLANT_MAX_RK4_STEPS 1e6

typedef struct {
    DisturbanceChannel d1, d2;
} ModelState;

#endif
