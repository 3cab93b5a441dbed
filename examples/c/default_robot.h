/* Written by `cablesim export c` from built-in robot 'default'; regenerate rather than edit:
 *   cablesim export c --robot default --out FILE.h
 * Robot default: 6 cables, 15 kg, tension method exact, parameter model rho7 (7 parameters).
 * The constants of examples/c/closed_loop.c: the robot, the true platform, the initial
 * estimate, the adaptive law's gains as cablesim's controller passes them to the C loop
 * (cs_law), and the paper's trajectory. tests/native/test_c_example.py holds the example to
 * cablesim.sim.simulator.simulate with rate_hz = 1000 on the same robot file. */
#ifndef CABLESIM_EXAMPLE_ROBOT_H
#define CABLESIM_EXAMPLE_ROBOT_H

#include <math.h> /* INFINITY */
#include <stddef.h> /* NULL */

#define N_CABLES 6
#define N_PARAMS 7
#define TENSION_METHOD CS_EXACT
#define HAS_PULLEYS 0
#define ESTIMATE_COLUMNS "m,Ixx,Iyy,Izz,Ixy,Ixz,Iyz"

/* a_i (body frame, relative to the reference point of the pose) and b_i (world frame), m */
static const double PLATFORM_ANCHORS[N_CABLES * 3] = {
    0.409576022144, 0.286788218176, 0.1,
    -0.409576022144, 0.286788218176, 0.1,
    -0.453153893518, 0.21130913087, 0.1,
    -0.0435778713738, -0.498097349046, 0.1,
    0.0435778713738, -0.498097349046, 0.1,
    0.453153893518, 0.21130913087, 0.1,
};
static const double BASE_ANCHORS[N_CABLES * 3] = {
    0.217889356869, 2.49048674523, 3.0,
    -0.217889356869, 2.49048674523, 3.0,
    -2.26576946759, -1.05654565435, 3.0,
    -2.04788011072, -1.43394109088, 3.0,
    2.04788011072, -1.43394109088, 3.0,
    2.26576946759, -1.05654565435, 3.0,
};
/* tension limits (N): the distribution aims within them, the winches saturate at them */
static const double TENSION_MIN[N_CABLES] = {
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
};
static const double TENSION_MAX[N_CABLES] = {
    1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0,
};
static const double BOUND_TOL = 1e-07; /* N */
static const double GRAVITY = 9.81; /* m/s², along -z */
/* [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]: the true platform and the estimate adaptive control
 * starts from */
static const double TRUE_PARAMS[N_PARAMS] = {
    15.0, 1.25, 0.75, 2.0, 0.0, 0.0, 0.0,
};
static const double INITIAL_ESTIMATE[N_PARAMS] = {
    1.0, 2.0, 2.0, 2.0, 1.0, 1.0, 1.0,
};
/* the adaptive law: diagonals of K_P and K_D, Bᵀ P_L (6 × 12, row-major), Γ⁻¹, the projection */
static const double KP[6] = {
    100.0, 100.0, 100.0, 100.0, 100.0, 100.0,
};
static const double KD[6] = {
    20.0, 20.0, 20.0, 20.0, 20.0, 20.0,
};
static const double BT_P[6 * 12] = {
    5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.75, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.75, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.75, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.75, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.75, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.75,
};
static const double GAMMA_INV[N_PARAMS] = {
    200.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0,
};
static const double MIN_MASS = 0.1, MIN_INERTIA_EIGENVALUE = 0.001;
/* the disturbance observer's λ_O = 2π bandwidth_hz (rad/s) of [control.observer]; 0: none */
static const double OBSERVER_BANDWIDTH = 0.0;

/* The paper's trajectory: a minimum-jerk revolution of a horizontal circle, and
 * θ_k = A sin(2π f_k t) h(t) with a minimum-jerk fade-in h */
static const double DURATION = 10.0, RADIUS = 0.3, AMPLITUDE_DEG = 5.0, FADE_IN = 1.0;
static const double CENTER[3] = {
    0.0, 0.0, 1.0,
};
static const double FREQUENCIES_HZ[3] = {
    0.5, 0.4, 0.3,
};

#endif
