/* The closed loop: plant, winches, events, sensors and controller, stepped by RK4.
 *
 * A step from t_k to t_{k+1} = t_k + dt:
 *   1. the events of step k happen (a payload changes ρ, a cable breaks, the controller
 *      learns of a break);
 *   2. a sensor due at step k samples the true state; samples that have come through
 *      their latency reach the estimator;
 *   3. a sampled controller due at step k computes its command from what it measures and
 *      holds it (zero-order hold), a disturbance observer's d̂ (cs_disturbance_sample)
 *      subtracted from its wrench;
 *   4. RK4 integrates q, q̇, the winches' tensions and, for a controller evaluated at every
 *      stage (control_period_steps = 0, the paper's loop), ρ̂; a sampled controller then
 *      advances a composite law's filters to its sample (cs_filter_sample) and ρ̂ by
 *      cs_update over its period; winches that wind length (cs_winches) integrate their
 *      drums' L0, L̇0, the law's tensions turned into commanded lengths (the PID law's
 *      lengths from its length errors, its integrals ∫e integrated with the state, or,
 *      sampled, the lengths of its sample held and ∫e ← ∫e + T d/dt ∫e after the step);
 *   5. checks: finite state, ρ̂ projected, tracking error below CS_DIVERGED_POSITION_ERROR_M;
 *      each recorded sample inside the run's limits (cs_limits: frame, cable lengths,
 *      orientation error), else the run stops there unless it keeps going.
 * An adaptive law learns only from what the cables realised: in a stage (or, sampled, a
 * period) whose command missed its wrench (infeasible) or was clipped by a winch, ρ̂ is not
 * adapted (docs/loop.md), or, with CS_SATURATION_DEFICIT, adapted on the error with the
 * wrench deficit's share removed (docs/model.md). With a disturbance observer every
 * realised period adapts so too, its compensation d̂ the deficit: ρ̂ learns what d̂ absorbs.
 * docs/loop.md says what each model does and when the controller learns what.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

typedef struct {
    double q[6], qd[6], qdd[6]; /* pose as measured; true rates for the plant estimator */
    int64_t taken, ready;       /* steps */
} sample;

struct cs_run {
    cs_setup s;
    int64_t k;          /* the next step */
    int failed;         /* a failure code: the run cannot go on */
    int continuous;     /* control at every RK stage */
    int lag;            /* winches with a first-order lag: their tensions are states */
    int dim, act0;      /* RK4 state: q, q̇, [ρ̂ if continuous], [tensions if lag] at act0 */
    int n_estimate;     /* entries of ρ̂: the law's n_params */
    double x[CS_STATE_MAX];
    double estimate[CS_MAX_PARAMS]; /* ρ̂ of a sampled controller */
    double params[CS_MAX_PARAMS];   /* the plant's platform now */
    uint8_t broken[CS_MAX_CABLES], known[CS_MAX_CABLES];
    double command[CS_MAX_CABLES]; /* held by a sampled controller */
    cs_filter filter;   /* a composite law's filters, sampled with the controller */
    cs_filter observed; /* the disturbance observer's filters, sampled with the controller */
    double disturbance[6]; /* its d̂, subtracted from the held command's wrench */
    int64_t command_feasible;
    int tick;           /* a sampled controller computed its command at this step */
    /* sensing */
    cs_rng rng;
    sample queue[CS_MAX_PENDING];
    int64_t head, count;
    int64_t fresh;      /* queue slot of this step's sample, until stage 0 gives its q̈ */
    double measured[18];/* q, q̇, q̈ the controller uses */
    int qdd_pending;    /* measured q̈ is the true one of this step's stage 0 */
    double observer[18];
    int64_t last_sample_step;
    double gains[3];
    double fk[6];       /* warm start of the forward kinematics */
    int length;         /* winches that wind length: the drums' L0 (n), L̇0 (n) at wound0 */
    int wound0;
    int pid;            /* the cable-space PID: its integrals ∫e (n) at integral0 at every stage */
    int integral0;
    /* A sampled PID: ∫e advanced once per period by ∫e ← ∫e + T d/dt ∫e, and the commanded
     * lengths, rates and d/dt ∫e of its last sample, held (zero-order hold). */
    double integral[CS_MAX_CABLES], held_target[CS_MAX_CABLES], held_target_rate[CS_MAX_CABLES];
    double held_integral_rate[CS_MAX_CABLES];
    /* Winches that wind length: the feed-forward tensions (saturated, zero on a broken cable)
     * of the controller's last command at a sample, for its drums' encoders (take_sample). */
    double feedforward[CS_MAX_CABLES];
    cs_mpc *mpc;        /* model predictive control's plan and workspace (CS_MPC) */
};

