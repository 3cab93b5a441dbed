"""Turn symbolic expressions into flattened NumPy functions through jinja2 templates.

Each :class:`Function` becomes two Python functions from one ``cse`` call:

* ``name(...)``: one state, scalar ``math`` code; plain enough that numba can compile it;
* ``name_batch(...)``: many states, batch axis first, ``numpy`` code over arrays.

Generated kernels do not validate their inputs (that would cost more than the
arithmetic in a control loop); ``cablesim`` checks shapes and values before calling.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import jinja2
import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

TEMPLATE_DIR = Path(__file__).resolve().parent.parent / "templates"

STATE = "state"  # one row per state; (6,) single, (N, 6) batched
PARAMS = "params"  # (7,) shared by the batch, or (N, 7)
SCALAR = "scalar"  # a float shared by the batch
CABLES = "cables"  # (n, 3), one row per cable, shared by the batch


@dataclass(frozen=True)
class Argument:
    name: str
    symbols: tuple[sp.Symbol, ...]
    kind: str
    description: str

    def shape(self, batched: bool) -> str:
        size = len(self.symbols)
        if self.kind == SCALAR:
            return "float"
        if self.kind == CABLES:
            return f"(n, {size})"
        if self.kind == PARAMS:
            return f"({size},) or (N, {size})" if batched else f"({size},)"
        return f"(N, {size})" if batched else f"({size},)"


@dataclass(frozen=True)
class Function:
    """One generated quantity.

    ``expression`` is the whole output, or for ``per_cable`` functions the output of a
    single cable, repeated over the rows of the CABLES arguments and laid out as
    columns (``(rows, n)``, like the structure matrix) or rows (``(n, cols)``).
    """

    name: str
    summary: str
    arguments: tuple[Argument, ...]
    expression: sp.Matrix
    per_cable: bool = False
    cable_layout: str = "columns"

    def __post_init__(self) -> None:
        declared = {s for a in self.arguments for s in a.symbols}
        undeclared = self.expression.free_symbols - declared
        if undeclared:
            names = ", ".join(sorted(map(str, undeclared)))
            raise ValueError(
                f"{self.name}: free symbols {names} are not among the declared arguments "
                f"({', '.join(a.name for a in self.arguments)}); declare them or substitute them"
            )
        if self.per_cable and self.expression.shape[1] != 1:
            raise ValueError(f"{self.name}: a per-cable expression must be a column")


class _MathPrinter(PythonCodePrinter):
    """Scalar code on floats: math.sin, math.sqrt."""


def _printers() -> tuple[PythonCodePrinter, NumPyPrinter]:
    settings = {"fully_qualified_modules": True, "standard": "python3"}
    return _MathPrinter(settings), NumPyPrinter(settings)


def _output_entries(f: Function) -> list[tuple[tuple[int, ...], sp.Expr]]:
    """(index, expression) of every entry; per-cable functions give the one-cable rows."""
    rows, cols = f.expression.shape
    if f.per_cable or cols == 1:
        return [((r,), f.expression[r, 0]) for r in range(rows)]
    return [((r, c), f.expression[r, c]) for r in range(rows) for c in range(cols)]


def _output_shape(f: Function) -> tuple[str, ...]:
    rows, cols = f.expression.shape
    if f.per_cable:
        return (str(rows), "n") if f.cable_layout == "columns" else ("n", str(rows))
    return (str(rows),) if cols == 1 else (str(rows), str(cols))


def _cable_dependent(
    replacements: Sequence[tuple[sp.Symbol, sp.Expr]], cable_symbols: set[sp.Symbol]
) -> list[bool]:
    """Which intermediate terms depend on a cable's anchors (the rest is hoisted)."""
    dependent: set[sp.Symbol] = set(cable_symbols)
    flags = []
    for symbol, expr in replacements:
        is_dependent = bool(expr.free_symbols & dependent)
        if is_dependent:
            dependent.add(symbol)
        flags.append(is_dependent)
    return flags


