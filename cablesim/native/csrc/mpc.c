/* Model predictive control with the tension limits as constraints (CS_MPC, docs/model.md).
 *
 * Each control period of T s, one convex QP in the tensions u_0..u_{N−1} (n N of them) of
 * the next N periods, each held over its period. Step k's error acceleration
 *   z_k = M̂_k⁻¹ (K_k u_k − ĥ_k) − q̈_d,k      (ĥ = c + g, ρ̂ = the law's estimate)
 * is linear in u_k, with M̂_k, ĥ_k, K_k at the measured state for k = 0 and at the desired
 * (q_d, q̇_d)(t + kT) for k ≥ 1: linearised about the desired path, so that the matrices do
 * not depend on u and one QP is the whole problem (at the predicted state they would, and
 * each period would need a sequence of QPs). The error integrates exactly for z held:
 *   ė_k = ė_0 + T Σ_{j<k} z_j,   e_k = e_0 + k T ė_0 + T² Σ_{j<k} (k − j − ½) z_j,
 * and the cost weighs what inverse dynamics would make zero, the residual of its error
 * dynamics, plus the tensions' null-space part:
 *   Σ_k ‖r_k‖²_W + ν Σ_k ‖N_k (u_k − t_k)‖²,   r_k = z_k + K_D ė_k + K_P e_k,
 * N_k = I − K_kᵀ (K_k K_kᵀ)⁻¹ K_k. Why it is inverse dynamics when no bound is active: with
 * K_k of full row rank each r_k can be made zero in turn (z_k = −K_D ė_k − K_P e_k), and
 * N_k (u_k − t_k) = 0 too, independently; the cost is ≥ 0, so that point is the optimum,
 * unique as the Hessian is positive definite (a direction with A d = 0 and N_k d_k = 0 has
 * d_0 in K_0's row and null space, so d_0 = 0, and so on down the horizon). Its u_0 has
 * K_0 u_0 = M̂ (q̈_d − K_D ė_0 − K_P e_0) + ĥ, the inverse-dynamics wrench, and
 * u_0 = t_0 + K_0⁺ (w − K_0 t_0): the "qp" and "closed-form" tensions (t the middle of
 * the limits) or "min-2-norm"'s (t = 0) whenever those are within the limits, and "exact"'s
 * for six cables. Residual i of step k is r_{k,i} = Σ_{j≤k} L_{kj,i} z_{j,i} + d_{k,i} with
 * L_{kk} = 1, L_{kj,i} = K_D,i T + K_P,i T² (k − j − ½) and d_{k,i} = K_D,i ė_0,i +
 * K_P,i (e_0,i + k T ė_0,i): the Hessian's block (j, l) is G_jᵀ diag(S_jl) G_l with
 * G_j = M̂_j⁻¹ K_j and S_jl,i = W_i Σ_{k ≥ max(j, l)} L_{kj,i} L_{kl,i}.
 */
#include <math.h>
#include <string.h>

#include "cablesim.h"
#include "internal.h"

/* L_{kj,i}: how z_j moves residual k (j ≤ k). */
static double influence(const cs_law *law, int i, int k, int j, double period)
{
    if (k == j) return 1.0;
    return law->kd[i] * period + law->kp[i] * period * period * ((double)(k - j) - 0.5);
}

/* The model at one step: G = M̂⁻¹ K (6 × n), f = −M̂⁻¹ ĥ − q̈_d, and K itself (broken
 * columns zero). Returns CS_OK or a failure. */
