/* The paper's adaptive controller on a cablesim robot, as a real-time computer would run
 * it: a controller sampled at 1 kHz in plain C99, no heap, no library but libm.
 *
 * The law, the tension distribution, the sampled update of the estimate and the plant
 * are cablesim's own C functions (cablesim/native/csrc, over the generated kernels of
 * generated/c), the ones its Python controllers and simulator call:
 *   control     cs_command_compensated: K u = Y(q, q̇, v) ρ̂ − d̂, v = q̈_d − K_D q̃̇ − K_P q̃, u
 *               distributed over the cables by the robot's method (the exact 6 × 6 solve,
 *               closed form or QP), d̂ the observer's (0 without one);
 *   winches     u clipped into [TENSION_MIN, TENSION_MAX] and held for the period;
 *   adaptation  cs_update: ρ̂ ← Π(ρ̂ + T ρ̂̇), ρ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P_L ξ, Φ = M(q, ρ̂)⁻¹ Y(q, q̇, q̈)
 *               with the plant's q̈ at the sample, Π the projection onto m̂ ≥ m_min, eig(Î) ≥ λ_min,
 *               after a command the cables realised (the simulator's rule);
 *   plant       cs_plant_step: one RK4 step of the true platform under the held tensions.
 *   observer    with OBSERVER_BANDWIDTH > 0, the disturbance observer (cs_disturbance_sample):
 *               its d̂ taken out of the wrench, and adapted on as a realised command's deficit;
 * This is cablesim's simulator with `rate_hz = 1000` on the robot of ROBOT_HEADER, a header
 * written by `cablesim export c --robot NAME|FILE --out FILE.h` (default: default_robot.h,
 * the default robot's).
 *
 * Usage: closed_loop [OUT.csv [DURATION_S]]  (default closed_loop.csv, the trajectory's
 * duration). One row per step: t, q (6), q̇ (6), commanded tensions u (N_CABLES), ρ̂
 * (N_PARAMS), written to OUT.csv.partial and renamed when the run succeeds, so a failed run
 * leaves no CSV. The time the loop took (the steps themselves, CSV writing left out) and its
 * slowest step go to stderr. Exit status 1 if the loop diverges or a solve is singular, 2 on
 * bad arguments or an unwritable file.
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cablesim_loop.h"
#ifndef ROBOT_HEADER
#define ROBOT_HEADER "default_robot.h"
#endif
#include ROBOT_HEADER

#define DT 1e-3
#define PI 3.14159265358979323846

/* ------------------------------------------------------------------ trajectory */
/* s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1], held outside, and its τ-derivatives */
static void minimum_jerk(double tau, double s[3])
{
    tau = tau < 0.0 ? 0.0 : (tau > 1.0 ? 1.0 : tau);
    s[0] = pow(tau, 3) * (10 - 15 * tau + 6 * (tau * tau));
    s[1] = 30 * (tau * tau) * ((1 - tau) * (1 - tau));
    s[2] = 60 * tau * (1 - tau) * (1 - 2 * tau);
}

/* q_d, q̇_d, q̈_d of cablesim.model.trajectories.PaperTrajectory at time t */
static void desired(double t, double q[6], double qd[6], double qdd[6])
{
    double s[3], h[3];
    minimum_jerk(t / DURATION, s);
    const double phase = 2 * PI * s[0];
    const double dphase = 2 * PI * s[1] / DURATION;
    const double ddphase = 2 * PI * s[2] / (DURATION * DURATION);
    const double c = cos(phase), sn = sin(phase), r = RADIUS;
    memset(q, 0, 6 * sizeof *q);
    memset(qd, 0, 6 * sizeof *qd);
    memset(qdd, 0, 6 * sizeof *qdd);
    q[0] = CENTER[0] + r * c;
    q[1] = CENTER[1] + r * sn;
    q[2] = CENTER[2];
    qd[0] = -r * sn * dphase;
    qd[1] = r * c * dphase;
    qdd[0] = -r * (c * (dphase * dphase) + sn * ddphase);
    qdd[1] = r * (-sn * (dphase * dphase) + c * ddphase);

    minimum_jerk(t / FADE_IN, h);
    const double dh = h[1] / FADE_IN, ddh = h[2] / (FADE_IN * FADE_IN);
    const double amplitude = AMPLITUDE_DEG * (PI / 180.0);
    for (int k = 0; k < 3; ++k) {
        const double w = 2 * PI * FREQUENCIES_HZ[k];
        const double wave = sin(w * t), dwave = w * cos(w * t), ddwave = -(w * w) * sin(w * t);
        q[3 + k] = amplitude * wave * h[0];
        qd[3 + k] = amplitude * (dwave * h[0] + wave * dh);
        qdd[3 + k] = amplitude * (ddwave * h[0] + 2 * dwave * dh + wave * ddh);
    }
}

