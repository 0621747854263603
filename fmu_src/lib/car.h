/* Car-like plants behind the Dubins command interface (turn rate omega, speed v): the kinematic
 * single-track (CommonRoad KS, reference point the rear axle) and the dynamic single-track
 * (CommonRoad ST, reference point the centre of gravity, with its switch to the kinematic model
 * below 0.1 m/s), with the steering adapter delta = atan(L omega / v), a steering chain (limit,
 * dead time, first-order lag with a rate limit) and a first-order speed lag (docs/manual/
 * your-vehicle.md). Hand-written: the FMUs are standalone C, and no C library of these models
 * exists. Python reference: plant_models/car.py, itself checked against the
 * commonroad-vehicle-models package. */
#ifndef CAR_H
#define CAR_H

#include <stdbool.h>

#include "actuator.h"
#include "disturbances.h"

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* The state vector: pose of the reference point (x, y, yaw psi), the front-wheel steering angle
 * delta, the speed v, and (dynamic model only) the yaw rate and the slip angle beta at the
 * centre of gravity. The kinematic model keeps the last two at 0. */
enum { CAR_X, CAR_Y, CAR_PSI, CAR_DELTA, CAR_V, CAR_YAW_RATE, CAR_BETA, CAR_NX };

/* CommonRoad's ST switches to its kinematic model below this speed [m/s], where the tyre
 * model's 1/v terms are singular. */
#define CAR_ST_SWITCH_SPEED 0.1
/* The gravity CommonRoad's ST uses [m/s^2]. */
#define CAR_GRAVITY 9.81
/* The most RK4 steps one doStep may take (as the DubinsPlant's PLANT_MAX_RK4_STEPS). */
#define CAR_MAX_RK4_STEPS 1e5

typedef struct {
    bool dynamic;             /* ST (true) or KS (false) */
    double lf, lr;            /* axle distances from the centre of gravity; KS: lf = 0, lr = L */
    double m, I_z, h_s;       /* ST: mass, yaw inertia, height of the centre of gravity */
    double C_Sf, C_Sr, mu;    /* ST: normalised cornering stiffnesses [1/rad], friction */
    double delta_max;         /* steering limit |delta| <= delta_max */
    double delta_rate_max;    /* steering-rate limit |delta'| <= delta_rate_max (0: none) */
    double tau_delta, tau_v;  /* first-order lags on the steering angle and the speed (0: none) */
    double v_max;             /* speed command limit 0 <= v <= v_max */
} CarParams;

/* What drives the vehicle over one RK4 stage: the steering and speed references (after the
 * adapter, the limits and the dead time) and the disturbances d1 (ground-speed error in the
 * position equations) and d2 (curvature error of the steering, tan delta_eff = (1 + d2) tan delta). */
typedef struct {
    double delta_ref, v_ref, d1, d2;
} CarDrive;

/* The steering adapter: delta = atan(L omega / v) at the commanded speed v >= 0, limited to
 * |delta| <= delta_max (at v = 0 a turn command is full lock, as the limit v -> 0+). */
double car_steering_command(double omega, double v, double L, double delta_max);

/* The steering rate of the chain: (delta_ref - delta)/tau_delta limited to delta_rate_max;
 * 0 without a lag (the angle then follows delta_ref at once). */
double car_steering_rate(const CarParams *p, double delta, double delta_ref);

/* The acceleration of the speed lag: (v_ref - v)/tau_v; 0 without a lag. */
double car_acceleration(const CarParams *p, double v, double v_ref);

/* The vehicle body of CommonRoad's KS or ST with the steering rate and the longitudinal
 * acceleration as inputs (CommonRoad's u1, u2), d1 and d2 as in CarDrive. */
void car_body_rhs(const CarParams *p, const double s[CAR_NX], double delta_rate, double accel,
                  double d1, double d2, double ds[CAR_NX]);

/* The whole plant's derivative: the steering chain and the speed lag drive the body. */
void car_rhs(const CarParams *p, const double s[CAR_NX], const CarDrive *u, double ds[CAR_NX]);

/* One classical RK4 step of car_rhs over h with the drive u[i] at t, t + h/2 and t + h. */
void car_rk4(const CarParams *p, double s[CAR_NX], double h, const CarDrive u[3]);

/* The plant around the vehicle: the disturbance channels, the steering dead time and the
 * Model Exchange latch (as the DubinsPlant's, model.h there). */
typedef struct {
    CarParams p;
    double max_step, delay_delta;
    bool model_exchange;
    DisturbanceChannel d1, d2;
    bool latched;
    double d1_latched, d2_latched;
    DelayLine delta_line; /* co-simulation: the steering commands of the dead time delay_delta */
} CarPlant;

/* Checks the parameters (writing the reason into `message` and returning false if one is
 * refused) and prepares the channels and the dead time. */
bool car_plant_setup(CarPlant *c, const char *disturbance, double d1_bar, double d2_bar,
                     double d1_freq, double d2_freq, int seed, char *message, size_t size);

/* The steering reference in force at time s of the step from t_now with the command delta_cmd
 * set for it. */
double car_plant_delta_ref(const CarPlant *c, double s, double t_now, double delta_cmd);

/* The values at a communication point (co-simulation) or at the importer's time (Model
 * Exchange): writes the algebraic states (an angle or speed without lag follows its reference),
 * the derivative ds and the disturbances in force. */
void car_plant_values(CarPlant *c, double t, double s[CAR_NX], double delta_cmd, double v_cmd,
                      double *d1, double *d2, double ds[CAR_NX]);

/* Model Exchange: the event update (latches a piecewise-constant disturbance) and the next
 * time event. */
void car_plant_event_update(CarPlant *c, double t);
double car_plant_next_time_event(CarPlant *c, double t);

/* Advances s from t to t + h with the commands held (co-simulation); false with the reason in
 * `message` if the step would take too many RK4 steps or overflow the dead time's line. */
bool car_plant_step(CarPlant *c, double t, double h, double s[CAR_NX], double delta_cmd,
                    double v_cmd, char *message, size_t size);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
