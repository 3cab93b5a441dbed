/* The control laws of cablesim, written from docs/model.md (q̃ = q − q_d, gains diagonal):
 *
 *   inverse dynamics   K u = Y(q, q̇, v) ρ̂,  v = q̈_d − K_D q̃̇ − K_P q̃;
 *   the paper's law    the same control, ρ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P_L ξ, Φ = M(q, ρ̂)⁻¹ Y(q, q̇, q̈)
 *                      with the measured q̈, ξ = [q̃; q̃̇];
 *   Slotine-Li         q̇_r = q̇_d − Λ q̃, s = q̃̇ + Λ q̃, K u = Y(q, q̇, q̇_r, q̈_r) ρ̂ − K_D s,
 *                      ρ̂̇ = −Γ⁻¹ Yᵀ s (the skew-consistent Coriolis matrix), or composite
 *                      ρ̂̇ = −Γ⁻¹ (Yᵀ s + Wᵀ R (W ρ̂ − τ_f)) with the filters of cs_filter_sample;
 *   cable-space PID    u = the tensions of Y(q_d, q̇_d, q̈_d) ρ̂ distributed at q_d (the model's
 *                      tensions of the desired motion) as feed-forward, and a PID on each
 *                      cable's length error in the commanded wound lengths (cs_pid_lengths);
 *
 * each with the 7-parameter ρ̂ of a platform posed at its centre of mass or the 10-parameter
 * ρ̂ of one posed at a reference point O (law->n_params picks the generated kernels), and
 * the projection of ρ̂ onto a set of physically consistent platforms, which keeps M̂
 * invertible (cs_project). The tensions come from the distribution of tensions.c over the
 * model's cables, for the law's wrench less a disturbance observer's estimate d̂ = W ρ̂ − τ_f
 * (cs_disturbance_sample: the filters of cs_filter_sample at the observer's bandwidth).
 */
#include <math.h>
#include <string.h>

#include "cablesim.h"
#include "internal.h"

static double norm6(const double x[6])
{
    double sum = 0.0;
    for (int i = 0; i < 6; ++i) sum += x[i] * x[i];
    return sqrt(sum);
}

/* What wrench and rate share at one measured state. */
typedef struct {
    double error[12];   /* ξ = [q̃; q̃̇] */
    double y_ref[6 * CS_MAX_PARAMS]; /* Slotine-Li: Y(q, q̇, q̇_r, q̈_r), 6 × n_params */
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
        if (law->n_params == 10)
            cablesim_dynamics_rho10_slotine_li_regressor(q, qd, qd_ref, qdd_ref, model->gravity, t->y_ref);
        else
            cablesim_dynamics_slotine_li_regressor(q, qd, qd_ref, qdd_ref, model->gravity, t->y_ref);
    }
}

int cs_adapts(const cs_law *law) { return law->kind == CS_ADAPTIVE || law->kind == CS_SLOTINE_LI; }

