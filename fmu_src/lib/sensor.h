/* The pose sensor the controller reads: a sensor delay of the pose sampled at the communication
 * points, and seeded Gaussian noise on each reading. Hand-written: the noise must be the same
 * stream in every importer and across FMU state replay, drawn by a counter-based generator
 * whose counter is part of the FMU state. Python reference: plant_models/sensor.py. */
#ifndef SENSOR_H
#define SENSOR_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "actuator.h"

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* The pose (x, y, theta). */
#define SENSOR_CHANNELS 3

typedef struct {
    double delay;                   /* sensor delay [s]; 0: the pose at the reading's time */
    double sigma[SENSOR_CHANNELS];  /* standard deviations of the noise; 0: none */
    uint64_t seed;
    double initial[SENSOR_CHANNELS]; /* the reading before the first sample is delay old */
    /* State: the pose samples at the communication points (unused without delay), and the
     * number of readings taken, the noise stream's counter. */
    DelayLine line[SENSOR_CHANNELS];
    double readings;
} Sensor;

/* The sensor's state in a model's MODEL_STATE_IMAGE (fmu_core.h), the Sensor being the member
 * `s` of the ModelState. */
#define SENSOR_LINE_IMAGE(REAL, REALS, s, i)                                                     \
    REAL(s.line[i].head) REAL(s.line[i].count) REALS(s.line[i].t, DELAY_LINE_ENTRIES)            \
    REALS(s.line[i].u, DELAY_LINE_ENTRIES)
#define SENSOR_STATE_IMAGE(REAL, REALS, s)                                                       \
    SENSOR_LINE_IMAGE(REAL, REALS, s, 0) SENSOR_LINE_IMAGE(REAL, REALS, s, 1)                    \
    SENSOR_LINE_IMAGE(REAL, REALS, s, 2) REAL(s.readings)

/* Sets the sensor up from the plant's parameters, the start pose the reading before the first
 * sample is delay old; clears the samples and the counter. */
void sensor_setup(Sensor *s, double delay, double sigma_xy, double sigma_theta, int seed,
                  const double start[SENSOR_CHANNELS]);

/* Model Exchange has no communication steps to hold a slew-limited command over, sample the
 * pose at or draw a noise per reading: false, with the reason in `message`, if the command's
 * slew-rate limit `slew` (named slew_name), the sensor delay or its noise is on. */
bool sensor_chain_model_exchange(const Sensor *s, const char *slew_name, double slew,
                                 char *message, size_t size);

/* False for a state no run could produce (what a restored FMU state image is checked against). */
bool sensor_valid(const Sensor *s);

/* The standard normal deviate number k of channel c of the stream `seed`: Box-Muller on two
 * uniforms of a splitmix64 counter-based generator. */
double sensor_normal(uint64_t seed, int channel, double k);

/* The reading at the communication point t of the pose `pose` there: the sample that is
 * `delay` old (the newest taken at or before t - delay, up to the rounding of the master's
 * times), plus the noise of the current reading. Exactly the pose when delay and noise are 0. */
void sensor_read(const Sensor *s, double t, const double pose[SENSOR_CHANNELS],
                 double out[SENSOR_CHANNELS]);

/* At the start of a step from t: samples the pose there (with delay); false, with the reason in
 * `message`, if the delay would need more samples than a DelayLine holds. */
bool sensor_sample(Sensor *s, double t, double h, const double pose[SENSOR_CHANNELS],
                   char *message, size_t size);

/* At the end of a step: the next reading draws the next noise. */
void sensor_advance(Sensor *s);

/* The delay or the noise is on. */
bool sensor_active(const Sensor *s);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
