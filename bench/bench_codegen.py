"""Compiled batches and the C closed loop, against their baselines in the same run.

(a) M, c, K (n = 6, default robot geometry) and Y at N = 10,000 states:
    * generated: the NumPy batch functions of cablesim.generated (the pure path);
    * compiled: the same kernels in C (cablesim.native.compiled, one call for the batch);
    * robot.method(Q): the public API (``robot.mass_matrix(Q)``, ...), which checks its
      inputs and runs the compiled kernels;
    * lambdify: ``sympy.lambdify(..., modules="numpy", cse=True)`` (bench_dynamics);
    * SymEngine-LLVM: ``symengine.Lambdify(args, exprs, backend="llvm", cse=True)`` of the
      same expressions, called with its natural input, one (N, args) array stacked
      beforehand (the stacking is not timed; K's one-cable column runs over N·n rows and
      is laid out as (N, 6, n), which is timed, since that is the result asked for).
    All five are checked to agree before they are timed. Target: compiled and the public
    methods ≤ SymEngine-LLVM.
(b) The one-off costs: building the C library, compiling SymEngine's LLVM code.
(c) The paper's adaptive closed loop for 10 s: examples/c against the fast engine.
"""

from __future__ import annotations

import re
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import symengine as se

from bench.bench_dynamics import BATCH, SEED, _agree, _lambdified, _stack, _us
from bench.timing import median_seconds, table
from cablesim import load, load_robot
from cablesim.control.laws import make_controller
from cablesim.generated import dynamics as gen
from cablesim.native import compiled
from cablesim.sim.simulator import simulate
from derive import model

ROOT = Path(__file__).resolve().parent.parent
TARGET = 1.0  # compiled / SymEngine-LLVM


def _symengine():
    """(seconds to compile, {quantity: Lambdify}) of SymEngine's LLVM backend."""
    q, qd, qdd, rho = list(model.q), list(model.qd), list(model.qdd), list(model.rho)
    g = model.generalised
    exprs = {
        "M": ([*q, *rho], g.mass_matrix),
        "c": ([*q, *qd, *rho], g.coriolis_vector),
        "K": ([*q, *model.anchor_platform, *model.anchor_base], g.structure_column),
        "Y": ([*q, *qd, *qdd, model.gravity], model.regressor),
    }
    start = time.perf_counter()
    functions = {k: se.Lambdify(args, list(e), backend="llvm", cse=True) for k, (args, e) in exprs.items()}
    return time.perf_counter() - start, functions


def _c_build_seconds() -> float:
    compiler = compiled.find_compiler()
    assert compiler is not None, "the compiled batches need a C compiler"
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        compiled.build(compiler, Path(out))
        return time.perf_counter() - start


