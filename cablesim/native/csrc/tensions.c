/* Tension distribution in the loop: the methods of cablesim/tensions/distribute.py, for one pose,
 * with no heap. What exact, feasible and singular mean is that module's docstring: this file
 * keeps each meaning, with the same thresholds (cablesim_loop.h, held to cablesim.checks at load).
 *
 * "qp" and "min-2-norm" are min ½ (u − t)ᵀ W (u − t) s.t. K u = w, lower ≤ u ≤ upper with W
 * diagonal: "qp" aims at the middle of the limits t = u_m with W = I, "min-2-norm" at t = 0
 * with the caller's weights. Both are solved by the dual active-set method of Goldfarb and
 * Idnani, as DAQP does. With a diagonal Hessian every quantity of a working set A (cables
 * held at a bound) is explicit: the free cables F get u_F = t_F + W_F⁻¹ K_Fᵀ λ with
 * (K_F W_F⁻¹ K_Fᵀ) λ = w − K_A b_A − K_F t_F for a target t (the objective's, or shifted
 * along the constraint being added, which is how the method's partial steps look here), and
 * each bound's multiplier follows from λ. The working set always keeps K_F of full row rank
 * (its normals independent); a bound that can be added neither by a primal step nor by
 * dropping another proves the request infeasible. When it is, the fallback is the tensions
 * within the limits whose wrench is nearest to w: bounded least squares by the active-set
 * method of Stark and Parker (BVLS), as cablesim.tensions.distribute computes it with scipy.
 */
#include <math.h>
#include <string.h>

#include "internal.h"

enum { FREE = 0, AT_LOWER = -1, AT_UPPER = 1, FIXED = 2 };

/* The middle-of-limits target of closed-form and qp; an unbounded cable (upper = inf) has
 * no middle and aims at its lower limit (cablesim.tensions.distribute.limits_middle). */
static double limits_middle(double lower, double upper)
{
    return upper < INFINITY ? 0.5 * (lower + upper) : lower;
}

/* column i of K (6, n) */
static void column(const double *K, int n, int i, double k[6])
{
    for (int r = 0; r < 6; ++r) k[r] = K[n * r + i];
}

/* ------------------------------------------------------------------------- exact */
/* u = K⁻¹ w as it is; returns 0 if K is singular: a vanishing pivot, or a 1-norm condition
 * number ‖K‖₁ ‖K⁻¹‖₁ above CS_EXACT_CONDITION_LIMIT (K⁻¹ from the same factors, solved
 * beside w, as cablesim/tensions/exact.py computes it). */
static int exact(const double *K, const double w[6], double u[6])
{
    double a[36], b[6 * 7]; /* right-hand sides: w, then the unit vectors */
    memcpy(a, K, sizeof a);
    for (int r = 0; r < 6; ++r) {
        b[7 * r] = w[r];
        for (int c = 0; c < 6; ++c) b[7 * r + 1 + c] = r == c ? 1.0 : 0.0;
    }
    if (!cs_solve(6, a, b, 7)) return 0;
    double norm_k = 0.0, norm_inverse = 0.0;
    for (int c = 0; c < 6; ++c) {
        double column_k = 0.0, column_inverse = 0.0;
        for (int r = 0; r < 6; ++r) {
            column_k += fabs(K[6 * r + c]);
            column_inverse += fabs(b[7 * r + 1 + c]);
        }
        norm_k = fmax(norm_k, column_k);
        norm_inverse = fmax(norm_inverse, column_inverse);
    }
    for (int r = 0; r < 6; ++r) u[r] = b[7 * r];
    return norm_k * norm_inverse <= CS_EXACT_CONDITION_LIMIT; /* NaN (an overflowed inverse) fails */
}

