/* One cable between its platform anchor A and its base point B at rest: Irvine's elastic
 * catenary (H. M. Irvine, Cable Structures, MIT Press 1981, §2.2) and, for w = 0, the
 * elastic line (docs/cables.md, "The equations"). This file is the law; cablesim's Python
 * calls it (cablesim/model/cables.py) and tests/catenary_reference.py is the
 * independent Python reference the tests hold it to.
 *
 * In the cable's vertical plane A is the origin, x horizontal towards B, z up, B at (h, v).
 * (H, V) is the force the support at B exerts on the cable, W = w L0 its weight:
 *   h = H L0/EA + (H/w) [asinh(V/H) − asinh((V − W)/H)]
 *   v = (V L0 − W L0/2)/EA + (1/w) [√(H² + V²) − √(H² + (V − W)²)]
 * with both differences evaluated without cancellation (asinh a − asinh b =
 * asinh(a√(1+b²) − b√(1+a²)), √p − √r = (p − r)/(√p + √r)), so that w → 0 is the elastic
 * line to rounding and a vertical span is the limit of the same expressions. */
#include <math.h>

#include "internal.h"

/* asinh(s)/s, 1 at s = 0. */
static double asinhc(double s)
{
    return fabs(s) < 1e-4 ? 1.0 - s * s / 6.0 + 0.075 * s * s * s * s : asinh(s) / s;
}

/* (asinh(V/H) − asinh((V − W)/H))/w without cancellation; L0/√(H² + V²) at w = 0; infinite
 * for a vertical cable folded over (H = 0 with V and V − W of opposite signs). */
static double asinh_term(double H, double V, double L0, double w)
{
    const double W = w * L0, VA = V - W;
    if (V * VA > 0 || W == 0) {
        const double tA = hypot(H, VA), tB = hypot(H, V);
        if (W == 0) return tB > 0 ? L0 / tB : INFINITY;
        const double D = V * tA + VA * tB;
        return L0 * (2 * V - W) / D * asinhc(W * (2 * V - W) / D);
    }
    if (H <= 0) return INFINITY;
    return (asinh(V / H) - asinh(VA / H)) / w;
}

void cs_catenary_span(double H, double V, double L0, double ea, double w, double span[2])
{
    const double W = w * L0, tA = hypot(H, V - W), tB = hypot(H, V);
    span[0] = H * (L0 / ea + asinh_term(H, V, L0, w));
    span[1] = (V * L0 - 0.5 * W * L0) / ea + (tA + tB > 0 ? L0 * (2 * V - W) / (tA + tB) : 0.0);
}

int cs_catenary_flexibility(double H, double V, double L0, double ea, double w, double flexibility[4])
{
    const double W = w * L0, tA = hypot(H, V - W), tB = hypot(H, V);
    if (!(tA > 0 && tB > 0)) return CS_STATICS_BAD_INPUT;  /* no tension at an end: undefined */
    const double g = L0 * (tB - V * (2 * V - W) / (tA + tB)) / (tA * tB); /* (V/τ_B − (V − W)/τ_A)/w */
    const double off = -H * L0 * (2 * V - W) / ((tA + tB) * tA * tB);
    flexibility[0] = L0 / ea + asinh_term(H, V, L0, w) - g;
    flexibility[1] = flexibility[2] = off;
    flexibility[3] = L0 / ea + g;
    return CS_STATICS_OK;
}

/* The span error |(h, v)(H, V) − (h, v)| and its components. */
static double span_error(double H, double V, double L0, double ea, double w, double h, double v, double r[2])
{
    double span[2];
    cs_catenary_span(H, V, L0, ea, w, span);
    r[0] = span[0] - h;
    r[1] = span[1] - v;
    return hypot(r[0], r[1]);
}

/* Newton from (H, V) with the flexibility as Jacobian, H kept positive (a step that would
 * make it negative is cut to halve it), each step halved until the span error falls.
 * 1 with force = (H, V) within tolerance, or a stall within 10³ tolerance (rounding);
 * 0 if it fails. *used counts the steps taken. */
