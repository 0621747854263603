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

/* The random profile's sum of eight weighted sines, given the sines: one definition for the
 * direct evaluation and the grid's. */
static double random_sum(const DisturbanceChannel *ch, const double *sines) {
    double sum = 0.0;
    for (int k = 0; k < DISTURBANCE_TERMS; k++) sum += ch->amplitude[k] * sines[k];
    return fabs(ch->bound) * sum / ch->amplitude_sum;
}

double disturbance_value(DisturbanceChannel *ch, double t) {
    switch (ch->kind) {
    case DIST_NONE: return 0.0;
    case DIST_CONSTANT: return ch->bound;
    case DIST_SINE: return fabs(ch->bound) * sin(2.0 * M_PI * ch->frequency * t);
    case DIST_RANDOM: {
        if (t == ch->cached_t) return ch->cached_value;
        double sines[DISTURBANCE_TERMS];
        for (int k = 0; k < DISTURBANCE_TERMS; k++)
            sines[k] = sin(2.0 * M_PI * ch->term_frequency[k] * t + ch->phase[k]);
        ch->cached_t = t;
        ch->cached_value = random_sum(ch, sines);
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

/* The random profile on the grid j delta. Hand-written: the recurrence of rotating phasors is
 * the whole method, and no C library offers it with the anchoring that keeps the value a pure
 * function of t. Between anchors, sin(w (j+1) delta + phi) and its cos follow from those at j
 * by one complex multiplication with (cos w delta, sin w delta); at the anchors, and after a
 * jump to another grid point, the phasors are taken directly at the window's anchor and
 * rotated to j, so that the value at j never depends on the evaluation order. */

static void rotate_phasors(DisturbanceChannel *ch) {
    for (int k = 0; k < DISTURBANCE_TERMS; k++) {
        double c = ch->phasor_cos[k], s = ch->phasor_sin[k];
        ch->phasor_cos[k] = c * ch->rotation_cos[k] - s * ch->rotation_sin[k];
        ch->phasor_sin[k] = c * ch->rotation_sin[k] + s * ch->rotation_cos[k];
    }
}

static void grid_point(DisturbanceChannel *ch, int64_t j) {
    bool next = ch->grid_valid && j == ch->grid_j + 1 && j % DISTURBANCE_ANCHOR_EVERY != 0;
    if (next) {
        rotate_phasors(ch);
    } else {
        int64_t anchor = j - ((j % DISTURBANCE_ANCHOR_EVERY) + DISTURBANCE_ANCHOR_EVERY) %
                                 DISTURBANCE_ANCHOR_EVERY;
        double t_anchor = (double)anchor * ch->grid_delta;
        for (int k = 0; k < DISTURBANCE_TERMS; k++) {
            double phase = 2.0 * M_PI * ch->term_frequency[k] * t_anchor + ch->phase[k];
            ch->phasor_cos[k] = cos(phase);
            ch->phasor_sin[k] = sin(phase);
        }
        for (int64_t i = anchor; i < j; i++) rotate_phasors(ch);
    }
    ch->grid_valid = true;
    ch->grid_j = j;
    ch->grid_value = random_sum(ch, ch->phasor_sin);
}

/* Grid points as far as this from t (in unit roundoffs of |t| + delta) are taken as t: the
 * plant's stage times are t_c + i dt (+ dt/2) from a communication point t_c = c h, a few
 * roundings away from j delta. */
#define GRID_TOLERANCE_ULPS 32.0
#define UNIT_ROUNDOFF 0x1p-53

void disturbance_set_grid(DisturbanceChannel *ch, double delta) {
    ch->grid_delta = delta;
    ch->grid_valid = false;
    for (int k = 0; k < DISTURBANCE_TERMS; k++) {
        double angle = 2.0 * M_PI * ch->term_frequency[k] * delta;
        ch->rotation_cos[k] = cos(angle);
        ch->rotation_sin[k] = sin(angle);
    }
}

double disturbance_value_on_grid(DisturbanceChannel *ch, double t) {
    double delta = ch->grid_delta;
    if (ch->kind != DIST_RANDOM || !(delta > 0.0)) return disturbance_value(ch, t);
    double q = t / delta;
    if (!(fabs(q) < 0x1p52)) return disturbance_value(ch, t);
    double j_real = floor(q + 0.5);
    double off = fabs(t - j_real * delta);
    if (!(off <= GRID_TOLERANCE_ULPS * UNIT_ROUNDOFF * (fabs(t) + delta)))
        return disturbance_value(ch, t);
    int64_t j = (int64_t)j_real;
    if (!(ch->grid_valid && j == ch->grid_j)) grid_point(ch, j);
    return ch->grid_value;
}

/* The rounding budget of disturbance_value_on_grid against disturbance_value, in unit
 * roundoffs u: each rotation adds at most 6 u to a phasor (the rotation's own sin and cos,
 * 1 ulp each, and the complex product, sqrt(5) u), so a grid point after m < A rotations from
 * its anchor is within 6 A u; the anchor's and the direct value's sin/cos, 1 ulp each, and the
 * weighted sum of eight terms add 64 u. The phases: the direct argument 2 pi f t + phi and the
 * anchor's are each rounded three times (3 u of their size), the rotation angle w delta twice
 * (2 u of it, times m), the grid time j delta and the anchor time once: within
 * 8 u (|t| + A delta) in time, times w; and t itself is off_grid from j delta. The weights
 * a_k / sum a_k sum to 1, so the value's error is |d_bar| times the largest term's. */
double disturbance_grid_bound(const DisturbanceChannel *ch, double t, double off_grid) {
    double delta = ch->grid_delta;
    double omega_max = 0.0;
    for (int k = 0; k < DISTURBANCE_TERMS; k++)
        omega_max = fmax(omega_max, 2.0 * M_PI * ch->term_frequency[k]);
    double u = UNIT_ROUNDOFF;
    double rounding = (6.0 * DISTURBANCE_ANCHOR_EVERY + 64.0) * u;
    /* the phases phi_k < 2 pi: 3 u of 2 pi in the anchor's argument and the direct one's */
    double phase = omega_max * (off_grid + 8.0 * u * (fabs(t) + DISTURBANCE_ANCHOR_EVERY * delta)) +
                   12.0 * M_PI * u;
    return fabs(ch->bound) * (rounding + phase);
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