/* ------------------------------------------------------------------- closed form */
/* Pott's improved closed form; returns whether the tensions are within the limits. */
static int closed_form(int n, const double *K, const double w[6], const double *lower,
                       const double *upper, double tol, const uint8_t *fixed, double *u,
                       int64_t *solves)
{
    double middle[CS_MAX_CABLES], base[CS_MAX_CABLES], free_[CS_MAX_CABLES];
    double normal[36] = {0}, rhs[6];
    int n_free = 0;
    for (int i = 0; i < n; ++i) {
        const int out = fixed && fixed[i];
        middle[i] = out ? 0.0 : limits_middle(lower[i], upper[i]);
        base[i] = middle[i];
        free_[i] = out ? 0.0 : 1.0;
        n_free += !out;
    }
    for (int r = 0; r < 6; ++r) {
        double sum = 0.0;
        for (int i = 0; i < n; ++i) sum += K[n * r + i] * middle[i];
        rhs[r] = w[r] - sum;
        for (int c = 0; c < 6; ++c) {
            double dot = 0.0;
            for (int i = 0; i < n; ++i) dot += K[n * r + i] * K[n * c + i] * free_[i];
            normal[6 * r + c] = dot;
        }
    }
    for (*solves = 1;; ++*solves) {
        double a[36], x[6];
        memcpy(a, normal, sizeof a);
        memcpy(x, rhs, sizeof x);
        if (!cs_solve(6, a, x, 1)) { /* the free cables cannot span every wrench */
            memcpy(u, base, (size_t)n * sizeof *u);
            return 0;
        }
        int worst = -1;
        double worst_violation = -INFINITY;
        for (int i = 0; i < n; ++i) {
            double dot = 0.0;
            for (int r = 0; r < 6; ++r) dot += K[n * r + i] * x[r];
            u[i] = base[i] + free_[i] * dot;
            if (fixed && fixed[i]) continue;
            const double violation = fmax(lower[i] - u[i], u[i] - upper[i]);
            if (violation > worst_violation) {
                worst_violation = violation;
                worst = i;
            }
        }
        if (worst_violation <= tol) return 1;
        if (*solves >= n_free - 5) return 0; /* only 6 cables were free: their tensions were unique */
        const double bound = u[worst] < lower[worst] ? lower[worst] : upper[worst];
        base[worst] = bound;
        free_[worst] = 0.0;
        double k[6];
        column(K, n, worst, k);
        for (int r = 0; r < 6; ++r) {
            rhs[r] -= k[r] * (bound - middle[worst]);
            for (int c = 0; c < 6; ++c) normal[6 * r + c] -= k[r] * k[c];
        }
    }
}

/* --------------------------------------------------------------------------- qp */
/* The solution u of a working set for the target t and the weights W, the multipliers mu of
 * its bounds (≥ 0 when dual feasible), and, for cable j added from side s, the derivatives
 * du_j and dmu along the shift t_j → t_j − s·τ (the new bound's multiplier is then W_j τ).
 * Returns 0 if K_F W_F⁻¹ K_Fᵀ is singular. */
static int qp_point(int n, const double *K, const double w[6], const double *lower, const double *upper,
                    const int8_t *side, const double *target, const double *weight, int j, int s,
                    double *u, double *mu, double *du_j, double *dmu)
{
    double normal[36] = {0}, b[12]; /* two right-hand sides: the point and its derivative */
    for (int r = 0; r < 6; ++r) {
        b[2 * r] = w[r];
        b[2 * r + 1] = j >= 0 ? s * K[n * r + j] : 0.0;
    }
    for (int i = 0; i < n; ++i) {
        double k[6];
        column(K, n, i, k);
        if (side[i] == FIXED) {
            u[i] = 0.0;
            continue;
        }
        const double value = side[i] == AT_LOWER ? lower[i] : side[i] == AT_UPPER ? upper[i] : target[i];
        for (int r = 0; r < 6; ++r) b[2 * r] -= k[r] * value;
        if (side[i] == FREE)
            for (int r = 0; r < 6; ++r)
                for (int c = 0; c < 6; ++c) normal[6 * r + c] += k[r] * k[c] / weight[i];
    }
    if (!cs_solve(6, normal, b, 2)) return 0;
    for (int i = 0; i < n; ++i) {
        if (side[i] == FIXED) continue;
        double k_lambda = 0.0, k_dlambda = 0.0;
        for (int r = 0; r < 6; ++r) {
            k_lambda += K[n * r + i] * b[2 * r];
            k_dlambda += K[n * r + i] * b[2 * r + 1];
        }
        if (side[i] == FREE) {
            u[i] = target[i] + k_lambda / weight[i];
            if (i == j) *du_j = -s + k_dlambda / weight[i];
        } else {
            u[i] = side[i] == AT_LOWER ? lower[i] : upper[i];
            mu[i] = -side[i] * (weight[i] * (u[i] - target[i]) - k_lambda);
            dmu[i] = side[i] * k_dlambda;
        }
    }
    return 1;
}

/* The optimum for the objective's target and weights (on entry; target is restored).
 * Returns 1 with u the optimum if the request is feasible (within tol), 0 if not. */
