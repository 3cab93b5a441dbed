"""Time per call of the tension distribution methods against straightforward SciPy baselines.

Random feasible problems with n = 8 cables (n = 6 for "exact"): the closed form against one
``scipy.optimize.linprog`` call that finds admissible tensions, the QP against
``scipy.optimize.minimize(method="SLSQP")`` on the same QP, the exact solve against
``numpy.linalg.solve``. Each time is the median of 7 repeats (``bench.timing``), each
repeat sized to take at least 0.1 s.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.optimize import linprog, minimize

from bench.timing import median_seconds, table
from cablesim.tensions.distribute import distribute_tensions, distribute_tensions_batch

N_CABLES = 8
N_PROBLEMS = 64
REPEATS = 7
REPEAT_SECONDS = 0.1
BATCH_POSES = 10_000
TARGET_US = {"closed-form": 50.0, "qp": 200.0}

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
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
