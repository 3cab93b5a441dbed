/* A driver of cablesim's whole C loop (cs_run_new, cs_run_steps) for the sanitizer test
 * of tests/native/test_c_example.py: the robot of ROBOT_HEADER (written by `cablesim export c`)
 * hovering at the trajectory's start under each law, with encoder sensors (noise,
 * resolution, zero offsets, latency, the observer), a controller at half the step rate,
 * winches with a lag and a rate limit, a payload, an external wrench and a cable break,
 * every array recorded. It checks only that each run ends with one of the loop's codes and
 * finite statistics of the samples it took (a harsh loop may stop early: that is the
 * loop's answer, not an error); the sanitizers check every access. Usage: loop_driver
 * STEPS. Exit status 0, or 1. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cablesim_loop.h"
#include ROBOT_HEADER

static int run_law(int64_t kind, int64_t steps)
{
    cs_law law;
    memset(&law, 0, sizeof law);
    law.kind = kind;
    law.n_params = N_PARAMS;
    memcpy(law.kp, KP, sizeof law.kp);
    memcpy(law.kd, KD, sizeof law.kd);
    memcpy(law.bt_p, BT_P, sizeof law.bt_p);
    memcpy(law.gamma_inv, GAMMA_INV, sizeof GAMMA_INV);
    for (int i = 0; i < 6; ++i) {
        law.lambda[i] = 10.0;
        law.slotine_kd[i] = 20.0 * TRUE_PARAMS[0];
    }
    law.min_mass = MIN_MASS;
    law.min_inertia_eigenvalue = MIN_INERTIA_EIGENVALUE;
    if (kind == CS_MPC) { /* a short horizon: its QP over the broken cable's bounds too */
        law.mpc_horizon = 5;
        for (int i = 0; i < 6; ++i) law.mpc_weights[i] = 1.0;
        law.mpc_null_space_weight = 1e-5;
    }
#if HAS_PULLEYS
    const double *pulleys = PULLEYS;
#else
    const double *pulleys = NULL;
