/* Bounded, seeded disturbance profiles d1(t), d2(t) of eq. (1). The paper leaves the
 * signals open (docs/design.md, "Disturbances"); the definitions here are mirrored by
 * plant_models/disturbances.py. */
#ifndef DISTURBANCE_H
#define DISTURBANCE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

#define DISTURBANCE_TERMS 8
/* Switch instants per window of the telegraph profile (M, even or odd; see disturbances.c). */
#define TELEGRAPH_SWITCHES 8

typedef enum {
    DIST_NONE,
    DIST_CONSTANT,
    DIST_SINE,
    DIST_RANDOM,
    DIST_TELEGRAPH,
    /* The adversarial profiles of the boundary-layer bound (docs/boundary-layer-bound.md): d2
     * in antiphase to d1, both at d1's frequency, and d1, d2 read from the plant's inputs. */
    DIST_ANTIPHASE_SINE,
    DIST_ANTIPHASE_SQUARE,
    DIST_INPUT
} DisturbanceKind;

/* One channel (d1 or d2). */
typedef struct {
    DisturbanceKind kind;
    double bound;     /* d_bar; signed for the constant profile */
    double frequency; /* Hz */
    /* random: sum of sinusoids */
    double amplitude[DISTURBANCE_TERMS], term_frequency[DISTURBANCE_TERMS], phase[DISTURBANCE_TERMS];
    double amplitude_sum;
    /* telegraph: window length W, the channel's stream key, and the last window evaluated (its
     * index, bounds, start sign and sorted switch instants inside it) */
    double window;
    uint64_t key;
    bool have_window;
    int64_t window_index;
    double window_start, window_end, start_sign;
    double switches[TELEGRAPH_SWITCHES];
    int n_switches;
    /* The plant asks for the same instant several times per step (outputs, the RK4 stages at
     * both ends of a sub-step); the smooth profiles cost 8 sines, so the last value is kept. */
    double cached_t, cached_value;
    /* random, on the grid j delta (disturbance_value_on_grid): the rotation of each term over
     * delta, and the phasors (cos, sin of each term's phase) at the grid point grid_j */
    double grid_delta;
    double rotation_cos[DISTURBANCE_TERMS], rotation_sin[DISTURBANCE_TERMS];
    bool grid_valid;
    int64_t grid_j;
    double phasor_cos[DISTURBANCE_TERMS], phasor_sin[DISTURBANCE_TERMS];
    double grid_value;
    /* antiphase profiles: +1 for d1, -1 for d2; square: half period 1/(2 f) */
    double polarity, half_period;
    /* input profile: the importer's value, set by the plant before each evaluation */
    double input;
} DisturbanceChannel;

/* For an unknown name, writes the reason and the known names into `message` and returns false. */
bool disturbance_kind_from_name(const char *name, DisturbanceKind *kind, char *message, size_t size);

/* True for the profiles that are constant between the instants of disturbance_next_switch: an
 * integrator reads them once per piece, at its midpoint. */
bool disturbance_piecewise(DisturbanceKind kind);

/* True for the profiles whose d2 runs at d1's frequency (the plant passes d1_freq to both). */
bool disturbance_antiphase(DisturbanceKind kind);

/* The input profile's value: the importer's d_in limited to |d| <= |d_bar| (eq. 1). */
double disturbance_clamp_input(double input, double bound);

void disturbance_init(DisturbanceChannel *ch, DisturbanceKind kind, double bound, double frequency,
                      uint64_t seed, int channel_index);

/* Value at time t (right-continuous), for any t in any order. The cost of a call is bounded
 * independently of t and of the parameters: at most TELEGRAPH_SWITCHES + 1 random draws. The
 * caller keeps |t| within the time horizon (fmu_core.h), so t/W fits an int64 exactly. */
double disturbance_value(DisturbanceChannel *ch, double t);

/* Grid points between the random profile's anchors (disturbance_value_on_grid). */
#define DISTURBANCE_ANCHOR_EVERY 64

/* Sets the grid j delta on which disturbance_value_on_grid computes the random profile
 * incrementally (the plant: the RK4 stage grid of sub-steps of max_step from t = 0, delta =
 * max_step/2); delta = 0: no grid. */
void disturbance_set_grid(DisturbanceChannel *ch, double delta);

/* The value at t for an integrator whose evaluation times lie on the channel's grid. The random
 * profile computes its sum of sines there incrementally (docs/design.md, "Disturbances: the
 * random profile on the RK4 grid"): each term's phasor is rotated by its precomputed rotation
 * over delta, and taken directly (sin, cos) at the anchors j = DISTURBANCE_ANCHOR_EVERY k. The
 * result is a pure function of t, delta and the parameters, within disturbance_grid_bound of
 * disturbance_value(t); at a t off the grid (beyond a few ulps), without a grid, and for the
 * other profiles it is disturbance_value(t). */
double disturbance_value_on_grid(DisturbanceChannel *ch, double t);

/* The bound on |disturbance_value_on_grid(t) - disturbance_value(t)| for the random profile at
 * a t within off_grid of a grid point j delta: |d_bar| (a + omega_max (off_grid + 8 u (|t| +
 * A delta)) + 12 pi u), omega_max = 2 pi max_k f_k, u the unit roundoff, A the anchor spacing,
 * a = (6 A + 64) u (disturbances.c gives the terms). */
double disturbance_grid_bound(const DisturbanceChannel *ch, double t, double off_grid);

/* A time after t at or before the next discontinuity: the next telegraph switch strictly after
 * t, or the end of t's window, where the signal may or may not jump (INFINITY if the profile is
 * continuous). Splitting an integration at these instants never straddles a jump. */
double disturbance_next_switch(DisturbanceChannel *ch, double t);

/* An upper bound on how many instants disturbance_next_switch yields in any interval of length
 * h: what an integrator that splits at them adds to its step count. */
double disturbance_max_splits(const DisturbanceChannel *ch, double h);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
