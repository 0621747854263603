#include "sensor.h"

#include <float.h>
#include <math.h>
#include <stdio.h>

/* splitmix64's finaliser, as in disturbances.c: a bijective mix, so that the deviates of
 * neighbouring counters are unrelated. */
static uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

void sensor_setup(Sensor *s, double delay, double sigma_xy, double sigma_theta, int seed,
                  const double start[SENSOR_CHANNELS]) {
    *s = (Sensor){.delay = delay, .sigma = {sigma_xy, sigma_xy, sigma_theta},
                  .seed = (uint64_t)seed};
    for (int i = 0; i < SENSOR_CHANNELS; i++) {
        s->initial[i] = start[i];
        delay_line_clear(&s->line[i]);
    }
    s->readings = 0.0;
}

bool sensor_chain_model_exchange(const Sensor *s, const char *slew_name, double slew,
                                 char *message, size_t size) {
    const char *name[4] = {slew_name, "sensor_delay", "sigma_xy", "sigma_theta"};
    double value[4] = {slew, s->delay, s->sigma[0], s->sigma[2]};
    for (int i = 0; i < 4; i++)
        if (value[i] > 0.0) {
            snprintf(message, size, "%s = %g: the Model Exchange interface has no communication "
                     "steps to hold a slew-limited command over, sample the pose at or draw a "
                     "noise per reading; set %s = 0, or use the co-simulation interface",
                     name[i], value[i], name[i]);
            return false;
        }
    return true;
}

/* Sample times this close to a reading's time t are taken as at it (the master's t_k + delay
 * and the t_j that should equal it may differ by rounding), as the actuator's delay does. */
static double sensor_tolerance(const Sensor *s, double t) {
    return 16.0 * DBL_EPSILON * (fabs(t) + s->delay);
}

bool sensor_valid(const Sensor *s) {
    for (int i = 0; i < SENSOR_CHANNELS; i++)
        if (!delay_line_valid(&s->line[i])) return false;
    return s->readings >= 0.0 && s->readings <= 0x1.0p53 && s->readings == floor(s->readings);
}

double sensor_normal(uint64_t seed, int channel, double k) {
    uint64_t key = mix64(seed * 0x9E3779B97F4A7C15ULL + (uint64_t)channel);
    uint64_t a = mix64(key ^ mix64(2u * (uint64_t)k)), b = mix64(key ^ mix64(2u * (uint64_t)k + 1u));
    /* u1 in (0, 1]: the logarithm stays finite */
    double u1 = ((double)(a >> 11) + 1.0) * 0x1.0p-53, u2 = (double)(b >> 11) * 0x1.0p-53;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

bool sensor_active(const Sensor *s) {
    return s->delay > 0.0 || s->sigma[0] > 0.0 || s->sigma[1] > 0.0 || s->sigma[2] > 0.0;
}

void sensor_read(const Sensor *s, double t, const double pose[SENSOR_CHANNELS],
                 double out[SENSOR_CHANNELS]) {
    double tol = sensor_tolerance(s, t);
    for (int i = 0; i < SENSOR_CHANNELS; i++) {
        double value = s->delay > 0.0 ? delay_line_value(&s->line[i], s->delay, t + tol, t,
                                                         pose[i], s->initial[i])
                                      : pose[i];
        if (s->sigma[i] > 0.0) value += s->sigma[i] * sensor_normal(s->seed, i, s->readings);
        out[i] = value;
    }
}

bool sensor_sample(Sensor *s, double t, double h, const double pose[SENSOR_CHANNELS],
                   char *message, size_t size) {
    if (!(s->delay > 0.0)) return true;
    for (int i = 0; i < SENSOR_CHANNELS; i++) {
        /* every line holds the same times: a refusal happens on the first, before any change */
        if (!delay_line_push(&s->line[i], s->delay, t, pose[i], sensor_tolerance(s, t))) {
            snprintf(message, size, "sensor_delay = %g s needs more than the %d pose samples of "
                     "the sensor at the step h = %g s; take communication steps of at least "
                     "sensor_delay/%d, or a shorter sensor_delay", s->delay, DELAY_LINE_ENTRIES,
                     h, DELAY_LINE_ENTRIES - 1);
            return false;
        }
    }
    return true;
}

void sensor_advance(Sensor *s) { s->readings += 1.0; }
