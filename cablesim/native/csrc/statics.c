/* The platform at rest on elastic or catenary cables (docs/cables.md, "Statics of the
 * platform"): the net generalised force and the stiffness K_s at a pose, and forward
 * kinematics with sag, the static equilibrium pose for wound lengths. In q-coordinates:
 * Q = Σ Jᵢᵀ fᵢ + J_cᵀ f_weight with J = ∂(p + R a)/∂q = [I₃ | −R [a]× P], and
 *   K_s = Σ Jᵢᵀ Sᵢ Jᵢ − Σ ∂Jᵢᵀ/∂q · fᵢ − ∂J_cᵀ/∂q · f_weight. */
#include <float.h>
#include <math.h>

#include "cablesim.h"
#include "internal.h"

void cs_pose_at(const double q[6], cs_pose_terms *pose)
{
    pose->q = q;
    cablesim_kinematics_rotation_matrix(q, pose->R);
    cablesim_kinematics_euler_rate_matrix(q, pose->P);
    for (int k = 0; k < 3; ++k) {
        double unit[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        unit[3 + k] = 1.0;
        cablesim_kinematics_euler_rate_matrix_dot(q, unit, pose->dP[k]);
    }
}

static void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

void cs_point_jacobian(const cs_pose_terms *pose, const double a[3], double point[3], double J[18])
{
    for (int i = 0; i < 3; ++i) {
        point[i] = pose->q[i];
        for (int j = 0; j < 3; ++j) point[i] += pose->R[3 * i + j] * a[j];
    }
    for (int k = 0; k < 3; ++k) {
        const double column[3] = {pose->P[k], pose->P[3 + k], pose->P[6 + k]};
        double ap[3];
        cross(a, column, ap);
        for (int i = 0; i < 3; ++i) {
            J[6 * i + k] = i == k;
            const double *row = pose->R + 3 * i;
            J[6 * i + 3 + k] = -(row[0] * ap[0] + row[1] * ap[1] + row[2] * ap[2]);
        }
    }
}

/* Q += Jᵀ f and K_s −= ∂(Jᵀ f)/∂q at fixed f: only the angle block, from the lever a turning
 * with the platform (Jθᵀ f = Pᵀ (a × Rᵀ f), ∂R/∂θk = R [P eₖ]×). */
static void add_force(const cs_pose_terms *pose, const double a[3], const double J[18], const double f[3],
                      double wrench[6], double stiffness[36])
{
    for (int r = 0; r < 6; ++r) wrench[r] += J[r] * f[0] + J[6 + r] * f[1] + J[12 + r] * f[2];
    double fb[3], moment[3];
    for (int i = 0; i < 3; ++i) fb[i] = pose->R[i] * f[0] + pose->R[3 + i] * f[1] + pose->R[6 + i] * f[2];
    cross(a, fb, moment);
    for (int k = 0; k < 3; ++k) {
        const double column[3] = {pose->P[k], pose->P[3 + k], pose->P[6 + k]};
        double turned[3], lever[3];
        cross(column, fb, turned);
        cross(a, turned, lever);
        for (int r = 0; r < 3; ++r) {
            const double *dP = pose->dP[k];
            const double *P = pose->P;
            const double term = dP[r] * moment[0] + dP[3 + r] * moment[1] + dP[6 + r] * moment[2]
                                - (P[r] * lever[0] + P[3 + r] * lever[1] + P[6 + r] * lever[2]);
            stiffness[6 * (3 + r) + 3 + k] -= term;
        }
    }
}

int cs_platform_statics(const cs_statics *statics, const double q[6], const double *lengths,
                        const double *starts, cs_cable_end *ends, double wrench[6], double stiffness[36],
                        double elastic[36], int64_t *cable)
{
    const cs_robot *robot = &statics->robot;
    cs_pose_terms pose;
    cs_pose_at(q, &pose);
    for (int i = 0; i < 6; ++i) wrench[i] = 0.0;
    for (int i = 0; i < 36; ++i) {
        stiffness[i] = 0.0;
        if (elastic) elastic[i] = 0.0;
    }
    *cable = -1;
    for (int64_t c = 0; c < robot->n; ++c) {
        const double *a = robot->platform_anchors + 3 * c;
        double point[3], J[18];
        cs_point_jacobian(&pose, a, point, J);
        const int status = cs_solve_cable_end(statics->axial_stiffness[c], statics->weight_per_metre[c],
                                              point, robot->base_anchors + 3 * c, lengths[c],
                                              starts ? starts + 2 * c : NULL, ends + c);
        if (status != CS_STATICS_OK) {
            *cable = c;
            return status;
        }
        const cs_cable_end *end = ends + c;
        double SJ[18], column[6];  /* S J (3 × 6) and Jᵀ d */
        for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 6; ++k)
                SJ[6 * i + k] = end->stiffness[3 * i] * J[k] + end->stiffness[3 * i + 1] * J[6 + k]
                                + end->stiffness[3 * i + 2] * J[12 + k];
        for (int r = 0; r < 6; ++r) {
            for (int k = 0; k < 6; ++k)
                stiffness[6 * r + k] += J[r] * SJ[k] + J[6 + r] * SJ[6 + k] + J[12 + r] * SJ[12 + k];
            const double *d = end->direction;
            column[r] = J[r] * d[0] + J[6 + r] * d[1] + J[12 + r] * d[2];
        }
        if (elastic)
            for (int r = 0; r < 6; ++r)
                for (int k = 0; k < 6; ++k) elastic[6 * r + k] += end->axial * column[r] * column[k];
        add_force(&pose, a, J, end->force, wrench, stiffness);
    }
    double point[3], J[18];
    const double weight[3] = {0.0, 0.0, -statics->mass * robot->gravity};
    cs_point_jacobian(&pose, statics->centre, point, J);
    add_force(&pose, statics->centre, J, weight, wrench, stiffness);
    return cs_all_finite(wrench, 6) && cs_all_finite(stiffness, 36) ? CS_STATICS_OK : CS_STATICS_BAD_INPUT;
}

