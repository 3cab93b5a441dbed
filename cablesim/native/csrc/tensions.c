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
 *
 * "min-1-norm" and "min-inf-norm" are linear programs (the least Σ u, the least max u), solved
 * by the simplex method below where Python calls HiGHS; both are made unique by the same second
 * stage, the minimum 2-norm tensions on the program's optimal face (qp() with t = 0 on the
 * face's bounds, face_qp), so that the two solvers' answers agree although their vertices need
 * not.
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

/* ------------------------------------------------------------------------ puncture */
/* The puncture method of Müller, Reichert and Bruckmann on the closed form above: the
 * minimum-norm tensions K⁺w if they are within the limits, else the point where the segment
 * from them to the closed form's (feasible) tensions enters the limits, lower and upper
 * (guarantees, and the jump where K⁺w crosses a limit the closed form holds a cable at: the
 * docstring of cablesim/tensions/distribute.py). Returns whether the tensions are within the
 * limits; *solves counts the 6 × 6 solves. */
static int puncture(int n, const double *K, const double w[6], const double *lower, const double *upper,
                    double tol, const uint8_t *fixed, double *u, int64_t *solves)
{
    double normal[36] = {0}, x[6], least[CS_MAX_CABLES];
    memcpy(x, w, sizeof x);
    for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 6; ++c)
            for (int i = 0; i < n; ++i)
                if (!(fixed && fixed[i])) normal[6 * r + c] += K[n * r + i] * K[n * c + i];
    const int regular = cs_solve(6, normal, x, 1); /* else K is singular: so the closed form finds it */
    if (regular) {
        double worst = -INFINITY;
        for (int i = 0; i < n; ++i) {
            double dot = 0.0;
            for (int r = 0; r < 6; ++r) dot += K[n * r + i] * x[r];
            least[i] = fixed && fixed[i] ? 0.0 : dot;
            if (!(fixed && fixed[i])) worst = fmax(worst, fmax(lower[i] - least[i], least[i] - upper[i]));
        }
        if (worst <= tol) {
            memcpy(u, least, (size_t)n * sizeof *u);
            *solves = 1;
            return 1;
        }
    }
    int64_t closed_solves;
    const int in_bounds = closed_form(n, K, w, lower, upper, tol, fixed, u, &closed_solves);
    *solves = 1 + closed_solves;
    if (!in_bounds || !regular) return 0;
    double step = 0.0; /* the smallest s in [0, 1] with least + s (u − least) within the limits */
    for (int i = 0; i < n; ++i) {
        if (fixed && fixed[i]) continue;
        if (least[i] < lower[i])
            step = fmax(step, u[i] > lower[i] ? (lower[i] - least[i]) / (u[i] - least[i]) : 1.0);
        else if (least[i] > upper[i])
            step = fmax(step, u[i] < upper[i] ? (upper[i] - least[i]) / (u[i] - least[i]) : 1.0);
    }
    step = fmin(step, 1.0);
    for (int i = 0; i < n; ++i) u[i] = least[i] + step * (u[i] - least[i]);
    return 1;
}

/* ---------------------------------------------------------------------- barycentre */
/* The centroid of the tension polytope {u : K u = w, lower − tol ≤ u ≤ upper + tol} of the
 * free cables, in the coordinates λ of an orthonormal basis N of K's null space
 * (u = K⁺w + N λ, both from a Householder QR factorisation of Kᵀ), as
 * cablesim.tensions.distribute computes it for r = n − 6 ≤ 2: the middle of an interval, or
 * the area centroid of a polygon clipped from a box. */
enum { POLYGON_CAPACITY = 4 * CS_BARYCENTRE_MAX_CABLES + 16 };

/* The middle of {t : normal_i t ≤ above_i, −normal_i t ≤ below_i}; 0 if it is empty. */
static int interval_middle(int m, const double *normal, const double *above, const double *below,
                           double *middle)
{
    double low = -INFINITY, high = INFINITY;
    for (int i = 0; i < m; ++i) {
        if (normal[i] > 0.0) {
            high = fmin(high, above[i] / normal[i]);
            low = fmax(low, -below[i] / normal[i]);
        } else if (normal[i] < 0.0) {
            high = fmin(high, -below[i] / normal[i]);
            low = fmax(low, above[i] / normal[i]);
        } else if (above[i] < 0.0 || below[i] < 0.0) { /* a tension that does not move, out of bounds */
            return 0;
        }
    }
    if (!(low <= high)) return 0;
    *middle = 0.5 * (low + high);
    return 1;
}

/* The area centroid of {λ : normal_i λ ≤ above_i, −normal_i λ ≤ below_i} (normal (m, 2))
 * within the box [−radius, radius]²: Sutherland-Hodgman clipping, counter-clockwise, then a
 * fan of triangles from the first vertex weighted by their areas, negative ones (rounding's)
 * counted as zero; the vertices' mean where every area vanishes. Returns the number of
 * vertices, 0 if the polygon is empty. */