static int newton(double h, double v, double L0, double ea, double w, double H, double V, double tolerance,
                  double force[2], int64_t *used)
{
    double r[2];
    double norm = span_error(H, V, L0, ea, w, h, v, r);
    for (int iteration = 1; iteration <= CS_CATENARY_MAX_ITERATIONS; ++iteration) {
        *used += 1;
        if (norm <= tolerance) {
            *used -= 1;  /* converged before this step */
            force[0] = H;
            force[1] = V;
            return 1;
        }
        double f[4];
        if (!isfinite(norm) || cs_catenary_flexibility(H, V, L0, ea, w, f) != CS_STATICS_OK) return 0;
        const double det = f[0] * f[3] - f[1] * f[1];
        if (!(isfinite(det) && det > 0)) return 0;
        const double dH = -(f[3] * r[0] - f[1] * r[1]) / det, dV = -(f[0] * r[1] - f[1] * r[0]) / det;
        double step = H + dH > 0 ? 1.0 : 0.5 * H / -dH;
        int lowered = 0;
        for (; step > 1e-12; step *= 0.5) {
            double trial[2];
            const double next = span_error(H + step * dH, V + step * dV, L0, ea, w, h, v, trial);
            if (next < norm) {
                H += step * dH;
                V += step * dV;
                r[0] = trial[0];
                r[1] = trial[1];
                norm = next;
                lowered = 1;
                break;
            }
        }
        if (!lowered) {  /* no step lowers the error: accept it at rounding level */
            force[0] = H;
            force[1] = V;
            return norm <= 1e3 * tolerance;
        }
    }
    force[0] = H;
    force[1] = V;
    return norm <= tolerance;
}

int cs_catenary_solve(double h, double v, double L0, double ea, double w, const double *start,
                      double force[2], int64_t *iterations)
{
    *iterations = 0;
    if (!(h >= 0 && L0 > 0 && ea > 0 && w > 0) || !isfinite(h) || !isfinite(v) || !isfinite(L0)
        || !isfinite(ea) || !isfinite(w))
        return CS_STATICS_BAD_INPUT;
    const double W = w * L0;
    if (h == 0) {  /* vertical: in closed form, the cable hanging from the upper end */
        const double V = ea * (v > 0 ? v - L0 : v + L0) / L0 + 0.5 * W;
        if (v > 0 ? !(V - W > 0) : !(V < 0)) return CS_STATICS_FOLDED;
        force[0] = 0.0;
        force[1] = V;
        return CS_STATICS_OK;
    }
    const double chord = hypot(h, v), tolerance = CS_CATENARY_SPAN_RTOL * (chord + L0);
    /* The starts: a neighbouring solution if given, the straight elastic line if it is
     * stretched (half the weight at each end), Peyrot and Goulois' catenary estimate (J.
     * Struct. Div. ASCE 105, 1979). */
    double starts[3][2];
    int count = 0;
    if (start && isfinite(start[0]) && isfinite(start[1])) {
        starts[count][0] = start[0];
        starts[count++][1] = start[1];
    }
    if (chord > L0) {
        const double t = ea * (chord - L0) / L0;
        starts[count][0] = t * h / chord;
        starts[count++][1] = t * v / chord + 0.5 * W;
    }
    double lambda = L0 * L0 <= chord * chord ? 0.2 : sqrt(3.0 * ((L0 * L0 - v * v) / (h * h) - 1.0));
    lambda = fmax(lambda, 1e-6);
    starts[count][0] = fabs(w * h / (2 * lambda));
    starts[count++][1] = 0.5 * w * (v / tanh(lambda) + L0);  /* coth: finite where cosh overflows */
    for (int k = 0; k < count; ++k) {
        const double H = fmax(starts[k][0], 1e-12 * (fabs(starts[k][1]) + W));
        if (newton(h, v, L0, ea, w, H, starts[k][1], tolerance, force, iterations)) return CS_STATICS_OK;
    }
    return CS_STATICS_UNSOLVED;
}

