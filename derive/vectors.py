"""generated/test_vectors.json: seeded inputs and the SymPy value of every generated quantity.

Each value is the function's SymPy expression evaluated by mpmath at 30 significant
digits from the (double) inputs, so any backend, and a user's own port, can check
itself against the derivation without SymPy. Inputs are JSON numbers (shortest
round-trip doubles); outputs are decimal strings of 30 significant digits, flat in
row-major order of ``shape``. Cable functions get one case with 6 cables and one with 8.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import mpmath
import numpy as np
import sympy as sp

from derive.codegen.kernel import CABLES, PARAMS, SCALAR, Argument, Function
from derive.codegen.templating import SCRIPT

FILE_NAME = "test_vectors.json"
DIGITS = 30
SEED = 20240613
CASES = 3  # states per function; the first two with 6 cables, the last with 8
CABLE_COUNTS = (6, 6, 8)


def _draw(a: Argument, rng: np.random.Generator, n: int) -> np.ndarray | float:
    """A plausible value: poses near the workspace, a physical platform, spread anchors."""
    if a.kind == SCALAR:
        return float(rng.uniform(1.0, 12.0))
    if a.kind == PARAMS:
        mass = rng.uniform(2.0, 20.0)
        m = rng.normal(size=(3, 3))
        tensor = m @ m.T + 0.3 * np.eye(3)
        if a.size == 10:  # about a reference point O off the centre of mass: parallel axes
            c = rng.uniform(-0.3, 0.3, size=3)
            tensor = tensor + mass * (c @ c * np.eye(3) - np.outer(c, c))
            return np.array([mass, *(mass * c), *np.diag(tensor), tensor[0, 1], tensor[0, 2], tensor[1, 2]])
        return np.array([mass, *np.diag(tensor), tensor[0, 1], tensor[0, 2], tensor[1, 2]])
    if a.kind == CABLES:
        if a.name == "base_anchors":
            phi = np.sort(rng.uniform(0.0, 2 * np.pi, size=n))
            radius = rng.uniform(2.0, 3.0, size=n)
            return np.column_stack([radius * np.cos(phi), radius * np.sin(phi), rng.uniform(2.5, 3.5, n)])
        if a.name == "pulleys":  # [unit swivel axis, radius]
            axes = rng.normal(size=(n, 3))
            return np.column_stack([axes / np.linalg.norm(axes, axis=1, keepdims=True),
                                    rng.uniform(0.02, 0.1, n)])
        return rng.uniform(-0.5, 0.5, size=(n, a.size))
    if a.name == "q":
        return rng.uniform([-0.5, -0.5, 0.5, -1.2, -1.2, -np.pi], [0.5, 0.5, 1.5, 1.2, 1.2, np.pi])
    return 1.5 * rng.normal(size=a.size)


def _digits(value: object) -> str:
    return mpmath.nstr(mpmath.mpf(value), DIGITS, min_fixed=1, max_fixed=0)


def _compiled(f: Function):
    """The expression as an mpmath function of the arguments' symbols (once per function:
    printing it costs far more than evaluating it)."""
    symbols = [s for a in f.arguments for s in a.symbols]
    return sp.lambdify(symbols, f.expression, modules="mpmath", cse=True)


def _evaluate(f: Function, fn, inputs: dict[str, np.ndarray | float]) -> tuple[list[int], list[str]]:
    """(shape, row-major 30-digit values) of the expression ``fn`` of ``f`` at ``inputs``."""

    def row(cable: int | None) -> list:
        values: list = []
        for a in f.arguments:
            value = inputs[a.name]
            if a.kind == CABLES:
                value = np.asarray(value)[cable]
            values.extend(mpmath.mpf(float(v)) for v in np.atleast_1d(value))
        return values

    with mpmath.workdps(DIGITS + 10):
        if not f.per_cable:
            matrix = fn(*row(None))
            rows, cols = f.expression.shape
            shape = [rows] if cols == 1 else [rows, cols]
            return shape, [_digits(matrix[r, c]) for r in range(rows) for c in range(cols)]
        n = len(np.asarray(next(inputs[a.name] for a in f.arguments if a.kind == CABLES)))
        per_cable = [[fn(*row(i))[r, 0] for r in range(f.expression.rows)] for i in range(n)]
        grid = np.array(per_cable, dtype=object)  # (n, rows)
        if f.cable_layout == "columns":
            grid = grid.T
        return list(grid.shape), [_digits(v) for v in grid.ravel()]


def _as_json(value: np.ndarray | float) -> object:
    return value.tolist() if isinstance(value, np.ndarray) else value


def render(modules: dict[str, Sequence[Function]]) -> str:
    rng = np.random.default_rng(SEED)
    functions = []
    for module, fs in modules.items():
        for f in fs:
            cases = []
            fn = _compiled(f)
            for n in CABLE_COUNTS[:CASES]:
                inputs = {a.name: _draw(a, rng, n) for a in f.arguments}
                shape, output = _evaluate(f, fn, inputs)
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