cs_run *cs_run_new(const cs_setup *s)
{
    if (s->plant.robot.n < 6 || s->plant.robot.n > CS_MAX_CABLES || s->model.n != s->plant.robot.n
        || (s->law.n_params != 7 && s->law.n_params != 10) || (s->plant.n_params != 7 && s->plant.n_params != 10)
        || (s->law.composite && s->control_period_steps == 0)
        || (s->law.observer_bandwidth > 0.0 && s->control_period_steps == 0)
        || (s->law.kind == CS_MPC /* sampled, without an observer, a horizon that fits */
            && (s->control_period_steps == 0 || s->law.observer_bandwidth > 0.0 || s->law.mpc_horizon < 1
                || s->law.mpc_horizon > CS_MPC_MAX_HORIZON
                || s->plant.robot.n * s->law.mpc_horizon > CS_MPC_MAX_VARIABLES)))
        return NULL;
    cs_run *run = calloc(1, sizeof *run);
    if (!run) return NULL;
    const int n = (int)s->plant.robot.n;
    run->s = *s;
    run->continuous = s->control_period_steps == 0;
    run->lag = s->plant.time_constant > 0.0;
    run->n_estimate = (int)s->law.n_params;
    run->act0 = run->continuous ? 12 + run->n_estimate : 12;
    run->dim = run->act0 + (run->lag ? n : 0);
    run->length = s->plant.winches.control == CS_CONTROL_LENGTH;
    run->wound0 = run->dim;
    if (run->length) run->dim += 2 * n;
    run->pid = s->law.kind == CS_PID;
    run->integral0 = run->dim;
    if (run->pid && run->continuous) run->dim += n;
    const cs_winches *w = &s->plant.winches;
    int drums = w->radius && w->inertia && w->friction && w->bandwidth && w->torque_max;
    for (int i = 0; drums && i < n; ++i) drums = w->radius[i] > 0.0 && w->inertia[i] > 0.0;
    if ((run->length && (run->lag || !w->axial_stiffness || !w->damping || !drums))
        /* no tension lag on a drum; a drum needs its cables */
        || (run->pid && !run->length)) { /* the PID commands lengths */
        free(run);
        return NULL;
    }
    if (s->law.kind == CS_MPC && !(run->mpc = calloc(1, sizeof *run->mpc))) {
        free(run);
        return NULL;
    }
    memcpy(run->x, s->q0, 6 * sizeof(double));
    memcpy(run->x + 6, s->qd0, 6 * sizeof(double));
    if (run->continuous) memcpy(run->x + 12, s->estimate0, (size_t)run->n_estimate * sizeof(double));
    memcpy(run->estimate, s->estimate0, (size_t)run->n_estimate * sizeof(double));
    memcpy(run->params, s->plant.params, (size_t)s->plant.n_params * sizeof(double));
    cs_rng_seed(&run->rng, s->seed);
    run->fresh = -1;
    /* The controller starts knowing the initial state, at rest in acceleration. */
    memcpy(run->measured, s->q0, 6 * sizeof(double));
    memcpy(run->measured + 6, s->qd0, 6 * sizeof(double));
    memcpy(run->observer, run->measured, sizeof run->observer);
    memcpy(run->fk, s->q0, sizeof run->fk);
    if (s->sensors.kind != CS_SENSOR_IDEAL)
        cs_observer_gains((double)s->sensors.period_steps * s->dt, s->sensors.bandwidth, run->gains);
    return run;
}

void cs_run_free(cs_run *run)
{
    if (run) free(run->mpc);
    free(run);
}

/* ------------------------------------------------------------------- one stage */
typedef struct {
    cs_run *run;
    const double *rows; /* desired at t_k, t_k + dt/2, t_{k+1} */
    double t;           /* t_k */
    int64_t k;
    /* what stage 0 saw: the sample of t_k */
    double tensions[CS_MAX_CABLES], applied[CS_MAX_CABLES], q_measured[6];
    int64_t feasible;
    int clamped;        /* a command reached a winch's limit in any stage of the step */
    int clipped;        /* a winch clipped a command (beyond its limit) in any stage */
    int frozen;         /* ρ̂ was not adapted in some stage: its command was not realised */
} stage_context;

static const int ROW[4] = {0, 1, 1, 2};
static const double FRACTION[4] = {0.0, 0.5, 0.5, 1.0};

