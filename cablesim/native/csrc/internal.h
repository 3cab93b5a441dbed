/* What the loop's C files share among themselves (not part of the library's API). */
#ifndef CABLESIM_LOOP_INTERNAL_H
#define CABLESIM_LOOP_INTERNAL_H

#include <stdint.h>

#include "cablesim_loop.h"

/* Solve A X = B (A dim×dim, B dim×m, row-major, both overwritten: B becomes X) by Gaussian
 * elimination with partial pivoting, as LAPACK's getrf/getrs. Returns 0 if a pivot is zero. */
int cs_solve(int dim, double *a, double *b, int m);

/* y = A x for A rows×cols row-major; y = Aᵀ x. */
void cs_matvec(const double *a, const double *x, int rows, int cols, double *y);
void cs_matvec_t(const double *a, const double *x, int rows, int cols, double *y);

/* Eigen-decomposition of a symmetric n×n matrix, n ≤ CS_EIGH_MAX (cyclic Jacobi):
 * a = V diag(w) Vᵀ, row-major, the eigenvectors V's columns. */
#define CS_EIGH_MAX 4
void cs_eigh(int n, const double *a, double *w, double *v);

int cs_all_finite(const double *x, int count);

/* K u meets w within the normwise backward error CS_WRENCH_RTOL, as
 * cablesim.tensions.distribute judges it (tensions.c): |K u − w| ≤ rtol (|w| + |K|_F |u|). */
int cs_wrench_met(int n, const double *K, const double *u, const double w[6]);

/* 1 for a law that adapts ρ̂ (CS_ADAPTIVE, CS_SLOTINE_LI). */
int cs_adapts(const cs_law *law);

/* The generalised force [f; Pᵀ Rᵀ m] of a world-frame wrench [f; m] acting at C. */
void cs_generalised_wrench(const double q[6], const double world[6], double out[6]);

/* ẋ = f(x) at RK stage 0..3 (times t, t + dt/2, t + dt/2, t + dt); CS_OK or a failure. */
typedef int (*cs_derivative)(void *context, int stage, const double *x, double *xdot);
/* a lag's tensions or the drums' L0, L̇0, and the PID's integrals */
#define CS_STATE_MAX (12 + CS_MAX_PARAMS + 3 * CS_MAX_CABLES)
/* One classical RK4 step of x (dim ≤ CS_STATE_MAX); stops at the first failing stage. */
int cs_rk4(cs_derivative f, void *context, double *x, int dim, double dt);

/* The noise generator: xoshiro256** seeded by splitmix64, normals by Box-Muller. */
typedef struct {
    uint64_t s[4];
    double spare;
    int64_t has_spare;
} cs_rng;
void cs_rng_seed(cs_rng *rng, uint64_t seed);
double cs_rng_normal(cs_rng *rng);

/* The observer's state [p, v, a] (6 each) advanced by `elapsed` s and corrected by the
 * pose y; period is the sample period its gains were made for. */
void cs_observer_update(double state[18], const double y[6], double elapsed, double period,
                        const double gains[3]);

/* The structure matrix K (6, n) and the cable lengths (n) of a robot: the point-anchor
 * kernels, and the pulley kernels for the cables over a pulley (as CableRobot merges them).
 * cs_structure_matrix returns 0 where a cable's geometry is undefined (non-finite K). */
int cs_structure_matrix(const cs_robot *robot, const double q[6], double *structure);
void cs_cable_lengths(const cs_robot *robot, const double q[6], double *lengths);

/* R, P and ∂P/∂θk at one pose (statics.c), and a body point a's world position p + R a and
 * Jacobian J = ∂(p + R a)/∂q = [I₃ | −R [a]× P] (3 × 6, row-major). */
typedef struct {
    const double *q;
    double R[9], P[9], dP[3][9];
} cs_pose_terms;
void cs_pose_at(const double q[6], cs_pose_terms *pose);
void cs_point_jacobian(const cs_pose_terms *pose, const double a[3], double point[3], double J[18]);

/* Sag compensation of winches that wind length (cs_winches' compensation_weight; nothing
 * without): for each cable whose model has w_c > 0, the commanded length and rate of the
 * law's tension at the platform end on the model's catenary at the measured state, and its
 * base tension as the motor's feed-forward, over the elastic ones (kept for a tension too
 * low for the model's catenary to hold its weight across its span). CS_OK or CS_NOT_FINITE. */
int cs_sag_targets(const cs_robot *model, const cs_winches *winches, const double q[6], const double qd[6],
                   const double *tensions, double *target, double *target_rate, double *feedforward);
/* The plant's catenaries wound at t = 0 for the tensions (at the platform end) at pose q,
 * over the elastic lengths in wound. CS_OK or CS_NOT_FINITE. */
int cs_sag_start(const cs_plant *plant, const double q[6], const double *tensions, double *wound);

#endif