static int qp(int n, const double *K, const double w[6], const double *lower, const double *upper,
              double tol, const uint8_t *fixed, double *target, const double *weight, double *u,
              int64_t *iterations)
{
    int8_t side[CS_MAX_CABLES];
    double mu[CS_MAX_CABLES], dmu[CS_MAX_CABLES], du_j = 0.0;
    for (int i = 0; i < n; ++i) side[i] = fixed && fixed[i] ? FIXED : FREE;
    const int max_iterations = 10 * n + 20;
    for (*iterations = 0; *iterations < max_iterations;) {
        if (!qp_point(n, K, w, lower, upper, side, target, weight, -1, 0, u, mu, &du_j, dmu)) return 0;
        int j = -1;
        double worst = tol;
        for (int i = 0; i < n; ++i) {
            if (side[i] != FREE) continue;
            const double violation = fmax(lower[i] - u[i], u[i] - upper[i]);
            if (violation > worst) {
                worst = violation;
                j = i;
            }
        }
        if (j < 0) return 1;
        const int s = u[j] < lower[j] ? AT_LOWER : AT_UPPER;
        const double bound = s == AT_LOWER ? lower[j] : upper[j];
        const double aim = target[j];
        double shift = 0.0; /* the new bound's multiplier so far */
        for (;;) {
            ++*iterations;
            target[j] = aim - s * shift;
            if (!qp_point(n, K, w, lower, upper, side, target, weight, j, s, u, mu, &du_j, dmu)) return 0;
            const double slack = -s * (u[j] - bound); /* < 0 while the bound is violated */
            const double rise = -s * du_j;            /* in [0, 1]: 0 when cable j is essential */
            const double full = rise > 1e-12 ? -slack / rise : INFINITY;
            double partial = INFINITY;
            int drop = -1;
            for (int i = 0; i < n; ++i)
                if ((side[i] == AT_LOWER || side[i] == AT_UPPER) && dmu[i] < 0.0) {
                    const double step = mu[i] / -dmu[i];
                    if (step < partial) {
                        partial = step;
                        drop = i;
                    }
                }
            if (full == INFINITY && drop < 0) { /* no admissible tensions */
                target[j] = aim;
                return 0;
            }
            if (full <= partial) {
                side[j] = (int8_t)s;
                target[j] = aim;
                break;
            }
            shift += partial;
            side[drop] = FREE;
            if (*iterations >= max_iterations) return 0;
        }
    }
    return 0;
}

/* ----------------------------------------------------- nearest admissible wrench */
/* Tensions within the limits minimising |K u − w| (BVLS). Cables with equal limits or
 * fixed stay at their lower limit (0 when fixed). */
static void nearest_admissible(int n, const double *K, const double w[6], const double *lower,
                               const double *upper, const uint8_t *fixed, double *u)
{
    int8_t state[CS_MAX_CABLES]; /* FREE, AT_LOWER, AT_UPPER or FIXED */
    uint8_t blocked[CS_MAX_CABLES];
    double k_norm = 0.0;
    for (int i = 0; i < n; ++i) {
        const int out = fixed && fixed[i];
        state[i] = out || !(lower[i] < upper[i]) ? FIXED : AT_LOWER;
        u[i] = out ? 0.0 : lower[i];
        blocked[i] = 0;
    }
    for (int i = 0; i < 6 * n; ++i) k_norm += K[i] * K[i];
    k_norm = sqrt(k_norm);
    for (int outer = 0; outer < 4 * n + 10; ++outer) {
        double r[6], scale = 0.0;
        cs_matvec(K, u, 6, n, r);
        for (int c = 0; c < 6; ++c) r[c] = w[c] - r[c];
        for (int i = 0; i < n; ++i) scale = fmax(scale, fabs(u[i]));
        const double g_tol = 1e-13 * k_norm * (k_norm * scale + sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
                                                                     + w[3] * w[3] + w[4] * w[4] + w[5] * w[5]));
        int entering = -1;
        double best = g_tol;
        for (int i = 0; i < n; ++i) {
            if (state[i] != AT_LOWER && state[i] != AT_UPPER) continue;
            if (blocked[i]) continue;
            double g = 0.0;
            for (int c = 0; c < 6; ++c) g += K[n * c + i] * r[c];
            const double wrong = state[i] == AT_LOWER ? g : -g; /* > 0: moving off the bound helps */
            if (wrong > best) {
                best = wrong;
                entering = i;
            }
        }
        if (entering < 0) return;
        state[entering] = FREE;
        for (int inner = 0; inner <= n; ++inner) {
            /* least squares over the free cables: (K_Fᵀ K_F) z = K_Fᵀ (w − K_B u_B) */
            int index[CS_MAX_CABLES], f = 0;
            double rhs_w[6];
            memcpy(rhs_w, w, sizeof rhs_w);
            for (int i = 0; i < n; ++i) {
                if (state[i] == FREE) {
                    index[f++] = i;
                } else {
                    for (int c = 0; c < 6; ++c) rhs_w[c] -= K[n * c + i] * u[i];
                }
            }
            double normal[CS_MAX_CABLES * CS_MAX_CABLES], z[CS_MAX_CABLES];
            for (int a = 0; a < f; ++a) {
                double dot = 0.0;
                for (int c = 0; c < 6; ++c) dot += K[n * c + index[a]] * rhs_w[c];
                z[a] = dot;
                for (int b = 0; b < f; ++b) {
                    double kk = 0.0;
                    for (int c = 0; c < 6; ++c) kk += K[n * c + index[a]] * K[n * c + index[b]];
                    normal[f * a + b] = kk;
                }
            }
            if (f > 6 || !cs_solve(f, normal, z, 1)) { /* the new cable is dependent on the free ones */
                state[entering] = u[entering] <= lower[entering] ? AT_LOWER : AT_UPPER;
                blocked[entering] = 1;
                break;
            }
            double alpha = 1.0;
            int hit = -1;
            for (int a = 0; a < f; ++a) {
                const int i = index[a];
                if (z[a] < lower[i] || z[a] > upper[i]) {
                    const double bound = z[a] < lower[i] ? lower[i] : upper[i];
                    const double step = (bound - u[i]) / (z[a] - u[i]);
                    if (step < alpha) {
                        alpha = step;
                        hit = i;
                    }
                }
            }
            if (hit < 0) {
                for (int a = 0; a < f; ++a) u[index[a]] = z[a];
                memset(blocked, 0, sizeof blocked);
                break;
            }
            if (hit == entering && alpha <= 0.0) { /* it would leave at once: try another */
                state[entering] = u[entering] <= lower[entering] ? AT_LOWER : AT_UPPER;
                blocked[entering] = 1;
                break;
            }
            for (int a = 0; a < f; ++a) {
                const int i = index[a];
                u[i] += alpha * (z[a] - u[i]);
                if (i == hit || u[i] <= lower[i] || u[i] >= upper[i]) {
                    const int at_lower = i == hit ? z[a] < lower[i] : u[i] <= lower[i];
                    u[i] = at_lower ? lower[i] : upper[i];
                    state[i] = at_lower ? AT_LOWER : AT_UPPER;
                }
            }
            memset(blocked, 0, sizeof blocked);
        }
    }
}

