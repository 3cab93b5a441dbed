"""The markers' promises: without SymPy the modules marked `sympy` are left out and named,
and what needs no CAS (the C kernels against the test vectors) is still collected."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WITHOUT_SYMPY = ("import sys; sys.modules['sympy'] = None; import pytest; "
                 "sys.exit(pytest.main(['--co', '-q', '-p', 'no:cacheprovider', 'tests/derive', "
                 "'tests/native/test_c_backend.py', 'tests/native/test_pattern_c.py']))")


def test_without_sympy_its_modules_are_left_out_and_named():
    run = subprocess.run([sys.executable, "-c", WITHOUT_SYMPY], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    assert ("skipped 7 modules that need SymPy (pip install -e '.[derive]'): test_generated.py, "
            "test_independent.py, test_pattern_kernels.py, test_patterns.py, test_staleness.py, "
            "test_symbolic.py, test_vectors.py") in run.stdout
    assert "tests/native/test_c_backend.py::" in run.stdout and "tests/derive/" not in run.stdout
    assert "tests/native/test_pattern_c.py::" in run.stdout
