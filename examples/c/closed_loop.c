/* The paper's adaptive controller on the default robot, as a real-time computer would run
 * it: plain C99 over the generated kernels (generated/c), no heap, no library but libm.
 *
 * The same loop as cablesim's simulator (cablesim/fastsim.py, cablesim/controllers.py):
 *   control   K u = Y(q, q̇, v) ρ̂,  v = q̈_d − K_D q̃̇ − K_P q̃,  u by the exact 6×6 solve;
 *   plant     M(q, ρ) q̈ = K max(u, 0) − c(q, q̇, ρ) − g(ρ)   (the true platform);
 *   adaptation  ρ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P_L ξ,  Φ = M(q, ρ̂)⁻¹ Y(q, q̇, q̈),  ξ = [q̃; q̃̇];
 * RK4 at 1 kHz on [q, q̇, ρ̂] with the control evaluated at every stage, and after each
 * step the projection of ρ̂ onto m̂ ≥ m_min, eig(Î) ≥ λ_min.
 *
 * Usage: closed_loop [OUT.csv [DURATION_S]]  (default closed_loop.csv, the trajectory's
 * 10 s). One row per step: t, q (6), q̇ (6), commanded tensions u (6), ρ̂ (7), written
 * to OUT.csv.partial and renamed when the run succeeds, so a failed run leaves no CSV.
 * The time the loop took (the steps themselves, CSV writing left out) and its slowest
 * step go to stderr. Exit status 1 if the loop diverges or a solve is singular, 2 on
 * bad arguments or an unwritable file.
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cablesim.h"
#include "default_robot.h"

#define DT 1e-3
#define DIVERGED_POSITION_ERROR_M 10.0
#define PI 3.14159265358979323846

/* ------------------------------------------------------------------ trajectory */
/* s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1], held outside, and its τ-derivatives */
static void minimum_jerk(double tau, double s[3])
{
    tau = tau < 0.0 ? 0.0 : (tau > 1.0 ? 1.0 : tau);
    s[0] = pow(tau, 3) * (10 - 15 * tau + 6 * (tau * tau));
    s[1] = 30 * (tau * tau) * ((1 - tau) * (1 - tau));
    s[2] = 60 * tau * (1 - tau) * (1 - 2 * tau);
}

/* q_d, q̇_d, q̈_d of cablesim.trajectories.PaperTrajectory at time t */
static void desired(double t, double q[6], double qd[6], double qdd[6])
{
    double s[3], h[3];
    minimum_jerk(t / DURATION, s);
    const double phase = 2 * PI * s[0];
    const double dphase = 2 * PI * s[1] / DURATION;
    const double ddphase = 2 * PI * s[2] / (DURATION * DURATION);
    const double c = cos(phase), sn = sin(phase), r = RADIUS;
    memset(q, 0, 6 * sizeof *q);
    memset(qd, 0, 6 * sizeof *qd);
    memset(qdd, 0, 6 * sizeof *qdd);
    q[0] = CENTER[0] + r * c;
    q[1] = CENTER[1] + r * sn;
    q[2] = CENTER[2];
    qd[0] = -r * sn * dphase;
    qd[1] = r * c * dphase;
    qdd[0] = -r * (c * (dphase * dphase) + sn * ddphase);
    qdd[1] = r * (-sn * (dphase * dphase) + c * ddphase);

    minimum_jerk(t / FADE_IN, h);
    const double dh = h[1] / FADE_IN, ddh = h[2] / (FADE_IN * FADE_IN);
    const double amplitude = AMPLITUDE_DEG * (PI / 180.0);
    for (int k = 0; k < 3; ++k) {
        const double w = 2 * PI * FREQUENCIES_HZ[k];
        const double wave = sin(w * t), dwave = w * cos(w * t), ddwave = -(w * w) * sin(w * t);
        q[3 + k] = amplitude * wave * h[0];
        qd[3 + k] = amplitude * (dwave * h[0] + wave * dh);
        qdd[3 + k] = amplitude * (ddwave * h[0] + 2 * dwave * dh + wave * ddh);
    }
}

/* ---------------------------------------------------------------- linear algebra */
/* Solve A X = B for X (A 6×6, B 6×m, both row-major, overwritten: B becomes X) by
 * Gaussian elimination with partial pivoting. Returns 0 if A is singular. */
