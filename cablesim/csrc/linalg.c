/* Small dense linear algebra of the closed loop: no heap, row-major. */
#include <math.h>
#include <string.h>

#include "internal.h"

int cs_solve(int dim, double *a, double *b, int m)
{
    for (int col = 0; col < dim; ++col) {
        int pivot = col;
        for (int r = col + 1; r < dim; ++r)
            if (fabs(a[dim * r + col]) > fabs(a[dim * pivot + col])) pivot = r;
        if (a[dim * pivot + col] == 0.0) return 0;
        if (pivot != col) {
            for (int c = 0; c < dim; ++c) {
                const double t = a[dim * col + c];
                a[dim * col + c] = a[dim * pivot + c];
                a[dim * pivot + c] = t;
            }
            for (int c = 0; c < m; ++c) {
                const double t = b[m * col + c];
                b[m * col + c] = b[m * pivot + c];
                b[m * pivot + c] = t;
            }
        }
        for (int r = col + 1; r < dim; ++r) {
            const double f = a[dim * r + col] / a[dim * col + col];
            for (int c = col; c < dim; ++c) a[dim * r + c] -= f * a[dim * col + c];
            for (int c = 0; c < m; ++c) b[m * r + c] -= f * b[m * col + c];
        }
    }
    for (int r = dim - 1; r >= 0; --r)
        for (int c = 0; c < m; ++c) {
            double sum = b[m * r + c];
            for (int k = r + 1; k < dim; ++k) sum -= a[dim * r + k] * b[m * k + c];
            b[m * r + c] = sum / a[dim * r + r];
        }
    return 1;
}

void cs_matvec(const double *a, const double *x, int rows, int cols, double *y)
{
    for (int i = 0; i < rows; ++i) {
        double sum = 0.0;
        for (int j = 0; j < cols; ++j) sum += a[cols * i + j] * x[j];
        y[i] = sum;
    }
}

void cs_matvec_t(const double *a, const double *x, int rows, int cols, double *y)
{
    for (int j = 0; j < cols; ++j) y[j] = 0.0;
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j) y[j] += a[cols * i + j] * x[i];
}

void cs_eigh3(const double a_in[9], double w[3], double v[9])
{
    double a[9];
    memcpy(a, a_in, sizeof a);
    for (int i = 0; i < 9; ++i) v[i] = (i % 4 == 0) ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 50; ++sweep) {
        const double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
        if (off == 0.0 || off < 1e-30 * (a[0] * a[0] + a[4] * a[4] + a[8] * a[8])) break;
        for (int p = 0; p < 2; ++p)
            for (int q = p + 1; q < 3; ++q) {
                const double apq = a[3 * p + q];
                if (apq == 0.0) continue;
                const double theta = (a[3 * q + q] - a[3 * p + p]) / (2 * apq);
                const double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1));
                const double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 3; ++k) { /* a ← a J (columns p, q) */
                    const double akp = a[3 * k + p], akq = a[3 * k + q];
                    a[3 * k + p] = c * akp - s * akq;
                    a[3 * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) { /* a ← Jᵀ a (rows p, q) */
                    const double apk = a[3 * p + k], aqk = a[3 * q + k];
                    a[3 * p + k] = c * apk - s * aqk;
                    a[3 * q + k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; ++k) { /* v ← v J */
                    const double vkp = v[3 * k + p], vkq = v[3 * k + q];
                    v[3 * k + p] = c * vkp - s * vkq;
                    v[3 * k + q] = s * vkp + c * vkq;
                }
            }
    }
    for (int i = 0; i < 3; ++i) w[i] = a[4 * i];
}

int cs_all_finite(const double *x, int count)
{
    for (int i = 0; i < count; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}
