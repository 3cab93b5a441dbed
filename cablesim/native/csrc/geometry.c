/* The per-cable geometry of a robot whose cables may run over swivel pulleys at their base
 * anchors: the generated point-anchor kernel for every cable, the pulley kernel for those
 * over a pulley, merged in cable order (what cablesim.model.robot.CableRobot does in NumPy). */
#include <math.h>

#include "cablesim.h"
#include "internal.h"

static int on_pulley(const cs_robot *robot, int64_t i)
{
    return robot->pulleys && robot->pulleys[4 * i + 3] > 0.0;
}

int cs_structure_matrix(const cs_robot *robot, const double q[6], double *structure)
{
    const int64_t n = robot->n;
    cablesim_dynamics_structure_matrix(q, (size_t)n, robot->platform_anchors, robot->base_anchors, structure);
    for (int64_t i = 0; i < n; ++i) {
        if (!on_pulley(robot, i)) continue;
        double column[6];
        cablesim_dynamics_pulley_structure_matrix(q, 1, robot->platform_anchors + 3 * i,
                                                  robot->base_anchors + 3 * i, robot->pulleys + 4 * i, column);
        for (int r = 0; r < 6; ++r) structure[n * r + i] = column[r];
    }
    return cs_all_finite(structure, 6 * (int)n);
}

void cs_cable_lengths(const cs_robot *robot, const double q[6], double *lengths)
{
    const int64_t n = robot->n;
    cablesim_kinematics_cable_lengths(q, (size_t)n, robot->platform_anchors, robot->base_anchors, lengths);
    for (int64_t i = 0; i < n; ++i)
        if (on_pulley(robot, i))
            cablesim_kinematics_pulley_cable_lengths(q, 1, robot->platform_anchors + 3 * i,
                                                     robot->base_anchors + 3 * i, robot->pulleys + 4 * i,
                                                     lengths + i);
}
