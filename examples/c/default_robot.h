/* The built-in default robot and scenario of cablesim (cablesim/robots/default.toml,
 * shared/paper/DEFAULT_ROBOT.md), as constants for the closed loop in closed_loop.c.
 * tests/test_c_example.py runs that loop against cablesim's own simulation of this
 * robot, so a number that drifts from the robot file makes the test fail. */
#ifndef DEFAULT_ROBOT_H
#define DEFAULT_ROBOT_H

#define N_CABLES 6

/* a_i (body frame, relative to the centre of mass) and b_i (world frame), m */
static const double PLATFORM_ANCHORS[N_CABLES * 3] = {
    0.409576022144496, 0.286788218175523, 0.1,
    -0.409576022144496, 0.286788218175523, 0.1,
    -0.453153893518325, 0.21130913087035, 0.1,
    -0.043577871373829, -0.498097349045873, 0.1,
    0.043577871373829, -0.498097349045873, 0.1,
    0.453153893518325, 0.21130913087035, 0.1,
};
static const double BASE_ANCHORS[N_CABLES * 3] = {
    0.217889356869145, 2.490486745229364, 3.0,
    -0.217889356869146, 2.490486745229364, 3.0,
    -2.265769467591625, -1.056545654351748, 3.0,
    -2.047880110722479, -1.433941090877615, 3.0,
    2.047880110722479, -1.433941090877616, 3.0,
    2.265769467591625, -1.056545654351748, 3.0,
};

static const double GRAVITY = 9.81; /* m/s², along -z */
/* rho = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]: the true platform (Table 1) and the estimate
 * adaptive control starts from (Table 2) */
static const double TRUE_PARAMS[7] = {15.0, 1.25, 0.75, 2.0, 0.0, 0.0, 0.0};
static const double INITIAL_ESTIMATE[7] = {1.0, 2.0, 2.0, 2.0, 1.0, 1.0, 1.0};
static const double TENSION_MIN = 0.0, TENSION_MAX = 1000.0; /* N */

/* Gains: diagonals of K_P, K_D, Q (Aᵀ P_L + P_L A = −Q) and Γ⁻¹; projection bounds */
static const double KP[6] = {100.0, 100.0, 100.0, 100.0, 100.0, 100.0};
static const double KD[6] = {20.0, 20.0, 20.0, 20.0, 20.0, 20.0};
static const double LYAPUNOV_Q[12] = {1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e2, 1e2, 1e2, 1e2, 1e2, 1e2};
static const double GAMMA_INV[7] = {200.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0};
static const double MIN_MASS = 0.1, MIN_INERTIA_EIGENVALUE = 0.001;

/* The paper's trajectory: a minimum-jerk revolution of a horizontal circle, and
 * θ_k = A sin(2π f_k t) h(t) with a minimum-jerk fade-in h */
static const double DURATION = 10.0, RADIUS = 0.3, AMPLITUDE_DEG = 5.0, FADE_IN = 1.0;
static const double CENTER[3] = {0.0, 0.0, 1.0};
static const double FREQUENCIES_HZ[3] = {0.5, 0.4, 0.3};

#endif
