/* The vehicle's actuator dynamics in front of the limits of eq. (2): a transport delay on a
 * command held over each communication step, and a first-order lag (docs/design.md, "Plant:
 * actuator dynamics"), and in front of them the command's quantisation and discrete slew-rate
 * limit. Hand-written: the delay of a zero-order-held signal is exact only if
 * it is kept as the held pieces themselves, which no C library for FMUs offers. Python
 * reference: plant_models/actuator.py. */
#ifndef ACTUATOR_H
#define ACTUATOR_H

#include <stdbool.h>
#include <stdint.h>

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* The held commands a delay line keeps: the one in force at the current time and those still
 * to come into force. A delay spanning more communication steps is refused. */
#define DELAY_LINE_ENTRIES 1024

/* The commands u_k held from the communication points t_k on, oldest first, in a ring: entry i
 * is at index (head + i) % DELAY_LINE_ENTRIES. Delayed by `delay`, u_k is in force on
 * [t_k + delay, t_{k+1} + delay). Unused slots are zero, so that equal lines have equal images.
 * The counters are doubles so that the FMU state image carries them as Reals. */
typedef struct {
    double head, count;
    double t[DELAY_LINE_ENTRIES], u[DELAY_LINE_ENTRIES];
} DelayLine;

void delay_line_clear(DelayLine *line);

/* False for a line no delay_line_push could produce (counters out of range or not integers,
 * times not increasing, an unused slot not zero): what a restored FMU state image is checked
 * against. */
bool delay_line_valid(const DelayLine *line);

/* The delayed command at time s: u_k of the last entry with t_k + delay <= s, the entry
 * (t_now, u_now) included as if pushed (the command the importer has set for the coming
 * step); `initial` if none is (before the first command has come into force). */
double delay_line_value(const DelayLine *line, double delay, double s, double t_now,
                        double u_now, double initial);

/* The first instant t_k + delay of the line that is strictly after s (INFINITY if none). */
double delay_line_next_switch(const DelayLine *line, double delay, double s);

/* Pushes the command u held from t on, after dropping the entries no longer in force at
 * t + tol (those whose successor came into force at or before it). A push at the time of the
 * newest entry replaces its command (its hold interval was empty). Returns false, leaving the
 * line as it was, if the line would hold more than DELAY_LINE_ENTRIES entries. */
bool delay_line_push(DelayLine *line, double delay, double t, double u, double tol);

/* The first-order lag w' = (u - w)/tau, solved exactly for a constant u over a time dt:
 * u + (w - u) exp(-dt/tau). */
double lag_response(double w, double u, double tau, double dt);

/* The time after which that solution reaches `level`, if it crosses it strictly between w and
 * u: tau ln((w - u)/(level - u)); INFINITY if it does not. */
double lag_crossing(double w, double u, double tau, double level);

/* The command as the bus carries it: rounded to the nearest multiple of the resolution q
 * (halves away from zero); u itself when q = 0 (no quantisation). */
double command_quantise(double u, double q);

/* The discrete slew-rate limit of a command held over a communication step of length h: the
 * held command moves from the one held before, prev, towards u by at most rate * h; u itself
 * when rate = 0 (no limit). */
double command_slew(double prev, double u, double rate, double h);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
