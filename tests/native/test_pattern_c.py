"""The C libraries of the motion patterns (generated/motion_*/c): each compiles as strict C99
with every warning an error, all four link into one library (their names carry the
pattern's prefix), and every function, one state and batched, matches the pattern's test
vectors through ctypes (a caller written here from kernels.json: the runtime's
cablesim.native.compiled loads the 3R3T library only, for now).
"""

from __future__ import annotations

import ctypes
import importlib
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from generated_vectors import GENERATED, assert_close, cases, expected, inputs, pattern_vectors

from cablesim.native import compiled

PACKAGES = ("motion_3t", "motion_2t", "motion_1r2t", "motion_2r3t")
COMPILER = compiled.find_compiler()
pytestmark = [pytest.mark.compiler,
              pytest.mark.skipif(COMPILER is None, reason="no C compiler: the patterns' C is unchecked")]
STRICT = ("-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion", "-Werror", "-O1")


def _source(package: str) -> Path:
    return next((GENERATED / package / "c").glob("cablesim_*.c"))


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> ctypes.CDLL:
    """All four pattern libraries compiled strictly and linked into one shared library."""
    folder = tmp_path_factory.mktemp("patterns-c")
    objects = []
    for package in PACKAGES:
        target = folder / f"{package}.o"
        result = subprocess.run([COMPILER, *STRICT, "-fPIC", "-ffp-contract=off", "-c", str(_source(package)),
                                 "-o", str(target)], capture_output=True, text=True)
        assert result.returncode == 0, result.stderr
        objects.append(str(target))
    shared = folder / "libpatterns.so"
    result = subprocess.run([COMPILER, "-shared", *objects, "-o", str(shared), "-lm"], capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stderr
    return ctypes.CDLL(str(shared))


def _describe(package: str) -> dict[tuple[str, str], dict]:
    document = json.loads((GENERATED / package / "c" / "kernels.json").read_text(encoding="utf-8"))
    return {(k["module"], k["name"]): k for k in document["kernels"]}


def _call(library: ctypes.CDLL, spec: dict, values: dict, batched: bool) -> np.ndarray:
    """The C function of ``spec`` at one state, or (``batched``) at the rows of the state
    arrays (count, k), ρ shared."""
    keep, args = [], []
    count = None
    if batched:
        first = next(values[a["name"]] for a in spec["arguments"] if a["kind"] == "state")
        count = 1 if np.ndim(first) == 1 else len(first)
        args.append(ctypes.c_size_t(count))
    cables = None
    for a in spec["arguments"]:
        value = values[a["name"]]
        if a["kind"] == "scalar":
            args.append(ctypes.c_double(float(value)))
            continue
        array = np.ascontiguousarray(value, dtype=float)
        if a["kind"] == "cables" and cables is None:
            cables = array.shape[0]
            args.append(ctypes.c_size_t(cables))
        keep.append(array)
        args.append(ctypes.c_void_p(array.ctypes.data))
        if batched and a["kind"] == "params":
            args.append(ctypes.c_size_t(0))
    shape = tuple(int(cables or 0) if d == "n" else int(d) for d in spec["shape"])
    out = np.full(shape if count is None or count == 1 else (count, *shape), np.nan)
    function = getattr(library, spec["symbol"] + ("_batch" if batched else ""))
    function.restype = None
    function(*args, ctypes.c_void_p(out.ctypes.data))
    return out


VECTOR_CASES = [(package, m, n, k, case) for package in PACKAGES
                for m, n, k, case in cases(pattern_vectors(package))]


def test_every_c_function_has_vectors():
    for package in PACKAGES:
        covered = {(m, n) for m, n, _, _ in cases(pattern_vectors(package))}
        assert set(_describe(package)) == covered, package


@pytest.mark.parametrize(("package", "module", "name", "k", "case"), VECTOR_CASES,
                         ids=[f"{p}.{m}.{n}-{k}" for p, m, n, k, _ in VECTOR_CASES])
def test_c_matches_vectors(library, package, module, name, k, case):
    spec = _describe(package)[module, name]
    values = inputs(case)
    assert_close(_call(library, spec, values, batched=False), expected(case))
    assert_close(_call(library, spec, values, batched=True), expected(case))


BATCH_CASES = [(package, m, n) for package in PACKAGES for m, n in _describe(package)]


@pytest.mark.parametrize(("package", "module", "name"), BATCH_CASES,
                         ids=[f"{p}.{m}.{n}" for p, m, n in BATCH_CASES])
def test_c_batch_matches_numpy_batch(library, package, module, name):
    """150 states around a vector's (more than two blocks of the batches' sine and cosine),
    a third of them with the angles beyond 2^19·π/2, where cablesim_<pattern>_sincos hands
    over to libm."""
    spec = _describe(package)[module, name]
    values = next(inputs(case) for m, n, _, case in cases(pattern_vectors(package))
                  if (m, n) == (module, name))
    pattern = importlib.import_module(f"cablesim.generated.{package}.pattern")
    angles = [k for k, axis in enumerate(pattern.POSE_AXES) if axis >= 3]
    rng = np.random.default_rng(7)
    batch = {}
    for a in spec["arguments"]:
        value = values[a["name"]]
        if a["kind"] == "state":
            value = value + rng.normal(scale=0.3, size=(150, a["size"]))
            if a["name"] == "q":
                value[50:100, angles] += 1e6
        batch[a["name"]] = value
    numpy_batch = getattr(importlib.import_module(f"cablesim.generated.{package}.{module}"), name + "_batch")
    assert_close(_call(library, spec, batch, batched=True), numpy_batch(**batch))