/* Σ of the external wrenches acting during step k at time t, as a generalised force. */
static int external_force(const cs_run *run, int64_t k, double t, const double q[6], double out[6])
{
    double world[6] = {0};
    int any = 0;
    for (int64_t e = 0; e < run->s.n_events; ++e) {
        const cs_event *event = run->s.events + e;
        if (event->kind != CS_EVENT_WRENCH || k < event->step || k >= event->end_step) continue;
        const double factor = event->frequency == 0.0 ? 1.0 : sin(event->frequency * (t - event->time) + event->phase);
        for (int i = 0; i < 6; ++i) world[i] += factor * event->wrench[i];
        any = 1;
    }
    if (any) cs_generalised_wrench(q, world, out);
    return any;
}

/* A law that adapts from a command the cables did not realise (CS_SATURATION_DEFICIT). */
static int adapts_unrealised(const cs_law *law)
{
    return cs_adapts(law) && law->saturation == CS_SATURATION_DEFICIT;
}

/* Winches that wind length: the law's tensions, saturated, in `applied` on entry, become
 * commanded lengths at the measured pose mq, q̇ mqd (cs_winches), or the PID's for the
 * desired motion `row` (cs_pid_lengths), and the motors' feed-forward; the drums' and the
 * PID's integrals' derivatives go to xdot, and `applied` leaves with the cables' tensions at
 * the platform; `sag` gets the generalised force of the catenaries' tangents beyond K τ. */
static int wind(const cs_run *run, const double *mq, const double *mqd, const double *row, const double *x,
                double *xdot, double *applied, double sag[6])
{
    const cs_setup *s = &run->s;
    const cs_winches *w = &s->plant.winches;
    const int n = (int)s->plant.robot.n;
    const double *wound = x + run->wound0, *wound_rate = wound + n;
    double lengths[CS_MAX_CABLES], structure[6 * CS_MAX_CABLES], rates[CS_MAX_CABLES];
    double target[CS_MAX_CABLES], target_rate[CS_MAX_CABLES], tensions[CS_MAX_CABLES];
    double feedforward[CS_MAX_CABLES], base[CS_MAX_CABLES];
    memcpy(feedforward, applied, (size_t)n * sizeof *feedforward);
    if (run->pid && run->continuous) {
        const int status = cs_pid_lengths(&s->law, &s->model, mq, mqd, row, x + run->integral0, w->compensation,
                                          applied, target, target_rate, xdot + run->integral0);
        if (status != CS_OK) return status;
    } else if (run->pid) { /* sampled: the lengths of the last sample, held */
        memcpy(target, run->held_target, (size_t)n * sizeof *target);
        memcpy(target_rate, run->held_target_rate, (size_t)n * sizeof *target_rate);
    } else {
        cs_cable_lengths(&s->model, mq, lengths);
        if (!cs_structure_matrix(&s->model, mq, structure)) return CS_NOT_FINITE;
        cs_matvec_t(structure, mqd, 6, n, rates); /* −l̂̇ */
        for (int i = 0; i < n; ++i) {
            const double ratio = w->compensation ? w->compensation[i] / (w->compensation[i] + applied[i]) : 1.0;
            target[i] = ratio * lengths[i];
            target_rate[i] = -ratio * rates[i];
        }
        const int status = cs_sag_targets(&s->model, w, mq, mqd, applied, target, target_rate, feedforward);
        if (status != CS_OK) return status;
    }
    int status = cs_elastic_tensions(&s->plant, x, x + 6, wound, wound_rate, run->broken, tensions);
    if (status != CS_OK) return status;
    memcpy(base, tensions, (size_t)n * sizeof *base);
    status = cs_sagging_cables(&s->plant, x, wound, run->broken, tensions, base, sag);
    if (status != CS_OK) return status;
    cs_winch_acceleration(&s->plant, base, target, target_rate, feedforward, wound, wound_rate,
                          xdot + run->wound0 + n);
    memcpy(xdot + run->wound0, wound_rate, (size_t)n * sizeof *xdot);
    memcpy(applied, tensions, (size_t)n * sizeof *applied);
    return CS_OK;
}

/* A sampled PID at its sample: the commanded lengths for the held command (its tensions
 * saturated by the winches, zero on a broken cable, as the stages give them to wind) at the
 * measured state, held until the next sample. */