static int step_model(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                      const double qdd_desired[6], const double *estimate, const uint8_t *known_broken,
                      double *structure, double *g_step, double f[6])
{
    const int n = (int)model->n, p = (int)law->n_params;
    double mass[36], y[6 * CS_MAX_PARAMS], h[6], both[6 * (CS_MAX_CABLES + 1)];
    static const double still[6] = {0};
    if (!cs_structure_matrix(model, q, structure)) return CS_NOT_FINITE;
    for (int i = 0; i < n; ++i)
        if (known_broken && known_broken[i])
            for (int r = 0; r < 6; ++r) structure[n * r + i] = 0.0;
    if (p == 10) {
        cablesim_dynamics_rho10_mass_matrix(q, estimate, mass);
        cablesim_dynamics_rho10_regressor(q, qd, still, model->gravity, y);
    } else {
        cablesim_dynamics_mass_matrix(q, estimate, mass);
        cablesim_dynamics_regressor(q, qd, still, model->gravity, y);
    }
    cs_matvec(y, estimate, 6, p, h); /* ĥ = Y(q, q̇, 0) ρ̂ = c + g */
    for (int r = 0; r < 6; ++r) {    /* solve M̂ [G | m] = [K | ĥ] at once */
        memcpy(both + (n + 1) * r, structure + n * r, (size_t)n * sizeof *both);
        both[(n + 1) * r + n] = h[r];
    }
    if (!cs_solve(6, mass, both, n + 1)) return CS_ESTIMATE_SINGULAR;
    for (int r = 0; r < 6; ++r) {
        memcpy(g_step + n * r, both + (n + 1) * r, (size_t)n * sizeof *g_step);
        f[r] = -both[(n + 1) * r + n] - qdd_desired[r];
    }
    return cs_all_finite(g_step, 6 * n) && cs_all_finite(f, 6) ? CS_OK : CS_NOT_FINITE;
}

/* hessian block (k, k) += ν N_k and gradient_k −= ν N_k t_k, N_k = I − Kᵀ (K Kᵀ)⁻¹ K. */
static int add_null_space(int n, const double *structure, const double *target, double weight, int dim,
                          double *hessian_block, double *gradient)
{
    double normal[36] = {0}, solved[6 * CS_MAX_CABLES];
    for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b)
            for (int i = 0; i < n; ++i) normal[6 * a + b] += structure[n * a + i] * structure[n * b + i];
    memcpy(solved, structure, (size_t)(6 * n) * sizeof *solved);
    if (!cs_solve(6, normal, solved, n)) return 0; /* (K Kᵀ)⁻¹ K */
    for (int i = 0; i < n; ++i) {
        double row_target = 0.0;
        for (int j = 0; j < n; ++j) {
            double projector = i == j ? 1.0 : 0.0;
            for (int r = 0; r < 6; ++r) projector -= structure[n * r + i] * solved[n * r + j];
            hessian_block[dim * i + j] += weight * projector;
            row_target += projector * target[j];
        }
        gradient[i] -= weight * row_target;
    }
    return 1;
}