/* ---------------------------------------------------------------- control law */
/* The adaptive law with the gains of the header: K_P, K_D, Bᵀ P_L (cablesim solves
 * Aᵀ P_L + P_L A = −Q for it), Γ⁻¹ and the projection's bounds. */
static void prepare(cs_law *law)
{
    memset(law, 0, sizeof *law);
    law->kind = CS_ADAPTIVE;
    law->n_params = N_PARAMS;
    memcpy(law->kp, KP, sizeof law->kp);
    memcpy(law->kd, KD, sizeof law->kd);
    memcpy(law->bt_p, BT_P, sizeof law->bt_p);
    memcpy(law->gamma_inv, GAMMA_INV, sizeof GAMMA_INV); /* N_PARAMS of its CS_MAX_PARAMS entries */
    law->min_mass = MIN_MASS;
    law->min_inertia_eigenvalue = MIN_INERTIA_EIGENVALUE;
    law->observer_bandwidth = OBSERVER_BANDWIDTH;
}

/* --------------------------------------------------------------------- the loop */
static void write_row(FILE *f, double t, const double q[6], const double qd[6],
                      const double u[N_CABLES], const double est[N_PARAMS])
{
    fprintf(f, "%.17g", t);
    for (int i = 0; i < 6; ++i) fprintf(f, ",%.17g", q[i]);
    for (int i = 0; i < 6; ++i) fprintf(f, ",%.17g", qd[i]);
    for (int i = 0; i < N_CABLES; ++i) fprintf(f, ",%.17g", u[i]);
    for (int i = 0; i < N_PARAMS; ++i) fprintf(f, ",%.17g", est[i]);
    fputc('\n', f);
}