static int polygon_centroid(int m, const double *normal, const double *above, const double *below,
                            double radius, double centroid[2])
{
    double polygon[2 * POLYGON_CAPACITY], clipped[2 * POLYGON_CAPACITY], distance[POLYGON_CAPACITY];
    const double box[8] = {-radius, -radius, radius, -radius, radius, radius, -radius, radius};
    int count = 4;
    memcpy(polygon, box, sizeof box);
    for (int h = 0; h < 2 * m; ++h) {
        const int i = h / 2, side = h % 2 ? -1 : 1;
        const double c0 = side * normal[2 * i], c1 = side * normal[2 * i + 1];
        const double bound = side > 0 ? above[i] : below[i];
        int kept = 0;
        for (int k = 0; k < count; ++k) distance[k] = c0 * polygon[2 * k] + c1 * polygon[2 * k + 1] - bound;
        for (int k = 0; k < count && kept < POLYGON_CAPACITY - 1; ++k) {
            const int j = k + 1 < count ? k + 1 : 0;
            const double here = distance[k], there = distance[j];
            if (here <= 0.0) {
                clipped[2 * kept] = polygon[2 * k];
                clipped[2 * kept + 1] = polygon[2 * k + 1];
                ++kept;
            }
            if ((here < 0.0 && 0.0 < there) || (there < 0.0 && 0.0 < here)) {
                const double t = here / (here - there);
                clipped[2 * kept] = polygon[2 * k] + t * (polygon[2 * j] - polygon[2 * k]);
                clipped[2 * kept + 1] = polygon[2 * k + 1] + t * (polygon[2 * j + 1] - polygon[2 * k + 1]);
                ++kept;
            }
        }
        count = kept;
        if (count == 0) return 0;
        memcpy(polygon, clipped, (size_t)(2 * count) * sizeof *polygon);
    }
    const double x0 = polygon[0], y0 = polygon[1];
    double area = 0.0, sum_x = 0.0, sum_y = 0.0;
    for (int k = 1; k + 1 < count; ++k) {
        const double dx1 = polygon[2 * k] - x0, dy1 = polygon[2 * k + 1] - y0;
        const double dx2 = polygon[2 * k + 2] - x0, dy2 = polygon[2 * k + 3] - y0;
        const double twice = dx1 * dy2 - dx2 * dy1;
        if (twice > 0.0) {
            area += twice;
            sum_x += twice * (dx1 + dx2);
            sum_y += twice * (dy1 + dy2);
        }
    }
    if (area > 0.0) {
        centroid[0] = x0 + sum_x / (3.0 * area);
        centroid[1] = y0 + sum_y / (3.0 * area);
    } else {
        centroid[0] = centroid[1] = 0.0;
        for (int k = 0; k < count; ++k) {
            centroid[0] += polygon[2 * k] / count;
            centroid[1] += polygon[2 * k + 1] / count;
        }
    }
    return count;
}

/* Returns whether the polytope is not empty (u its centroid), with *vertices its vertices;
 * more than CS_BARYCENTRE_MAX_CABLES free cables (a null space of more than two dimensions),
 * fewer than 6, or an unbounded upper limit count as empty. */
