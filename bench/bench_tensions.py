"""Time per call of the tension distribution methods against straightforward SciPy baselines.

Random feasible problems with n = 8 cables (n = 6 for "exact"): the closed form against one
``scipy.optimize.linprog`` call that finds admissible tensions, the QP against
``scipy.optimize.minimize(method="SLSQP")`` on the same QP, the exact solve against
``numpy.linalg.solve``. Then every method for n > 6, in Python and in C (``cs_distribute``
through ctypes, whose call overhead the C times include), against one direct call of the
solver its problem is made for: DAQP for the QPs, HiGHS (``linprog``) for the linear
programs; and a 10 s closed loop of suspended8 with each method the C loop runs, against
its own closed-form run. Each time is the median of 7 repeats (``bench.timing``), each
repeat sized to take at least 0.1 s.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.optimize import linprog, minimize

from bench.timing import median_seconds, table
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.native import calls, structs
from cablesim.sim.simulator import simulate
from cablesim.tensions.distribute import METHODS, distribute_tensions, distribute_tensions_batch

N_CABLES = 8
N_PROBLEMS = 64
REPEATS = 7
REPEAT_SECONDS = 0.1
BATCH_POSES = 10_000
TARGET_US = {"closed-form": 50.0, "qp": 200.0}
C_TARGET_US = {"min-2-norm": 20.0, "min-inf-norm": 20.0}  # issue 20
LOOP_ROBOT = "suspended8"
LOOP_TARGET_RATIO = 2.0  # a 10 s closed loop with any method, against closed-form's

Problem = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def random_feasible_problems(
    rng: np.random.Generator, n: int, count: int, near_bounds: bool = False
) -> list[Problem]:
    """Random K and the wrench of tensions drawn inside random bounds.

    With ``near_bounds``, about half the tensions lie within 1 % of a bound, so that the
    closed form has to fix cables.
    """
    problems = []
    for _ in range(count):
        K = rng.normal(size=(6, n))
        lower, upper = rng.uniform(1.0, 10.0, n), rng.uniform(150.0, 300.0, n)
        fraction = rng.uniform(0.05, 0.95, n)
        if near_bounds:
            fraction = np.where(rng.random(n) < 0.5, rng.choice([0.01, 0.99], n), fraction)
        u = lower + (upper - lower) * fraction
        problems.append((K, K @ u, lower, upper))
    return problems


def microseconds_per_call(solve: Callable[[Problem], object], problems: list[Problem]) -> float:
    """Median over repeats of the time of one call, cycling through ``problems``."""

    def run_all() -> None:
        for problem in problems:
            solve(problem)

    seconds = median_seconds(run_all, repeat=REPEATS, min_time=REPEAT_SECONDS)
    return seconds / len(problems) * 1e6


def linprog_tensions(problem: Problem) -> np.ndarray:
    K, wrench, lower, upper = problem
    result = linprog(
        np.zeros(K.shape[1]),
        A_eq=K,
        b_eq=wrench,
        bounds=np.column_stack([lower, upper]),
        method="highs",
    )
    return np.asarray(result.x)


def slsqp_tensions(problem: Problem) -> np.ndarray:
    K, wrench, lower, upper = problem
    middle = 0.5 * (lower + upper)
    result = minimize(
        lambda u: float(np.sum((u - middle) ** 2)),
        middle,
        jac=lambda u: 2.0 * (u - middle),
        method="SLSQP",
        bounds=np.column_stack([lower, upper]),
        constraints={"type": "eq", "fun": lambda u: K @ u - wrench, "jac": lambda u: K},
    )
    return np.asarray(result.x)


def daqp_tensions(problem: Problem, target: np.ndarray | None = None) -> np.ndarray:
    """One direct DAQP call: the tensions nearest ``target`` (default 0, the minimum 2-norm)."""
    import daqp

    K, wrench, lower, upper = problem
    n = K.shape[1]
    sense = np.zeros(n + 6, dtype=np.intc)
    sense[n:] = 5  # DAQP's equality flag
    u, *_ = daqp.solve(np.eye(n), -(np.zeros(n) if target is None else target), np.array(K),
                       np.concatenate((upper, wrench)), np.concatenate((lower, wrench)), sense)
    return np.asarray(u)


def linprog_norm(problem: Problem, largest: bool) -> np.ndarray:
    """One HiGHS call of the 1-norm (least total) or the ∞-norm (least largest) program."""
    K, wrench, lower, upper = problem
    n = K.shape[1]
    if not largest:
        return np.asarray(linprog(np.ones(n), A_eq=K, b_eq=wrench, bounds=np.column_stack([lower, upper]),
                                  method="highs").x)
    cost = np.zeros(n + 1)
    cost[n] = 1.0
    fit = linprog(cost, A_ub=np.hstack((np.eye(n), -np.ones((n, 1)))), b_ub=np.zeros(n),
                  A_eq=np.hstack((K, np.zeros((6, 1)))), b_eq=wrench,
                  bounds=[*zip(lower, upper, strict=True), (None, None)], method="highs")
    return np.asarray(fit.x[:n])


BASELINES: dict[str, tuple[str, Callable[[Problem], object]]] = {
    "closed-form": ("linprog (HiGHS), feasibility", linprog_tensions),
    "qp": ("DAQP, direct", lambda p: daqp_tensions(p, 0.5 * (p[2] + p[3]))),
    "min-2-norm": ("DAQP, direct", daqp_tensions),
    "min-1-norm": ("linprog (HiGHS)", lambda p: linprog_norm(p, largest=False)),
    "min-inf-norm": ("linprog (HiGHS)", lambda p: linprog_norm(p, largest=True)),
    "puncture": ("linprog (HiGHS), feasibility", linprog_tensions),
    "barycentre": ("linprog (HiGHS), feasibility", linprog_tensions),
}


def every_method(problems: list[Problem]) -> str:
    """Each method for n > 6 in Python and in C, against its solver called directly."""
    rows = []
    for name in METHODS:
        if name == "exact":
            continue
        python = microseconds_per_call(lambda p, name=name: distribute_tensions(*p, method=name), problems)
        in_c = (microseconds_per_call(lambda p, name=name: calls.distribute(name, *p), problems)
                if name in structs.METHODS else None)
        baseline_name, baseline = BASELINES[name]
        base = microseconds_per_call(baseline, problems)
        target = C_TARGET_US.get(name)
        c_cells = ["refused", ""] if in_c is None else [f"{in_c:.1f}", f"{base / in_c:.0f}×"]
        rows.append([name, f"{python:.1f}", f"{base / python:.1f}×", *c_cells,
                     f"{target:.0f}" if target else "",
                     "" if target is None else "yes" if in_c is not None and in_c <= target else "NO",
                     baseline_name, f"{base:.1f}"])
    return table(["method", "Python µs", "vs baseline", "C µs", "vs baseline", "C target µs", "met",
                  "baseline", "baseline µs"], rows)


def loop_per_method() -> str:
    """A 10 s adaptive run of LOOP_ROBOT with each method the C loop runs, interleaved."""
    cfg = robot_file.load(LOOP_ROBOT)
    names = [m for m in structs.METHODS if m != "exact"]
    runs = {m: cfg.robot.replace(tension_method=m) for m in names}
    law = {m: make_controller("adaptive", r, cfg.estimate, cfg.gains) for m, r in runs.items()}
    for m, robot in runs.items():
        simulate(robot, law[m], cfg.trajectory, duration=0.01)  # build or load the library
    seconds: dict[str, list[float]] = {m: [] for m in names}
    steps = round(cfg.trajectory.duration / 1e-3)
    for _ in range(REPEATS):
        for m, robot in runs.items():
            seconds[m].append(simulate(robot, law[m], cfg.trajectory, record="summary").wall_time_s)
    base = float(np.median(seconds["closed-form"]))
    rows = []
    for m in names:
        median = float(np.median(seconds[m]))
        rows.append([m, f"{median:.3f}", f"{1e6 * median / steps:.1f}", f"{median / base:.2f}",
                     "yes" if median <= LOOP_TARGET_RATIO * base else "NO"])
    return (f"10 s adaptive run of {LOOP_ROBOT} ({cfg.robot.n_cables} cables, 1 kHz RK4), each method:\n\n"
            + table(["method", "median (s)", "µs per step", f"vs closed-form (≤ {LOOP_TARGET_RATIO:g})",
                     "met"], rows))


def run() -> str:
    """Markdown table of microseconds per call, with ratios against the baselines."""
    rng = np.random.default_rng(0)
    problems = random_feasible_problems(rng, N_CABLES, N_PROBLEMS)
    square_problems = random_feasible_problems(rng, 6, N_PROBLEMS)

    def method(name: str) -> Callable[[Problem], object]:
        return lambda p: distribute_tensions(*p, method=name)

    closed_form = [distribute_tensions(*p, method="closed-form") for p in problems]
    qp = [distribute_tensions(*p, method="qp") for p in problems]
    slsqp_gap = max(
        float(np.max(np.abs(slsqp_tensions(p) - r.tensions)))
        for p, r in zip(problems, qp, strict=True)
    )
    # The most solves the closed form can need: a cable fixed on every round but the last.
    worst_case = [
        p
        for p in random_feasible_problems(rng, N_CABLES, 40 * N_PROBLEMS, near_bounds=True)
        if distribute_tensions(*p, method="closed-form").iterations == N_CABLES - 5
    ][:N_PROBLEMS]

    rows = [
        (
            f"closed-form, n = {N_CABLES}",
            microseconds_per_call(method("closed-form"), problems),
            "linprog (HiGHS)",
            microseconds_per_call(linprog_tensions, problems),
            "closed-form",
        ),
        (
            f"closed-form, n = {N_CABLES}, worst case ({N_CABLES - 5} solves)",
            microseconds_per_call(method("closed-form"), worst_case),
            "linprog (HiGHS)",
            microseconds_per_call(linprog_tensions, worst_case),
            "closed-form",
        ),
        (
            f"qp (DAQP), n = {N_CABLES}",
            microseconds_per_call(method("qp"), problems),
            "minimize SLSQP",
            microseconds_per_call(slsqp_tensions, problems),
            "qp",
        ),
        (
            "exact, n = 6",
            microseconds_per_call(method("exact"), square_problems),
            "numpy.linalg.solve",
            microseconds_per_call(lambda p: np.linalg.solve(p[0], p[1]), square_problems),
            "",
        ),
    ]

    batch_K = rng.normal(size=(BATCH_POSES, 6, N_CABLES))
    batch_u = rng.uniform(20.0, 130.0, size=(BATCH_POSES, N_CABLES))
    batch_wrench = np.einsum("kij,kj->ki", batch_K, batch_u)
    batch_seconds = median_seconds(
        lambda: distribute_tensions_batch(batch_K, batch_wrench, 5.0, 200.0), repeat=REPEATS, min_time=0.0
    )

    body = [
        [name, f"{ours:.1f}", f"{TARGET_US[key]:.0f}" if key else "", baseline_name, f"{baseline:.1f}",
         f"{baseline / ours:.1f}×"]
        for name, ours, baseline_name, baseline, key in rows
    ]
    lines = ["## Tension distribution", "",
             table(["method", "µs/call", "target µs", "baseline", "baseline µs/call", "speed-up"], body)]
    solves = np.bincount([r.iterations for r in closed_form], minlength=N_CABLES - 4)[1:]
    lines += [
        f"Batched closed-form, {BATCH_POSES} poses: "
        f"{batch_seconds * 1e6 / BATCH_POSES:.2f} µs per pose.",
        f"Closed-form solves per problem (1..{N_CABLES - 5}): {solves.tolist()}; "
        f"feasible {sum(r.feasible for r in closed_form)}/{len(problems)}, "
        f"qp feasible {sum(r.feasible for r in qp)}/{len(problems)}; "
        f"max |u_SLSQP - u_qp| = {slsqp_gap:.1e} N.",
        "", f"### Every method, n = {N_CABLES}", "", every_method(problems),
        "", "### Every method in the closed loop", "", loop_per_method(),
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
