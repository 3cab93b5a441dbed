/* The statics of cables in C (catenary.c, statics.c) as a program, for the sanitizer test
 * (tests/native/test_statics_c.py): reads a robot hanging on its cables from stdin,
 *   n
 *   n lines: a (3, body) b (3, world) EA w L0
 *   mass centre (3) gravity
 *   q (6, the start)
 * finds its equilibrium cold and again warm from there (cs_equilibrium), evaluates the
 * statics there with the elastic part (cs_platform_statics) and winds each cable for its
 * tension at the platform (cs_unstretched_length), and the catenaries there as the plant on
 * winches that wind length sees them (cs_sagging_cables), and prints
 *   status iterations residual q (6)     (cold, then warm)
 *   L0 of each cable                     (the wound lengths back)
 *   τ_A of each cable, τ_B of each cable, the tangents' generalised force (6)
 * Exit status 0, or 1 on bad input. */
#include <stdio.h>

#include "cablesim.h"
#include "cablesim_loop.h"

int main(void)
{
    int n;
    if (scanf("%d", &n) != 1 || n < 1 || n > CS_MAX_CABLES) return 1;
    double a[3 * CS_MAX_CABLES], b[3 * CS_MAX_CABLES], ea[CS_MAX_CABLES], w[CS_MAX_CABLES], L0[CS_MAX_CABLES];
    for (int i = 0; i < n; ++i)
        if (scanf("%lf %lf %lf %lf %lf %lf %lf %lf %lf", a + 3 * i, a + 3 * i + 1, a + 3 * i + 2, b + 3 * i,
                  b + 3 * i + 1, b + 3 * i + 2, ea + i, w + i, L0 + i) != 9)
            return 1;
    cs_statics statics = {.robot = {.n = n, .platform_anchors = a, .base_anchors = b},
                          .axial_stiffness = ea, .weight_per_metre = w};
    double q[6];
    if (scanf("%lf %lf %lf %lf %lf", &statics.mass, statics.centre, statics.centre + 1, statics.centre + 2,
              &statics.robot.gravity) != 5)
        return 1;
    for (int j = 0; j < 6; ++j)
        if (scanf("%lf", q + j) != 1) return 1;

    cs_cable_end ends[CS_MAX_CABLES];
    double starts[2 * CS_MAX_CABLES];
    for (int pass = 0; pass < 2; ++pass) {  /* cold, then warm from the cold equilibrium */
        int64_t iterations, cable;
        double residual;
        const int status = cs_equilibrium(&statics, L0, pass ? starts : NULL, q, ends, &iterations, &residual,
                                          &cable);
        printf("%d %lld %.17g", status, (long long)iterations, residual);
        for (int j = 0; j < 6; ++j) printf(" %.17g", q[j]);
        printf("\n");
        for (int i = 0; i < n; ++i) {
            starts[2 * i] = ends[i].horizontal;
            starts[2 * i + 1] = ends[i].vertical;
        }
    }
    double wrench[6], stiffness[36], elastic[36];
    int64_t cable;
    if (cs_platform_statics(&statics, q, L0, starts, ends, wrench, stiffness, elastic, &cable)
        != CS_STATICS_OK)
        return 1;
    double R[9];
    cablesim_kinematics_rotation_matrix(q, R);
    for (int i = 0; i < n; ++i) {
        double anchor[3], length;
        for (int r = 0; r < 3; ++r)
            anchor[r] = q[r] + R[3 * r] * a[3 * i] + R[3 * r + 1] * a[3 * i + 1]
                        + R[3 * r + 2] * a[3 * i + 2];
        const double t = ends[i].tension_platform;
        if (cs_unstretched_length(ea[i], w[i], anchor, b + 3 * i, t, &length) != CS_STATICS_OK) length = -1.0;
        printf("%.17g%s", length, i + 1 < n ? " " : "\n");
    }
    const cs_plant plant = {.robot = statics.robot, .winches = {.control = CS_CONTROL_LENGTH,
                                                                .axial_stiffness = ea, .weight_per_metre = w}};
    double platform[CS_MAX_CABLES] = {0.0}, base[CS_MAX_CABLES] = {0.0}, sag[6];
    if (cs_sagging_cables(&plant, q, L0, NULL, platform, base, sag) != CS_OK) return 1;
    for (int i = 0; i < n; ++i) printf("%.17g ", platform[i]);
    for (int i = 0; i < n; ++i) printf("%.17g ", base[i]);
    for (int j = 0; j < 6; ++j) printf("%.17g%s", sag[j], j < 5 ? " " : "\n");
    return 0;
}
