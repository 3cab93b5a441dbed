"""The Python backend: each kernel as two functions of one module.

* ``name(...)``: one state, scalar ``math`` code; plain enough that numba can compile it;
* ``name_batch(...)``: many states, batch axis first, ``numpy`` code over arrays.

Generated kernels do not validate their inputs (that would cost more than the
arithmetic in a control loop); ``cablesim`` checks shapes and values before calling.
"""

from __future__ import annotations

from collections.abc import Sequence

from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from derive.codegen.kernel import CABLE, CABLES, PARAMS, SCALAR, STATE, Argument, Kernel, sections
from derive.codegen.templating import render

MODULE_TEMPLATE = "python/module.py.jinja"
PACKAGE_TEMPLATE = "python/package.py.jinja"
PARAMETERS_TEMPLATE = "python/parameters.py.jinja"
PATTERN_TEMPLATE = "python/pattern.py.jinja"
COMMENT = "# {}"


class _MathPrinter(PythonCodePrinter):
    """Scalar code on floats: math.sin, math.sqrt."""


def _printers() -> tuple[PythonCodePrinter, NumPyPrinter]:
    settings = {"fully_qualified_modules": True, "standard": "python3"}
    return _MathPrinter(settings), NumPyPrinter(settings)


def _shape_text(a: Argument, batched: bool) -> str:
    if a.kind == SCALAR:
        return "float"
    if a.kind == CABLES:
        return f"(n, {a.size})"
    if a.kind == PARAMS:
        return f"({a.size},) or (N, {a.size})" if batched else f"({a.size},)"
    return f"(N, {a.size})" if batched else f"({a.size},)"


def _bindings(k: Kernel, batched: bool) -> list[tuple[bool, str]]:
    """(reads a cable, line) binding every input symbol to a local name."""
    lines = []
    for i in k.inputs:
        a, s = i.argument, i.symbol
        if a.kind == SCALAR:
            continue  # the argument is the symbol
        if a.kind == CABLES:
            index = f"[:, {i.index}]" if batched else f"[i, {i.index}]"
        elif a.kind == PARAMS:
            index = f"[..., {i.index}]" if batched else f"[{i.index}]"
        elif batched and k.per_cable:
            index = f"[:, {i.index}, None]"  # (N, 1) broadcasts against (n,) cables
        else:
            index = f"[:, {i.index}]" if batched else f"[{i.index}]"
        value = f"{a.name}{index}"
        # Python floats: arithmetic on numpy.float64 scalars costs 2-3x more.
        lines.append((a.kind == CABLES, f"{s} = {value}" if batched else f"{s} = float({value})"))
    return lines


def _target(cell: tuple[int | str, ...], batched: bool) -> str:
    parts = [(":" if batched else "i") if c == CABLE else str(c) for c in cell]
    return f"out[{', '.join(([':'] if batched else []) + parts)}]"


def _single_body(k: Kernel, printer: PythonCodePrinter) -> dict:
    binds = _bindings(k, batched=False)
    temps = [(t.per_cable, f"{t.symbol} = {printer.doprint(t.expression)}") for t in k.temporaries]
    outs = [f"{_target(o.cell, False)} = {printer.doprint(o.expression)}"
            for o in k.outputs if o.expression != 0]
    if k.per_cable:
        # Pose terms once, then a loop over cables for the rest.
        return {
            "pre": sections(COMMENT, [line for cable, line in binds if not cable],
                            [line for c, line in temps if not c], []),
            "loop": sections(COMMENT, [line for cable, line in binds if cable],
                             [line for c, line in temps if c], outs),
            "fill": [],
        }
    return {"pre": sections(COMMENT, [line for _, line in binds], [line for _, line in temps], outs),
            "loop": [], "fill": []}


def _batch_body(k: Kernel, printer: PythonCodePrinter) -> dict:
    # Every entry first, then free the intermediate arrays, then allocate the output,
    # which reuses their (cache-warm) memory: ~25 % faster at N = 10^4 than allocating
    # the output first.
    values, fill, kept = [], [], set()
    written = [o for o in k.outputs if o.expression != 0]
    for n, o in enumerate(written):
        if o.expression.is_Atom:
            fill.append(f"{_target(o.cell, True)} = {printer.doprint(o.expression)}")
            kept.add(o.expression)
        else:
            values.append(f"_out{n} = {printer.doprint(o.expression)}")
            fill.append(f"{_target(o.cell, True)} = _out{n}")
    freed = [str(t.symbol) for t in k.temporaries if t.symbol not in kept]
    release = [f"del {', '.join(freed)}"] if freed else []
    temps = [f"{t.symbol} = {printer.doprint(t.expression)}" for t in k.temporaries]
    binds = [line for _, line in _bindings(k, batched=True)]
    return {"pre": sections(COMMENT, binds, temps, values + release), "loop": [], "fill": fill}


def _context(k: Kernel) -> dict:
    math_printer, numpy_printer = _printers()
    shape = [str(s) for s in k.shape]
    first_state = next(a.name for a in k.arguments if a.kind == STATE)
    cables = k.cables
    return {
        "name": k.name,
        "summary": k.summary,
        "arguments": [
            {
                "name": a.name,
                "annotation": "float" if a.kind == SCALAR else "numpy.ndarray",
                "single_shape": _shape_text(a, False),
                "batch_shape": _shape_text(a, True),
                "description": a.description,
            }
            for a in k.arguments
        ],
        "ops": k.ops,
        "single_shape": "(" + ", ".join(shape) + (",)" if len(shape) == 1 else ")"),
        "batch_shape": "(N, " + ", ".join(shape) + ")",
        "size_lines": [f"n = {cables.name}.shape[0]"] if cables else [],
        "batch_size_line": f"N = {first_state}.shape[0]",
        "single": _single_body(k, math_printer),
        "batch": _batch_body(k, numpy_printer),
    }


def render_module(kernels: Sequence[Kernel], *, docstring: str) -> str:
    return render(MODULE_TEMPLATE, docstring=docstring, functions=[_context(k) for k in kernels])


def render_package(*, docstring: str) -> str:
    return render(PACKAGE_TEMPLATE, docstring=docstring)


def render_parameters(models: Sequence[dict], *, docstring: str) -> str:
    """The parameter layouts: each model's ``name``, ``module``, ``names``, ``units``,
    ``reference``, and the indices ``mass``, ``first_moment`` (or None), ``inertia``."""
    return render(PARAMETERS_TEMPLATE, docstring=docstring, models=models)


def render_pattern(pattern: dict, *, docstring: str) -> str:
    """A motion pattern as data: ``name``, ``summary``, ``coordinates``, the axes its pose and
    anchors keep, and its parameter ``models`` (each ``name``, ``module``, ``base``, ``names``,
    ``units``, ``reference`` and the ``embedding`` matrix into the base model's ρ)."""
    return render(PATTERN_TEMPLATE, docstring=docstring, pattern=pattern)
