"""The derivation's test vectors (generated/test_vectors.json, and generated/<pattern>/ of
each motion pattern) as the tests read them: the NumPy kernels and the C kernels are both
held to them, without SymPy."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np

GENERATED = Path(__file__).resolve().parents[1] / "generated"
VECTORS = GENERATED / "test_vectors.json"


RTOL = 1e-12


def pattern_vectors(package: str) -> Path:
    """The test vectors of the motion pattern in generated/<package>/."""
    return GENERATED / package / "test_vectors.json"


@cache
def document(path: Path = VECTORS) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def cases(path: Path = VECTORS) -> list[tuple[str, str, int, dict]]:
    """(module, function, case number, case) of every vector."""
    return [(f["module"], f["name"], k, case) for f in document(path)["functions"]
            for k, case in enumerate(f["cases"])]


def expected(case: dict) -> np.ndarray:
    return np.array([float(v) for v in case["output"]]).reshape(case["shape"])


def inputs(case: dict) -> dict:
    return {k: (np.array(v) if isinstance(v, list) else v) for k, v in case["inputs"].items()}


def assert_close(actual: np.ndarray, wanted: np.ndarray) -> None:
    assert actual.shape == wanted.shape
    scale = max(1.0, float(np.max(np.abs(wanted))))
    np.testing.assert_allclose(actual, wanted, rtol=RTOL, atol=RTOL * scale)
