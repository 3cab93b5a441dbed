/* Catenary cables in the plant, on winches that wind length (cs_winches, docs/cables.md): each
 * sagging cable's ends at the pose (catenary.c), the tension its drum holds, and the
 * generalised force of its tangent at the platform where the plant's K(q) u pulls along
 * the chord. */
#include <math.h>

#include "cablesim.h"
#include "internal.h"

int cs_sagging_cables(const cs_plant *plant, const double q[6], const double *wound, const uint8_t *broken,
                      double *tension_platform, double *tension_base, double sag[6])
{
    const cs_robot *robot = &plant->robot;
    const cs_winches *w = &plant->winches;
    for (int j = 0; j < 6; ++j) sag[j] = 0.0;
    if (!w->weight_per_metre) return CS_OK;
    const int n = (int)robot->n;
    double structure[6 * CS_MAX_CABLES];
    if (!cs_structure_matrix(robot, q, structure)) return CS_NOT_FINITE;
    cs_pose_terms pose;
    cs_pose_at(q, &pose);
    for (int i = 0; i < n; ++i) {
        if (!(w->weight_per_metre[i] > 0.0) || (broken && broken[i])) continue;
        double point[3], J[18];
        cs_point_jacobian(&pose, robot->platform_anchors + 3 * i, point, J);
        cs_cable_end end;
        if (cs_solve_cable_end(w->axial_stiffness[i], w->weight_per_metre[i], point,
                               robot->base_anchors + 3 * i, wound[i], NULL, &end) != CS_STATICS_OK)
            return CS_NOT_FINITE;
        tension_platform[i] = end.tension_platform;
        tension_base[i] = end.tension_base;
        for (int r = 0; r < 6; ++r)
            sag[r] += J[r] * end.force[0] + J[6 + r] * end.force[1] + J[12 + r] * end.force[2]
                      - structure[n * r + i] * end.tension_platform;
    }
    return CS_OK;
}

int cs_sag_targets(const cs_robot *model, const cs_winches *winches, const double q[6], const double qd[6],
                   const double *tensions, double *target, double *target_rate, double *feedforward)
{
    if (!winches->compensation || !winches->compensation_weight) return CS_OK;
    cs_pose_terms pose;
    cs_pose_at(q, &pose);
    for (int i = 0; i < (int)model->n; ++i) {
        if (!(winches->compensation_weight[i] > 0.0)) continue;
        double point[3], J[18], rate[3];
        cs_point_jacobian(&pose, model->platform_anchors + 3 * i, point, J);
        cs_matvec(J, qd, 3, 6, rate);
        double L0, L0_rate, base;
        const double *b = model->base_anchors + 3 * i;
        const int status = cs_wound_length(winches->compensation[i], winches->compensation_weight[i], point,
                                           rate, b, tensions[i], &L0, &L0_rate, &base);
        if (status == CS_STATICS_UNSOLVED) continue; /* too light for its weight: wound as an elastic line */
        if (status != CS_STATICS_OK) return CS_NOT_FINITE;
        target[i] = L0;
        target_rate[i] = L0_rate;
        feedforward[i] = base;
    }
    return CS_OK;
}

int cs_sag_start(const cs_plant *plant, const double q[6], const double *tensions, double *wound)
{
    const cs_winches *w = &plant->winches;
    if (!w->weight_per_metre) return CS_OK;
    cs_pose_terms pose;
    cs_pose_at(q, &pose);
    for (int i = 0; i < (int)plant->robot.n; ++i) {
        if (!(w->weight_per_metre[i] > 0.0)) continue;
        double point[3], J[18];
        cs_point_jacobian(&pose, plant->robot.platform_anchors + 3 * i, point, J);
        if (cs_unstretched_length(w->axial_stiffness[i], w->weight_per_metre[i], point,
                                  plant->robot.base_anchors + 3 * i, tensions[i], wound + i) != CS_STATICS_OK)
            return CS_NOT_FINITE;
    }
    return CS_OK;
}
