"""generated/test_vectors.json (written by `make derive`: the SymPy value of every generated
quantity at 30 digits) against the NumPy functions, one state and batched.

The C functions are held to the same file in test_c_backend.py; a port of the kernels to
another language can be checked the same way without SymPy.
"""

from __future__ import annotations

import importlib
import re

import numpy as np
import pytest
from generated_vectors import assert_close, cases, document, expected, inputs

from derive import build, vectors

pytestmark = pytest.mark.sympy


IDS = [f"{m}.{n}-{k}" for m, n, k, _ in cases()]


def test_every_generated_function_has_vectors():
    covered = {(f["module"], f["name"]) for f in document()["functions"]}
    declared = {(module, f.name) for module, (_, functions) in build.MODULES.items() for f in functions}
    assert covered == declared
    assert all(len(f["cases"]) >= 2 for f in document()["functions"])
    # a cable function is exercised with more than one cable count
    structure = next(f for f in document()["functions"] if f["name"] == "structure_matrix")
    assert {case["shape"][1] for case in structure["cases"]} == {6, 8}


def test_values_carry_30_digits():
    digits = document()["digits"]
    assert digits == 30
    mantissas = [re.sub(r"[-.]|e.*$", "", v).lstrip("0") for _, _, _, c in cases() for v in c["output"]]
    assert max(len(m) for m in mantissas) == digits
    assert all(len(m) <= digits for m in mantissas)


@pytest.mark.parametrize(("module", "name", "k", "case"), cases(), ids=IDS)
def test_numpy_matches_vectors(module, name, k, case):
    generated = importlib.import_module(f"cablesim.generated.{module}")
    values = inputs(case)
    assert_close(getattr(generated, name)(**values), expected(case))
    batched = {key: (v[None] if key not in ("gravity", "platform_anchors", "base_anchors", "pulleys") else v)
               for key, v in values.items()}
    assert_close(getattr(generated, name + "_batch")(**batched)[0], expected(case))


def _significant_digits(x: float) -> int:
    return len(re.sub(r"[-.]|e.*$", "", repr(float(x))).strip("0"))


def test_inputs_are_short_decimals():
    """Inputs are decimals of at most 12 significant digits, so every machine reads each one
    as the same double, whatever its BLAS and SIMD code would have made of a computed one."""
    lengths = [_significant_digits(x) for _, _, _, c in cases()
               for v in c["inputs"].values() for x in np.ravel(v)]
    assert max(lengths) <= vectors.INPUT_DIGITS


def test_printed_digits_are_exact():
    """Every printed value is the expression's value to all 30 digits: re-evaluated from the
    file's own inputs at twice the working precision, each string comes out the same (and
    each 0.0 is below 1e-30 of its function's largest output)."""
    functions = {(module, f.name): f for module, (_, fs) in build.MODULES.items() for f in fs}
    wrong = []
    for module, name, k, case in cases():
        f = functions[module, name]
        shape, output = vectors._evaluate(f, inputs(case), working_digits=2 * vectors.WORKING_DIGITS)
        assert shape == case["shape"]
        wrong += [f"{module}.{name} case {k} cell {j}: file {a}, at 120 digits {b}"
                  for j, (a, b) in enumerate(zip(case["output"], output, strict=True)) if a != b]
    assert not wrong, "\n".join(wrong[:10])