static double norm6(const double x[6])
{
    double s = 0.0;
    for (int i = 0; i < 6; ++i) s += x[i] * x[i];
    return sqrt(s);
}

static double largest_tension(const cs_cable_end *ends, int64_t n)
{
    double t = 0.0;
    for (int64_t c = 0; c < n; ++c) t = fmax(t, ends[c].tension_platform);
    return t;
}

/* The catenaries' (H, V) of ends, to start the next pose's solves from (NaN: elastic). */
static void forces_of(const cs_cable_end *ends, int64_t n, double *starts)
{
    for (int64_t c = 0; c < n; ++c) {
        starts[2 * c] = ends[c].horizontal;
        starts[2 * c + 1] = ends[c].vertical;
    }
}

int cs_equilibrium(const cs_statics *statics, const double *lengths, const double *starts, double q[6],
                   cs_cable_end *ends, int64_t *iterations, double *residual, int64_t *cable)
{
    const int64_t n = statics->robot.n;
    *iterations = 0;
    *residual = NAN;
    *cable = -1;
    if (n < 1 || n > CS_MAX_CABLES || !cs_all_finite(q, 6) || fabs(cos(q[4])) < CS_EULER_SINGULARITY_COS)
        return CS_STATICS_BAD_INPUT;
    double wrench[6], stiffness[36], previous[2 * CS_MAX_CABLES];
    int status = cs_platform_statics(statics, q, lengths, starts, ends, wrench, stiffness, NULL, cable);
    if (status != CS_STATICS_OK) return status;
    double ea_sum = 0.0;
    for (int64_t c = 0; c < n; ++c) ea_sum += statics->axial_stiffness[c];
    /* A length is known to a relative ε, so a cable's force only to ~ EA ε: very stiff
     * cables cannot reach the relative tolerance on the net force. */
    const double rounding = 64 * DBL_EPSILON * ea_sum, weight = statics->mass * statics->robot.gravity;
    cs_cable_end trial_ends[CS_MAX_CABLES];
    for (int iteration = 0; iteration <= CS_EQUILIBRIUM_MAX_ITERATIONS; ++iteration) {
        double norm = norm6(wrench);
        const double scale = weight + largest_tension(ends, n);
        *iterations = iteration;
        *residual = norm;
        if (norm <= CS_EQUILIBRIUM_WRENCH_RTOL * scale) return CS_STATICS_OK;
        if (iteration == CS_EQUILIBRIUM_MAX_ITERATIONS) break;
        double step[6];
        for (int i = 0; i < 6; ++i) step[i] = wrench[i];
        if (!cs_solve(6, stiffness, step, 1) || !cs_all_finite(step, 6)) break;
        forces_of(ends, n, previous);
        /* Within 10³ of the tolerance the net force is at the catenaries' own rounding (their
         * spans are met to CS_CATENARY_SPAN_RTOL): the full step alone is tried there, not a
         * line search through that noise. */
        const double accept = 1e3 * CS_EQUILIBRIUM_WRENCH_RTOL * scale + rounding;
        const double smallest = norm <= accept ? 1.0 : 1e-10;
        double factor = 1.0;
        int accepted = 0;
        for (; factor >= smallest; factor *= 0.5) {
            double trial[6], trial_wrench[6], trial_stiffness[36];
            int64_t failed;
            for (int i = 0; i < 6; ++i) trial[i] = q[i] + factor * step[i];
            if (fabs(cos(trial[4])) < CS_EULER_SINGULARITY_COS) continue;
            if (cs_platform_statics(statics, trial, lengths, previous, trial_ends, trial_wrench,
                                    trial_stiffness, NULL, &failed) != CS_STATICS_OK)
                continue;
            if (norm6(trial_wrench) < norm) {
                for (int i = 0; i < 6; ++i) {
                    q[i] = trial[i];
                    wrench[i] = trial_wrench[i];
                }
                for (int i = 0; i < 36; ++i) stiffness[i] = trial_stiffness[i];
                for (int64_t c = 0; c < n; ++c) ends[c] = trial_ends[c];
                accepted = 1;
                break;
            }
        }
        if (!accepted)  /* no step lowers the net force: done if it is at rounding level */
            return norm <= accept ? CS_STATICS_OK : CS_STATICS_NO_EQUILIBRIUM;
        double largest_step = 0.0, largest_q = 0.0;
        for (int i = 0; i < 6; ++i) {
            largest_step = fmax(largest_step, fabs(factor * step[i]));
            largest_q = fmax(largest_q, fabs(q[i]));
        }
        if (largest_step <= CS_STATIONARY_STEP_RTOL * (1 + largest_q)) {  /* stationary */
            norm = norm6(wrench);
            *iterations = iteration + 1;
            *residual = norm;
            return norm <= accept ? CS_STATICS_OK : CS_STATICS_NO_EQUILIBRIUM;
        }
    }
    return CS_STATICS_NO_EQUILIBRIUM;
}
