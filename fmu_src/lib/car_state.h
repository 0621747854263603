/* The model options (fmu_core.h) of the car-like plants, BicyclePlant and SingleTrackPlant: their
 * state beyond the variables is a CarPlant (car.h). Header-only: each model.h includes it. */
#ifndef CAR_STATE_H
#define CAR_STATE_H

#include "car.h"
#include "sensor.h"

typedef struct {
    CarPlant car;
    /* Co-simulation: the steering command held over the last step after the slew-rate limit
     * slew_delta (its start for the next), and the pose sensor. */
    double delta_held;
    Sensor sensor;
} ModelState;

#define MODEL_HAS_STATE
/* The latch and the dead time's line are the plant's state beyond its variables (the pose, the
 * steering angle, the speed and the single-track's yaw rate and slip are outputs); the rest of
 * CarPlant is set up from the parameters. */
#define MODEL_STATE_IMAGE(BOOL, REAL, REALS)                                                     \
    BOOL(car.latched) REAL(car.d1_latched) REAL(car.d2_latched) REAL(car.delta_line.head)        \
    REAL(car.delta_line.count) REALS(car.delta_line.t, DELAY_LINE_ENTRIES)                       \
    REALS(car.delta_line.u, DELAY_LINE_ENTRIES) REAL(delta_held)                                 \
    SENSOR_STATE_IMAGE(REAL, REALS, sensor)
#define MODEL_STATE_INVALID(state)                                                               \
    (!delay_line_valid(&(state)->car.delta_line) ? "delta_line"                                 \
     : !sensor_valid(&(state)->sensor)           ? "sensor"                                     \
                                                 : NULL)
#define MODEL_HAS_DO_STEP /* RK4 integration of the single-track (car_plant_step) */

#endif
