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

void cs_eigh(int n, const double *a_in, double *w, double *v)
{
    double a[CS_EIGH_MAX * CS_EIGH_MAX];
    memcpy(a, a_in, (size_t)(n * n) * sizeof *a);
    for (int i = 0; i < n * n; ++i) v[i] = (i % (n + 1) == 0) ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 50; ++sweep) {
        double off = 0.0, diagonal = 0.0;
        for (int p = 0; p < n; ++p) {
            diagonal += a[(n + 1) * p] * a[(n + 1) * p];
            for (int q = p + 1; q < n; ++q) off += a[n * p + q] * a[n * p + q];
        }
        if (off == 0.0 || off < 1e-30 * diagonal) break;
        for (int p = 0; p < n - 1; ++p)
            for (int q = p + 1; q < n; ++q) {
                const double apq = a[n * p + q];
                if (apq == 0.0) continue;
                const double theta = (a[n * q + q] - a[n * p + p]) / (2 * apq);
                const double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1));
                const double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < n; ++k) { /* a ← a J (columns p, q) */
                    const double akp = a[n * k + p], akq = a[n * k + q];
                    a[n * k + p] = c * akp - s * akq;
                    a[n * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < n; ++k) { /* a ← Jᵀ a (rows p, q) */
                    const double apk = a[n * p + k], aqk = a[n * q + k];
                    a[n * p + k] = c * apk - s * aqk;
                    a[n * q + k] = s * apk + c * aqk;
                }
                for (int k = 0; k < n; ++k) { /* v ← v J */
                    const double vkp = v[n * k + p], vkq = v[n * k + q];
                    v[n * k + p] = c * vkp - s * vkq;
                    v[n * k + q] = s * vkp + c * vkq;
                }
            }
    }
    for (int i = 0; i < n; ++i) w[i] = a[(n + 1) * i];
}

int cs_all_finite(const double *x, int count)
{
    for (int i = 0; i < count; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}