static int terms_wrench(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                        const double desired[18], const double *estimate, const terms *t, double wrench[6])
{
    if (law->kind == CS_PID) { /* the desired motion's wrench: no feedback in it */
        double y[6 * CS_MAX_PARAMS];
        if (law->n_params == 10)
            cablesim_dynamics_rho10_regressor(desired, desired + 6, desired + 12, model->gravity, y);
        else
            cablesim_dynamics_regressor(desired, desired + 6, desired + 12, model->gravity, y);
        cs_matvec(y, estimate, 6, (int)law->n_params, wrench);
    } else if (law->kind == CS_SLOTINE_LI) {
        cs_matvec(t->y_ref, estimate, 6, (int)law->n_params, wrench);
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

/* The law adapts with a wrench deficit's error removed: CS_SATURATION_DEFICIT, or a
 * disturbance observer, whose compensation d̂ is a deficit of every command (docs/model.md). */
static int takes_deficit(const cs_law *law)
{
    return law->saturation == CS_SATURATION_DEFICIT || law->observer_bandwidth > 0.0;
}

/* clip(u) within the law's robot's limits: the tensions the cables can give. */
static void given_tensions(const cs_robot *model, const double *tensions, double *given)
{
    for (int i = 0; i < (int)model->n; ++i)
        given[i] = fmin(fmax(tensions[i], model->tension_min[i]), model->tension_max[i]);
}

/* weighted += Wᵀ R (W ρ̂ − τ_f), R = prediction_gain · K_D⁻¹: the prediction error's gradient. */
static void add_prediction(const cs_law *law, const cs_filter *filter, const double *estimate, double *weighted)
{
    const int p = (int)law->n_params;
    double error[6], term[CS_MAX_PARAMS];
    cs_matvec(filter->regressor, estimate, 6, p, error);
    for (int i = 0; i < 6; ++i) error[i] = law->prediction_gain * (error[i] - filter->wrench[i]) / law->slotine_kd[i];
    cs_matvec_t(filter->regressor, error, 6, p, term);
    for (int j = 0; j < p; ++j) weighted[j] += term[j];
}

/* ρ̂̇ at the measured state. `deficit` (NULL: none) is the wrench Δw = w − K u the cables did
 * not give; with it ε becomes the error the parameters alone hold, ε − ε_Δ, ε_Δ being the
 * steady-state error of Δw in the law's error equation (docs/model.md):
 *   the paper's law  q̃̈ + K_D q̃̇ + K_P q̃ = Φ ρ̃ − M̂⁻¹ Δw:  ξ_Δ = [−K_P⁻¹ M̂⁻¹ Δw; 0], ε_Δ = Bᵀ P_L ξ_Δ;
 *   Slotine-Li       M ṡ + (C + K_D) s = Y ρ̃ − Δw:        ε_Δ = s_Δ = −K_D⁻¹ Δw.
 * A composite Slotine-Li law with a filter adds the prediction error's gradient, inside the
 * dead zone too (the zone is sized for the tracking error s), without the leakage there. */
static int terms_rate(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                      const double qdd[6], const double *estimate, const terms *t, const double *deficit,
                      const cs_filter *filter, double *rate)
{
    int inside = 0; /* the tracking error is inside the dead zone */
    const int p = (int)law->n_params;
    double weighted[CS_MAX_PARAMS], error[6];
    if (law->kind == CS_ADAPTIVE) {
        double mass[36], phi[6 * CS_MAX_PARAMS], shifted[6];
        if (p == 10) {
            cablesim_dynamics_rho10_mass_matrix(q, estimate, mass);
            cablesim_dynamics_rho10_regressor(q, qd, qdd, model->gravity, phi);
        } else {
            cablesim_dynamics_mass_matrix(q, estimate, mass);
            cablesim_dynamics_regressor(q, qd, qdd, model->gravity, phi);
        }
        if (deficit) { /* solve for [Φ | M̂⁻¹ Δw] at once */
            double both[6 * (CS_MAX_PARAMS + 1)];
            for (int i = 0; i < 6; ++i) {
                memcpy(both + (p + 1) * i, phi + p * i, (size_t)p * sizeof *phi);
                both[(p + 1) * i + p] = deficit[i];
            }
            if (!cs_solve(6, mass, both, p + 1)) return CS_ESTIMATE_SINGULAR;
            for (int i = 0; i < 6; ++i) {
                memcpy(phi + p * i, both + (p + 1) * i, (size_t)p * sizeof *phi);
                shifted[i] = t->error[i] + both[(p + 1) * i + p] / law->kp[i]; /* q̃ − q̃_Δ */
            }
        } else if (!cs_solve(6, mass, phi, p)) {
            return CS_ESTIMATE_SINGULAR; /* Φ = M(q, ρ̂)⁻¹ Y */
        }
        if (deficit) {
            double xi[12];
            memcpy(xi, shifted, sizeof shifted);
            memcpy(xi + 6, t->error + 6, 6 * sizeof *xi);
            cs_matvec(law->bt_p, xi, 6, 12, error);
        } else {
            cs_matvec(law->bt_p, t->error, 6, 12, error);
        }
        if (law->dead_zone > 0.0 && norm6(error) <= law->dead_zone) goto still;
        cs_matvec_t(phi, error, 6, p, weighted);
    } else if (law->kind == CS_SLOTINE_LI) {
        memcpy(error, t->sliding, sizeof error);
        if (deficit)
            for (int i = 0; i < 6; ++i) error[i] += deficit[i] / law->slotine_kd[i];
        const int composite = law->composite && filter;
        if (law->dead_zone > 0.0 && norm6(error) <= law->dead_zone) {
            if (!composite) goto still;
            inside = 1;
            memset(weighted, 0, sizeof weighted);
        } else {
            cs_matvec_t(t->y_ref, error, 6, p, weighted);
        }
        if (composite) add_prediction(law, filter, estimate, weighted);
    } else {
        goto still;
    }
    if (law->modification == CS_MODIFICATION_NONE || inside) {
        for (int j = 0; j < p; ++j) rate[j] = -(law->gamma_inv[j] * weighted[j]);
    } else {
        const double leakage = law->modification == CS_MODIFICATION_SIGMA ? law->leakage : law->leakage * norm6(error);
        for (int j = 0; j < p; ++j)
            rate[j] = -(law->gamma_inv[j] * (weighted[j] + leakage * (estimate[j] - law->reference[j])));
    }
    return CS_OK;
still:
    memset(rate, 0, (size_t)p * sizeof *rate);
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
    return cs_command_compensated(law, model, q, qd, desired, estimate, NULL, known_broken, tensions, wrench,
                                  feasible);
}

int cs_command_compensated(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                           const double desired[18], const double *estimate, const double *disturbance,
                           const uint8_t *known_broken, double *tensions, double wrench[6], int64_t *feasible)
{
    double structure[6 * CS_MAX_CABLES];
    const int status = cs_wrench(law, model, q, qd, desired, estimate, wrench);
    if (status != CS_OK) return status;
    if (disturbance)
        for (int i = 0; i < 6; ++i) wrench[i] -= disturbance[i]; /* what the observer says acts already */
    /* the PID's feed-forward: the tensions that hold the desired pose */
    if (!cs_structure_matrix(model, law->kind == CS_PID ? desired : q, structure))
        return CS_NOT_FINITE; /* a cable of zero length */
    int64_t iterations;
    return cs_distribute(model->method, model->n, structure, wrench, model->tension_min,
                         model->tension_max, NULL, model->bound_tol, known_broken, tensions, feasible,
                         &iterations);
}

int cs_pid_lengths(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                   const double desired[18], const double *integral, const double *compensation,
                   const double *tensions, double *target, double *target_rate, double *integral_rate)
{
    const int n = (int)model->n;
    double lengths[CS_MAX_CABLES], wanted[CS_MAX_CABLES], rates[CS_MAX_CABLES], wanted_rates[CS_MAX_CABLES];
    double structure[6 * CS_MAX_CABLES];
    cs_cable_lengths(model, q, lengths);
    cs_cable_lengths(model, desired, wanted);
    if (!cs_structure_matrix(model, q, structure)) return CS_NOT_FINITE;
    cs_matvec_t(structure, qd, 6, n, rates); /* −l̇ */
    if (!cs_structure_matrix(model, desired, structure)) return CS_NOT_FINITE;
    cs_matvec_t(structure, desired + 6, 6, n, wanted_rates); /* −l̇_d */
    for (int i = 0; i < n; ++i) {
        const double ratio = compensation ? compensation[i] / (compensation[i] + tensions[i]) : 1.0;
        const double error = wanted[i] - lengths[i], error_rate = rates[i] - wanted_rates[i];
        const double limit = law->pid_integral_limit[i];
        const int wound_up = (integral[i] >= limit && error > 0.0) || (integral[i] <= -limit && error < 0.0);
        integral_rate[i] = wound_up ? 0.0 : error;
        const double held = fmin(fmax(integral[i], -limit), limit);
        target[i] = ratio * wanted[i] + law->pid_kp[i] * error + law->pid_ki[i] * held + law->pid_kd[i] * error_rate;
        target_rate[i] = -ratio * wanted_rates[i] + law->pid_kp[i] * error_rate + law->pid_ki[i] * integral_rate[i];
    }
    return cs_all_finite(target, n) && cs_all_finite(target_rate, n) ? CS_OK : CS_NOT_FINITE;
}

int cs_estimate_rate(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                     const double qdd[6], const double desired[18], const double *estimate,
                     const cs_filter *filter, double *rate)
{
    terms t;
    law_terms(law, model, q, qd, desired, &t);
    return terms_rate(law, model, q, qd, qdd, estimate, &t, NULL, filter, rate);
}

int cs_estimate_rate_unrealised(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                                const double qdd[6], const double desired[18], const double *estimate,
                                const double *tensions, const cs_filter *filter, double *rate)
{
    const int p = (int)law->n_params;
    if (!cs_adapts(law) || !takes_deficit(law)) {
        memset(rate, 0, (size_t)p * sizeof *rate);
        return CS_OK;
    }
    terms t;
    law_terms(law, model, q, qd, desired, &t);
    double wrench[6], structure[6 * CS_MAX_CABLES], given[CS_MAX_CABLES], realised[6];
    int status = terms_wrench(law, model, q, qd, desired, estimate, &t, wrench);
    if (status != CS_OK) return status;
    if (!cs_structure_matrix(model, q, structure)) return CS_NOT_FINITE;
    given_tensions(model, tensions, given);
    cs_matvec(structure, given, 6, (int)model->n, realised);
    for (int i = 0; i < 6; ++i) wrench[i] -= realised[i]; /* Δw = w − K clip(u) */
    return terms_rate(law, model, q, qd, qdd, estimate, &t, wrench, filter, rate);
}

/* F at `bandwidth` advanced to the sample (q, q̇) over the period since the last, its input
 * the period's mean for the command held there (cs_filter_sample); `structure` K(q) in. */
static void advance_filter(int64_t n_params, const cs_robot *model, cs_filter *filter, const double q[6],
                           const double qd[6], const double *structure, double bandwidth, double period)
{
    const int size = 6 * (int)n_params, n = (int)model->n;
    double momentum[6 * CS_MAX_PARAMS], remainder[6 * CS_MAX_PARAMS];
    if (n_params == 10) {
        cablesim_dynamics_rho10_momentum_regressor(q, qd, momentum);
        cablesim_dynamics_rho10_momentum_remainder_regressor(q, qd, model->gravity, remainder);
    } else {
        cablesim_dynamics_momentum_regressor(q, qd, momentum);
        cablesim_dynamics_momentum_remainder_regressor(q, qd, model->gravity, remainder);
    }
    if (filter->samples > 0) { /* F over the period, its input the period's mean */
        const double gain = -expm1(-bandwidth * period), keep = 1.0 - gain;
        double arrived[6]; /* K(q) clip(u) of the command held over the period, at its end */
        cs_matvec(structure, filter->tensions, 6, n, arrived);
        for (int k = 0; k < size; ++k)
            filter->regressor[k] = keep * filter->regressor[k]
                + gain * ((momentum[k] - filter->momentum[k]) / period + 0.5 * (remainder[k] + filter->remainder[k]));
        for (int i = 0; i < 6; ++i)
            filter->wrench[i] = keep * filter->wrench[i] + gain * 0.5 * (filter->applied[i] + arrived[i]);
    }
    memcpy(filter->momentum, momentum, (size_t)size * sizeof *momentum);
    memcpy(filter->remainder, remainder, (size_t)size * sizeof *remainder);
}

/* The command held from the sample just advanced to, K(q) = structure. */
static void hold_command(const cs_robot *model, cs_filter *filter, const double *structure, const double *tensions)
{
    given_tensions(model, tensions, filter->tensions);
    cs_matvec(structure, filter->tensions, 6, (int)model->n, filter->applied);
    ++filter->samples;
}

int cs_filter_sample(const cs_law *law, const cs_robot *model, cs_filter *filter, const double q[6],
                     const double qd[6], const double *tensions, double period)
{
    if (!law->composite) return CS_OK;
    double structure[6 * CS_MAX_CABLES];
    if (!cs_structure_matrix(model, q, structure)) return CS_NOT_FINITE;
    advance_filter(law->n_params, model, filter, q, qd, structure, law->filter_bandwidth, period);
    hold_command(model, filter, structure, tensions);
    return CS_OK;
}

/* ------------------------------------------------------------ disturbance observer */
int cs_disturbance_sample(const cs_law *law, const cs_robot *model, cs_filter *filter, const double q[6],
                          const double qd[6], const double *estimate, double period, double disturbance[6])
{
    memset(disturbance, 0, 6 * sizeof *disturbance);
    if (!(law->observer_bandwidth > 0.0)) return CS_OK;
    double structure[6 * CS_MAX_CABLES];
    if (!cs_structure_matrix(model, q, structure)) return CS_NOT_FINITE;
    advance_filter(law->n_params, model, filter, q, qd, structure, law->observer_bandwidth, period);
    cs_matvec(filter->regressor, estimate, 6, (int)law->n_params, disturbance);
    for (int i = 0; i < 6; ++i) disturbance[i] -= filter->wrench[i]; /* d̂ = W ρ̂ − τ_f */
    return cs_all_finite(disturbance, 6) ? CS_OK : CS_NOT_FINITE;
}

int cs_disturbance_hold(const cs_law *law, const cs_robot *model, cs_filter *filter, const double q[6],
                        const double *tensions)
{
    if (!(law->observer_bandwidth > 0.0)) return CS_OK;
    double structure[6 * CS_MAX_CABLES];
    if (!cs_structure_matrix(model, q, structure)) return CS_NOT_FINITE;
    hold_command(model, filter, structure, tensions);
    return CS_OK;
}

/* M = V diag(max(w, bound)) Vᵀ of a symmetric n×n matrix: the nearest one (Frobenius
 * norm) with every eigenvalue ≥ bound. Returns 0 (m untouched) if none was below. */
static int clip_eigenvalues(int n, double *m, double bound)
{
    double w[CS_EIGH_MAX], v[CS_EIGH_MAX * CS_EIGH_MAX];
    cs_eigh(n, m, w, v);
    int below = 0;
    for (int k = 0; k < n; ++k) below |= w[k] < bound;
    if (!below) return 0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            double sum = 0.0;
            for (int k = 0; k < n; ++k) sum += v[n * i + k] * (w[k] < bound ? bound : w[k]) * v[n * j + k];
            m[n * i + j] = sum;
        }
    return 1;
}

/* The layouts of ρ the derivation emits (generated/c/cablesim.h). */
static const int MASS7 = CABLESIM_DYNAMICS_MASS, INERTIA7[9] = CABLESIM_DYNAMICS_INERTIA;
static const int MASS10 = CABLESIM_DYNAMICS_RHO10_MASS, FIRST_MOMENT10[3] = CABLESIM_DYNAMICS_RHO10_FIRST_MOMENT,
                 INERTIA10[9] = CABLESIM_DYNAMICS_RHO10_INERTIA;

/* The inertia tensor's upper triangle (r ≤ c) written back into ρ. */
static void store_inertia(const int index[9], const double inertia[9], double *est)
{
    for (int r = 0; r < 3; ++r)
        for (int c = r; c < 3; ++c) est[index[3 * r + c]] = inertia[3 * r + c];
}

/* ρ̂ of 7 parameters: m̂ ≥ m_min and eig(Î) ≥ λ_min. */
static void project7(const cs_law *law, double *est)
{
    if (est[MASS7] < law->min_mass) est[MASS7] = law->min_mass;
    double inertia[9];
    for (int k = 0; k < 9; ++k) inertia[k] = est[INERTIA7[k]];
    if (clip_eigenvalues(3, inertia, law->min_inertia_eigenvalue)) store_inertia(INERTIA7, inertia, est);
}

/* ρ̂ of 10 parameters: the pseudo-inertia matrix J = [[Σ, h], [hᵀ, m]] (Σ = ½ tr(Ī) I₃ − Ī),
 * with its last row and column scaled by a length L so that every entry is in kg·m², has
 * eigenvalues ≥ λ_min; L² = λ_min / m_min, so the corner m L² ≥ λ_min says m̂ ≥ m_min. The
 * clip is the nearest such ρ̂ in the Frobenius norm of the scaled J, a convex set of
 * physically consistent platforms (docs/model.md). */
static void project10(const cs_law *law, double *est)
{
    const double bound = law->min_inertia_eigenvalue, length = sqrt(bound / law->min_mass);
    const double trace = est[INERTIA10[0]] + est[INERTIA10[4]] + est[INERTIA10[8]];
    double j[16];
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) j[4 * r + c] = (r == c ? 0.5 * trace : 0.0) - est[INERTIA10[3 * r + c]];
        j[4 * r + 3] = j[12 + r] = length * est[FIRST_MOMENT10[r]];
    }
    j[15] = length * length * est[MASS10];
    if (!clip_eigenvalues(4, j, bound)) return;
    const double sigma_trace = j[0] + j[5] + j[10]; /* Ī = tr(Σ) I₃ − Σ */
    double inertia[9];
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) inertia[3 * r + c] = (r == c ? sigma_trace : 0.0) - j[4 * r + c];
        est[FIRST_MOMENT10[r]] = j[4 * r + 3] / length;
    }
    est[MASS10] = j[15] / (length * length);
    store_inertia(INERTIA10, inertia, est);
}