static int barycentre(int n, const double *K, const double w[6], const double *lower, const double *upper,
                      double tol, const uint8_t *fixed, double *u, int64_t *vertices)
{
    enum { M = CS_BARYCENTRE_MAX_CABLES };
    int index[M], m = 0;
    *vertices = 0;
    for (int i = 0; i < n; ++i) {
        u[i] = fixed && fixed[i] ? 0.0 : 0.5 * (lower[i] + upper[i]);
        if (fixed && fixed[i]) continue;
        if (m == M || !isfinite(upper[i])) return 0; /* an unbounded polytope has no centroid */
        index[m++] = i;
    }
    if (m < 6) return 0;
    /* Householder QR of A = K_Fᵀ (m × 6): H_5 ⋯ H_0 A = [R; 0], Q = H_0 ⋯ H_5. */
    double a[M * 6], v[6][M], vv[6];
    for (int k = 0; k < m; ++k)
        for (int c = 0; c < 6; ++c) a[6 * k + c] = K[n * c + index[k]];
    for (int j = 0; j < 6; ++j) {
        double norm = 0.0;
        for (int k = j; k < m; ++k) norm += a[6 * k + j] * a[6 * k + j];
        norm = sqrt(norm);
        if (norm == 0.0) return 0; /* K of rank below 6 */
        const double beta = -copysign(norm, a[6 * j + j]);
        vv[j] = 0.0;
        for (int k = j; k < m; ++k) {
            v[j][k] = k == j ? a[6 * j + j] - beta : a[6 * k + j];
            vv[j] += v[j][k] * v[j][k];
        }
        for (int c = j; c < 6; ++c) {
            double dot = 0.0;
            for (int k = j; k < m; ++k) dot += v[j][k] * a[6 * k + c];
            const double f = 2.0 * dot / vv[j];
            for (int k = j; k < m; ++k) a[6 * k + c] -= f * v[j][k];
        }
    }
    /* Rᵀ y = w: the minimum-norm tensions are Q [y; 0], the null space Q's last m − 6 columns. */
    double least[M] = {0}, basis[M * 2] = {0}; /* basis (m, r) row-major, r ≤ 2 */
    const int r = m - 6;
    for (int j = 0; j < 6; ++j) {
        double sum = w[j];
        for (int k = 0; k < j; ++k) sum -= a[6 * k + j] * least[k];
        least[j] = sum / a[6 * j + j];
    }
    if (!cs_all_finite(least, 6)) return 0;
    for (int col = -1; col < r; ++col) { /* col −1: the tensions, then each basis vector */
        double z[M] = {0};
        if (col < 0)
            memcpy(z, least, 6 * sizeof *z);
        else
            z[6 + col] = 1.0;
        for (int j = 5; j >= 0; --j) {
            double dot = 0.0;
            for (int k = j; k < m; ++k) dot += v[j][k] * z[k];
            const double f = 2.0 * dot / vv[j];
            for (int k = j; k < m; ++k) z[k] -= f * v[j][k];
        }
        for (int k = 0; k < m; ++k) {
            if (col < 0)
                least[k] = z[k];
            else
                basis[r * k + col] = z[k];
        }
    }
    double above[M], below[M], lambda[2] = {0.0, 0.0}, radius = 0.0;
    for (int k = 0; k < m; ++k) {
        above[k] = (upper[index[k]] + tol) - least[k];
        below[k] = least[k] - (lower[index[k]] - tol);
        radius += fmax(fabs(above[k]), fabs(below[k])) * fmax(fabs(above[k]), fabs(below[k]));
    }
    if (r == 0) {
        for (int k = 0; k < m; ++k)
            if (above[k] < 0.0 || below[k] < 0.0) return 0;
        *vertices = 1;
    } else if (r == 1) {
        if (!interval_middle(m, basis, above, below, lambda)) return 0;
        *vertices = 2;
    } else {
        *vertices = polygon_centroid(m, basis, above, below, 2.0 * sqrt(radius), lambda);
        if (*vertices == 0) return 0;
    }
    for (int k = 0; k < m; ++k) {
        double offset = 0.0;
        for (int c = 0; c < r; ++c) offset += basis[r * k + c] * lambda[c];
        u[index[k]] = least[k] + offset;
    }
    return 1;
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

/* One step of iterative refinement of a working set's solution u: the wrench residual
 * w − K u, computed from K rather than through K_F W_F⁻¹ K_Fᵀ (whose forming squares K_F's
 * condition number), taken back through the same normal equations. It makes u about as
 * accurate as K_F's own conditioning allows, as DAQP's factorisation does; a square K_F
 * (six free cables, a linear program's vertex) would otherwise lose digits to the square. */
static void qp_refine(int n, const double *K, const double w[6], const int8_t *side, const double *weight,
                      double *u)
{
    double normal[36] = {0}, r[6];
    cs_matvec(K, u, 6, n, r);
    for (int c = 0; c < 6; ++c) r[c] = w[c] - r[c];
    for (int i = 0; i < n; ++i) {
        if (side[i] != FREE) continue;
        for (int a = 0; a < 6; ++a)
            for (int b = 0; b < 6; ++b) normal[6 * a + b] += K[n * a + i] * K[n * b + i] / weight[i];
    }
    if (!cs_solve(6, normal, r, 1)) return;
    for (int i = 0; i < n; ++i) {
        if (side[i] != FREE) continue;
        double k_r = 0.0;
        for (int c = 0; c < 6; ++c) k_r += K[n * c + i] * r[c];
        u[i] += k_r / weight[i];
    }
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
        if (j < 0) {
            qp_refine(n, K, w, side, weight, u);
            return 1;
        }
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

/* ------------------------------------------------------------- linear programs */
/* "min-1-norm" and "min-inf-norm" are linear programs, min cᵀx s.t. A x = b, lo ≤ x ≤ hi
 * (lo finite, hi possibly inf), solved by the bounded-variable primal simplex method in
 * tableau form, with a phase 1 on six artificial variables for the wrench rows. Why this
 * method: the programs are small and dense (6 rows for the 1-norm; 6 + n for the ∞-norm,
 * whose n rows u_i − s + σ_i = 0 need no artificial variable), the simplex method is exact
 * (it ends at a vertex, with the optimal basis' multipliers that the second stage needs) and
 * finite, and its tableau fits on the stack (LP_ROWS × LP_COLS doubles, 75 kB for
 * CS_MAX_CABLES; no heap; packed to the program's own width). An interior-point method would
 * give neither a vertex nor an end in a known number of steps. The reduced costs are kept,
 * updated by each pivot as one more row, rather than priced afresh at each step.
 *
 * Phase 1 works on the wrench rows alone: the ∞-norm's ceilings, which every cable starts
 * on (at the common floor, s at its lower bound max lower), would otherwise block each
 * cable entering with a degenerate step, as many pivots again on a tableau twice as tall.
 * With the wrench met, the ceiling rows are written from the wrench rows (lp_ceilings) and
 * one pivot lifts s to the largest tension: a basis of the whole program, feasible.
 *
 * Pricing is Dantzig's (the largest reduced cost); after LP_DEGENERATE_RUN degenerate steps
 * (of length 0) in a row, both the entering and the leaving variable follow Bland's
 * smallest-index rule to the phase's end, which cannot cycle: the method ends on degenerate
 * programs too (a floor every cable sits on, equal limits, symmetric robots). Cycling is an
 * endless run of degenerate steps, and between runs the cost falls strictly, so no basis
 * comes back: Dantzig's rule through the short runs (common here) is finite too. The
 * phase 1 optimum says whether the program is feasible on the limits as they are: the
 * artificials it leaves carry a residual of rounding alone (LP_FEASIBLE_RTOL). */
#define LP_ROWS (6 + CS_MAX_CABLES)
#define LP_COLS (2 * CS_MAX_CABLES + 7) /* the columns: u, the 6 artificials, then s and the σ */
#define LP_PRICE_TOL 1e-11               /* a reduced cost counts as improving beyond this */
#define LP_PIVOT_TOL 1e-11               /* of a column's largest entry: smaller ones are no pivots */
#define LP_FEASIBLE_RTOL 1e-12           /* phase 1's residual × (|w| + |K|_F |u|) that is rounding */
#define LP_DEGENERATE_RUN 8              /* degenerate steps in a row before Bland's rule */
enum { LP_BASIC = 3 };                   /* a variable's status, besides AT_LOWER and AT_UPPER */

typedef struct {
    int m, cols, n;                   /* rows, columns, cables */
    double t[LP_ROWS * LP_COLS];      /* the tableau B⁻¹ A, row stride cols */
    double d[LP_COLS];                /* the reduced costs c − Aᵀ B⁻ᵀ c_B, 0 on the basis */
    double x[LP_COLS], lo[LP_COLS], hi[LP_COLS], c[LP_COLS];
    double sign[6];                   /* artificial r's column in A is sign[r] e_r */
    double w_norm, k_norm;            /* |w|, |K|_F: the scale of the wrench test */
    int basis[LP_ROWS];
    int8_t status[LP_COLS];
} lp_program;

/* The columns: u_i at i, artificial r at n + r, then the ∞-norm's s at n + 6 and σ_i at
 * n + 7 + i, so that phase 1 (which has no use for s and the σ) works on the first n + 6. */
static int lp_artificial(int n, int r) { return n + r; }
static int lp_largest(int n) { return n + 6; }
static int lp_slack(int n, int i) { return n + 7 + i; }

/* The program of "min-1-norm" (largest = 0: min Σ u) or "min-inf-norm" (largest = 1:
 * variables (u, s, σ), min s s.t. K u = w, u_i − s + σ_i = 0, σ ≥ 0, s ≥ max lower), with
 * every cable at its lower limit (fixed cables at 0), s at its lower bound, the artificials
 * basic at the wrench residual. The ceiling rows are lp_ceilings' to write, after phase 1. */
static void lp_setup(lp_program *lp, int n, const double *K, const double w[6], const double *lower,
                     const double *upper, const uint8_t *fixed, int largest)
{
    const int cols = largest ? 2 * n + 7 : n + 6, s = lp_largest(n);
    lp->n = n;
    lp->m = largest ? 6 + n : 6;
    lp->cols = cols;
    memset(lp->t, 0, (size_t)6 * (size_t)cols * sizeof *lp->t);
    double s_lo = -INFINITY;
    for (int i = 0; i < n; ++i) {
        const int out = fixed && fixed[i];
        lp->lo[i] = out ? 0.0 : lower[i];
        lp->hi[i] = out ? 0.0 : upper[i];
        lp->c[i] = largest ? 0.0 : 1.0;
        lp->x[i] = lp->lo[i];
        lp->status[i] = AT_LOWER;
        s_lo = fmax(s_lo, lp->lo[i]);
    }
    if (largest) {
        lp->lo[s] = lp->x[s] = s_lo;
        lp->hi[s] = INFINITY;
        lp->c[s] = 1.0;
        lp->status[s] = AT_LOWER;
        for (int i = 0; i < n; ++i) {
            const int slack = lp_slack(n, i);
            lp->lo[slack] = 0.0;
            lp->hi[slack] = INFINITY;
            lp->c[slack] = 0.0;
            lp->status[slack] = LP_BASIC; /* in its ceiling row, once lp_ceilings writes it */
            lp->basis[6 + i] = slack;
        }
    }
    lp->w_norm = lp->k_norm = 0.0;
    for (int r = 0; r < 6; ++r) {
        double residual = w[r];
        for (int i = 0; i < n; ++i) {
            residual -= K[n * r + i] * lp->x[i];
            lp->k_norm += K[n * r + i] * K[n * r + i];
        }
        lp->w_norm += w[r] * w[r];
        lp->sign[r] = residual < 0.0 ? -1.0 : 1.0;
        for (int i = 0; i < n; ++i) lp->t[cols * r + i] = lp->sign[r] * K[n * r + i];
        const int artificial = lp_artificial(n, r);
        lp->t[cols * r + artificial] = 1.0;
        lp->c[artificial] = 0.0; /* phase 2's cost; lp_solve sets phase 1's */
        lp->lo[artificial] = 0.0;
        lp->hi[artificial] = INFINITY;
        lp->x[artificial] = fabs(residual);
        lp->status[artificial] = LP_BASIC;
        lp->basis[r] = artificial;
    }
    lp->w_norm = sqrt(lp->w_norm);
    lp->k_norm = sqrt(lp->k_norm);
}

/* The reduced costs for the costs lp->c, the tableau's first `rows` rows zero beyond its
 * first `width` columns. */
static void lp_price(lp_program *lp, int rows, int width)
{
    for (int j = 0; j < lp->cols; ++j) lp->d[j] = lp->status[j] == LP_BASIC ? 0.0 : lp->c[j];
    for (int r = 0; r < rows; ++r) {
        const double c_r = lp->c[lp->basis[r]];
        if (c_r == 0.0) continue;
        const double *q = lp->t + lp->cols * r;
        for (int j = 0; j < width; ++j)
            if (lp->status[j] != LP_BASIC) lp->d[j] -= c_r * q[j];
    }
}

/* Gauss-Jordan step on the tableau's first `rows` rows and `width` columns and the reduced
 * costs: column col becomes the unit vector of row. */
static void lp_pivot(lp_program *lp, int rows, int width, int row, int col)
{
    const int cols = lp->cols;
    double *p = lp->t + cols * row;
    const double inverse = 1.0 / p[col];
    for (int j = 0; j < width; ++j) p[j] *= inverse;
    p[col] = 1.0;
    for (int r = 0; r <= rows; ++r) {
        double *q = r < rows ? lp->t + cols * r : lp->d;
        const double factor = q[col];
        if (r == row || factor == 0.0) continue;
        for (int j = 0; j < width; ++j) q[j] -= factor * p[j];
        q[col] = 0.0;
    }
}

/* Simplex steps on the tableau's first `rows` rows and `width` columns (the others zero
 * there, or not yet written) for the costs lp->c until no reduced cost improves: returns 1
 * at an optimum, 0 if the program is unbounded or the steps run out (neither happens to the
 * programs here, whose costs are bounded below). */
static int lp_phase(lp_program *lp, int rows, int width, int64_t *pivots)
{
    const int64_t max_pivots = *pivots + 50 * (rows + width);
    const int cols = lp->cols;
    int bland = 0, degenerate = 0;
    lp_price(lp, rows, width);
    while (*pivots < max_pivots) {
        int enter = -1;
        double best_gain = LP_PRICE_TOL;
        for (int j = 0; j < width; ++j) {
            if (lp->status[j] == LP_BASIC || !(lp->lo[j] < lp->hi[j])) continue;
            /* > 0: leaving the bound lowers the cost */
            const double gain = lp->status[j] == AT_LOWER ? -lp->d[j] : lp->d[j];
            if (gain > best_gain) {
                best_gain = gain;
                enter = j;
                if (bland) break;
            }
        }
        if (enter < 0) return 1;
        const double direction = lp->status[enter] == AT_LOWER ? 1.0 : -1.0;
        /* The ratio test: the entering variable's own range (a bound flip), or the first
         * basic variable to reach a bound. */
        double column_max = 0.0;
        for (int r = 0; r < rows; ++r) {
            const double a = fabs(lp->t[cols * r + enter]);
            if (a > column_max) column_max = a;
        }
        double step = lp->hi[enter] - lp->lo[enter];
        int leave = -1, leave_index = enter;
        double leave_pivot = 0.0;
        for (int r = 0; r < rows; ++r) {
            const double a = lp->t[cols * r + enter];
            if (fabs(a) <= LP_PIVOT_TOL * column_max) continue;
            const double rate = -direction * a; /* of the basic variable, per unit step */
            const int k = lp->basis[r];
            double limit = rate < 0.0 ? (lp->x[k] - lp->lo[k]) / -rate : (lp->hi[k] - lp->x[k]) / rate;
            if (!(limit > 0.0)) limit = 0.0; /* at (or rounded past) its bound already */
            const int better = limit < step
                               || (limit == step && (bland ? k < leave_index : fabs(a) > leave_pivot));
            if (better) {
                step = limit;
                leave = r;
                leave_index = k;
                leave_pivot = fabs(a);
            }
        }
        if (step == INFINITY) return 0;
        ++*pivots;
        degenerate = step > 0.0 ? 0 : degenerate + 1;
        if (degenerate >= LP_DEGENERATE_RUN) bland = 1;
        lp->x[enter] += direction * step;
        for (int r = 0; r < rows; ++r) lp->x[lp->basis[r]] -= direction * lp->t[cols * r + enter] * step;
        if (leave < 0) { /* a bound flip: no pivot */
            lp->status[enter] = lp->status[enter] == AT_LOWER ? AT_UPPER : AT_LOWER;
            lp->x[enter] = lp->status[enter] == AT_LOWER ? lp->lo[enter] : lp->hi[enter];
            continue;
        }
        const int k = lp->basis[leave];
        const int to_lower = -direction * lp->t[cols * leave + enter] < 0.0;
        lp->status[k] = to_lower ? AT_LOWER : AT_UPPER;
        lp->x[k] = to_lower ? lp->lo[k] : lp->hi[k];
        lp->basis[leave] = enter;
        lp->status[enter] = LP_BASIC;
        lp_pivot(lp, rows, width, leave, enter);
    }
    return 0;
}

/* The ∞-norm's ceiling rows u_i − s + σ_i = 0 in the basis phase 1 left on the wrench rows
 * (σ_i basic in row 6 + i, s at its lower bound), then s lifted to the largest tension. Row
 * 6 + i is the ceiling less the wrench row where u_i is basic, if it is (which zeroes u_i's
 * column); σ_i = s − u_i may be negative. Lifting s by the most negative σ's deficit (s's
 * column is −1 on every ceiling row, 0 on the wrench rows) makes every σ ≥ 0, that σ
 * leaving the basis at 0 for s: one pivot. */
static void lp_ceilings(lp_program *lp, int64_t *pivots)
{
    const int n = lp->n, cols = lp->cols, s = lp_largest(n);
    int row_of[CS_MAX_CABLES];
    for (int i = 0; i < n; ++i) row_of[i] = -1;
    for (int r = 0; r < 6; ++r)
        if (lp->basis[r] < n) row_of[lp->basis[r]] = r;
    int lowest = -1;
    for (int i = 0; i < n; ++i) {
        const int row = 6 + i, slack = lp_slack(n, i);
        double *q = lp->t + cols * row;
        if (row_of[i] < 0)
            memset(q, 0, (size_t)cols * sizeof *q);
        else
            for (int j = 0; j < cols; ++j) q[j] = -lp->t[cols * row_of[i] + j];
        q[i] += 1.0;
        q[s] = -1.0;
        q[slack] = 1.0;
        lp->x[slack] = lp->x[s] - lp->x[i];
        if (lp->x[slack] < 0.0 && (lowest < 0 || lp->x[slack] < lp->x[lp_slack(n, lowest)])) lowest = i;
    }
    if (lowest < 0) return;
    const int row = 6 + lowest, slack = lp_slack(n, lowest);
    const double lift = -lp->x[slack];
    lp->x[s] += lift;
    for (int i = 0; i < n; ++i) lp->x[lp_slack(n, i)] += lift;
    lp->x[slack] = 0.0;
    lp->status[slack] = AT_LOWER;
    lp->basis[row] = s;
    lp->status[s] = LP_BASIC;
    lp_pivot(lp, lp->m, cols, row, s);
    ++*pivots;
}

/* Phase 1 (the artificials' sum, on the wrench rows), then for the ∞-norm its ceiling rows
 * (lp_ceilings), then phase 2 (the program's costs, the artificials held at 0). Returns 1 at
 * an optimum, 0 if no tensions within the limits as they are (with no tolerance) meet the
 * wrench, or the steps ran out. */
static int lp_solve(lp_program *lp, int64_t *pivots)
{
    double costs[LP_COLS];
    const int first_artificial = lp_artificial(lp->n, 0), width = first_artificial + 6;
    memcpy(costs, lp->c, (size_t)lp->cols * sizeof *costs);
    for (int j = 0; j < lp->cols; ++j) lp->c[j] = j >= first_artificial && j < width ? 1.0 : 0.0;
    const int ended = lp_phase(lp, 6, width, pivots);
    memcpy(lp->c, costs, (size_t)lp->cols * sizeof *costs);
    double residual = 0.0, u_norm = 0.0;
    for (int r = 0; r < 6; ++r) residual += lp->x[first_artificial + r] * lp->x[first_artificial + r];
    for (int i = 0; i < lp->n; ++i) u_norm += lp->x[i] * lp->x[i];
    if (!ended || !(sqrt(residual) <= LP_FEASIBLE_RTOL * (lp->w_norm + lp->k_norm * sqrt(u_norm)))) return 0;
    for (int r = 0; r < 6; ++r) {
        const int a = first_artificial + r;
        lp->hi[a] = lp->x[a] = 0.0; /* basic ones carry rounding alone: dropped */
        if (lp->status[a] != LP_BASIC) lp->status[a] = AT_LOWER;
    }
    if (lp->m > 6) lp_ceilings(lp, pivots);
    return lp_phase(lp, lp->m, lp->cols, pivots);
}

/* The minimum 2-norm tensions on a linear program's optimal face, as _face_qp in
 * cablesim.tensions.distribute: within [lower, upper] (the face's bounds), meeting w, the
 * cables marked tight all at one common tension. Cables left out (fixed) or with equal
 * bounds move to the wrench side; the tight ones become one column, their sum, of weight
 * their count: the face's equalities stay exact, with no slab for a tolerance to resolve.
 * A face of six columns (a vertex that is not degenerate) is one point, the square solve,
 * taken if it is within the bounds and tol; any other face is qp()'s. Returns 1 with u those
 * tensions, 0 if qp() finds none (rounding in a degenerate program). */
static int face_qp(int n, const double *K, const double w[6], const double *lower, const double *upper,
                   const uint8_t *fixed, const uint8_t *tight, double tol, double *u, int64_t *iterations)
{
    double face[6 * CS_MAX_CABLES], rhs[6], low[CS_MAX_CABLES], high[CS_MAX_CABLES];
    double target[CS_MAX_CABLES], weight[CS_MAX_CABLES], v[CS_MAX_CABLES];
    int index[CS_MAX_CABLES], m = 0, n_tight = 0;
    double common_low = -INFINITY, common_high = INFINITY, tight_column[6] = {0};
    memcpy(rhs, w, sizeof rhs);
    for (int i = 0; i < n; ++i) {
        const int out = fixed && fixed[i];
        if (!out && tight[i]) {
            ++n_tight;
            common_low = fmax(common_low, lower[i]);
            common_high = fmin(common_high, upper[i]);
            for (int r = 0; r < 6; ++r) tight_column[r] += K[n * r + i];
        } else if (out || !(lower[i] < upper[i])) {
            u[i] = out ? 0.0 : lower[i];
            for (int r = 0; r < 6; ++r) rhs[r] -= K[n * r + i] * u[i];
        } else {
            index[m] = i;
            low[m] = lower[i];
            high[m] = upper[i];
            weight[m++] = 1.0;
        }
    }
    const int n_free = m;
    if (n_tight) {
        low[m] = common_low;
        high[m] = fmax(common_high, common_low);
        weight[m++] = n_tight;
    }
    if (m == 0) return 0;
    for (int c = 0; c < m; ++c) {
        target[c] = 0.0;
        for (int r = 0; r < 6; ++r) face[m * r + c] = c < n_free ? K[n * r + index[c]] : tight_column[r];
    }
    /* Six columns, nearly always: the one point meeting the wrench is the face's least 2-norm
     * point, by one LU solve rather than qp()'s normal equations and refinement. */
    double square[36];
    int point = m == 6;
    if (point) {
        memcpy(square, face, sizeof square);
        memcpy(v, rhs, sizeof rhs);
        point = cs_solve(6, square, v, 1);
        for (int c = 0; point && c < m; ++c) point = v[c] >= low[c] - tol && v[c] <= high[c] + tol;
    }
    if (!point && !qp(m, face, rhs, low, high, tol, NULL, target, weight, v, iterations)) return 0;
    for (int c = 0; c < n_free; ++c) u[index[c]] = v[c];
    for (int i = 0; i < n; ++i)
        if (tight[i] && !(fixed && fixed[i])) u[i] = v[n_free];
    return 1;
}

/* "min-1-norm" (largest = 0) and "min-inf-norm" (largest = 1) as cablesim.tensions.distribute
 * defines them: the program's optimum (the least total tension; the least largest tension
 * t*), made unique by a second stage, the minimum 2-norm tensions on the program's optimal
 * face (face_qp). The face follows from the optimal basis' multipliers by complementary
 * slackness, as _optimal_face has it: y of K u = w, z of the ceilings u_i − s + σ_i = 0
 * (none in the 1-norm); a cable whose reduced cost c_i − k_iᵀ y − z_i is not zero is held at
 * the bound its sign names, one whose ceiling's multiplier is not zero (−z_i > 0) is tight,
 * at t*, and the others stay below t*; "not zero" is beyond CS_REDUCED_COST_RTOL times the
 * size of the terms. If the second stage fails (to rounding in a degenerate program), u is the
 * simplex method's optimal vertex as it is. The program's limits have no tolerance: where it
 * is infeasible, tensions within the bound tolerance may still exist, as qp() decides for
 * "qp" (so that feasible means the same for every method); u is then qp()'s least 2-norm
 * tensions, which stand for the optimum of an admissible set thinner than the tolerance.
 * Returns 1 with u the tensions, 0 if none within the limits (and the tolerance) meet w. */
static int min_norm_program(int n, const double *K, const double w[6], const double *lower,
                            const double *upper, double tol, const uint8_t *fixed, int largest, double *u,
                            int64_t *iterations)
{
    lp_program lp;
    lp_setup(&lp, n, K, w, lower, upper, fixed, largest);
    *iterations = 0;
    int64_t qp_iterations = 0;
    if (!lp_solve(&lp, iterations)) {
        double target[CS_MAX_CABLES], weight[CS_MAX_CABLES];
        for (int i = 0; i < n; ++i) {
            target[i] = 0.0;
            weight[i] = 1.0;
        }
        const int solved = qp(n, K, w, lower, upper, fmax(tol, 1e-12), fixed, target, weight, u, &qp_iterations);
        *iterations += qp_iterations;
        return solved;
    }
    /* The multipliers c_Bᵀ B⁻¹: B⁻¹'s columns are the tableau's columns of the identity in A,
     * the artificials' (times their sign) for the wrench rows, the σ's for the ceilings. */
    const int first_artificial = lp_artificial(n, 0);
    double y[6] = {0}, z[CS_MAX_CABLES] = {0};
    for (int k = 0; k < lp.m; ++k) {
        const double c_k = lp.c[lp.basis[k]];
        if (c_k == 0.0) continue;
        for (int r = 0; r < 6; ++r) y[r] += c_k * lp.sign[r] * lp.t[lp.cols * k + first_artificial + r];
        if (largest)
            for (int i = 0; i < n; ++i) z[i] += c_k * lp.t[lp.cols * k + lp_slack(n, i)];
    }
    const double least = largest ? lp.x[lp_largest(n)] : INFINITY;
    double face_lower[CS_MAX_CABLES], face_upper[CS_MAX_CABLES];
    uint8_t tight[CS_MAX_CABLES];
    for (int i = 0; i < n; ++i) {
        double reduced = (largest ? 0.0 : 1.0) - z[i], scale = 1.0 + fabs(z[i]);
        for (int r = 0; r < 6; ++r) {
            reduced -= K[n * r + i] * y[r];
            scale += fabs(K[n * r + i] * y[r]);
        }
        face_lower[i] = reduced < -CS_REDUCED_COST_RTOL * scale && isfinite(upper[i]) ? upper[i] : lower[i];
        face_upper[i] = reduced > CS_REDUCED_COST_RTOL * scale ? lower[i] : upper[i];
        tight[i] = -z[i] > CS_REDUCED_COST_RTOL * (1.0 + fabs(z[i]));
        if (!tight[i]) face_upper[i] = fmax(fmin(face_upper[i], least), face_lower[i]);
    }
    if (!face_qp(n, K, w, face_lower, face_upper, fixed, tight, fmax(tol, 1e-12), u, &qp_iterations))
        for (int i = 0; i < n; ++i) u[i] = lp.x[i];
    *iterations += qp_iterations;
    return 1;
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
    /* The complete methods fall back to the nearest admissible wrench. */
    const int complete = method == CS_QP || method == CS_MIN_2_NORM || method == CS_MIN_1_NORM
                         || method == CS_MIN_INF_NORM || method == CS_BARYCENTRE;
    int in_bounds = 1;
    if (method == CS_EXACT) {
        /* The solve as it is: a negative tension is a cable asked to push, for the plant
         * (or the user) to see, not something to clip away here. */
        *iterations = 1;
        if (!exact(K, w, u)) return CS_STRUCTURE_SINGULAR;
        for (int i = 0; i < 6; ++i) in_bounds &= u[i] >= lower[i] - bound_tol && u[i] <= upper[i] + bound_tol;
    } else if (method == CS_CLOSED_FORM) {
        in_bounds = closed_form(n, K, w, lower, upper, bound_tol, fixed, u, iterations);
    } else if (method == CS_MIN_1_NORM || method == CS_MIN_INF_NORM) {
        in_bounds = min_norm_program(n, K, w, lower, upper, bound_tol, fixed, method == CS_MIN_INF_NORM, u,
                                     iterations);
    } else if (method == CS_PUNCTURE) {
        in_bounds = puncture(n, K, w, lower, upper, bound_tol, fixed, u, iterations);
    } else if (method == CS_BARYCENTRE) {
        in_bounds = barycentre(n, K, w, lower, upper, bound_tol, fixed, u, iterations);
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
    *feasible = in_bounds && cs_wrench_met(n, K, u, w);
    if (complete && !*feasible) nearest_admissible(n, K, w, lower, upper, fixed, u);
    return CS_OK;
}

int cs_wrench_met(int n, const double *K, const double *u, const double w[6])
{
    double residual = 0.0, w_norm = 0.0, k_norm = 0.0, u_norm = 0.0, produced[6];
    cs_matvec(K, u, 6, n, produced);
    for (int r = 0; r < 6; ++r) {
        residual += (produced[r] - w[r]) * (produced[r] - w[r]);
        w_norm += w[r] * w[r];
    }
    for (int i = 0; i < 6 * n; ++i) k_norm += K[i] * K[i];
    for (int i = 0; i < n; ++i) u_norm += u[i] * u[i];
    return sqrt(residual) <= CS_WRENCH_RTOL * (sqrt(w_norm) + sqrt(k_norm) * sqrt(u_norm));
}
