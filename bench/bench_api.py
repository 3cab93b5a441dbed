"""The public API's overhead (issue 13): each single-state method of CableRobot, checks
included, against ``sympy.lambdify(cse=True)`` of the same quantity; distribute_tensions
against the bare solve; ``import cablesim`` in a new process against a bare interpreter.
All measured in the same run."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

import cablesim
from bench.bench_dynamics import _lambdified
from bench.timing import median_seconds, table

METHOD_TARGET = 1.0  # public method / lambdify, one state
EXACT_TARGET = 2.0  # distribute_tensions("exact") / np.linalg.solve
CLOSED_FORM_TARGET_US = 20.0
QP_TARGET_US = 25.0
IMPORT_TARGET_S = 0.25


def _import_seconds(code: str) -> float:
    return median_seconds(lambda: subprocess.run([sys.executable, "-c", code], check=True),
                          repeat=7, min_time=0)


def run() -> str:
    robot = cablesim.load_robot()
    rng = np.random.default_rng(3)
    q = np.array([0.1, -0.05, 1.0, 0.05, -0.08, 0.1])
    qd, qdd = rng.normal(size=6), rng.normal(size=6)
    rho = robot.params
    a, b = robot.platform_anchors, robot.base_anchors
    single, _ = _lambdified()
    # The lambdified K is one cable's column: n calls make the matrix, as the method does.
    methods = [
        ("mass_matrix(q)", lambda: robot.mass_matrix(q), lambda: single["M"](*q, *rho)),
        ("coriolis_vector(q, qd)", lambda: robot.coriolis_vector(q, qd),
         lambda: single["c"](*q, *qd, *rho)),
        ("structure_matrix(q)", lambda: robot.structure_matrix(q),
         lambda: [single["K"](*q, *a[i], *b[i]) for i in range(robot.n_cables)]),
        ("regressor(q, qd, qdd)", lambda: robot.regressor(q, qd, qdd),
         lambda: single["Y"](*q, *qd, *qdd, robot.gravity)),
    ]
    rows = []
    for name, public, baseline in methods:
        ours, theirs = median_seconds(public), median_seconds(baseline)
        ratio = ours / theirs
        rows.append([name, f"{1e6 * ours:.1f}", f"{1e6 * theirs:.1f}", f"{ratio:.2f}",
                     f"≤ {METHOD_TARGET}, {'met' if ratio <= METHOD_TARGET else 'not met'}"])
    api = table(["method (one state)", "µs, checks included", "lambdify µs", "ratio", "target"], rows)

    K6, w6 = robot.structure_matrix(q), robot.gravity_vector(q)
    robot8 = cablesim.load_robot("suspended8")
    q8 = np.array([0.2, -0.1, 1.5, 0.0, 0.05, 0.0])
    K8, w8 = robot8.structure_matrix(q8), robot8.gravity_vector(q8)
    exact = median_seconds(lambda: cablesim.distribute_tensions(K6, w6, 0.0, 1000.0, method="exact"))
    lower6, upper6 = np.linspace(1.0, 6.0, 6), np.linspace(900.0, 1000.0, 6)  # a limit per cable
    exact_arrays = median_seconds(
        lambda: cablesim.distribute_tensions(K6, w6, lower6, upper6, method="exact"))
    solve = median_seconds(lambda: np.linalg.solve(K6, w6))
    closed = median_seconds(lambda: cablesim.distribute_tensions(K8, w8, 2.0, 500.0, method="closed-form"))
    qp = median_seconds(lambda: cablesim.distribute_tensions(K8, w8, 2.0, 500.0, method="qp"))
    tension_rows = [
        [what, f"{1e6 * seconds:.1f}", f"np.linalg.solve {1e6 * solve:.1f}", f"{seconds / solve:.2f}×",
         f"≤ {EXACT_TARGET}×, {'met' if seconds / solve <= EXACT_TARGET else 'not met'}"]
        for what, seconds in (("exact (n = 6), limits as numbers", exact),
                              ("exact (n = 6), a limit per cable (arrays)", exact_arrays))
    ] + [
        ["closed-form (n = 8)", f"{1e6 * closed:.1f}", "", "",
         f"≤ {CLOSED_FORM_TARGET_US} µs, {'met' if 1e6 * closed <= CLOSED_FORM_TARGET_US else 'not met'}"],
        ["qp (n = 8)", f"{1e6 * qp:.1f}", "", "",
         f"≤ {QP_TARGET_US} µs, {'met' if 1e6 * qp <= QP_TARGET_US else 'not met'}"],
    ]
    tensions = table(["distribute_tensions", "µs", "baseline µs", "ratio", "target"], tension_rows)

    bare, ours_import = _import_seconds("pass"), _import_seconds("import cablesim")
    net = ours_import - bare
    imports = table(["new process", "median s", "target"], [
        ["python -c pass", f"{bare:.3f}", ""],
        ["python -c 'import cablesim'", f"{ours_import:.3f}", ""],
        ["import cablesim alone", f"{net:.3f}",
         f"< {IMPORT_TARGET_S} s, {'met' if net < IMPORT_TARGET_S else 'not met'}"],
    ])
    return ("## Public API overhead\n\nMedians in one run; lambdify is "
            "`sympy.lambdify(..., cse=True)` of the same expressions.\n\n" + api + "\n" + tensions
            + "\n" + imports)
