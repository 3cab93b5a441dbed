/* The control laws of cablesim, written from docs/model.md (q̃ = q − q_d, gains diagonal):
 *
 *   inverse dynamics   K u = Y(q, q̇, v) ρ̂,  v = q̈_d − K_D q̃̇ − K_P q̃;
 *   the paper's law    the same control, ρ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P_L ξ, Φ = M(q, ρ̂)⁻¹ Y(q, q̇, q̈)
 *                      with the measured q̈, ξ = [q̃; q̃̇];
 *   Slotine-Li         q̇_r = q̇_d − Λ q̃, s = q̃̇ + Λ q̃, K u = Y(q, q̇, q̇_r, q̈_r) ρ̂ − K_D s,
 *                      ρ̂̇ = −Γ⁻¹ Yᵀ s (the skew-consistent Coriolis matrix);
 *
 * and the projection of ρ̂ onto m̂ ≥ m_min, eig(Î) ≥ λ_min, which keeps M̂ invertible.
 * The tensions come from the distribution of tensions.c over the model's cables. Inverse
 * dynamics also takes the 10-parameter ρ̂ of a platform posed at a reference point off its
 * centre of mass (the rho10 regressor); the adaptive laws adapt the 7 parameters only.
 */
#include <math.h>
#include <string.h>

#include "cablesim.h"
#include "internal.h"

/* What wrench and rate share at one measured state. */
typedef struct {
    double error[12];   /* ξ = [q̃; q̃̇] */
    double y_ref[42];   /* Slotine-Li: Y(q, q̇, q̇_r, q̈_r) */
    double sliding[6];  /* Slotine-Li: s */
} terms;

static void law_terms(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                      const double desired[18], terms *t)
{
    for (int i = 0; i < 6; ++i) {
        t->error[i] = q[i] - desired[i];
        t->error[6 + i] = qd[i] - desired[6 + i];
    }
    if (law->kind == CS_SLOTINE_LI) {
        double qd_ref[6], qdd_ref[6];
        for (int i = 0; i < 6; ++i) {
            qd_ref[i] = desired[6 + i] - law->lambda[i] * t->error[i];
            qdd_ref[i] = desired[12 + i] - law->lambda[i] * t->error[6 + i];
            t->sliding[i] = t->error[6 + i] + law->lambda[i] * t->error[i];
        }
        cablesim_dynamics_slotine_li_regressor(q, qd, qd_ref, qdd_ref, model->gravity, t->y_ref);
    }
}

static int terms_wrench(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                        const double desired[18], const double *estimate, const terms *t, double wrench[6])
{
    if (law->kind == CS_SLOTINE_LI) {
        cs_matvec(t->y_ref, estimate, 6, 7, wrench);
        for (int i = 0; i < 6; ++i) wrench[i] -= law->slotine_kd[i] * t->sliding[i];
    } else {
        double v[6], y[6 * CS_MAX_PARAMS];
        for (int i = 0; i < 6; ++i)
            v[i] = desired[12 + i] - law->kd[i] * t->error[6 + i] - law->kp[i] * t->error[i];
        if (law->n_params == 10)
            cablesim_dynamics_rho10_regressor(q, qd, v, model->gravity, y);
        else
            cablesim_dynamics_regressor(q, qd, v, model->gravity, y);
        cs_matvec(y, estimate, 6, (int)law->n_params, wrench);
    }
    return cs_all_finite(wrench, 6) ? CS_OK : CS_NOT_FINITE;
}

static int terms_rate(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                      const double qdd[6], const double *estimate, const terms *t, double *rate)
{
    double weighted[7];
    if (law->kind == CS_ADAPTIVE) {
        double mass[36], phi[42], bt_p_xi[6];
        cablesim_dynamics_mass_matrix(q, estimate, mass);
        cablesim_dynamics_regressor(q, qd, qdd, model->gravity, phi);
        if (!cs_solve(6, mass, phi, 7)) return CS_ESTIMATE_SINGULAR; /* Φ = M(q, ρ̂)⁻¹ Y */
        cs_matvec(law->bt_p, t->error, 6, 12, bt_p_xi);
        cs_matvec_t(phi, bt_p_xi, 6, 7, weighted);
    } else if (law->kind == CS_SLOTINE_LI) {
        cs_matvec_t(t->y_ref, t->sliding, 6, 7, weighted);
    } else {
        memset(rate, 0, (size_t)law->n_params * sizeof *rate);
        return CS_OK;
    }
    for (int j = 0; j < 7; ++j) rate[j] = -(law->gamma_inv[j] * weighted[j]);
    return CS_OK;
}

int cs_wrench(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
              const double desired[18], const double *estimate, double wrench[6])
{
    terms t;
    law_terms(law, model, q, qd, desired, &t);
    return terms_wrench(law, model, q, qd, desired, estimate, &t, wrench);
}

int cs_command(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
               const double desired[18], const double *estimate, const uint8_t *known_broken,
               double *tensions, double wrench[6], int64_t *feasible)
{
    double structure[6 * CS_MAX_CABLES];
    const int status = cs_wrench(law, model, q, qd, desired, estimate, wrench);
    if (status != CS_OK) return status;
    if (!cs_structure_matrix(model, q, structure)) return CS_NOT_FINITE; /* a cable of zero length */
    int64_t iterations;
    return cs_distribute(model->method, model->n, structure, wrench, model->tension_min,
                         model->tension_max, model->bound_tol, known_broken, tensions, feasible,
                         &iterations);
}

int cs_estimate_rate(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                     const double qdd[6], const double desired[18], const double *estimate,
                     double *rate)
{
    terms t;
    law_terms(law, model, q, qd, desired, &t);
    return terms_rate(law, model, q, qd, qdd, estimate, &t, rate);
}

void cs_project(const cs_law *law, double est[7])
{
    if (est[0] < law->min_mass) est[0] = law->min_mass;
    const double inertia[9] = {est[1], est[4], est[5], est[4], est[2], est[6], est[5], est[6], est[3]};
    double w[3], v[9];
    cs_eigh3(inertia, w, v);
    const double bound = law->min_inertia_eigenvalue;
    if (fmin(w[0], fmin(w[1], w[2])) >= bound) return;
    double clipped[9] = {0};
    for (int k = 0; k < 3; ++k) {
        const double wk = w[k] < bound ? bound : w[k];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) clipped[3 * i + j] += v[3 * i + k] * wk * v[3 * j + k];
    }
    est[1] = clipped[0];
    est[2] = clipped[4];
    est[3] = clipped[8];
    est[4] = clipped[1];
    est[5] = clipped[2];
    est[6] = clipped[5];
}

int cs_update(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
              const double qdd[6], const double desired[18], double *estimate, double dt)
{
    if (law->kind == CS_INVERSE_DYNAMICS) return CS_OK;
    double rate[7];
    const int status = cs_estimate_rate(law, model, q, qd, qdd, desired, estimate, rate);
    if (status != CS_OK) return status;
    for (int j = 0; j < 7; ++j) estimate[j] += dt * rate[j];
    if (!cs_all_finite(estimate, 7)) return CS_NOT_FINITE;
    cs_project(law, estimate);
    return CS_OK;
}