static int sample_pid(cs_run *run, const double *row)
{
    const cs_setup *s = &run->s;
    const int n = (int)s->plant.robot.n;
    double feedforward[CS_MAX_CABLES];
    for (int i = 0; i < n; ++i)
        feedforward[i] = run->broken[i] ? 0.0
                                        : fmin(fmax(run->command[i], s->plant.saturation_min[i]), s->plant.saturation_max[i]);
    return cs_pid_lengths(&s->law, &s->model, run->measured, run->measured + 6, row, run->integral,
                          s->plant.winches.compensation, feedforward, run->held_target, run->held_target_rate,
                          run->held_integral_rate);
}

/* The drums at rest at t = 0, at the lengths that give the plant's cables the first
 * command's tensions (saturated) at the initial pose: the command for the initial state
 * the controller knows, before its first sample; its tensions are the feed-forward the
 * drums' encoders read the first sample with. */
static int start_winding(cs_run *run, const double *command)
{
    const cs_plant *plant = &run->s.plant;
    const int n = (int)plant->robot.n;
    double lengths[CS_MAX_CABLES], limited[CS_MAX_CABLES];
    cs_cable_lengths(&plant->robot, run->x, lengths);
    for (int i = 0; i < n; ++i) {
        const double u = fmin(fmax(command[i], plant->saturation_min[i]), plant->saturation_max[i]);
        const double ea = plant->winches.axial_stiffness[i];
        run->x[run->wound0 + i] = ea / (ea + u) * lengths[i];
        run->x[run->wound0 + n + i] = 0.0;
        run->feedforward[i] = run->broken[i] ? 0.0 : u;
        limited[i] = u;
    }
    return cs_sag_start(plant, run->x, limited, run->x + run->wound0);
}