int cs_mpc_command(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                   const double *desired, int64_t stride, double period, const double *estimate,
                   const uint8_t *known_broken, cs_mpc *mpc, double *tensions, double wrench[6], int64_t *feasible)
{
    const int n = (int)model->n, horizon = (int)law->mpc_horizon, dim = n * horizon;
    if (horizon < 1 || horizon > CS_MPC_MAX_HORIZON || dim > CS_MPC_MAX_VARIABLES || !(period > 0.0)
        || !(law->mpc_null_space_weight > 0.0))
        return CS_NOT_FINITE; /* cablesim refuses such a law by name */
    int status = cs_wrench(law, model, q, qd, desired, estimate, wrench);
    if (status != CS_OK) return status;

    double structure0[6 * CS_MAX_CABLES], structure[6 * CS_MAX_CABLES];
    double g_all[6 * CS_MPC_MAX_VARIABLES], f[CS_MPC_MAX_HORIZON][6]; /* G_k at g_all + 6 n k */
    double target[CS_MAX_CABLES];
    double *hessian = mpc->hessian, *gradient = mpc->gradient;
    memset(hessian, 0, (size_t)(dim * dim) * sizeof *hessian);
    memset(gradient, 0, (size_t)dim * sizeof *gradient);
    for (int i = 0; i < n; ++i) {
        const int broken = known_broken && known_broken[i];
        const double lo = broken ? 0.0 : model->tension_min[i], hi = broken ? 0.0 : model->tension_max[i];
        target[i] = broken || model->method == CS_MIN_2_NORM ? 0.0 : hi < INFINITY ? 0.5 * (lo + hi) : lo;
        for (int k = 0; k < horizon; ++k) {
            mpc->lower[n * k + i] = lo;
            mpc->upper[n * k + i] = hi;
        }
    }
    for (int k = 0; k < horizon; ++k) {
        const double *row = desired + stride * k;
        double *here = k == 0 ? structure0 : structure;
        status = step_model(law, model, k == 0 ? q : row, k == 0 ? qd : row + 6, row + 12, estimate, known_broken,
                            here, g_all + 6 * n * k, f[k]);
        if (status != CS_OK) return status;
        if (!add_null_space(n, here, target, law->mpc_null_space_weight, dim, hessian + (dim + 1) * n * k,
                            gradient + n * k))
            return CS_STRUCTURE_SINGULAR;
    }
    /* b = L f + d, then c_j = Σ_{k ≥ j} W L_kj b_k: the gradient's g_j = G_jᵀ c_j. */
    double b[CS_MPC_MAX_HORIZON][6];
    for (int k = 0; k < horizon; ++k)
        for (int i = 0; i < 6; ++i) {
            const double e0 = q[i] - desired[i], ed0 = qd[i] - desired[6 + i];
            double sum = law->kd[i] * ed0 + law->kp[i] * (e0 + k * period * ed0);
            for (int j = 0; j <= k; ++j) sum += influence(law, i, k, j, period) * f[j][i];
            b[k][i] = sum;
        }
    for (int j = 0; j < horizon; ++j) {
        double c[6];
        for (int i = 0; i < 6; ++i) {
            double sum = 0.0;
            for (int k = j; k < horizon; ++k) sum += influence(law, i, k, j, period) * b[k][i];
            c[i] = law->mpc_weights[i] * sum;
        }
        for (int a = 0; a < n; ++a)
            for (int i = 0; i < 6; ++i) gradient[n * j + a] += g_all[6 * n * j + n * i + a] * c[i];
    }
    for (int j = 0; j < horizon; ++j)
        for (int l = 0; l <= j; ++l) {
            double s[6]; /* S_jl, l ≤ j */
            for (int i = 0; i < 6; ++i) {
                double sum = 0.0;
                for (int k = j; k < horizon; ++k)
                    sum += influence(law, i, k, j, period) * influence(law, i, k, l, period);
                s[i] = law->mpc_weights[i] * sum;
            }
            for (int a = 0; a < n; ++a)
                for (int c = 0; c < n; ++c) {
                    double sum = 0.0;
                    for (int i = 0; i < 6; ++i)
                        sum += g_all[6 * n * j + n * i + a] * s[i] * g_all[6 * n * l + n * i + c];
                    hessian[dim * (n * j + a) + n * l + c] += sum;
                    if (l != j) hessian[dim * (n * l + c) + n * j + a] += sum;
                }
        }

    /* The warm start: the last plan shifted by one period, its last step repeated. */
    if (mpc->planned) {
        memmove(mpc->plan, mpc->plan + n, (size_t)(dim - n) * sizeof *mpc->plan);
        memmove(mpc->active, mpc->active + n, (size_t)(dim - n) * sizeof *mpc->active);
    } else {
        for (int v = 0; v < dim; ++v) {
            mpc->plan[v] = target[v % n];
            mpc->active[v] = CS_FREE;
        }
    }
    const int solved = cs_boxqp(dim, hessian, gradient, mpc->lower, mpc->upper, mpc->active, mpc->plan,
                                mpc->multipliers, mpc->work, &mpc->iterations)
                       == CS_BOXQP_SOLVED && cs_all_finite(mpc->plan, dim);
    if (solved) {
        memcpy(tensions, mpc->plan, (size_t)n * sizeof *tensions);
        mpc->planned = 1;
    } else { /* inverse dynamics' command, clipped into the limits */
        double asked[6];
        int64_t met;
        status = cs_command(law, model, q, qd, desired, estimate, known_broken, tensions, asked, &met);
        if (status != CS_OK) return status;
        for (int i = 0; i < n; ++i) tensions[i] = fmin(fmax(tensions[i], mpc->lower[i]), mpc->upper[i]);
        ++mpc->fallbacks;
        mpc->planned = 0;
    }
    *feasible = cs_wrench_met(n, structure0, tensions, wrench);
    return CS_OK;
}