int cs_solve_cable_end(double ea, double w, const double a[3], const double b[3], double L0,
                       const double *start, cs_cable_end *end)
{
    const double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double length = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(L0 > 0 && ea > 0 && w >= 0 && length > 0) || !isfinite(L0) || !isfinite(length))
        return CS_STATICS_BAD_INPUT;
    end->iterations = 0;
    if (w == 0) {  /* the elastic line, along the chord e, pulling only while stretched */
        const int stretched = length > L0;
        const double t = stretched ? ea * (length - L0) / L0 : 0.0, k = stretched ? ea / L0 : 0.0;
        for (int i = 0; i < 3; ++i) {
            const double e = d[i] / length;
            end->direction[i] = e;
            end->direction_base[i] = -e;
            end->force[i] = t * e;
            for (int j = 0; j < 3; ++j) {
                const double ej = d[j] / length;
                end->stiffness[3 * i + j] = k * e * ej + (t / length) * ((i == j) - e * ej);
            }
        }
        end->tension_platform = end->tension_base = t;
        end->axial = k;
        end->horizontal = end->vertical = NAN;
        for (int i = 0; i < 4; ++i) end->flexibility[i] = NAN;
        return CS_STATICS_OK;
    }
    const double h = hypot(d[0], d[1]), v = d[2];
    const double hh[3] = {h > 0 ? d[0] / h : 1.0, h > 0 ? d[1] / h : 0.0, 0.0};
    double force[2];
    const int status = cs_catenary_solve(h, v, L0, ea, w, start, force, &end->iterations);
    if (status != CS_STATICS_OK) return status;
    const double H = force[0], V = force[1], VA = V - w * L0;
    const double tA = hypot(H, VA), tB = hypot(H, V);
    double *f = end->flexibility;
    if (cs_catenary_flexibility(H, V, L0, ea, w, f) != CS_STATICS_OK) return CS_STATICS_UNSOLVED;
    const double det = f[0] * f[3] - f[1] * f[2];
    const double G[4] = {f[3] / det, -f[1] / det, -f[2] / det, f[0] / det}; /* the in-plane stiffness */
    /* Across the plane the cable turns about B like a string of tension H over h. */
    const double lateral = h > 0 ? H / h : 1.0 / f[0];
    const double plane[3][2] = {{hh[0], 0.0}, {hh[1], 0.0}, {0.0, 1.0}};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double s = 0.0;
            for (int p = 0; p < 2; ++p)
                for (int r = 0; r < 2; ++r) s += plane[i][p] * G[2 * p + r] * plane[j][r];
            const double across = (i == j && i < 2) - hh[i] * hh[j];
            end->stiffness[3 * i + j] = s + lateral * across;
        }
    for (int i = 0; i < 3; ++i)
        for (int j = i + 1; j < 3; ++j)
            end->stiffness[3 * i + j] = end->stiffness[3 * j + i] =
                0.5 * (end->stiffness[3 * i + j] + end->stiffness[3 * j + i]);
    for (int i = 0; i < 3; ++i) {
        end->force[i] = H * hh[i] + (i == 2 ? VA : 0.0);
        end->direction[i] = end->force[i] / tA;
        end->direction_base[i] = -(H * hh[i] + (i == 2 ? V : 0.0)) / tB;
    }
    double axial = 0.0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            axial += end->direction[i] * end->stiffness[3 * i + j] * end->direction[j];
    end->tension_platform = tA;
    end->tension_base = tB;
    end->axial = axial;
    end->horizontal = H;
    end->vertical = V;
    return CS_STATICS_OK;
}

/* The Jacobian (3 × 3, row-major) of F(H, V, L0) = (Irvine's span − (h, v), τ_A − t). */
static int wound_jacobian(double H, double V, double L0, double ea, double w, double jacobian[9])
{
    const double VA = V - w * L0, tA = hypot(H, VA);
    double f[4];
    if (cs_catenary_flexibility(H, V, L0, ea, w, f) != CS_STATICS_OK) return 0;
    const double rows[9] = {f[0], f[1], H / ea + H / tA,
                            f[2], f[3], VA / ea + VA / tA,
                            H / tA, VA / tA, -w * VA / tA};
    for (int i = 0; i < 9; ++i) jacobian[i] = rows[i];
    return 1;
}

