/* What the controller measures: seeded noise, the pose from cable lengths, and the
 * observer that estimates velocity and acceleration from sampled poses (docs/loop.md). */
#include <math.h>
#include <string.h>

#include "cablesim.h"
#include "internal.h"

/* ------------------------------------------------------------------- noise */
/* xoshiro256** (Blackman and Vigna), seeded by splitmix64: fast, and the same sequence
 * on every machine for a seed. */
static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static uint64_t next(cs_rng *rng)
{
    uint64_t *s = rng->s;
    const uint64_t result = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

void cs_rng_seed(cs_rng *rng, uint64_t seed)
{
    for (int i = 0; i < 4; ++i) rng->s[i] = splitmix64(&seed);
    rng->has_spare = 0;
    rng->spare = 0.0;
}

/* A standard normal number (Box-Muller, both values used in turn). */
double cs_rng_normal(cs_rng *rng)
{
    if (rng->has_spare) {
        rng->has_spare = 0;
        return rng->spare;
    }
    const double u1 = (double)((next(rng) >> 11) + 1) * 0x1.0p-53; /* (0, 1] */
    const double u2 = (double)(next(rng) >> 11) * 0x1.0p-53;       /* [0, 1) */
    const double r = sqrt(-2.0 * log(u1)), angle = 6.283185307179586 * u2;
    rng->spare = r * sin(angle);
    rng->has_spare = 1;
    return r * cos(angle);
}

void cs_normal_numbers(uint64_t seed, int64_t count, double *out)
{
    cs_rng rng;
    cs_rng_seed(&rng, seed);
    for (int64_t i = 0; i < count; ++i) out[i] = cs_rng_normal(&rng);
}

/* ---------------------------------------------------------------- observer */
/* The critically damped fading-memory filter (g-h-k) with its triple pole at
 * θ = exp(−2π bandwidth T): the error of its estimate obeys e_{k+1} = (I − L H) F e_k,
 * whose characteristic polynomial is (z − θ)³. */
void cs_observer_gains(double period, double bandwidth, double gains[3])
{
    const double theta = exp(-6.283185307179586 * bandwidth * period);
    gains[0] = 1.0 - theta * theta * theta;
    gains[1] = 1.5 * (1.0 - theta * theta) * (1.0 - theta);
    gains[2] = 0.5 * (1.0 - theta) * (1.0 - theta) * (1.0 - theta);
}

void cs_observer_update(double state[18], const double y[6], double elapsed, double period,
                        const double gains[3])
{
    /* predict from the last sample (constant acceleration), then correct towards y */
    for (int j = 0; j < 6; ++j) {
        double *p = state + j, *v = state + 6 + j, *a = state + 12 + j;
        *p += elapsed * *v + 0.5 * elapsed * elapsed * *a;
        *v += elapsed * *a;
        const double residual = y[j] - *p;
        *p += gains[0] * residual;
        *v += gains[1] / period * residual;
        *a += 2.0 * gains[2] / (period * period) * residual;
    }
}

/* ------------------------------------------------------- forward kinematics */
/* The contract of cablesim/model/kinematics.py (its module docstring), with max_residual = ∞:
 * this is its method. */
#define FK_MAX_ITERATIONS 30

int cs_forward_kinematics(const cs_robot *model, const double *lengths, double q[6])
{
    /* Gauss-Newton on l(q) = L with the Jacobian ∂l/∂q = −Kᵀ (virtual work):
     * Kᵀ Δq = l(q) − L in the least-squares sense, Δq = (K Kᵀ)⁻¹ K (l(q) − L). */
    const int n = (int)model->n;
    double best[6], best_cost = INFINITY; /* the iterate of the smallest residual, for a failure */
    memcpy(best, q, sizeof best);
    for (int iteration = 0; iteration < FK_MAX_ITERATIONS; ++iteration) {
        if (!cs_all_finite(q, 6) || fabs(cos(q[4])) < CS_EULER_SINGULARITY_COS) break;
        double l[CS_MAX_CABLES], structure[6 * CS_MAX_CABLES], normal[36], step[6], cost = 0.0;
        cs_cable_lengths(model, q, l);
        if (!cs_structure_matrix(model, q, structure)) break;
        for (int i = 0; i < n; ++i) {
            l[i] -= lengths[i];
            cost += l[i] * l[i];
        }
        if (cost < best_cost) {
            best_cost = cost;
            memcpy(best, q, sizeof best);
        }
        cs_matvec(structure, l, 6, n, step);
        for (int r = 0; r < 6; ++r)
            for (int c = 0; c < 6; ++c) {
                double dot = 0.0;
                for (int i = 0; i < n; ++i) dot += structure[n * r + i] * structure[n * c + i];
                normal[6 * r + c] = dot;
            }
        if (!cs_solve(6, normal, step, 1)) break;
        double largest = 0.0, size = 0.0;
        for (int j = 0; j < 6; ++j) {
            q[j] += step[j];
            largest = fmax(largest, fabs(step[j]));
            size = fmax(size, fabs(q[j]));
        }
        if (largest <= CS_STATIONARY_STEP_RTOL * (1.0 + size) && cs_all_finite(q, 6)
            && fabs(cos(q[4])) >= CS_EULER_SINGULARITY_COS)
            return CS_OK;
    }
    memcpy(q, best, sizeof best);
    return CS_MEASUREMENT_FAILED;
}
