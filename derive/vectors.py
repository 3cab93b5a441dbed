"""generated/test_vectors.json: seeded inputs and the SymPy value of every generated quantity.

Each value is the function's SymPy expression evaluated by mpmath from the inputs at 60
digits and printed to 30 significant digits, all of them correct, so any backend, and a
user's own port, can check itself against the derivation without SymPy. A value below
1e-30 of the function's largest output is an expression that cancels to zero (its digits
would be rounding noise) and is written as 0.0.
Inputs are decimals of at most 12 significant digits (JSON numbers that every machine
reads as the same double); outputs are decimal strings of 30 significant digits, flat in
row-major order of ``shape``. Cable functions get one case with 6 cables and one with 8.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence

import mpmath
import numpy as np
import sympy as sp

from derive.codegen.kernel import CABLES, PARAMS, SCALAR, Argument, Function
from derive.codegen.templating import SCRIPT

FILE_NAME = "test_vectors.json"
DIGITS = 30
# Working precision: 30 digits survive the cancellation in these expressions with a wide
# margin (tests/derive/test_vectors.py re-evaluates at twice it and compares every string).
WORKING_DIGITS = 60
INPUT_DIGITS = 12
SEED = 20240613
CASES = 3  # states per function; the first two with 6 cables, the last with 8
CABLE_COUNTS = (6, 6, 8)


class _Draws:
    """Seeded numbers that are the same on every machine.

    Only the generator's uniform doubles are taken from NumPy (PCG64 and its conversion to
    [0, 1) are bit-exact everywhere); every transformation of them runs in mpmath, and each
    input is rounded to INPUT_DIGITS significant digits. So no input passes through BLAS,
    SIMD transcendental functions or anything else whose last bit depends on the CPU.
    """

    def __init__(self, seed: int) -> None:
        self._rng = np.random.default_rng(seed)

    def uniform(self, low: float | mpmath.mpf, high: float | mpmath.mpf) -> mpmath.mpf:
        return mpmath.mpf(low) + (mpmath.mpf(high) - mpmath.mpf(low)) * mpmath.mpf(float(self._rng.random()))

    def normal(self) -> mpmath.mpf:
        """Box-Muller from two uniform draws."""
        u1 = 1 - mpmath.mpf(float(self._rng.random()))  # in (0, 1]: log is finite
        u2 = mpmath.mpf(float(self._rng.random()))
        return mpmath.sqrt(-2 * mpmath.log(u1)) * mpmath.cos(2 * mpmath.pi * u2)


def _decimal(value: mpmath.mpf) -> float:
    """value rounded to INPUT_DIGITS significant digits: a decimal every machine parses alike."""
    return float(mpmath.nstr(value, INPUT_DIGITS, min_fixed=-np.inf, max_fixed=np.inf))


# A reduced argument (of a motion pattern) -> the 6-DOF argument it restricts and the
# entries of one of its rows that it keeps.
Restrictions = Mapping[Argument, tuple[Argument, tuple[int, ...]]]


def _draw(a: Argument, draws: _Draws, n: int, restrictions: Restrictions) -> np.ndarray | float:
    """A plausible value: poses near the workspace, a physical platform, spread anchors; for
    a reduced argument, the entries it keeps of a plausible value of the 6-DOF one."""
    with mpmath.workdps(WORKING_DIGITS):
        if a in restrictions:
            full, kept = restrictions[a]
            drawn = _draw_exact(full, draws, n)
            value = ([[row[k] for k in kept] for row in drawn] if a.kind == CABLES
                     else [drawn[k] for k in kept])
        else:
            value = _draw_exact(a, draws, n)
        if a.kind == SCALAR:
            return _decimal(value)
        return np.array([[_decimal(v) for v in row] for row in value] if a.kind == CABLES
                        else [_decimal(v) for v in value])


def _draw_exact(a: Argument, draws: _Draws, n: int):
    if a.kind == SCALAR:
        return draws.uniform(1.0, 12.0)
    if a.kind == PARAMS:
        mass = draws.uniform(2.0, 20.0)
        m = mpmath.matrix([[draws.normal() for _ in range(3)] for _ in range(3)])
        tensor = m * m.T + mpmath.mpf("0.3") * mpmath.eye(3)
        if a.size == 10:  # about a reference point O off the centre of mass: parallel axes
            c = mpmath.matrix([draws.uniform(-0.3, 0.3) for _ in range(3)])
            tensor = tensor + mass * ((c.T * c)[0] * mpmath.eye(3) - c * c.T)
            first_moment = [mass * c[k] for k in range(3)]
        else:
            first_moment = []
        return [mass, *first_moment, tensor[0, 0], tensor[1, 1], tensor[2, 2],
                tensor[0, 1], tensor[0, 2], tensor[1, 2]]
    if a.kind == CABLES:
        if a.name == "base_anchors":
            phi = sorted(draws.uniform(0.0, 2 * mpmath.pi) for _ in range(n))
            radius = [draws.uniform(2.0, 3.0) for _ in range(n)]
            height = [draws.uniform(2.5, 3.5) for _ in range(n)]
            return [[r * mpmath.cos(p), r * mpmath.sin(p), z]
                    for p, r, z in zip(phi, radius, height, strict=True)]
        if a.name == "pulleys":  # [unit swivel axis, radius]
            rows = []
            for _ in range(n):
                axis = [draws.normal() for _ in range(3)]
                norm = mpmath.sqrt(sum(x * x for x in axis))
                rows.append([x / norm for x in axis])
            return [[*axis, draws.uniform(0.02, 0.1)] for axis in rows]
        return [[draws.uniform(-0.5, 0.5) for _ in range(a.size)] for _ in range(n)]
    if a.name == "q":
        low = (-0.5, -0.5, 0.5, -1.2, -1.2, -mpmath.pi)
        high = (0.5, 0.5, 1.5, 1.2, 1.2, mpmath.pi)
        return [draws.uniform(lo, hi) for lo, hi in zip(low, high, strict=True)]
    return [mpmath.mpf("1.5") * draws.normal() for _ in range(a.size)]


def _digits(value: object) -> str:
    return mpmath.nstr(mpmath.mpf(value), DIGITS, min_fixed=1, max_fixed=0)


_FUNCTIONS: dict[type, Callable] = {sp.sin: mpmath.sin, sp.cos: mpmath.cos, sp.atan2: mpmath.atan2}


def evaluate(expression: sp.Expr, values: dict[sp.Symbol, mpmath.mpf], memo: dict) -> mpmath.mpf:
    """The SymPy expression tree evaluated in mpmath at the current precision.

    Walks the tree itself rather than printing it as code (lambdify): ``memo`` keeps each
    shared subtree's value, so the DAG is evaluated once per node, in a fraction of the
    time printing takes, and nothing of the code printers under test is involved.
    """
    if expression in memo:
        return memo[expression]
    if isinstance(expression, sp.Symbol):
        result = values[expression]
    elif isinstance(expression, sp.Rational):
        result = mpmath.mpf(expression.p) / expression.q
    elif isinstance(expression, sp.Add):
        result = mpmath.fsum(evaluate(arg, values, memo) for arg in expression.args)
    elif isinstance(expression, sp.Mul):
        result = mpmath.fprod(evaluate(arg, values, memo) for arg in expression.args)
    elif isinstance(expression, sp.Pow):
        base, exponent = expression.args
        x = evaluate(base, values, memo)
        if exponent == sp.S.Half:
            result = mpmath.sqrt(x)
        elif isinstance(exponent, sp.Integer):
            result = x ** int(exponent)
        else:
            result = mpmath.power(x, evaluate(exponent, values, memo))
    elif type(expression) in _FUNCTIONS:
        result = _FUNCTIONS[type(expression)](*(evaluate(arg, values, memo) for arg in expression.args))
    else:
        raise TypeError(f"no mpmath evaluation for {type(expression).__name__} in {expression}")
    memo[expression] = result
    return result


def _evaluate(f: Function, inputs: dict[str, np.ndarray | float],
              working_digits: int = WORKING_DIGITS) -> tuple[list[int], list[str]]:
    """(shape, row-major 30-digit values) of ``f`` at ``inputs``."""

    def values(cable: int | None) -> dict[sp.Symbol, mpmath.mpf]:
        bound: dict[sp.Symbol, mpmath.mpf] = {}
        for a in f.arguments:
            value = inputs[a.name]
            if a.kind == CABLES:
                value = np.asarray(value)[cable]
            for s, v in zip(a.symbols, np.atleast_1d(value), strict=True):
                bound[s] = mpmath.mpf(float(v))
        return bound

    def cells(cable: int | None) -> list[mpmath.mpf]:
        bound, memo = values(cable), dict[sp.Expr, mpmath.mpf]()
        return [evaluate(e, bound, memo) for e in f.expression]  # row-major

    def printed(grid: np.ndarray) -> list[str]:
        flat = grid.ravel()
        cutoff = mpmath.mpf(10) ** -DIGITS * max([mpmath.mpf(1), *map(abs, flat)])
        return [_digits(0 if abs(v) < cutoff else v) for v in flat]

    with mpmath.workdps(working_digits):
        if not f.per_cable:
            rows, cols = f.expression.shape
            shape = [rows] if cols == 1 and not f.matrix else [rows, cols]
            return shape, printed(np.array(cells(None), dtype=object))
        n = len(np.asarray(next(inputs[a.name] for a in f.arguments if a.kind == CABLES)))
        grid = np.array([cells(i) for i in range(n)], dtype=object)  # (n, rows)
        if f.cable_layout == "columns":
            grid = grid.T
        return list(grid.shape), printed(grid)


def _as_json(value: np.ndarray | float) -> object:
    return value.tolist() if isinstance(value, np.ndarray) else value


def draw_inputs(modules: dict[str, Sequence[Function]], restrictions: Restrictions | None = None
                ) -> list[tuple[str, Function, list[dict]]]:
    """(module, function, the inputs of each case), drawn in file order from one seed."""
    draws, restricted = _Draws(SEED), restrictions or {}
    return [(module, f, [{a.name: _draw(a, draws, n, restricted) for a in f.arguments}
                         for n in CABLE_COUNTS[:CASES]])
            for module, fs in modules.items() for f in fs]


def render(modules: dict[str, Sequence[Function]], restrictions: Restrictions | None = None) -> str:
    """The test vectors of ``modules``; ``restrictions`` says how to draw the reduced
    arguments of a motion pattern."""
    functions = []
    for module, f, case_inputs in draw_inputs(modules, restrictions):
        cases = []
        for inputs in case_inputs:
            shape, output = _evaluate(f, inputs)
            cases.append({"inputs": {k: _as_json(v) for k, v in inputs.items()},
                          "shape": shape, "output": output})
        functions.append({"module": module, "name": f.name, "cases": cases})
    document = {
        "generated_by": SCRIPT,
        "sympy_version": sp.__version__,
        "about": __doc__.split("\n\n")[1].replace("\n", " "),
        "digits": DIGITS,
        "seed": SEED,
        "functions": functions,
    }
    return json.dumps(document, indent=1, ensure_ascii=False) + "\n"