static int stage(void *context, int index, const double *x, double *xdot)
{
    stage_context *c = context;
    cs_run *run = c->run;
    const cs_setup *s = &run->s;
    const int n = (int)s->plant.robot.n;
    const double *row = c->rows + 18 * ROW[index];
    const double *q = x, *qd = x + 6;
    if (!cs_all_finite(x, run->dim)) return CS_NOT_FINITE;
    if (fabs(cos(q[4])) < CS_EULER_SINGULARITY_COS) return CS_GIMBAL_LOCK;

    const int ideal = s->sensors.kind == CS_SENSOR_IDEAL;
    const double *mq = run->measured, *mqd = run->measured + 6;
    double stage_tensions[CS_MAX_CABLES], wrench[6];
    const double *tensions = run->command;
    int64_t feasible = run->command_feasible;
    if (run->continuous) {
        if (ideal) {
            mq = q;
            mqd = qd;
        }
        const int status = cs_command(&s->law, &s->model, mq, mqd, row, x + 12, run->known, stage_tensions,
                                      wrench, &feasible);
        if (status != CS_OK) return status;
        tensions = stage_tensions;
    }

    double applied[CS_MAX_CABLES];
    const double *low = s->plant.saturation_min, *high = s->plant.saturation_max;
    const double tol = isfinite(s->plant.robot.bound_tol) ? s->plant.robot.bound_tol : 0.0;
    int clipped = 0;
    for (int i = 0; i < n; ++i) {
        const double target = fmin(fmax(tensions[i], low[i]), high[i]);
        if (!run->broken[i]) {
            if (target != tensions[i]) clipped = 1;
            if (tensions[i] <= low[i] + tol || tensions[i] >= high[i] - tol) c->clamped = 1;
        }
        if (run->lag) {
            const double u = x[run->act0 + i];
            double rate = (target - u) / s->plant.time_constant;
            rate = fmin(fmax(rate, -s->plant.rate_limit), s->plant.rate_limit);
            xdot[run->act0 + i] = run->broken[i] ? 0.0 : rate;
            applied[i] = fmin(fmax(u, low[i]), high[i]);
        } else {
            applied[i] = target;
        }
        if (run->broken[i]) applied[i] = 0.0;
    }
    double sag[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    if (run->length) {
        if (index == 0) memcpy(run->feedforward, applied, (size_t)n * sizeof *applied);
        const int status = wind(run, mq, mqd, row, x, xdot, applied, sag);
        if (status != CS_OK) return status;
    }

    double external[6];
    int pushed = external_force(run, c->k, c->t + FRACTION[index] * s->dt, q, external);
    if (s->plant.winches.weight_per_metre) {  /* the catenaries' tangents: a generalised force beyond K τ */
        for (int j = 0; j < 6; ++j) external[j] = (pushed ? external[j] : 0.0) + sag[j];
        pushed = 1;
    }
    memcpy(xdot, qd, 6 * sizeof *xdot);
    int status = cs_plant_acceleration(&s->plant, run->params, q, qd, applied, pushed ? external : NULL,
                                       xdot + 6);
    if (status != CS_OK) return status;

    if (index == 0) {
        memcpy(c->tensions, tensions, (size_t)n * sizeof *tensions);
        memcpy(c->applied, applied, (size_t)n * sizeof *applied);
        memcpy(c->q_measured, mq, sizeof c->q_measured);
        c->feasible = feasible;
        /* the true q̈ at t_k, for the ideal sensor and the plant estimator */
        if (run->qdd_pending) {
            memcpy(run->measured + 12, xdot + 6, 6 * sizeof *xdot);
            run->qdd_pending = 0;
        }
        if (run->fresh >= 0) {
            memcpy(run->queue[run->fresh].qdd, xdot + 6, 6 * sizeof *xdot);
            run->fresh = -1;
        }
    }
    c->clipped |= clipped;
    if (run->continuous) {
        if (feasible && !clipped) {
            const double *mqdd = ideal ? xdot + 6 : run->measured + 12;
            status = cs_estimate_rate(&s->law, &s->model, mq, mqd, mqdd, row, x + 12, NULL, xdot + 12);
            if (status != CS_OK) return status;
        } else if (adapts_unrealised(&s->law)) { /* the wrench deficit's error removed */
            const double *mqdd = ideal ? xdot + 6 : run->measured + 12;
            status = cs_estimate_rate_unrealised(&s->law, &s->model, mq, mqd, mqdd, row, x + 12, tensions, NULL,
                                                 xdot + 12);
            if (status != CS_OK) return status;
        } else { /* not realised: the error equation the law adapts on does not hold */
            memset(xdot + 12, 0, (size_t)run->n_estimate * sizeof *xdot);
            c->frozen = cs_adapts(&s->law);
        }
    }
    return CS_OK;
}

/* ---------------------------------------------------------------------- sensing */
static int take_sample(cs_run *run, int64_t k)
{
    const cs_setup *s = &run->s;
    const cs_sensors *sensors = &s->sensors;
    const int n = (int)s->plant.robot.n;
    if (run->count == CS_MAX_PENDING) return CS_MEASUREMENT_FAILED; /* refused by the Python side */
    const int64_t slot = (run->head + run->count) % CS_MAX_PENDING;
    sample *taken = run->queue + slot;
    if (sensors->kind == CS_SENSOR_POSE) {
        for (int j = 0; j < 6; ++j) taken->q[j] = run->x[j] + sensors->pose_noise_std[j] * cs_rng_normal(&run->rng);
    } else { /* encoders: of the cables' lengths, or on the drums of winches that wind length */
        double lengths[CS_MAX_CABLES];
        const double *compensation = s->plant.winches.compensation;
        if (run->length)
            memcpy(lengths, run->x + run->wound0, (size_t)n * sizeof *lengths); /* the drums' L0 */
        else
            cs_cable_lengths(&s->plant.robot, run->x, lengths);
        for (int i = 0; i < n; ++i) {
            double l = lengths[i] + sensors->length_offsets[i];
            if (sensors->length_noise_std > 0.0) l += sensors->length_noise_std * cs_rng_normal(&run->rng);
            if (sensors->resolution > 0.0) l = sensors->resolution * round(l / sensors->resolution);
            /* a drum's reading through the controller's elastic model: the cable stretched by the
             * tension the controller last commanded, l̂ = L0 (EA_c + u)/EA_c (L0 itself without) */
            if (run->length && compensation) l *= (compensation[i] + run->feedforward[i]) / compensation[i];
            lengths[i] = l;
        }
        if (cs_forward_kinematics(&s->model, lengths, run->fk) != CS_OK) return CS_MEASUREMENT_FAILED;
        memcpy(taken->q, run->fk, sizeof taken->q);
    }
    memcpy(taken->qd, run->x + 6, sizeof taken->qd);
    memset(taken->qdd, 0, sizeof taken->qdd);
    taken->taken = k;
    taken->ready = k + sensors->latency_steps;
    run->fresh = slot;
    ++run->count;
    return CS_OK;
}

static void deliver(cs_run *run, int64_t k)
{
    const cs_sensors *sensors = &run->s.sensors;
    while (run->count > 0 && run->queue[run->head].ready <= k) {
        const sample *arrived = run->queue + run->head;
        if (sensors->estimator == CS_ESTIMATOR_OBSERVER) {
            const double period = (double)sensors->period_steps * run->s.dt;
            cs_observer_update(run->observer, arrived->q, (double)(arrived->taken - run->last_sample_step) * run->s.dt,
                               period, run->gains);
            run->last_sample_step = arrived->taken;
            memcpy(run->measured, run->observer, sizeof run->measured);
        } else {
            memcpy(run->measured, arrived->q, 6 * sizeof(double));
            memcpy(run->measured + 6, arrived->qd, 6 * sizeof(double));
            memcpy(run->measured + 12, arrived->qdd, 6 * sizeof(double));
            if (arrived->taken == k) run->qdd_pending = 1; /* its q̈ comes from this step's stage 0 */
        }
        if (run->head == run->fresh) run->fresh = -1;
        run->head = (run->head + 1) % CS_MAX_PENDING;
        --run->count;
    }
}

/* Events, sensing and a sampled controller's command at the start of step k. */
static int begin_step(cs_run *run, int64_t k, const double *row)
{
    const cs_setup *s = &run->s;
    const int n = (int)s->plant.robot.n;
    for (int64_t e = 0; e < s->n_events; ++e) {
        const cs_event *event = s->events + e;
        if (event->kind == CS_EVENT_CABLE_BREAK && event->detected_step == k) run->known[event->cable] = 1;
        if (event->step != k) continue;
        if (event->kind == CS_EVENT_PAYLOAD)
            for (int j = 0; j < (int)s->plant.n_params; ++j) run->params[j] += event->params[j];
        if (event->kind == CS_EVENT_CABLE_BREAK) {
            run->broken[event->cable] = 1;
            if (run->lag) run->x[run->act0 + event->cable] = 0.0;
        }
    }
    const int ideal = s->sensors.kind == CS_SENSOR_IDEAL;
    if (k == 0 && run->length) { /* the drums start before the first sample: their encoders read them */
        double first[CS_MAX_CABLES], wrench[6];
        int64_t feasible;
        const int status = cs_command(&s->law, &s->model, run->measured, run->measured + 6, row,
                                      run->continuous ? run->x + 12 : run->estimate, run->known, first, wrench,
                                      &feasible);
        if (status != CS_OK) return status;
        const int wound = start_winding(run, first);
        if (wound != CS_OK) return wound;
    }
    if (!ideal) {
        if (k % s->sensors.period_steps == 0) {
            const int status = take_sample(run, k);
            if (status != CS_OK) return status;
        }
        deliver(run, k);
    }
    run->tick = !run->continuous && k % s->control_period_steps == 0;
    if (run->tick) {
        if (ideal) {
            memcpy(run->measured, run->x, 12 * sizeof(double));
            run->qdd_pending = 1;
        }
        double wrench[6]; /* the observer (if any) at this sample, the command less its d̂, held */
        int status = cs_disturbance_sample(&s->law, &s->model, &run->observed, run->measured, run->measured + 6,
                                           run->estimate, (double)s->control_period_steps * s->dt,
                                           run->disturbance);
        if (status == CS_OK && run->mpc) /* its horizon's rows, one control period apart */
            status = cs_mpc_command(&s->law, &s->model, run->measured, run->measured + 6, row,
                                    36 * s->control_period_steps, (double)s->control_period_steps * s->dt,
                                    run->estimate, run->known, run->mpc, run->command, wrench,
                                    &run->command_feasible);
        else if (status == CS_OK)
            status = cs_command_compensated(&s->law, &s->model, run->measured, run->measured + 6, row,
                                            run->estimate, run->disturbance, run->known, run->command, wrench,
                                            &run->command_feasible);
        if (status == CS_OK)
            status = cs_disturbance_hold(&s->law, &s->model, &run->observed, run->measured, run->command);
        if (status == CS_OK && run->pid) status = sample_pid(run, row);
        if (status != CS_OK) return status;
    }
    if (k == 0 && run->lag) { /* the winches start at what the controller first asks for */
        double first[CS_MAX_CABLES], wrench[6];
        const double *command = run->command;
        if (run->continuous) {
            const double *mq = ideal ? run->x : run->measured, *mqd = ideal ? run->x + 6 : run->measured + 6;
            int64_t feasible;
            const int status = cs_command(&s->law, &s->model, mq, mqd, row, run->x + 12, run->known, first,
                                          wrench, &feasible);
            if (status != CS_OK) return status;
            command = first;
        }
        for (int i = 0; i < n; ++i)
            run->x[run->act0 + i] = fmin(fmax(command[i], s->plant.saturation_min[i]), s->plant.saturation_max[i]);
    }
    return CS_OK;
}

/* ---------------------------------------------------------------------- recording */
static void record_sample(const cs_run *run, int64_t k, const double *x0, const double *estimate,
                          const stage_context *c, const double *row, const cs_record *rec, cs_summary *sum)
{
    const int n = (int)run->s.plant.robot.n;
    if (rec->q) memcpy(rec->q + 6 * k, x0, 6 * sizeof(double));
    if (rec->qd) memcpy(rec->qd + 6 * k, x0 + 6, 6 * sizeof(double));
    if (rec->q_measured) memcpy(rec->q_measured + 6 * k, c->q_measured, 6 * sizeof(double));
    if (rec->tensions) memcpy(rec->tensions + n * k, c->tensions, (size_t)n * sizeof(double));
    if (rec->applied) memcpy(rec->applied + n * k, c->applied, (size_t)n * sizeof(double));
    const int p = run->n_estimate;
    if (rec->estimate) memcpy(rec->estimate + p * k, estimate, (size_t)p * sizeof(double));
    if (rec->clamped) rec->clamped[k] = (uint8_t)c->clamped;
    if (rec->feasible) rec->feasible[k] = (uint8_t)(c->feasible != 0);
    if (rec->disturbance) memcpy(rec->disturbance + 6 * k, run->disturbance, sizeof run->disturbance);
    if (run->length) { /* the drums' state: L0 and L̇0 of the RK state's drum block */
        if (rec->wound) memcpy(rec->wound + n * k, x0 + run->wound0, (size_t)n * sizeof(double));
        if (rec->wound_rate) memcpy(rec->wound_rate + n * k, x0 + run->wound0 + n, (size_t)n * sizeof(double));
    }

    double position = 0.0, orientation = 0.0;
    for (int i = 0; i < 3; ++i) {
        position += (x0[i] - row[i]) * (x0[i] - row[i]);
        orientation += (x0[3 + i] - row[3 + i]) * (x0[3 + i] - row[3 + i]);
    }
    position = sqrt(position);
    orientation = sqrt(orientation);
    if (sum->samples == 0) {
        sum->min_tension = INFINITY;
        sum->max_tension = -INFINITY;
    }
    ++sum->samples;
    sum->sum_position_sq += position * position;
    sum->max_position = fmax(sum->max_position, position);
    sum->final_position = position;
    sum->sum_orientation_sq += orientation * orientation;
    sum->final_orientation = orientation;
    for (int i = 0; i < n; ++i) {
        sum->min_tension = fmin(sum->min_tension, c->tensions[i]);
        sum->max_tension = fmax(sum->max_tension, c->tensions[i]);
    }
    sum->clamped_steps += c->clamped;
    sum->infeasible_steps += !c->feasible;
    sum->frozen_steps += c->frozen;
    sum->qp_fallbacks = run->mpc ? run->mpc->fallbacks : 0;
    memcpy(sum->final_estimate, estimate, (size_t)p * sizeof(double));
}

/* ----------------------------------------------------------------------- limits */
/* The first of the run's limits that the state x (sample k, desired row) is outside:
 * its code, *index and *value as cs_summary.stop_*; CS_OK inside them all. */
static int outside_limits(const cs_run *run, const double *x, const double *row, int64_t *index, double *value)
{
    const cs_limits *limits = &run->s.limits;
    if (limits->frame) {
        for (int j = 0; j < 3; ++j) {
            if (x[j] < limits->frame[j]) {
                *index = j;
                *value = x[j];
                return CS_LEFT_FRAME;
            }
            if (x[j] > limits->frame[3 + j]) {
                *index = 3 + j;
                *value = x[j];
                return CS_LEFT_FRAME;
            }
        }
    }
    if (limits->length_min) {
        const int n = (int)run->s.plant.robot.n;
        double lengths[CS_MAX_CABLES];
        cs_cable_lengths(&run->s.plant.robot, x, lengths);
        for (int i = 0; i < n; ++i) {
            if (run->broken[i]) continue; /* a broken cable has no length to keep */
            if (lengths[i] < limits->length_min[i] || lengths[i] > limits->length_max[i]) {
                *index = i;
                *value = lengths[i];
                return CS_CABLE_LENGTH;
            }
        }
    }
    double orientation = 0.0;
    for (int i = 3; i < 6; ++i) orientation += (x[i] - row[i]) * (x[i] - row[i]);
    orientation = sqrt(orientation);
    if (limits->max_orientation_error > 0.0 && orientation > limits->max_orientation_error) {
        *index = 0;
        *value = orientation;
        return CS_ORIENTATION_DIVERGED;
    }
    return CS_OK;
}

/* ------------------------------------------------------------------------ steps */
int cs_run_steps(cs_run *run, int64_t k_stop, const double *desired, const cs_record *record,
                 cs_summary *summary, int64_t *failed_step)
{
    const cs_setup *s = &run->s;
    const int64_t first = run->k;
    if (k_stop > s->steps + 1) k_stop = s->steps + 1;
    for (int64_t k = first; k < k_stop && !run->failed; ++k) {
        const double *rows = desired + 18 * 2 * (k - first);
        int status = begin_step(run, k, rows);
        double x0[CS_STATE_MAX], estimate0[CS_MAX_PARAMS];
        memcpy(x0, run->x, (size_t)run->dim * sizeof *x0);
        memcpy(estimate0, run->continuous ? run->x + 12 : run->estimate, (size_t)run->n_estimate * sizeof(double));
        stage_context c = {.run = run, .rows = rows, .t = (double)k * s->dt, .k = k};
        if (status == CS_OK) {
            if (k == s->steps) { /* the last sample: no step after it */
                double xdot[CS_STATE_MAX];
                status = stage(&c, 0, run->x, xdot);
            } else {
                status = cs_rk4(stage, &c, run->x, run->dim, s->dt);
            }
        }
        const int realised = run->command_feasible && !c.clipped;
        const double period = (double)s->control_period_steps * s->dt;
        if (status == CS_OK && run->tick && k < s->steps) /* a composite law's filters, realised or not */
            status = cs_filter_sample(&s->law, &s->model, &run->filter, run->measured, run->measured + 6,
                                      run->command, period);
        const int observing = s->law.observer_bandwidth > 0.0; /* d̂ is a deficit of every command */
        if (status == CS_OK && run->tick && k < s->steps && realised && !observing) /* ρ̂ over the period */
            status = cs_update(&s->law, &s->model, run->measured, run->measured + 6, run->measured + 12, rows,
                               &run->filter, run->estimate, period);
        else if (status == CS_OK && run->tick && k < s->steps && realised)
            status = cs_update_unrealised(&s->law, &s->model, run->measured, run->measured + 6,
                                          run->measured + 12, rows, run->command, &run->filter, run->estimate,
                                          period);
        else if (status == CS_OK && run->tick && k < s->steps && adapts_unrealised(&s->law))
            status = cs_update_unrealised(&s->law, &s->model, run->measured, run->measured + 6,
                                          run->measured + 12, rows, run->command, &run->filter, run->estimate,
                                          period);
        if (status == CS_OK && run->tick && k < s->steps && run->pid) /* a sampled PID's ∫e over the period */
            for (int i = 0; i < (int)s->plant.robot.n; ++i) run->integral[i] += period * run->held_integral_rate[i];
        if (status != CS_OK) {
            run->failed = status;
            *failed_step = k;
            return status;
        }
        if (run->tick && k < s->steps && cs_adapts(&s->law) && !realised
            && !adapts_unrealised(&s->law))
            c.frozen = 1;
        record_sample(run, k, x0, estimate0, &c, rows, record, summary);
        run->k = k + 1;
        int64_t index = 0;
        double value = 0.0;
        const int outside = outside_limits(run, x0, rows, &index, &value);
        if (outside != CS_OK) {
            if (summary->stop_code == CS_OK) {
                summary->stop_code = outside;
                summary->stop_step = k;
                summary->stop_index = index;
                summary->stop_value = value;
            }
            ++summary->violations;
            if (!s->limits.keep_going) {
                run->failed = outside;
                *failed_step = k;
                return outside;
            }
        }
        if (k == s->steps) break;
        if (!cs_all_finite(run->x, run->dim)) { /* before the projection, which needs a finite ρ̂ */
            run->failed = CS_NOT_FINITE;
        } else {
            if (run->continuous && cs_adapts(&s->law)) cs_project(&s->law, run->x + 12);
            double distance = 0.0;
            for (int i = 0; i < 3; ++i) distance += (run->x[i] - rows[36 + i]) * (run->x[i] - rows[36 + i]);
            if (sqrt(distance) > CS_DIVERGED_POSITION_ERROR_M) run->failed = CS_TOO_FAR;
        }
        if (run->failed) {
            *failed_step = k + 1;
            return run->failed;
        }
    }
    return CS_OK;
}
