"""The committed generated/ tree is what `make derive` produces now, and looks like a
build product: a header, only math and numpy imports, a cost line in every docstring.
The wheel installs it as cablesim.generated, and the runtime never imports SymPy."""

from __future__ import annotations

import ast
import difflib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import sympy
from machines import MACHINE_VARIANTS

from derive import build

pytestmark = pytest.mark.sympy

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "generated"
TEMPLATES = ROOT / "templates"
REGENERATE = "make derive  (or: .venv/bin/python -m derive)"


def _tree(folder: Path) -> dict[str, bytes]:
    """Relative path -> bytes of every file under folder, bytecode caches left out."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts
    }


def _generated_modules() -> list[Path]:
    """Every generated Python module: the 3R3T ones and those of each motion pattern."""
    return sorted(p for p in GENERATED.rglob("*.py") if "__pycache__" not in p.parts)


def _vectors_difference(committed: bytes, fresh: bytes) -> str:
    """What differs in test_vectors.json, named per function and case rather than as a diff
    of ten thousand lines: inputs that differ mean the inputs are drawn differently here (a
    machine-dependent draw, see derive/vectors.py), outputs alone mean the expressions or the
    evaluation changed."""
    old, new = json.loads(committed), json.loads(fresh)
    header = {k: (old.get(k), new.get(k)) for k in set(old) | set(new) if k != "functions"
              and old.get(k) != new.get(k)}
    lines = [f"  {key}: committed {a!r}, derived now {b!r}" for key, (a, b) in sorted(header.items())]
    old_f = {(f["module"], f["name"]): f["cases"] for f in old.get("functions", [])}
    new_f = {(f["module"], f["name"]): f["cases"] for f in new.get("functions", [])}
    for key in sorted(set(old_f) ^ set(new_f)):
        lines.append(f"  {'.'.join(key)}: only in the {'committed' if key in old_f else 'new'} file")
    for key in sorted(set(old_f) & set(new_f)):
        for k, (a, b) in enumerate(zip(old_f[key], new_f[key], strict=False)):
            what = [part for part in ("inputs", "shape", "output") if a.get(part) != b.get(part)]
            if what:
                lines.append(f"  {'.'.join(key)} case {k}: {', '.join(what)} differ")
    inputs = any("inputs" in line for line in lines)
    cause = ("the inputs differ, so they were drawn differently on this machine: the draw must use no "
             "BLAS or CPU-dependent arithmetic" if inputs else "outputs differ from the same inputs")
    shown = lines[:20] + ([f"  … and {len(lines) - 20} more"] if len(lines) > 20 else [])
    return f"generated/{build.vectors.FILE_NAME}: {cause}\n" + "\n".join(shown)


def _difference(name: str, committed: bytes, fresh: bytes) -> str:
    if name == build.vectors.FILE_NAME:
        return _vectors_difference(committed, fresh)
    diff = list(difflib.unified_diff(
        committed.decode().splitlines(keepends=True), fresh.decode().splitlines(keepends=True),
        fromfile=f"generated/{name} (committed)", tofile=f"generated/{name} (derived now)"))
    return "".join(diff[:60]) + (f"… {len(diff) - 60} more diff lines\n" if len(diff) > 60 else "")


def test_generated_is_up_to_date(tmp_path):
    """`python -m derive --out DIR` writes the committed bytes there, and only there (the
    bench and CI rely on that): one derivation for both, the slowest test of the suite."""
    before = _tree(GENERATED)
    result = subprocess.run([sys.executable, "-m", "derive", "--out", str(tmp_path)], cwd=ROOT,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert _tree(GENERATED) == before
    fresh, committed = _tree(tmp_path), before
    problems = []
    for name in sorted(set(fresh) - set(committed)):
        problems.append(f"missing from generated/: {name}")
    for name in sorted(set(committed) - set(fresh)):
        problems.append(f"in generated/ but no longer derived: {name}")
    for name in sorted(set(fresh) & set(committed)):
        if fresh[name] != committed[name]:
            problems.append(_difference(name, committed[name], fresh[name]))
    if problems:
        pytest.fail("generated/ is stale; regenerate with `" + REGENERATE + "` and commit it.\n\n"
                    + "\n".join(problems), pytrace=False)


@pytest.mark.slow
@pytest.mark.parametrize("variant", MACHINE_VARIANTS, ids=list(MACHINE_VARIANTS))
def test_generated_is_the_same_on_any_machine(tmp_path, variant):
    """`python -m derive` in a new process under another hash seed, BLAS build and SIMD path
    writes the committed bytes (the last bits of a BLAS product made the vectors differ)."""
    env = {**os.environ, **MACHINE_VARIANTS[variant]}
    if "NPY_DISABLE_CPU_FEATURES" in env:  # NumPy refuses to disable a feature the CPU lacks
        probe = subprocess.run([sys.executable, "-c", "import numpy"], env=env, capture_output=True,
                               text=True)
        if probe.returncode != 0:
            env.pop("NPY_DISABLE_CPU_FEATURES")
    result = subprocess.run([sys.executable, "-m", "derive", "--out", str(tmp_path)], cwd=ROOT, env=env,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    fresh, committed = _tree(tmp_path), _tree(GENERATED)
    assert set(fresh) == set(committed)
    differing = [_difference(name, committed[name], fresh[name]) for name in sorted(fresh)
                 if fresh[name] != committed[name]]
    assert not differing, "\n".join(differing)


@pytest.mark.slow
def test_rendering_is_deterministic(tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    build.write_all(first)
    build.write_all(second)
    assert _tree(first) == _tree(second)
    assert build.render_all() == build.render_all()


def _name(path: Path) -> str:
    return str(path.relative_to(GENERATED))


def test_pattern_files_leave_the_spatial_ones_alone():
    """The motion patterns live in generated/motion_*/ only: the 3R3T modules, C library and
    vectors are those a derivation without patterns writes (the runtime reads them). On the
    committed tree: test_generated_is_up_to_date holds it equal to a fresh derivation."""
    names = set(_tree(GENERATED))
    spatial = {name for name in names if not name.startswith("motion_")}
    assert spatial == {"kinematics.py", "dynamics.py", "newton_euler.py", "dynamics_rho10.py",
                       "newton_euler_rho10.py", "__init__.py", "parameters.py", "c/cablesim.h",
                       "c/cablesim.c", "c/kernels.json", build.vectors.FILE_NAME}
    assert {name.split("/")[0] for name in names if name.startswith("motion_")} == {
        p.package for p in build.patterns.PATTERNS.values()}


@pytest.mark.parametrize("path", _generated_modules(), ids=_name)
def test_header(path):
    text = path.read_text(encoding="utf-8")
    docstring = ast.get_docstring(ast.parse(text)) or ""
    assert text.startswith('"""'), "the header must be the module docstring, first thing"
    assert "Generated by `python -m derive`" in docstring
    match = re.search(r"from `templates/([\w./]+\.jinja)`", docstring)
    assert match, "the header must name the template"
    assert (TEMPLATES / match.group(1)).is_file()
    assert f"with SymPy {sympy.__version__}." in docstring
    assert "Do not edit" in docstring
    assert "make derive" in docstring


@pytest.mark.parametrize("path", _generated_modules(), ids=_name)
def test_imports_only_math_and_numpy(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add((node.module or "").split(".")[0] if node.level == 0 else ".")
    assert imported <= {"math", "numpy"}, imported


@pytest.mark.parametrize("path", _generated_modules(), ids=_name)
def test_functions_document_their_cost(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    functions = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]
    if path.name in ("__init__.py", "parameters.py", "pattern.py"):  # package markers, and data
        assert not functions
        return
    assert functions
    for fn in functions:
        docstring = ast.get_docstring(fn) or ""
        assert re.search(r"^Total ops: \d+$", docstring, re.MULTILINE), fn.name
        assert "Args:" in docstring and "Returns:" in docstring, fn.name
    names = {fn.name for fn in functions}
    declared = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                    and any(getattr(t, "id", None) == "__all__" for t in n.targets))
    assert set(declared) == names


def test_import_cablesim_does_not_import_sympy():
    code = ("import sys, cablesim, cablesim.model.robot, cablesim.generated.dynamics; "
            "bad = [m for m in ('sympy', 'jinja2', 'derive') if m in sys.modules]; "
            "assert not bad, bad")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=ROOT / "tests", timeout=60)
    assert result.returncode == 0, result.stderr