static double seconds(struct timespec from, struct timespec to)
{
    return (double)(to.tv_sec - from.tv_sec) + 1e-9 * (double)(to.tv_nsec - from.tv_nsec);
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "closed_loop.csv";
    const double duration = argc > 2 ? atof(argv[2]) : DURATION;
    if (argc > 3 || !(duration > 0.0) || !isfinite(duration)) {
        fprintf(stderr, "usage: %s [OUT.csv [DURATION_S > 0]]\n", argv[0]);
        return 2;
    }
    char partial[4096];
    if (snprintf(partial, sizeof partial, "%s.partial", path) >= (int)sizeof partial) {
        fprintf(stderr, "output path too long: %s\n", path);
        return 2;
    }
    FILE *csv = fopen(partial, "w");
    if (!csv) {
        perror(partial);
        return 2;
    }
    fprintf(csv, "t,x,y,z,theta1,theta2,theta3,xd,yd,zd,theta1d,theta2d,theta3d");
    for (int i = 0; i < N_CABLES; ++i) fprintf(csv, ",u%d", i + 1);
    fprintf(csv, ",%s\n", ESTIMATE_COLUMNS);

    cs_law law;
    prepare(&law);
#if HAS_PULLEYS
    const double *pulleys = PULLEYS;
#else
    const double *pulleys = NULL;
#endif
    const cs_robot robot = {N_CABLES, PLATFORM_ANCHORS, BASE_ANCHORS, pulleys, TENSION_MIN, TENSION_MAX,
                            GRAVITY, TENSION_METHOD, BOUND_TOL};
    const cs_plant plant = {robot, N_PARAMS, TRUE_PARAMS, TENSION_MIN, TENSION_MAX, 0.0, INFINITY,
                            {.control = CS_CONTROL_TENSION}};
    const long steps = lround(duration / DT);
    double q[6], qd[6], desired_now[18], est[N_PARAMS];
    desired(0.0, q, qd, desired_now + 12); /* start on the trajectory */
    memcpy(est, INITIAL_ESTIMATE, sizeof est);
    cs_project(&law, est);

    /* The disturbance observer's filters (cs_disturbance_sample; with OBSERVER_BANDWIDTH 0 its
     * calls do nothing and d̂ stays 0): sampled with the controller, d̂ taken out of the wrench. */
    cs_filter observed;
    memset(&observed, 0, sizeof observed);
    double disturbance[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};

    double total_s = 0.0, slowest_s = 0.0;
    int status = 0;
    long k;
    for (k = 0; k <= steps; ++k) {
        struct timespec start, stop;
        clock_gettime(CLOCK_MONOTONIC, &start);
        const double t = (double)k * DT;
        double tensions[N_CABLES], applied[N_CABLES], wrench[6], qdd[6];
        int64_t feasible;
        desired(t, desired_now, desired_now + 6, desired_now + 12);
        if (cs_disturbance_sample(&law, &robot, &observed, q, qd, est, DT, disturbance) != CS_OK
            || cs_command_compensated(&law, &robot, q, qd, desired_now, est, disturbance, NULL, tensions, wrench,
                                      &feasible) != CS_OK
            || cs_disturbance_hold(&law, &robot, &observed, q, tensions) != CS_OK) {
            status = 1;
            break;
        }
        int realised = (int)feasible; /* adapted from only what the cables realise, as the simulator */
        for (int i = 0; i < N_CABLES; ++i) {
            applied[i] = fmin(fmax(tensions[i], TENSION_MIN[i]), TENSION_MAX[i]);
            realised &= applied[i] == tensions[i];
        }
        clock_gettime(CLOCK_MONOTONIC, &stop);
        double elapsed = seconds(start, stop);
        write_row(csv, t, q, qd, tensions, est); /* a step's start is recorded before it runs */
        if (k == steps) break;
        clock_gettime(CLOCK_MONOTONIC, &start);
        /* the q̈ the adaptation measures: the plant's at the sample, under the new command */
        int stepped = cs_plant_acceleration(&plant, TRUE_PARAMS, q, qd, applied, NULL, qdd);
        if (stepped == CS_OK && realised) /* with an observer, d̂ (its compensation) is the deficit */
            stepped = OBSERVER_BANDWIDTH > 0.0
                          ? cs_update_unrealised(&law, &robot, q, qd, qdd, desired_now, tensions, NULL, est, DT)
                          : cs_update(&law, &robot, q, qd, qdd, desired_now, NULL, est, DT);
        if (stepped != CS_OK || cs_plant_step(&plant, q, qd, applied, DT) != CS_OK) {
            status = 1;
            break;
        }
        double q_d[6], unused[6], distance = 0.0;
        desired(t + DT, q_d, unused, unused);
        for (int i = 0; i < 3; ++i) distance += (q[i] - q_d[i]) * (q[i] - q_d[i]);
        if (sqrt(distance) > CS_DIVERGED_POSITION_ERROR_M) {
            status = 1;
            break;
        }
        clock_gettime(CLOCK_MONOTONIC, &stop);
        elapsed += seconds(start, stop);
        total_s += elapsed;
        slowest_s = elapsed > slowest_s ? elapsed : slowest_s;
    }
    if (fclose(csv) != 0 || status) {
        remove(partial);
        if (status)
            fprintf(stderr, "the closed loop diverged or met a singular matrix in the step from t = %.3f s\n",
                    (double)k * DT);
        else
            fprintf(stderr, "could not write %s\n", partial);
        return status ? 1 : 2;
    }
    if (rename(partial, path) != 0) {
        perror(path);
        remove(partial);
        return 2;
    }
    fprintf(stderr, "simulated %.3f s in %.1f ms: %ld steps of control, adaptation and an RK4 step of the "
                    "plant, %.2f us per step on average, %.1f us the slowest (CSV writing left out); wrote %s\n",
            duration, 1e3 * total_s, steps, 1e6 * total_s / (double)steps, 1e6 * slowest_s, path);
    return 0;
}