def _closed_loop() -> list[list[str]]:
    """Rows of the closed-loop table: examples/c and the simulator running the same sampled
    loop (rate_hz = 1000), 10 s each."""
    with tempfile.TemporaryDirectory() as out:
        subprocess.run(["make", "-C", str(ROOT / "examples" / "c"), f"BUILD={out}"], check=True,
                       capture_output=True)
        c_times = []
        for _ in range(5):
            run = subprocess.run([f"{out}/closed_loop", f"{out}/loop.csv"], check=True, capture_output=True,
                                 text=True)
            c_times.append(float(re.search(r"in ([\d.]+) ms", run.stderr).group(1)) / 1e3)  # type: ignore[union-attr]
    cfg = load()
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains, rate_hz=1000.0)
    simulate(cfg.robot, law, cfg.trajectory, duration=0.01)  # build (or load) the library first
    fast = sorted(simulate(cfg.robot, law, cfg.trajectory).wall_time_s for _ in range(3))[1]
    c = sorted(c_times)[len(c_times) // 2]
    steps = round(cfg.trajectory.duration / 1e-3)
    return [["C (examples/c)", f"{c * 1e3:.0f}", f"{c / steps * 1e6:.1f}", f"{c / fast:.2f}"],
            ["cablesim.sim.simulator (C, called from Python)", f"{fast * 1e3:.0f}",
             f"{fast / steps * 1e6:.1f}",
             "1.00"]]


def run() -> str:
    rng = np.random.default_rng(SEED)
    robot = load_robot()
    a, b = robot.platform_anchors, robot.base_anchors
    n = a.shape[0]
    params = robot.params.copy()
    params[4:] = [0.05, -0.03, 0.02]  # non-zero products of inertia, so no term is free
    gravity = robot.gravity
    q = np.array([0.1, -0.05, 1.0, 0.05, -0.08, 0.1]) + 0.1 * rng.normal(size=(BATCH, 6))
    qd, qdd = rng.normal(size=(BATCH, 6)), rng.normal(size=(BATCH, 6))
    c_build = _c_build_seconds()
    se_compile, symengine = _symengine()
    _, flat = _lambdified()

    params_rows = np.tile(params, (BATCH, 1))
    se_inputs = {
        "M": np.hstack([q, params_rows]),
        "c": np.hstack([q, qd, params_rows]),
        "K": np.hstack([np.repeat(q, n, axis=0), np.tile(np.hstack([a, b]), (BATCH, 1))]),
        "Y": np.hstack([q, qd, qdd, np.full((BATCH, 1), gravity)]),
    }
    q_cable = [x[:, None] for x in q.T]
    c_mass, c_coriolis, c_structure, c_regressor = (
        compiled.batch("dynamics", name)
        for name in ("mass_matrix", "coriolis_vector", "structure_matrix", "regressor"))
    cases = [
        ("M", lambda: gen.mass_matrix_batch(q, params), lambda: c_mass(q, params),
         lambda: _stack(flat["M"](*q.T, *params), (6, 6), (BATCH,)),
         lambda: symengine["M"](se_inputs["M"]).reshape(BATCH, 6, 6), lambda: robot.mass_matrix(q, params)),
        ("c", lambda: gen.coriolis_vector_batch(q, qd, params), lambda: c_coriolis(q, qd, params),
         lambda: _stack(flat["c"](*q.T, *qd.T, *params), (6,), (BATCH,)),
         lambda: symengine["c"](se_inputs["c"]), lambda: robot.coriolis_vector(q, qd, params)),
        (f"K (n = {n})", lambda: gen.structure_matrix_batch(q, a, b), lambda: c_structure(q, a, b),
         lambda: np.stack(np.broadcast_arrays(*flat["K"](*q_cable, *a.T, *b.T)), axis=1),
         lambda: symengine["K"](se_inputs["K"]).reshape(BATCH, n, 6).transpose(0, 2, 1).copy(),
         lambda: robot.structure_matrix(q)),
        ("Y", lambda: gen.regressor_batch(q, qd, qdd, gravity), lambda: c_regressor(q, qd, qdd, gravity),
         lambda: _stack(flat["Y"](*q.T, *qd.T, *qdd.T, gravity), (6, 7), (BATCH,)),
         lambda: symengine["Y"](se_inputs["Y"]).reshape(BATCH, 6, 7), lambda: robot.regressor(q, qd, qdd)),
    ]
    rows = []
    for name, *fns in cases:
        _agree(f"{name} batch", *(f() for f in fns))
        t_gen, t_c, t_lam, t_se, t_api = (median_seconds(f) for f in fns)
        met = max(t_c, t_api) / t_se <= TARGET
        rows.append([name, _us(t_gen), _us(t_c), _us(t_api), _us(t_lam), _us(t_se), f"{t_c / t_se:.2f}",
                     f"{t_api / t_se:.2f}", f"{t_c / t_lam:.2f}", f"{t_gen / t_lam:.2f}",
                     f"C and robot/SymEngine ≤ {TARGET}", "yes" if met else "NO"])
    headers = ["quantity", "generated NumPy (µs)", "compiled C (µs)", "robot.method(Q) (µs)", "lambdify (µs)",
               "SymEngine-LLVM (µs)", "C/SymEngine", "robot/SymEngine", "C/lambdify", "NumPy/lambdify",
               "target", "met"]
    one_off = table(["one-off cost", "s"], [["build the C library (cc, all 17 kernels)", f"{c_build:.2f}"],
                                           ["SymEngine-LLVM compile of M, c, K, Y", f"{se_compile:.2f}"]])
    loop = table(["10 s adaptive closed loop (default robot, RK4 at 1 kHz)", "ms", "µs per step",
                  "vs fast engine"], _closed_loop())
    return (f"## Compiled batches (N = {BATCH:,}) and the C closed loop\n\nMedian time per call, all in "
            "this process.\n\n" + table(headers, rows) + "\n" + one_off + "\n" + loop)


if __name__ == "__main__":
    print(run())
