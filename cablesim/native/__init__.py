"""The only package that builds, loads and calls C: the compiled kernels and the closed loop."""