/* (H, V, L0) of the catenary (w > 0) spanning (h, v) with tension t at A: Newton on F = 0 from
 * the line stretched by its mean tension t + w v/2 (the cable's weight over the rise adds to
 * the tension towards B: from t alone, a hanging cable heavier than its load starts folded,
 * with no catenary to solve); the first solve's branch is the taut one. */
static int wound_catenary(double ea, double w, double h, double v, double tension, double x[3])
{
    const double chord = hypot(h, v);
    double length = chord * ea / (ea + fmax(tension + 0.5 * w * v, 0.0)), force[2];
    int64_t iterations;
    if (cs_catenary_solve(h, v, length, ea, w, NULL, force, &iterations) != CS_STATICS_OK)
        return CS_STATICS_UNSOLVED;
    double H = force[0], V = force[1];
    const double tolerance = CS_CATENARY_SPAN_RTOL * (chord + length);
    for (int iteration = 0; iteration < CS_CATENARY_MAX_ITERATIONS; ++iteration) {
        const double W = w * length, tA = hypot(H, V - W);
        double span[2], jacobian[9];
        cs_catenary_span(H, V, length, ea, w, span);
        double r[3] = {span[0] - h, span[1] - v, tA - tension};
        if (fabs(r[0]) + fabs(r[1]) <= tolerance && fabs(r[2]) <= CS_CATENARY_SPAN_RTOL * (tension + W)) {
            x[0] = H;
            x[1] = V;
            x[2] = length;
            return CS_STATICS_OK;
        }
        if (!wound_jacobian(H, V, length, ea, w, jacobian)) return CS_STATICS_UNSOLVED;
        for (int i = 0; i < 3; ++i) r[i] = -r[i];
        if (!cs_solve(3, jacobian, r, 1)) return CS_STATICS_UNSOLVED;
        double step = 1.0;
        while ((H + step * r[0] < 0 || length + step * r[2] <= 0) && step > 1e-12) step *= 0.5;
        H = h == 0 ? 0.0 : H + step * r[0];
        V += step * r[1];
        length += step * r[2];
    }
    return CS_STATICS_UNSOLVED;
}

int cs_unstretched_length(double ea, double w, const double a[3], const double b[3], double tension,
                          double *L0)
{
    return cs_wound_length(ea, w, a, NULL, b, tension, L0, NULL, NULL);
}

int cs_wound_length(double ea, double w, const double a[3], const double a_rate[3], const double b[3],
                    double tension, double *L0, double *L0_rate, double *tension_base)
{
    const double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double chord = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(isfinite(tension) && tension >= 0 && ea > 0 && w >= 0 && chord > 0) || !isfinite(chord))
        return CS_STATICS_BAD_INPUT;
    const double h = hypot(d[0], d[1]), v = d[2];
    /* how fast the span closes as A moves (B fixed): l̇, ḣ, v̇ */
    const double rate[3] = {a_rate ? -(d[0] * a_rate[0] + d[1] * a_rate[1] + d[2] * a_rate[2]) / chord : 0.0,
                            a_rate && h > 0 ? -(d[0] * a_rate[0] + d[1] * a_rate[1]) / h : 0.0,
                            a_rate ? -a_rate[2] : 0.0};
    if (w == 0) {
        *L0 = chord * ea / (ea + tension);
        if (L0_rate) *L0_rate = rate[0] * ea / (ea + tension);
        if (tension_base) *tension_base = tension;
        return CS_STATICS_OK;
    }
    double x[3], jacobian[9];
    const int status = wound_catenary(ea, w, h, v, tension, x);
    if (status != CS_STATICS_OK) return status;
    *L0 = x[2];
    if (tension_base) *tension_base = hypot(x[0], x[1]);
    if (L0_rate) {  /* F(H, V, L0) = (h, v, t) held as the span moves: J d(H, V, L0) = d(h, v, 0) */
        double change[3] = {rate[1], rate[2], 0.0};
        if (!wound_jacobian(x[0], x[1], x[2], ea, w, jacobian) || !cs_solve(3, jacobian, change, 1))
            return CS_STATICS_UNSOLVED;
        *L0_rate = change[2];
    }
    return CS_STATICS_OK;
}
