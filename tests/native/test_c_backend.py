"""The generated C library (generated/c) compiled with the system C compiler and called
through ctypes (cablesim.native.compiled): every function, one state and batched, against the
NumPy functions at seeded random states and against generated/test_vectors.json.

Skipped, with a message saying so, where no C compiler is found.
"""

from __future__ import annotations

import ctypes
import importlib
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from generated_vectors import assert_close, cases, expected, inputs

from cablesim.native import compiled

ROOT = Path(__file__).resolve().parents[2]
C_DIR = ROOT / "generated" / "c"
COMPILER = compiled.find_compiler()
pytestmark = pytest.mark.skipif(COMPILER is None, reason="no C compiler found (cc, gcc, clang or $CC): "
                                "the generated C code is not compiled or checked")
KERNELS = compiled.kernels()
IDS = [f"{m}.{n}" for m, n in KERNELS]


def arguments(module: str, name: str) -> tuple[str, ...]:
    return tuple(a["name"] for a in compiled._describe(module, name)["arguments"])


@pytest.fixture(scope="module", autouse=True)
def _private_cache(tmp_path_factory):
    """Build into a fresh folder, so the test sees this checkout's sources compiled."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("CABLESIM_CACHE_DIR", str(tmp_path_factory.mktemp("c-cache")))
        compiled.library.cache_clear()
        compiled.batch.cache_clear()
        compiled.single.cache_clear()
        yield
    compiled.library.cache_clear()
    compiled.batch.cache_clear()
    compiled.single.cache_clear()


def numpy_function(module: str, name: str):
    return getattr(importlib.import_module(f"cablesim.generated.{module}"), name)


def random_params(sample, module: str) -> np.ndarray:
    """A platform in the parameter model whose kernels ``module`` holds."""
    return sample.params10() if module.endswith("_rho10") else sample.params()


def random_inputs(sample, module: str, names: tuple[str, ...], n: int, size: int | None) -> dict:
    a, b = sample.geometry(n)
    axes = sample.rng.normal(size=(n, 3))
    pool = {
        "q": sample.pose(size), "qd": sample.velocity(size), "qdd": sample.velocity(size, 3.0),
        "qd_ref": sample.velocity(size), "qdd_ref": sample.velocity(size, 3.0),
        "params": random_params(sample, module), "gravity": float(sample.rng.uniform(1.0, 12.0)),
        "platform_anchors": a, "base_anchors": b,
        "pulleys": np.column_stack([axes / np.linalg.norm(axes, axis=1, keepdims=True),
                                    sample.rng.uniform(0.02, 0.1, n)]),
    }
    return {k: pool[k] for k in names}


def test_strict_c99_without_warnings(tmp_path):
    """The header and source compile as ISO C99 with every warning an error, no local
    shadowing another (the template's locals against SymPy's names), and no implicit
    conversion."""
    command = [COMPILER, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion", "-Werror",
               "-O2",
               "-c", str(C_DIR / "cablesim.c"), "-o", str(tmp_path / "cablesim.o")]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_no_heap_and_no_global_state():
    source = (C_DIR / "cablesim.c").read_text(encoding="utf-8")
    code = re.sub(r"/\*.*?\*/", "", source, flags=re.DOTALL)
    for word in ("malloc", "calloc", "realloc", "free", "static", "alloca"):
        assert not re.search(rf"\b{word}\b", code), word
    # every pointer or array parameter that is not an output (named *out) is const
    for signature in re.findall(r"^void \w+\((.*)\)$", code, flags=re.MULTILINE):
        for parameter in signature.split(", "):
            if ("*" in parameter or "[" in parameter) and not re.fullmatch(r"double (\*\w*out|out\[\d+\])",
                                                                           parameter):
                assert parameter.startswith("const double"), parameter


def test_generated_bodies_show_inputs_intermediate_terms_and_outputs():
    """Every function body in both backends reads under the same three headings, in order."""
    source = (C_DIR / "cablesim.c").read_text(encoding="utf-8")
    python = "".join(p.read_text(encoding="utf-8") for p in sorted(C_DIR.parent.glob("*.py")))
    for text, comment in ((source, "/* {} */"), (python, "# {}")):
        headings = [comment.format(h) for h in ("Inputs", "Intermediate terms", "Outputs")]
        assert all(text.count(h) > 50 for h in headings), [text.count(h) for h in headings]
        order = [h for line in text.splitlines() for h in headings if line.strip() == h]
        for previous, current in zip(order, order[1:], strict=False):
            # a heading comes only after one before it, or opens a new body (Inputs)
            assert headings.index(current) > headings.index(previous) or current == headings[0]


def test_header_documents_every_function():
    header = (C_DIR / "cablesim.h").read_text(encoding="utf-8")
    assert header.startswith("/* ")
    assert "Generated by `python -m derive` from `templates/c/header.h.jinja`" in header
    assert "Do not edit by hand." in header
    assert "row-major" in header
    source = (C_DIR / "cablesim.c").read_text(encoding="utf-8")
    assert "Generated by `python -m derive` from `templates/c/source.c.jinja`" in source
    prototypes = re.findall(r"^void (\w+)\(", header, flags=re.MULTILINE)
    expected_names = {compiled._describe(m, n)["symbol"] + s for m, n in KERNELS for s in ("", "_batch")}
    expected_names.add("cablesim_sincos")
    assert set(prototypes) == expected_names
    blocks = re.findall(r"/\* (.*?)\*/\nvoid (\w+)\(", header, flags=re.DOTALL)
    assert len(blocks) == len(prototypes)
    for doc, name in blocks:
        if name == "cablesim_sincos":
            continue  # a helper, documented in prose
        assert re.search(r"Total ops: \d+", doc), name
        assert "out:" in doc, name


@pytest.mark.parametrize("n", [6, 8])
@pytest.mark.parametrize(("module", "name"), KERNELS, ids=IDS)
def test_single_state_matches_numpy(module, name, n, sample):
    names = arguments(module, name)
    for _ in range(3):
        values = random_inputs(sample, module, names, n, None)
        c_out = compiled.single(module, name)(*values.values())
        assert_close(c_out, numpy_function(module, name)(**values))


BATCH_CASES = [pytest.param(m, n, shape, id=f"{m}.{n}-params_{shape}") for m, n in KERNELS
               for shape in (("shared", "per_state") if "params" in arguments(m, n) else ("shared",))]


@pytest.mark.parametrize(("module", "name", "params_shape"), BATCH_CASES)
def test_batch_matches_numpy(module, name, params_shape, sample):
    """params as (k,) shared by the batch, and (where a function takes them) as (N, k)."""
    names = arguments(module, name)
    size = 17
    values = random_inputs(sample, module, names, 8, size)
    if params_shape == "per_state":
        values["params"] = np.array([random_params(sample, module) for _ in range(size)])
    c_out = compiled.batch(module, name)(*values.values())
    assert_close(c_out, numpy_function(module, name + "_batch")(**values))


@pytest.mark.parametrize(("module", "name", "k", "case"), cases(),
                         ids=[f"{m}.{n}-{k}" for m, n, k, _ in cases()])
def test_c_matches_vectors(module, name, k, case):
    values = inputs(case)
    assert_close(compiled.single(module, name)(*values.values()), expected(case))


@pytest.mark.parametrize(("module", "name"), KERNELS, ids=IDS)
def test_batch_at_extreme_angles_matches_numpy(module, name, sample):
    """Angles past ±π, near the Euler singularity, and beyond 2^19·π/2 (where the batches'
    sine and cosine hand over to libm), in one batch longer than a block of 64 states."""
    names = arguments(module, name)
    values = random_inputs(sample, module, names, 6, 150)
    values["q"][:50, 3:] = [3.0, 1.5, -4.0]
    values["q"][50:100, 3:] = [1e6 + 0.3, -2e6, 7.0]
    c_out = compiled.batch(module, name)(*values.values())
    assert_close(c_out, numpy_function(module, name + "_batch")(**values))


def test_block_sine_and_cosine_within_one_ulp_of_libm():
    """cablesim_sincos, which the batch functions use for the angles: a polynomial after
    reduction by π/2, against NumPy (libm) over many periods, at the quadrant boundaries,
    and handed to libm where it would lose accuracy (huge), or for inf and nan."""
    bounds = np.arange(-400, 401) * (np.pi / 4)  # where the quadrant changes, and its neighbours
    x = np.concatenate([
        np.linspace(-50.0, 50.0, 200_001),
        *(np.nextafter(bounds, towards) for towards in (-np.inf, np.inf)), bounds,
        [0.0, -0.0, 5e-324, -1e-300, 1e-8, 8.2e5, 8.3e5, -3e7, 1e300],
    ])
    sines, cosines = np.empty_like(x), np.empty_like(x)
    function = compiled.library().cablesim_sincos
    function.restype = None
    pointer = compiled._pointer
    function(ctypes.c_size_t(x.size), pointer(x), ctypes.c_size_t(1), pointer(sines), pointer(cosines))
    np.testing.assert_array_max_ulp(sines, np.sin(x), maxulp=1)
    np.testing.assert_array_max_ulp(cosines, np.cos(x), maxulp=1)
    special = np.array([np.inf, -np.inf, np.nan, 1.0])
    strided = np.zeros((4, 3))
    strided[:, 1] = special
    out_s, out_c = np.empty(4), np.empty(4)
    function(ctypes.c_size_t(4), ctypes.c_void_p(strided.ctypes.data + 8), ctypes.c_size_t(3),
             pointer(out_s), pointer(out_c))
    assert np.isnan(out_s[:3]).all() and np.isnan(out_c[:3]).all()
    assert (out_s[3], out_c[3]) == pytest.approx((np.sin(1.0), np.cos(1.0)), rel=1e-15)


def test_empty_batch():
    out = compiled.batch("dynamics", "mass_matrix")(np.zeros((0, 6)), np.ones(7))
    assert out.shape == (0, 6, 6)


def test_bad_shapes_are_refused_by_name(sample):
    mass_matrix = compiled.batch("dynamics", "mass_matrix")
    with pytest.raises(ValueError, match=r"q must be .* shape \(N, 6\), got shape \(6,\)"):
        mass_matrix(np.zeros(6), np.ones(7))
    with pytest.raises(ValueError, match=r"params must be .*got shape \(3, 7\)"):
        mass_matrix(np.zeros((4, 6)), np.ones((3, 7)))
    a, b = sample.geometry(6)
    with pytest.raises(ValueError, match="base_anchors has 5 rows, the other anchors 6"):
        compiled.single("dynamics", "structure_matrix")(np.zeros(6), a, b[:5])
    with pytest.raises(TypeError, match="takes 2 arguments"):
        mass_matrix(np.zeros((4, 6)))
    with pytest.raises(ValueError, match="no generated kernel dynamics.nope"):
        compiled.batch("dynamics", "nope")


@pytest.mark.slow  # rebuilds the whole library twice (about 9 s)
def test_library_is_rebuilt_when_the_source_changes(tmp_path, monkeypatch):
    """The cache key covers the sources: a changed source gets a new library, never the old."""
    first = compiled.build(COMPILER, tmp_path)
    assert compiled.build(COMPILER, tmp_path) == first
    changed = tmp_path / "src"
    changed.mkdir()
    for name in ("cablesim.h", "cablesim.c", "kernels.json"):
        (changed / name).write_text((C_DIR / name).read_text(encoding="utf-8") + "\n", encoding="utf-8")
    monkeypatch.setattr(compiled, "source_dir", lambda: changed)
    assert compiled.build(COMPILER, tmp_path) != first


def test_missing_compiler_is_reported(monkeypatch):
    monkeypatch.setattr(compiled, "find_compiler", lambda: None)
    compiled.library.cache_clear()
    try:
        with pytest.raises(compiled.CompilerNotFound, match="no C compiler found"):
            compiled.library()
    finally:
        compiled.library.cache_clear()
