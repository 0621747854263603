#ifndef MODEL_H
#define MODEL_H

#include "actuator.h"
#include "disturbances.h"
#include "sensor.h"

/* The most RK4 steps one doStep may take: its sub-steps of at most max_step plus the splits at
 * telegraph switches (disturbance_max_splits) and at the delayed command's switches (at most
 * one per held command). Each costs at most 48 sines (the random profile at three stage times,
 * two channels), so no call blocks an importer for long; a longer step is refused with a
 * message, not truncated. 1e5 admits h = 100 s at the default max_step. */
#define PLANT_MAX_RK4_STEPS 1e5

/* The shortest lag tau_omega > 0 admitted: below it the lag's eigenvalue -1/tau_omega makes
 * the Model Exchange interface stiff beyond what an importer's integrator resolves. */
#define TAU_MIN 1e-6

typedef struct {
    DisturbanceChannel d1, d2;
    /* Model Exchange: a piecewise-constant (telegraph) disturbance is a discrete state, taken
     * at each event (model_event_update) and held in Continuous-Time Mode, so that an
     * integrator evaluating at or beyond the next switch before its time event still sees
     * the current piece. Co-simulation never latches. */
    bool latched;
    double d1_latched, d2_latched;
    /* Co-simulation: the turn-rate commands of the transport delay delay_omega (unused at 0). */
    DelayLine omega_line;
    /* Co-simulation: the turn-rate command held over the last step after the slew-rate limit
     * slew_omega (its start for the next), and the pose sensor. */
    double omega_held;
    Sensor sensor;
} ModelState;

#define MODEL_HAS_STATE
/* The latch and the delay line are the plant's state beyond its variables (the lag's state is
 * the output omega_lag): the profiles are functions of the time and the parameters, their
 * caches are refilled on demand. */
#define MODEL_STATE_IMAGE(BOOL, REAL, REALS)                                                     \
    BOOL(latched) REAL(d1_latched) REAL(d2_latched) REAL(omega_line.head)                        \
    REAL(omega_line.count) REALS(omega_line.t, DELAY_LINE_ENTRIES)                               \
    REALS(omega_line.u, DELAY_LINE_ENTRIES) REAL(omega_held) SENSOR_STATE_IMAGE(REAL, REALS, sensor)
/* A restored image's delay line must be one the plant could have built. */
#define MODEL_STATE_INVALID(state)                                                               \
    (!delay_line_valid(&(state)->omega_line) ? "omega_line"                                     \
     : !sensor_valid(&(state)->sensor)       ? "sensor"                                         \
                                             : NULL)
#define MODEL_HAS_DO_STEP /* RK4 integration of eq. (1) over the step */

#endif
