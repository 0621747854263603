#include "actuator.h"

#include <math.h>
#include <string.h>

static long slot(const DelayLine *line, long i) {
    return ((long)line->head + i) % DELAY_LINE_ENTRIES;
}

void delay_line_clear(DelayLine *line) { memset(line, 0, sizeof *line); }

bool delay_line_valid(const DelayLine *line) {
    double head = line->head, count = line->count;
    if (!(head >= 0 && head < DELAY_LINE_ENTRIES && head == floor(head))) return false;
    if (!(count >= 0 && count <= DELAY_LINE_ENTRIES && count == floor(count))) return false;
    for (long i = 1; i < (long)count; i++)
        if (!(line->t[slot(line, i)] > line->t[slot(line, i - 1)])) return false;
    for (long i = (long)count; i < DELAY_LINE_ENTRIES; i++)
        if (line->t[slot(line, i)] != 0.0 || line->u[slot(line, i)] != 0.0) return false;
    return true;
}

double delay_line_value(const DelayLine *line, double delay, double s, double t_now,
                        double u_now, double initial) {
    if (t_now + delay <= s) return u_now;
    /* Entries come into force in order: the newest one in force is the answer. */
    double value = initial;
    for (long i = 0; i < (long)line->count; i++) {
        long k = slot(line, i);
        if (line->t[k] + delay > s) break;
        value = line->u[k];
    }
    return value;
}

double delay_line_next_switch(const DelayLine *line, double delay, double s) {
    for (long i = 0; i < (long)line->count; i++) {
        double switch_time = line->t[slot(line, i)] + delay;
        if (switch_time > s) return switch_time;
    }
    return INFINITY;
}

bool delay_line_push(DelayLine *line, double delay, double t, double u, double tol) {
    long count = (long)line->count;
    if (count > 0 && line->t[slot(line, count - 1)] == t) {
        line->u[slot(line, count - 1)] = u;
        return true;
    }
    /* Entries before the one in force at t (entry `drop` and later are kept). */
    long drop = 0;
    while (drop + 1 < count && line->t[slot(line, drop + 1)] + delay <= t + tol) drop++;
    /* The new entry comes into force at t + delay > t: the one in force now stays. */
    if (count - drop + 1 > DELAY_LINE_ENTRIES) return false;
    for (long i = 0; i < drop; i++) {
        long k = slot(line, i);
        line->t[k] = line->u[k] = 0.0;
    }
    line->head = (double)slot(line, drop);
    count -= drop;
    long k = slot(line, count);
    line->t[k] = t;
    line->u[k] = u;
    line->count = (double)(count + 1);
    return true;
}

double lag_response(double w, double u, double tau, double dt) {
    return u + (w - u) * exp(-dt / tau);
}

double lag_crossing(double w, double u, double tau, double level) {
    bool between = (w < level && level < u) || (u < level && level < w);
    return between ? tau * log((w - u) / (level - u)) : INFINITY;
}

double command_quantise(double u, double q) { return q > 0.0 ? q * round(u / q) : u; }

double command_slew(double prev, double u, double rate, double h) {
    if (!(rate > 0.0)) return u;
    double step = rate * h;
    return prev + fmin(fmax(u - prev, -step), step);
}
