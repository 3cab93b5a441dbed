"""What could make an output depend on the machine, as environments a test runs a new
process under: the generated files (tests/derive/test_staleness.py) and the exported C
header (tests/native/test_c_example.py) must not change under any of them."""

# What could make the generated files depend on the machine: the hash seed (set order in
# SymPy), BLAS threads and kernels (OpenBLAS picks one per CPU), NumPy's SIMD paths.
MACHINE_VARIANTS = {
    "hash seed 1, one BLAS thread": {"PYTHONHASHSEED": "1", "OPENBLAS_NUM_THREADS": "1"},
    "hash seed 4242, a generic (Prescott) BLAS kernel": {
        "PYTHONHASHSEED": "4242", "OPENBLAS_CORETYPE": "Prescott"},
    "NumPy without AVX2/AVX-512/FMA, two BLAS threads": {
        "NPY_DISABLE_CPU_FEATURES": "AVX512F,AVX512_SKX,AVX2,FMA3", "OPENBLAS_NUM_THREADS": "2"},
}
