/* A dense convex QP with bounds only, the solver of model predictive control (mpc.c):
 *
 *   min ½ xᵀ H x + gᵀ x   s.t.  lo ≤ x ≤ hi,   H symmetric positive definite (dim × dim).
 *
 * The primal active-set method (Nocedal and Wright, Numerical Optimization, 16.5) on box
 * constraints, where every quantity of a working set is explicit: the variables held at a
 * bound (the working set A) are fixed there, and the free ones F minimise the objective
 * with them, H_FF x_F = −(g_F + H_FA x_A), by a Cholesky factorisation of H_FF. From a
 * feasible point x each iteration either
 *   - moves towards that minimiser and stops at the first bound in the way, which joins A, or
 *   - reaches it, and then checks the multipliers μ_i = (H x + g)_i of A: a bound at lo needs
 *     μ_i ≥ 0, at hi μ_i ≤ 0; the most violated one leaves A, or x is optimal (KKT).
 * A strictly convex QP has one optimum; the objective never rises, and it falls strictly at
 * every release (a multiplier beyond the tolerance), so no working set repeats between
 * releases: the method ends. The cap (CS_BOXQP_MAX_ITERATIONS(dim)) only guards against
 * rounding. The caller's working set and point are a warm start (model predictive control
 * passes the last period's plan, shifted): from the optimal working set the method ends
 * after one solve. One step of iterative refinement on the final free set makes x as
 * accurate as H_FF's conditioning allows.
 */
#include <math.h>
#include <string.h>

#include "internal.h"

/* Cholesky factor L (lower, row-major, stride dim) of the rows and columns `index` of H in
 * the leading m × m block; 0 if H_FF is not positive definite. */
static int factor_free(int dim, const double *H, const int *index, int m, double *L)
{
    for (int r = 0; r < m; ++r) {
        for (int c = 0; c <= r; ++c) {
            double sum = H[dim * index[r] + index[c]];
            for (int k = 0; k < c; ++k) sum -= L[dim * r + k] * L[dim * c + k];
            if (r == c) {
                if (!(sum > 0.0)) return 0;
                L[dim * r + r] = sqrt(sum);
            } else {
                L[dim * r + c] = sum / L[dim * c + c];
            }
        }
    }
    return 1;
}

/* b ← (L Lᵀ)⁻¹ b in place, L from factor_free. */
static void solve_factor(int dim, const double *L, int m, double *b)
{
    for (int r = 0; r < m; ++r) {
        double sum = b[r];
        for (int k = 0; k < r; ++k) sum -= L[dim * r + k] * b[k];
        b[r] = sum / L[dim * r + r];
    }
    for (int r = m - 1; r >= 0; --r) {
        double sum = b[r];
        for (int k = r + 1; k < m; ++k) sum -= L[dim * k + r] * b[k];
        b[r] = sum / L[dim * r + r];
    }
}

/* (H x + g)_i */
static double gradient(int dim, const double *H, const double *g, const double *x, int i)
{
    double sum = g[i];
    for (int j = 0; j < dim; ++j) sum += H[dim * i + j] * x[j];
    return sum;
}