static int solve6(double a[36], double *b, int m)
{
    for (int col = 0; col < 6; ++col) {
        int pivot = col;
        for (int r = col + 1; r < 6; ++r)
            if (fabs(a[6 * r + col]) > fabs(a[6 * pivot + col])) pivot = r;
        if (a[6 * pivot + col] == 0.0) return 0;
        if (pivot != col) {
            for (int c = 0; c < 6; ++c) {
                const double t = a[6 * col + c]; a[6 * col + c] = a[6 * pivot + c]; a[6 * pivot + c] = t;
            }
            for (int c = 0; c < m; ++c) {
                const double t = b[m * col + c]; b[m * col + c] = b[m * pivot + c]; b[m * pivot + c] = t;
            }
        }
        for (int r = col + 1; r < 6; ++r) {
            const double f = a[6 * r + col] / a[6 * col + col];
            for (int c = col; c < 6; ++c) a[6 * r + c] -= f * a[6 * col + c];
            for (int c = 0; c < m; ++c) b[m * r + c] -= f * b[m * col + c];
        }
    }
    for (int r = 5; r >= 0; --r)
        for (int c = 0; c < m; ++c) {
            double sum = b[m * r + c];
            for (int k = r + 1; k < 6; ++k) sum -= a[6 * r + k] * b[m * k + c];
            b[m * r + c] = sum / a[6 * r + r];
        }
    return 1;
}

/* y = A x for A rows×cols row-major */
static void matvec(const double *a, const double *x, int rows, int cols, double *y)
{
    for (int i = 0; i < rows; ++i) {
        y[i] = 0.0;
        for (int j = 0; j < cols; ++j) y[i] += a[cols * i + j] * x[j];
    }
}

/* Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations:
 * a = V diag(w) Vᵀ, V's columns the eigenvectors. */
static void eigh3(const double a_in[9], double w[3], double v[9])
{
    double a[9];
    memcpy(a, a_in, sizeof a);
    for (int i = 0; i < 9; ++i) v[i] = (i % 4 == 0) ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 50; ++sweep) {
        const double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
        if (off < 1e-30 * (a[0] * a[0] + a[4] * a[4] + a[8] * a[8]) || off == 0.0) break;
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

/* ---------------------------------------------------------------- control law */
struct law {
    double bt_p[6 * 12]; /* Bᵀ P_L with B = [0; I] */
};

/* Bᵀ P_L for diagonal gains: Aᵀ P_L + P_L A = −Q splits into one 2×2 Lyapunov
 * equation per axis, A_i = [0 1; −kp −kd], whose solution is closed form:
 * p12 = q1 / (2 kp), p22 = (q1/kp + q2) / (2 kd). */
static void prepare(struct law *law)
{
    memset(law->bt_p, 0, sizeof law->bt_p);
    for (int i = 0; i < 6; ++i) {
        const double q1 = LYAPUNOV_Q[i], q2 = LYAPUNOV_Q[6 + i];
        law->bt_p[12 * i + i] = q1 / (2 * KP[i]);
        law->bt_p[12 * i + 6 + i] = (q1 / KP[i] + q2) / (2 * KD[i]);
    }
}

struct stage_result {
    double qdd[6], rate[7], tensions[6];
};

/* One evaluation of the closed loop: control, tensions, plant, adaptation.
 * Returns 0 if a solve was singular. */
static int stage(const struct law *law, double t, const double q[6], const double qd[6],
                 const double est[7], struct stage_result *out)
{
    double q_d[6], qd_d[6], qdd_d[6], error[12], v[6], y[42], structure[36], wrench[6];
    desired(t, q_d, qd_d, qdd_d);
    for (int i = 0; i < 6; ++i) {
        error[i] = q[i] - q_d[i];
        error[6 + i] = qd[i] - qd_d[i];
        v[i] = qdd_d[i] - KD[i] * error[6 + i] - KP[i] * error[i];
    }
    cablesim_dynamics_structure_matrix(q, N_CABLES, PLATFORM_ANCHORS, BASE_ANCHORS, structure);
    cablesim_dynamics_regressor(q, qd, v, GRAVITY, y);
    matvec(y, est, 6, 7, wrench);

    double k_copy[36];
    memcpy(k_copy, structure, sizeof k_copy);
    memcpy(out->tensions, wrench, sizeof wrench);
    if (!solve6(k_copy, out->tensions, 1)) return 0;

    double applied[6], pulled[6], c[6], g[6], mass[36];
    for (int i = 0; i < 6; ++i) applied[i] = out->tensions[i] < 0.0 ? 0.0 : out->tensions[i];
    matvec(structure, applied, 6, 6, pulled);
    cablesim_dynamics_coriolis_vector(q, qd, TRUE_PARAMS, c);
    cablesim_dynamics_gravity_vector(q, TRUE_PARAMS, GRAVITY, g);
    for (int i = 0; i < 6; ++i) out->qdd[i] = pulled[i] - c[i] - g[i];
    cablesim_dynamics_mass_matrix(q, TRUE_PARAMS, mass);
    if (!solve6(mass, out->qdd, 1)) return 0;

    double phi[42], weighted[6];
    cablesim_dynamics_mass_matrix(q, est, mass);
    cablesim_dynamics_regressor(q, qd, out->qdd, GRAVITY, phi);
    if (!solve6(mass, phi, 7)) return 0; /* Φ = M(q, ρ̂)⁻¹ Y(q, q̇, q̈) */
    matvec(law->bt_p, error, 6, 12, weighted);
    for (int j = 0; j < 7; ++j) {
        double sum = 0.0;
        for (int i = 0; i < 6; ++i) sum += phi[7 * i + j] * weighted[i];
        out->rate[j] = -GAMMA_INV[j] * sum;
    }
    return 1;
}

/* The nearest ρ̂ (Frobenius norm on Î) with m̂ ≥ MIN_MASS and eig(Î) ≥ MIN_INERTIA_EIGENVALUE */
static void project(double est[7])
{
    if (est[0] < MIN_MASS) est[0] = MIN_MASS;
    const double inertia[9] = {est[1], est[4], est[5], est[4], est[2], est[6], est[5], est[6], est[3]};
    double w[3], v[9];
    eigh3(inertia, w, v);
    if (fmin(w[0], fmin(w[1], w[2])) >= MIN_INERTIA_EIGENVALUE) return;
    double clipped[9] = {0};
    for (int k = 0; k < 3; ++k) {
        const double wk = w[k] < MIN_INERTIA_EIGENVALUE ? MIN_INERTIA_EIGENVALUE : w[k];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) clipped[3 * i + j] += v[3 * i + k] * wk * v[3 * j + k];
    }
    est[1] = clipped[0]; est[2] = clipped[4]; est[3] = clipped[8];
    est[4] = clipped[1]; est[5] = clipped[2]; est[6] = clipped[5];
}