void cs_project(const cs_law *law, double *estimate)
{
    if (law->n_params == 10)
        project10(law, estimate);
    else
        project7(law, estimate);
}

int cs_update(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
              const double qdd[6], const double desired[18], const cs_filter *filter, double *estimate,
              double dt)
{
    if (!cs_adapts(law)) return CS_OK;
    const int p = (int)law->n_params;
    double rate[CS_MAX_PARAMS];
    const int status = cs_estimate_rate(law, model, q, qd, qdd, desired, estimate, filter, rate);
    if (status != CS_OK) return status;
    for (int j = 0; j < p; ++j) estimate[j] += dt * rate[j];
    if (!cs_all_finite(estimate, p)) return CS_NOT_FINITE;
    cs_project(law, estimate);
    return CS_OK;
}

int cs_update_unrealised(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                         const double qdd[6], const double desired[18], const double *tensions,
                         const cs_filter *filter, double *estimate, double dt)
{
    if (!cs_adapts(law) || !takes_deficit(law)) return CS_OK;
    const int p = (int)law->n_params;
    double rate[CS_MAX_PARAMS];
    const int status = cs_estimate_rate_unrealised(law, model, q, qd, qdd, desired, estimate, tensions, filter,
                                                   rate);
    if (status != CS_OK) return status;
    for (int j = 0; j < p; ++j) estimate[j] += dt * rate[j];
    if (!cs_all_finite(estimate, p)) return CS_NOT_FINITE;
    cs_project(law, estimate);
    return CS_OK;
}
