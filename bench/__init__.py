"""Benchmarks of cablesim: `python -m bench` (what `make bench` runs) prints each section.

Each section is a module ``bench/bench_<name>.py`` with ``run() -> str`` returning Markdown;
``bench.timing`` has the shared timer and table formatter. Timings are reported, never
asserted in tests.
"""
