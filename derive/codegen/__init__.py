"""Code generation: a language-neutral kernel description, lowered by one backend per language.

* :mod:`derive.codegen.kernel`: :class:`Function` (what to generate) and :func:`lower`,
  which gives the :class:`Kernel` (inputs, CSE temporaries, outputs, shape) that every
  backend prints from;
* :mod:`derive.codegen.python`: NumPy/``math`` modules (``templates/python/``);
* :mod:`derive.codegen.c`: a C99 header and source (``templates/c/``).
"""

from derive.codegen.kernel import CABLES, PARAMS, SCALAR, STATE, Argument, Function, Kernel, lower

__all__ = ["CABLES", "PARAMS", "SCALAR", "STATE", "Argument", "Function", "Kernel", "lower"]