/* ----------------------------------------------------------------------- the API */
int cs_distribute(int64_t method, int64_t n64, const double *K, const double w[6], const double *lower,
                  const double *upper, const double *weights, double bound_tol, const uint8_t *fixed,
                  double *u, int64_t *feasible, int64_t *iterations)
{
    const int n = (int)n64;
    const int is_qp = method == CS_QP || method == CS_MIN_2_NORM;
    int in_bounds = 1;
    if (method == CS_EXACT) {
        /* The solve as it is: a negative tension is a cable asked to push, for the plant
         * (or the user) to see, not something to clip away here. */
        *iterations = 1;
        if (!exact(K, w, u)) return CS_STRUCTURE_SINGULAR;
        for (int i = 0; i < 6; ++i) in_bounds &= u[i] >= lower[i] - bound_tol && u[i] <= upper[i] + bound_tol;
    } else if (method == CS_CLOSED_FORM) {
        in_bounds = closed_form(n, K, w, lower, upper, bound_tol, fixed, u, iterations);
    } else { /* CS_QP or CS_MIN_2_NORM */
        double target[CS_MAX_CABLES], weight[CS_MAX_CABLES];
        for (int i = 0; i < n; ++i) {
            target[i] = method == CS_QP ? limits_middle(lower[i], upper[i]) : 0.0;
            weight[i] = method == CS_MIN_2_NORM && weights ? weights[i] : 1.0;
        }
        in_bounds = qp(n, K, w, lower, upper, fmax(bound_tol, 1e-12), fixed, target, weight, u, iterations);
    }
    if (method != CS_EXACT) {
        for (int i = 0; i < n; ++i) {
            u[i] = fixed && fixed[i] ? 0.0 : fmin(fmax(u[i], lower[i]), upper[i]);
            if (!isfinite(u[i])) u[i] = limits_middle(lower[i], upper[i]);
        }
    }
    /* The wrench is met within a normwise backward error, as cablesim.tensions.distribute judges it. */
    double residual = 0.0, w_norm = 0.0, k_norm = 0.0, u_norm = 0.0, produced[6];
    cs_matvec(K, u, 6, n, produced);
    for (int r = 0; r < 6; ++r) {
        residual += (produced[r] - w[r]) * (produced[r] - w[r]);
        w_norm += w[r] * w[r];
    }
    for (int i = 0; i < 6 * n; ++i) k_norm += K[i] * K[i];
    for (int i = 0; i < n; ++i) u_norm += u[i] * u[i];
    *feasible = in_bounds && sqrt(residual) <= CS_WRENCH_RTOL * (sqrt(w_norm) + sqrt(k_norm) * sqrt(u_norm));
    if (is_qp && !*feasible) nearest_admissible(n, K, w, lower, upper, fixed, u);
    return CS_OK;
}