int cs_boxqp(int64_t dim64, const double *H, const double *g, const double *lo, const double *hi,
             int64_t *active, double *x, double *multipliers, double *work, int64_t *iterations)
{
    const int dim = (int)dim64;
    double *L = work, *rhs = work + dim * dim, *step = rhs + dim;
    int free_set[CS_BOXQP_MAX_DIM];
    if (dim < 1 || dim > CS_BOXQP_MAX_DIM) return CS_BOXQP_FAILED;
    /* The start: the working set given, where its bound exists; a variable with lo = hi is
     * held for good; x feasible. */
    for (int i = 0; i < dim; ++i) {
        if (!(lo[i] <= hi[i])) return CS_BOXQP_FAILED;
        if (lo[i] == hi[i]) active[i] = CS_AT_LOWER;
        else if (active[i] == CS_AT_LOWER && !isfinite(lo[i])) active[i] = CS_FREE;
        else if (active[i] == CS_AT_UPPER && !isfinite(hi[i])) active[i] = CS_FREE;
        else if (active[i] != CS_AT_LOWER && active[i] != CS_AT_UPPER) active[i] = CS_FREE;
        if (active[i] == CS_AT_LOWER) x[i] = lo[i];
        else if (active[i] == CS_AT_UPPER) x[i] = hi[i];
        else x[i] = isfinite(x[i]) ? fmin(fmax(x[i], lo[i]), hi[i]) : fmin(fmax(0.0, lo[i]), hi[i]);
    }
    const int64_t cap = CS_BOXQP_MAX_ITERATIONS(dim64);
    for (*iterations = 0; *iterations < cap; ++*iterations) {
        int m = 0;
        for (int i = 0; i < dim; ++i)
            if (active[i] == CS_FREE) free_set[m++] = i;
        if (m > 0) { /* the minimiser y_F on the working set, d = y_F − x_F */
            if (!factor_free(dim, H, free_set, m, L)) return CS_BOXQP_FAILED;
            for (int r = 0; r < m; ++r) {
                double sum = -g[free_set[r]];
                for (int j = 0; j < dim; ++j)
                    if (active[j] != CS_FREE) sum -= H[dim * free_set[r] + j] * x[j];
                rhs[r] = sum;
            }
            solve_factor(dim, L, m, rhs);
            double alpha = 1.0;
            int blocking = -1;
            for (int r = 0; r < m; ++r) {
                const int i = free_set[r];
                step[r] = rhs[r] - x[i];
                if (step[r] < 0.0 && isfinite(lo[i]) && (lo[i] - x[i]) / step[r] < alpha) {
                    alpha = (lo[i] - x[i]) / step[r];
                    blocking = r;
                } else if (step[r] > 0.0 && isfinite(hi[i]) && (hi[i] - x[i]) / step[r] < alpha) {
                    alpha = (hi[i] - x[i]) / step[r];
                    blocking = r;
                }
            }
            for (int r = 0; r < m; ++r) x[free_set[r]] = blocking < 0 ? rhs[r] : x[free_set[r]] + alpha * step[r];
            if (blocking >= 0) { /* a bound in the way joins the working set */
                const int i = free_set[blocking];
                active[i] = step[blocking] < 0.0 ? CS_AT_LOWER : CS_AT_UPPER;
                x[i] = active[i] == CS_AT_LOWER ? lo[i] : hi[i];
                continue;
            }
        }
        /* At the working set's minimiser: the multipliers say whether it is the optimum. */
        int worst = -1;
        double worst_violation = 0.0;
        for (int i = 0; i < dim; ++i) {
            multipliers[i] = 0.0;
            if (active[i] == CS_FREE) continue;
            multipliers[i] = gradient(dim, H, g, x, i);
            if (lo[i] == hi[i]) continue;
            double scale = fabs(g[i]);
            for (int j = 0; j < dim; ++j) scale += fabs(H[dim * i + j] * x[j]);
            const double violation = (active[i] == CS_AT_LOWER ? -multipliers[i] : multipliers[i])
                                     - CS_BOXQP_MULTIPLIER_RTOL * scale;
            if (violation > worst_violation) {
                worst_violation = violation;
                worst = i;
            }
        }
        if (worst < 0) {
            if (m > 0) { /* one step of iterative refinement on the free set */
                for (int r = 0; r < m; ++r) rhs[r] = -gradient(dim, H, g, x, free_set[r]);
                solve_factor(dim, L, m, rhs);
                for (int r = 0; r < m; ++r) {
                    const int i = free_set[r];
                    x[i] = fmin(fmax(x[i] + rhs[r], lo[i]), hi[i]);
                }
                for (int i = 0; i < dim; ++i)
                    if (active[i] != CS_FREE) multipliers[i] = gradient(dim, H, g, x, i);
            }
            ++*iterations;
            return CS_BOXQP_SOLVED;
        }
        active[worst] = CS_FREE; /* the bound whose multiplier has the wrong sign leaves */
        multipliers[worst] = 0.0;
    }
    return CS_BOXQP_FAILED;
}