/* --------------------------------------------------------------------- the loop */
static void write_row(FILE *f, double t, const double q[6], const double qd[6],
                      const double u[6], const double est[7])
{
    fprintf(f, "%.17g", t);
    for (int i = 0; i < 6; ++i) fprintf(f, ",%.17g", q[i]);
    for (int i = 0; i < 6; ++i) fprintf(f, ",%.17g", qd[i]);
    for (int i = 0; i < 6; ++i) fprintf(f, ",%.17g", u[i]);
    for (int i = 0; i < 7; ++i) fprintf(f, ",%.17g", est[i]);
    fputc('\n', f);
}

static double seconds(struct timespec from, struct timespec to)
{
    return (double)(to.tv_sec - from.tv_sec) + 1e-9 * (double)(to.tv_nsec - from.tv_nsec);
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "closed_loop.csv";
    const double duration = argc > 2 ? atof(argv[2]) : DURATION;
    if (argc > 3 || !(duration > 0.0) || !isfinite(duration)) {
        fprintf(stderr, "usage: %s [OUT.csv [DURATION_S > 0]]\n", argv[0]);
        return 2;
    }
    char partial[4096];
    if (snprintf(partial, sizeof partial, "%s.partial", path) >= (int)sizeof partial) {
        fprintf(stderr, "output path too long: %s\n", path);
        return 2;
    }
    FILE *csv = fopen(partial, "w");
    if (!csv) {
        perror(partial);
        return 2;
    }
    fprintf(csv, "t,x,y,z,theta1,theta2,theta3,xd,yd,zd,theta1d,theta2d,theta3d,"
                 "u1,u2,u3,u4,u5,u6,m,Ixx,Iyy,Izz,Ixy,Ixz,Iyz\n");

    struct law law;
    prepare(&law);
    const long steps = lround(duration / DT);
    const double h = 0.5 * DT;
    double q[6], qd[6], unused[6], est[7];
    desired(0.0, q, qd, unused); /* start on the trajectory */
    memcpy(est, INITIAL_ESTIMATE, sizeof est);
    project(est);

    double total_s = 0.0, slowest_s = 0.0;
    int status = 0;
    long k;
    for (k = 0; k <= steps; ++k) {
        struct timespec start, stop;
        clock_gettime(CLOCK_MONOTONIC, &start);
        /* stage times j·dt/2 as the simulator computes them */
        const double t = (double)(2 * k) * h, t_half = (double)(2 * k + 1) * h, t_next = (double)(2 * k + 2) * h;
        struct stage_result s1, s2, s3, s4;
        if (!stage(&law, t, q, qd, est, &s1)) { status = 1; break; }
        write_row(csv, t, q, qd, s1.tensions, est); /* a step's start is recorded before it runs */
        if (k == steps) break;
        clock_gettime(CLOCK_MONOTONIC, &stop);
        double elapsed = seconds(start, stop);
        clock_gettime(CLOCK_MONOTONIC, &start);
        double q2[6], v2[6], e2[7], q3[6], v3[6], e3[7], q4[6], v4[6], e4[7];
        for (int i = 0; i < 6; ++i) { q2[i] = q[i] + h * qd[i]; v2[i] = qd[i] + h * s1.qdd[i]; }
        for (int i = 0; i < 7; ++i) e2[i] = est[i] + h * s1.rate[i];
        if (!stage(&law, t_half, q2, v2, e2, &s2)) { status = 1; break; }
        for (int i = 0; i < 6; ++i) { q3[i] = q[i] + h * v2[i]; v3[i] = qd[i] + h * s2.qdd[i]; }
        for (int i = 0; i < 7; ++i) e3[i] = est[i] + h * s2.rate[i];
        if (!stage(&law, t_half, q3, v3, e3, &s3)) { status = 1; break; }
        for (int i = 0; i < 6; ++i) { q4[i] = q[i] + DT * v3[i]; v4[i] = qd[i] + DT * s3.qdd[i]; }
        for (int i = 0; i < 7; ++i) e4[i] = est[i] + DT * s3.rate[i];
        if (!stage(&law, t_next, q4, v4, e4, &s4)) { status = 1; break; }
        for (int i = 0; i < 6; ++i) {
            q[i] = q[i] + DT / 6 * (qd[i] + 2 * v2[i] + 2 * v3[i] + v4[i]);
            qd[i] = qd[i] + DT / 6 * (s1.qdd[i] + 2 * s2.qdd[i] + 2 * s3.qdd[i] + s4.qdd[i]);
        }
        for (int i = 0; i < 7; ++i)
            est[i] = est[i] + DT / 6 * (s1.rate[i] + 2 * s2.rate[i] + 2 * s3.rate[i] + s4.rate[i]);
        project(est);
        double q_d[6], distance = 0.0;
        desired(t_next, q_d, unused, unused);
        for (int i = 0; i < 3; ++i) distance += (q[i] - q_d[i]) * (q[i] - q_d[i]);
        int finite = 1;
        for (int i = 0; i < 6; ++i) finite &= isfinite(q[i]) && isfinite(qd[i]);
        for (int i = 0; i < 7; ++i) finite &= isfinite(est[i]);
        if (!finite || sqrt(distance) > DIVERGED_POSITION_ERROR_M) { status = 1; break; }
        clock_gettime(CLOCK_MONOTONIC, &stop);
        elapsed += seconds(start, stop);
        total_s += elapsed;
        slowest_s = elapsed > slowest_s ? elapsed : slowest_s;
    }
    if (fclose(csv) != 0 || status) {
        remove(partial);
        if (status)
            fprintf(stderr, "the closed loop diverged or met a singular matrix in the step from t = %.3f s\n",
                    (double)k * DT);
        else
            fprintf(stderr, "could not write %s\n", partial);
        return status ? 1 : 2;
    }
    if (rename(partial, path) != 0) {
        perror(path);
        remove(partial);
        return 2;
    }
    fprintf(stderr, "simulated %.3f s in %.1f ms: %ld RK4 steps of 4 control evaluations, "
                    "%.2f us per step on average, %.1f us the slowest (CSV writing left out); wrote %s\n",
            duration, 1e3 * total_s, steps, 1e6 * total_s / (double)steps, 1e6 * slowest_s, path);
    return 0;
}
