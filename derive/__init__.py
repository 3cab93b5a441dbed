"""Build-time derivation of the cable robot's dynamics (SymPy) and its code generation.

`python -m derive` (or `make derive`) writes the modules of `generated/`.
"""
