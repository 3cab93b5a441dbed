/* The plant: the platform's dynamics M(q, ρ) q̈ + c + g = K(q) u + Q_ext on the true
 * geometry, an external wrench as a generalised force, the elastic cables and the drums of
 * winches that wind length (cs_winches), and the RK4 step the loop and cs_plant_step share. */
#include <math.h>
#include <string.h>

#include "cablesim.h"
#include "internal.h"

int cs_plant_acceleration(const cs_plant *plant, const double *params, const double q[6],
                          const double qd[6], const double *applied, const double *external,
                          double qdd[6])
{
    const cs_robot *robot = &plant->robot;
    double structure[6 * CS_MAX_CABLES], c[6], g[6], mass[36];
    if (!cs_structure_matrix(robot, q, structure)) return CS_NOT_FINITE;
    cs_matvec(structure, applied, 6, (int)robot->n, qdd);
    if (plant->n_params == 10) {  /* the pose is that of a reference point off the centre of mass */
        cablesim_dynamics_rho10_coriolis_vector(q, qd, params, c);
        cablesim_dynamics_rho10_gravity_vector(q, params, robot->gravity, g);
        cablesim_dynamics_rho10_mass_matrix(q, params, mass);
    } else {
        cablesim_dynamics_coriolis_vector(q, qd, params, c);
        cablesim_dynamics_gravity_vector(q, params, robot->gravity, g);
        cablesim_dynamics_mass_matrix(q, params, mass);
    }
    for (int i = 0; i < 6; ++i) qdd[i] += (external ? external[i] : 0.0) - c[i] - g[i];
    if (!cs_solve(6, mass, qdd, 1)) return CS_NOT_FINITE;
    return cs_all_finite(qdd, 6) ? CS_OK : CS_NOT_FINITE;
}

int cs_elastic_tensions(const cs_plant *plant, const double q[6], const double qd[6], const double *wound,
                        const double *wound_rate, const uint8_t *broken, double *tensions)
{
    const cs_robot *robot = &plant->robot;
    const cs_winches *w = &plant->winches;
    const int n = (int)robot->n;
    double lengths[CS_MAX_CABLES], structure[6 * CS_MAX_CABLES], rates[CS_MAX_CABLES];
    cs_cable_lengths(robot, q, lengths);
    if (!cs_structure_matrix(robot, q, structure)) return CS_NOT_FINITE;
    cs_matvec_t(structure, qd, 6, n, rates); /* K's columns pull the platform: l̇ = −Kᵀ q̇ */
    for (int i = 0; i < n; ++i) {
        if (!(wound[i] > 0.0)) return CS_NOT_FINITE;
        const double stretch = lengths[i] - wound[i];
        double t = 0.0;
        if (stretch > 0.0 && !(broken && broken[i]))
            t = fmax(0.0, (w->axial_stiffness[i] * stretch + w->damping[i] * (-rates[i] - wound_rate[i])) / wound[i]);
        tensions[i] = t;
    }
    return CS_OK;
}

void cs_winch_acceleration(const cs_plant *plant, const double *tensions, const double *target,
                           const double *target_rate, const double *feedforward, const double *wound,
                           const double *wound_rate, double *acceleration)
{
    const cs_winches *w = &plant->winches;
    for (int i = 0; i < (int)plant->robot.n; ++i) { /* each drum its own */
        const double r = w->radius[i], mass = w->inertia[i] / (r * r), omega = 2.0 * acos(-1.0) * w->bandwidth[i];
        const double loop = omega * omega * (target[i] - wound[i]) + 2.0 * omega * (target_rate[i] - wound_rate[i]);
        const double torque = fmin(fmax(r * (feedforward[i] - mass * loop), -w->torque_max[i]), w->torque_max[i]);
        acceleration[i] = (tensions[i] - torque / r - w->friction[i] / (r * r) * wound_rate[i]) / mass;
    }
}

void cs_generalised_wrench(const double q[6], const double world[6], double out[6])
{
    /* A force f at C and a world-frame moment m deliver the power f·ċ + m·(R P Θ̇): the
     * generalised force is [f; Pᵀ Rᵀ m], as in the columns of K. */
    double rotation[9], euler_rate[9], body[3];
    cablesim_kinematics_rotation_matrix(q, rotation);
    cablesim_kinematics_euler_rate_matrix(q, euler_rate);
    cs_matvec_t(rotation, world + 3, 3, 3, body);
    memcpy(out, world, 3 * sizeof *out);
    cs_matvec_t(euler_rate, body, 3, 3, out + 3);
}

int cs_rk4(cs_derivative f, void *context, double *x, int dim, double dt)
{
    double k1[CS_STATE_MAX], k2[CS_STATE_MAX], k3[CS_STATE_MAX], k4[CS_STATE_MAX], y[CS_STATE_MAX];
    const double h = 0.5 * dt;
    int status = f(context, 0, x, k1);
    if (status != CS_OK) return status;
    for (int i = 0; i < dim; ++i) y[i] = x[i] + h * k1[i];
    if ((status = f(context, 1, y, k2)) != CS_OK) return status;
    for (int i = 0; i < dim; ++i) y[i] = x[i] + h * k2[i];
    if ((status = f(context, 2, y, k3)) != CS_OK) return status;
    for (int i = 0; i < dim; ++i) y[i] = x[i] + dt * k3[i];
    if ((status = f(context, 3, y, k4)) != CS_OK) return status;
    for (int i = 0; i < dim; ++i) x[i] = x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    return CS_OK;
}

typedef struct {
    const cs_plant *plant;
    const double *applied;
} held;

static int platform_derivative(void *context, int stage, const double *x, double *xdot)
{
    (void)stage;
    const held *h = context;
    memcpy(xdot, x + 6, 6 * sizeof *xdot);
    return cs_plant_acceleration(h->plant, h->plant->params, x, x + 6, h->applied, NULL, xdot + 6);
}

int cs_plant_step(const cs_plant *plant, double q[6], double qd[6], const double *applied, double dt)
{
    held context = {plant, applied};
    double x[12];
    memcpy(x, q, 6 * sizeof *x);
    memcpy(x + 6, qd, 6 * sizeof *x);
    const int status = cs_rk4(platform_derivative, &context, x, 12, dt);
    if (status != CS_OK) return status;
    if (!cs_all_finite(x, 12)) return CS_NOT_FINITE;
    memcpy(q, x, 6 * sizeof *q);
    memcpy(qd, x + 6, 6 * sizeof *qd);
    return CS_OK;
}
