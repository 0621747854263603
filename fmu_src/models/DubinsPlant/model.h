#ifndef MODEL_H
#define MODEL_H

#include "disturbances.h"

/* The most RK4 steps one doStep may take: its sub-steps of at most max_step plus the splits at
 * telegraph switches (disturbance_max_splits). Each costs at most 48 sines (the random profile
 * at three stage times, two channels), so no call blocks an importer for long; a longer step
 * is refused with a message, not truncated. 1e5 admits h = 100 s at the default max_step. */
#define PLANT_MAX_RK4_STEPS 1e5

typedef struct {
    DisturbanceChannel d1, d2;
    /* Model Exchange: a piecewise-constant (telegraph) disturbance is a discrete state, taken
     * at each event (model_event_update) and held in Continuous-Time Mode, so that an
     * integrator evaluating at or beyond the next switch before its time event still sees
     * the current piece. Co-simulation never latches. */
    bool latched;
    double d1_latched, d2_latched;
} ModelState;

#define MODEL_HAS_STATE
/* The latch is the plant's only state beyond its variables: the profiles are functions of the
 * time and the parameters, their caches are refilled on demand. */
#define MODEL_STATE_IMAGE(BOOL, REAL) BOOL(latched) REAL(d1_latched) REAL(d2_latched)
#define MODEL_HAS_DO_STEP /* RK4 integration of eq. (1) over the step */

#endif