def _render_context(f: Function) -> dict:
    math_printer, numpy_printer = _printers()
    entries = _output_entries(f)
    replacements, reduced = sp.cse(
        [e for _, e in entries], symbols=sp.numbered_symbols("_t"), order="canonical"
    )
    ops = sp.count_ops([e for _, e in replacements] + list(reduced))
    cable_symbols = {s for a in f.arguments if a.kind == CABLES for s in a.symbols}
    hoist = [not d for d in _cable_dependent(replacements, cable_symbols)]

    used = f.expression.free_symbols

    def bindings(batched: bool) -> list[tuple[bool, str]]:
        lines = []
        for a in f.arguments:
            if a.kind == SCALAR:
                continue
            for k, s in enumerate(a.symbols):
                if s not in used:
                    continue
                if a.kind == CABLES:
                    index = f"[:, {k}]" if batched else f"[i, {k}]"
                elif a.kind == PARAMS:
                    index = f"[..., {k}]" if batched else f"[{k}]"
                elif batched and f.per_cable:
                    index = f"[:, {k}, None]"  # (N, 1) broadcasts against (n,) cables
                else:
                    index = f"[:, {k}]" if batched else f"[{k}]"
                value = f"{a.name}{index}"
                # Python floats: arithmetic on numpy.float64 scalars costs 2-3x more.
                lines.append((a.kind == CABLES, f"{s} = {value}" if batched else f"{s} = float({value})"))
        return lines

    def target(index: tuple[int, ...], batched: bool) -> str:
        lead = [":"] if batched else []
        if f.per_cable:
            cable = ":" if batched else "i"
            idx = [str(index[0]), cable] if f.cable_layout == "columns" else [cable, str(index[0])]
        else:
            idx = [str(i) for i in index]
        return f"out[{', '.join(lead + idx)}]"

    def body(printer: PythonCodePrinter, batched: bool) -> dict:
        binds = bindings(batched)
        temps = [(h, f"{s} = {printer.doprint(e)}") for (s, e), h in zip(replacements, hoist, strict=True)]
        written = [(idx, e) for (idx, _), e in zip(entries, reduced, strict=True) if e != 0]
        if batched:
            # Every entry first, then free the intermediate arrays, then allocate the
            # output, which reuses their (cache-warm) memory: ~25 % faster at N = 10^4
            # than allocating the output first.
            values, fill, kept = [], [], set()
            for k, (idx, e) in enumerate(written):
                if e.is_Atom:
                    fill.append(f"{target(idx, batched)} = {printer.doprint(e)}")
                    kept.add(e)
                else:
                    values.append(f"_out{k} = {printer.doprint(e)}")
                    fill.append(f"{target(idx, batched)} = _out{k}")
            freed = [str(symbol) for symbol, _ in replacements if symbol not in kept]
            release = [f"del {', '.join(freed)}"] if freed else []
            return {"pre": [line for _, line in binds] + [line for _, line in temps] + values + release,
                    "loop": [], "fill": fill}
        outs = [f"{target(idx, batched)} = {printer.doprint(e)}" for idx, e in written]
        if f.per_cable:
            # Pose terms once, then a loop over cables for the rest.
            return {
                "pre": [line for is_cable, line in binds if not is_cable]
                + [line for h, line in temps if h],
                "loop": [line for is_cable, line in binds if is_cable]
                + [line for h, line in temps if not h]
                + outs,
                "fill": [],
            }
        return {"pre": [line for _, line in binds] + [line for _, line in temps] + outs, "loop": [],
                "fill": []}

    shape = _output_shape(f)
    first_state = next(a.name for a in f.arguments if a.kind == STATE)
    cables = next((a.name for a in f.arguments if a.kind == CABLES), None)
    return {
        "name": f.name,
        "summary": f.summary,
        "arguments": [
            {
                "name": a.name,
                "annotation": "float" if a.kind == SCALAR else "numpy.ndarray",
                "single_shape": a.shape(False),
                "batch_shape": a.shape(True),
                "description": a.description,
            }
            for a in f.arguments
        ],
        "ops": ops,
        "single_shape": "(" + ", ".join(shape) + (",)" if len(shape) == 1 else ")"),
        "batch_shape": "(N, " + ", ".join(shape) + ")",
        "size_lines": ([f"n = {cables}.shape[0]"] if cables else []),
        "batch_size_line": f"N = {first_state}.shape[0]",
        "single": body(math_printer, batched=False),
        "batch": body(numpy_printer, batched=True),
    }


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATE_DIR),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def render_module(
    functions: Sequence[Function], *, docstring: str, script: str, template: str = "module.py.jinja"
) -> str:
    return environment().get_template(template).render(
        docstring=docstring,
        script=script,
        template=template,
        sympy_version=sp.__version__,
        functions=[_render_context(f) for f in functions],
    )