#endif
    const cs_robot robot = {N_CABLES, PLATFORM_ANCHORS, BASE_ANCHORS, pulleys, TENSION_MIN, TENSION_MAX,
                            GRAVITY, TENSION_METHOD, BOUND_TOL};
    double offsets[N_CABLES];
    for (int i = 0; i < N_CABLES; ++i) offsets[i] = 1e-4 * (double)(i % 3);
    cs_sensors sensors;
    memset(&sensors, 0, sizeof sensors);
    sensors.kind = CS_SENSOR_ENCODERS;
    sensors.period_steps = 2;
    sensors.latency_steps = 1;
    sensors.estimator = CS_ESTIMATOR_OBSERVER;
    sensors.resolution = 1e-6;
    sensors.length_noise_std = 1e-6;
    sensors.length_offsets = offsets;
    sensors.bandwidth = 20.0;

    cs_event events[3];
    memset(events, 0, sizeof events);
    events[0].kind = CS_EVENT_PAYLOAD;
    events[0].step = steps / 4;
    events[0].params[0] = 0.1 * TRUE_PARAMS[0];
    events[0].time = (double)events[0].step * 1e-3;
    events[1].kind = CS_EVENT_WRENCH;
    events[1].step = steps / 3;
    events[1].end_step = steps / 2;
    events[1].wrench[2] = -0.05 * TRUE_PARAMS[0] * GRAVITY;
    events[1].frequency = 6.0;
    events[1].time = (double)events[1].step * 1e-3;
    events[2].kind = CS_EVENT_CABLE_BREAK;
    events[2].step = (3 * steps) / 4;
    events[2].cable = N_CABLES - 1;
    events[2].detected_step = events[2].step + 10;
    events[2].time = (double)events[2].step * 1e-3;

    double q0[6] = {CENTER[0] + RADIUS, CENTER[1], CENTER[2], 0.0, 0.0, 0.0}, qd0[6] = {0.0};
    double estimate0[N_PARAMS];
    memcpy(estimate0, TRUE_PARAMS, sizeof estimate0);
    estimate0[0] *= 0.9;
    cs_project(&law, estimate0);

    cs_setup setup;
    memset(&setup, 0, sizeof setup);
    setup.plant = (cs_plant){robot, N_PARAMS, TRUE_PARAMS, TENSION_MIN, TENSION_MAX, 0.005, 1e6,
                             {.control = CS_CONTROL_TENSION}};
    setup.model = robot;
    setup.law = law;
    setup.sensors = sensors;
    setup.events = N_CABLES > 6 ? events : events + 0;
    setup.n_events = N_CABLES > 6 ? 3 : 2; /* a 6-cable robot cannot lose a cable */
    setup.control_period_steps = 2;
    setup.steps = steps;
    setup.dt = 1e-3;
    setup.seed = 7;
    setup.q0 = q0;
    setup.qd0 = qd0;
    setup.estimate0 = estimate0;

    const size_t samples = (size_t)steps + 1;
    /* the rows of the run, and the mpc horizon's beyond the last (cs_run_steps) */
    const size_t lookahead = kind == CS_MPC ? (size_t)((law.mpc_horizon - 1) * setup.control_period_steps) : 0;
    const size_t rows = 2 * (samples + lookahead) + 1;
    double *desired = malloc(sizeof(double) * 18 * rows);
    double *q = malloc(sizeof(double) * 6 * samples), *qd = malloc(sizeof(double) * 6 * samples);
    double *qm = malloc(sizeof(double) * 6 * samples);
    double *tensions = malloc(sizeof(double) * N_CABLES * samples);
    double *applied = malloc(sizeof(double) * N_CABLES * samples);
    double *estimate = malloc(sizeof(double) * N_PARAMS * samples);
    uint8_t *clamped = malloc(samples), *feasible = malloc(samples);
    cs_run *run = cs_run_new(&setup);
    int status = 1;
    if (desired && q && qd && qm && tensions && applied && estimate && clamped && feasible && run) {
        for (size_t r = 0; r < rows; ++r) {
            memset(desired + 18 * r, 0, 18 * sizeof(double));
            memcpy(desired + 18 * r, q0, sizeof q0);
        }
        const cs_record record = {q, qd, qm, tensions, applied, estimate, clamped, feasible, NULL, NULL, NULL};
        cs_summary summary;
        memset(&summary, 0, sizeof summary);
        int64_t failed = -1;
        const int code = cs_run_steps(run, steps + 1, desired, &record, &summary, &failed);
        fprintf(stderr, "law %lld: status %d, %lld samples, max position error %.3g m, tensions %.4g..%.4g N\n",
                (long long)kind, code, (long long)summary.samples, summary.max_position, summary.min_tension,
                summary.max_tension);
        const int known = code >= CS_OK && code <= CS_MEASUREMENT_FAILED;
        const int complete = code != CS_OK || summary.samples == (int64_t)samples;
        status = known && complete && summary.samples > 0 && isfinite(summary.max_position)
                         && isfinite(summary.max_tension) ? 0 : 1;
    }
    cs_run_free(run);
    free(desired), free(q), free(qd), free(qm), free(tensions), free(applied), free(estimate);
    free(clamped), free(feasible);
    return status;
}

int main(int argc, char **argv)
{
    const long steps = argc > 1 ? atol(argv[1]) : 2000;
    if (steps < 8) {
        fprintf(stderr, "usage: %s STEPS (at least 8)\n", argv[0]);
        return 1;
    }
    int status = 0;
    const int64_t laws[4] = {CS_INVERSE_DYNAMICS, CS_ADAPTIVE, CS_SLOTINE_LI, CS_MPC};
    for (int i = 0; i < 4; ++i) status |= run_law(laws[i], steps);
    return status;
}
