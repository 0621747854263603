#include "disturbances.h"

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
             {"telegraph", DIST_TELEGRAPH},
             {"antiphase_sine", DIST_ANTIPHASE_SINE},
             {"antiphase_square", DIST_ANTIPHASE_SQUARE},
             {"input", DIST_INPUT}};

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

/* The finaliser of splitmix64: a bijective 64-bit mix, so that window k of a channel gets a
 * generator state unrelated to its neighbours' (a counter-based stream). */
static uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

bool disturbance_piecewise(DisturbanceKind kind) {
    return kind == DIST_TELEGRAPH || kind == DIST_ANTIPHASE_SQUARE;
}

bool disturbance_antiphase(DisturbanceKind kind) {
    return kind == DIST_ANTIPHASE_SINE || kind == DIST_ANTIPHASE_SQUARE;
}

double disturbance_clamp_input(double input, double bound) {
    double b = fabs(bound);
    return input > b ? b : (input < -b ? -b : input);
}

void disturbance_init(DisturbanceChannel *ch, DisturbanceKind kind, double bound, double frequency,
                      uint64_t seed, int channel_index) {
    memset(ch, 0, sizeof *ch);
    ch->kind = kind;
    ch->bound = bound;
    ch->frequency = frequency;
    ch->cached_t = NAN;
    uint64_t rng = seed * 2u + (uint64_t)channel_index;
    if (kind == DIST_RANDOM) {
        for (int k = 0; k < DISTURBANCE_TERMS; k++) {
            ch->amplitude[k] = 0.5 + uniform(&rng);
            ch->term_frequency[k] = frequency * (0.25 + 1.5 * uniform(&rng));
            ch->phase[k] = 2.0 * M_PI * uniform(&rng);
            ch->amplitude_sum += ch->amplitude[k];
        }
    } else if (kind == DIST_TELEGRAPH) {
        ch->window = (TELEGRAPH_SWITCHES + 0.5) / frequency;
        ch->key = mix64(rng);
    }
    ch->polarity = channel_index == 0 ? 1.0 : -1.0;
    ch->half_period = 0.5 / frequency;
}

/* The telegraph profile (docs/design.md, "Disturbances"): time is cut into windows
 * [k W, (k+1) W), W = (M + 1/2)/f, M = TELEGRAPH_SWITCHES. Window k draws, from a splitmix64
 * generator with state mix64(mix64(2 seed + channel) + k), its start sign (first draw < 1/2
 * gives +1) and M switch instants k W + u W (the next M draws), where the sign flips. At a window
 * boundary the sign jumps with probability 1/2 (a fresh start sign), so the mean switching rate
 * is (M + 1/2)/W = f, and the state at any t needs only its own window: no walk over the
 * switches since t = 0. */
/* Index k of the interval [k w, (k+1) w) holding t, for the telegraph's windows and the square
 * wave's half periods. */
static int64_t settled_index(double t, double w) {
    double q = floor(t / w);
    /* |q| <= 2^52 keeps the int64 conversion exact and defined; the time horizon keeps far
     * below it (|t| <= 1e9 s, W >= 8.5e-3 s: |q| <= 1.2e11; T/2 >= 5e-4 s: |q| <= 2e12). */
    int64_t k = fabs(q) <= 0x1p52 ? (int64_t)q : 0;
    /* Bounds are (double)k * w exactly as computed here; floor(t / w) can be off by one at a
     * bound after rounding, so t's interval is settled against those bounds (one step
     * suffices; at most one, so that no input can make this loop). */
    if (t < (double)k * w)
        k--;
    else if (t >= (double)(k + 1) * w)
        k++;
    return k;
}

static void telegraph_window(DisturbanceChannel *ch, double t) {
    int64_t k = settled_index(t, ch->window);
    if (ch->have_window && ch->window_index == k) return;
    ch->have_window = true;
    ch->window_index = k;
    ch->window_start = (double)k * ch->window;
    ch->window_end = (double)(k + 1) * ch->window;
    uint64_t state = mix64(ch->key + (uint64_t)k);
    ch->start_sign = uniform(&state) < 0.5 ? 1.0 : -1.0;
    double *sw = ch->switches;
    for (int j = 0; j < TELEGRAPH_SWITCHES; j++) {
        double x = ch->window_start + uniform(&state) * ch->window;
        int i = j; /* insertion sort of at most M values */
        while (i > 0 && sw[i - 1] > x) {
            sw[i] = sw[i - 1];
            i--;
        }
        sw[i] = x;
    }
    /* An instant rounded onto the window end belongs to the next window's fresh start sign. */
    ch->n_switches = 0;
    while (ch->n_switches < TELEGRAPH_SWITCHES && sw[ch->n_switches] < ch->window_end)
        ch->n_switches++;
}

static double telegraph_sign(DisturbanceChannel *ch, double t) {
    telegraph_window(ch, t);
    double sign = ch->start_sign;
    for (int j = 0; j < ch->n_switches && ch->switches[j] <= t; j++) sign = -sign;
    return sign;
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
    case DIST_TELEGRAPH: return fabs(ch->bound) * telegraph_sign(ch, t);
    case DIST_ANTIPHASE_SINE: return ch->polarity * fabs(ch->bound) * sin(2.0 * M_PI * ch->frequency * t);
    case DIST_ANTIPHASE_SQUARE:
        /* +|d_bar| on the first half of each period, -|d_bar| on the second (right-continuous) */
        return ch->polarity * fabs(ch->bound) *
               ((settled_index(t, ch->half_period) & 1) ? -1.0 : 1.0);
    case DIST_INPUT: return disturbance_clamp_input(ch->input, ch->bound);
    }
    return 0.0;
}

double disturbance_next_switch(DisturbanceChannel *ch, double t) {
    if (ch->kind == DIST_ANTIPHASE_SQUARE)
        return (double)(settled_index(t, ch->half_period) + 1) * ch->half_period;
    if (ch->kind != DIST_TELEGRAPH) return INFINITY;
    telegraph_window(ch, t);
    for (int j = 0; j < ch->n_switches; j++)
        if (ch->switches[j] > t) return ch->switches[j];
    return ch->window_end;
}

double disturbance_max_splits(const DisturbanceChannel *ch, double h) {
    /* An interval of length h holds at most floor(h / (T/2)) + 1 half-period ends. */
    if (ch->kind == DIST_ANTIPHASE_SQUARE) return floor(h / ch->half_period) + 1.0;
    if (ch->kind != DIST_TELEGRAPH) return 0.0;
    /* An interval of length h meets at most floor(h/W) + 2 windows, each with M switches and
     * its end. */
    return (TELEGRAPH_SWITCHES + 1.0) * (floor(h / ch->window) + 2.0);
}
