#include "disturbance.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* splitmix64 (Steele, Lea, Flood 2014): tiny, seedable from any integer, and trivially
 * reproduced in Python, so the C and reference profiles are the same numbers. */
static uint64_t splitmix64(uint64_t *state) {
    uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static double uniform(uint64_t *state) { return (double)(splitmix64(state) >> 11) * 0x1.0p-53; }

static const struct {
    const char *name;
    DisturbanceKind kind;
} KINDS[] = {{"none", DIST_NONE},
             {"constant", DIST_CONSTANT},
             {"sine", DIST_SINE},
             {"random", DIST_RANDOM},
             {"telegraph", DIST_TELEGRAPH}};

bool disturbance_kind_from_name(const char *name, DisturbanceKind *kind, char *message, size_t size) {
    size_t n = sizeof KINDS / sizeof KINDS[0];
    for (size_t i = 0; i < n; i++)
        if (strcmp(name, KINDS[i].name) == 0) {
            *kind = KINDS[i].kind;
            return true;
        }
    int used = snprintf(message, size, "Unknown disturbance '%s'; known profiles:", name);
    for (size_t i = 0; i < n && used >= 0 && (size_t)used < size; i++)
        used += snprintf(message + used, size - (size_t)used, "%s %s", i ? "," : "", KINDS[i].name);
    return false;
}

void disturbance_init(DisturbanceChannel *ch, DisturbanceKind kind, double bound, double frequency,
                      uint64_t seed, int channel_index) {
    memset(ch, 0, sizeof *ch);
    ch->kind = kind;
    ch->bound = bound;
    ch->frequency = frequency;
    ch->rng = seed * 2u + (uint64_t)channel_index;
    ch->next_switch = INFINITY;
    ch->cached_t = NAN;
    if (kind == DIST_RANDOM) {
        for (int k = 0; k < DISTURBANCE_TERMS; k++) {
            ch->amplitude[k] = 0.5 + uniform(&ch->rng);
            ch->term_frequency[k] = frequency * (0.25 + 1.5 * uniform(&ch->rng));
            ch->phase[k] = 2.0 * M_PI * uniform(&ch->rng);
            ch->amplitude_sum += ch->amplitude[k];
        }
    } else if (kind == DIST_TELEGRAPH) {
        ch->sign = uniform(&ch->rng) < 0.5 ? 1.0 : -1.0;
        ch->next_switch = -log(1.0 - uniform(&ch->rng)) / frequency;
    }
}

static void advance_telegraph(DisturbanceChannel *ch, double t) {
    while (ch->next_switch <= t) {
        ch->sign = -ch->sign;
        ch->next_switch += -log(1.0 - uniform(&ch->rng)) / ch->frequency;
    }
}

double disturbance_value(DisturbanceChannel *ch, double t) {
    switch (ch->kind) {
    case DIST_NONE: return 0.0;
    case DIST_CONSTANT: return ch->bound;
    case DIST_SINE: return fabs(ch->bound) * sin(2.0 * M_PI * ch->frequency * t);
    case DIST_RANDOM: {
        if (t == ch->cached_t) return ch->cached_value;
        double sum = 0.0;
        for (int k = 0; k < DISTURBANCE_TERMS; k++)
            sum += ch->amplitude[k] * sin(2.0 * M_PI * ch->term_frequency[k] * t + ch->phase[k]);
        ch->cached_t = t;
        ch->cached_value = fabs(ch->bound) * sum / ch->amplitude_sum;
        return ch->cached_value;
    }
    case DIST_TELEGRAPH: advance_telegraph(ch, t); return fabs(ch->bound) * ch->sign;
    }
    return 0.0;
}

double disturbance_next_switch(DisturbanceChannel *ch, double t) {
    if (ch->kind != DIST_TELEGRAPH) return INFINITY;
    advance_telegraph(ch, t);
    return ch->next_switch;
}
