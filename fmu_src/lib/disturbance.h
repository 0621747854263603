/* Bounded, seeded disturbance profiles d1(t), d2(t) of eq. (1). The paper leaves the
 * signals open (docs/design.md, "Disturbances"); the definitions here are mirrored by
 * plant_models/disturbances.py. */
#ifndef DISTURBANCE_H
#define DISTURBANCE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define DISTURBANCE_TERMS 8

typedef enum { DIST_NONE, DIST_CONSTANT, DIST_SINE, DIST_RANDOM, DIST_TELEGRAPH } DisturbanceKind;

/* One channel (d1 or d2). */
typedef struct {
    DisturbanceKind kind;
    double bound;     /* d_bar; signed for the constant profile */
    double frequency; /* Hz */
    /* random: sum of sinusoids */
    double amplitude[DISTURBANCE_TERMS], term_frequency[DISTURBANCE_TERMS], phase[DISTURBANCE_TERMS];
    double amplitude_sum;
    /* telegraph: current sign on [last_switch, next_switch) and the generator state */
    double sign, next_switch;
    uint64_t rng;
    /* The plant asks for the same instant several times per step (outputs, the RK4 stages at
     * both ends of a sub-step); the smooth profiles cost 8 sines, so the last value is kept. */
    double cached_t, cached_value;
} DisturbanceChannel;

/* For an unknown name, writes the reason and the known names into `message` and returns false. */
bool disturbance_kind_from_name(const char *name, DisturbanceKind *kind, char *message, size_t size);

void disturbance_init(DisturbanceChannel *ch, DisturbanceKind kind, double bound, double frequency,
                      uint64_t seed, int channel_index);

/* Value at time t (right-continuous). Telegraph channels advance monotonically: t must not
 * decrease between calls beyond the last switch already passed. */
double disturbance_value(DisturbanceChannel *ch, double t);

/* First discontinuity strictly after t (INFINITY if none). */
double disturbance_next_switch(DisturbanceChannel *ch, double t);

#endif
