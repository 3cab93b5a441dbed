"""The language-neutral description of a generated kernel.

A :class:`Function` declares one quantity: its arguments and its SymPy expression.
:func:`lower` turns it into a :class:`Kernel`, which every backend prints from and
nothing else: the scalar inputs with the argument and flat index they are read from,
one ``cse`` of all outputs (temporaries in evaluation order, each marked whether it
depends on a cable), and the outputs with their cell in the output array. So the
Python and the C code of a quantity run the same intermediate terms and cannot drift.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

STATE = "state"  # one row per state; (6,) single, (N, 6) batched
PARAMS = "params"  # (7,) shared by the batch, or (N, 7)
SCALAR = "scalar"  # a float shared by the batch
CABLES = "cables"  # (n, 3), one row per cable, shared by the batch

CABLE = "i"  # stands for the cable index in an output cell and a shape ("n" cables)
CABLE_COUNT = "n"


@dataclass(frozen=True)
class Argument:
    name: str
    symbols: tuple[sp.Symbol, ...]
    kind: str
    description: str

    @property
    def size(self) -> int:
        """Scalars in one row (one state, one cable)."""
        return len(self.symbols)


@dataclass(frozen=True)
class Function:
    """One generated quantity.

    ``expression`` is the whole output, or for ``per_cable`` functions the output of a
    single cable, repeated over the rows of the CABLES arguments and laid out as
    columns (``(rows, n)``, like the structure matrix) or rows (``(n, cols)``). A
    one-column expression is a vector ``(rows,)`` unless ``matrix`` is set (a regressor of
    one parameter is ``(rows, 1)``).
    """

    name: str
    summary: str
    arguments: tuple[Argument, ...]
    expression: sp.Matrix
    per_cable: bool = False
    cable_layout: str = "columns"
    matrix: bool = False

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
        if self.cable_layout not in ("columns", "rows"):
            raise ValueError(f"{self.name}: cable_layout must be 'columns' or 'rows'")


@dataclass(frozen=True)
class Input:
    """A scalar the kernel reads: ``argument[index]`` of one row (state or cable)."""

    symbol: sp.Symbol
    argument: Argument
    index: int


@dataclass(frozen=True)
class Temporary:
    symbol: sp.Symbol
    expression: sp.Expr
    per_cable: bool  # depends on a cable's anchors; otherwise computed once per state


@dataclass(frozen=True)
class Output:
    """One entry of the output: its cell (CABLE where the cable index goes) and value."""

    cell: tuple[int | str, ...]
    expression: sp.Expr


@dataclass(frozen=True)
class Kernel:
    name: str
    summary: str
    arguments: tuple[Argument, ...]
    inputs: tuple[Input, ...]  # only the symbols the expression uses, in argument order
    temporaries: tuple[Temporary, ...]
    outputs: tuple[Output, ...]  # every entry, zeros included, in row-major order
    shape: tuple[int | str, ...]  # of one state's output; CABLE_COUNT for the cables
    per_cable: bool
    ops: int  # sympy.count_ops of temporaries and outputs

    @property
    def cables(self) -> Argument | None:
        return next((a for a in self.arguments if a.kind == CABLES), None)


def sections(comment: str, inputs: Sequence[str], intermediate: Sequence[str],
             outputs: Sequence[str]) -> list[str]:
    """The lines of a body under the headings every backend prints (SymForce's layout):
    ``comment`` is the language's comment format with a ``{}`` for the heading."""
    lines: list[str] = []
    for heading, part in (("Inputs", inputs), ("Intermediate terms", intermediate), ("Outputs", outputs)):
        if part:
            lines += [comment.format(heading), *part]
    return lines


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


def lower(f: Function) -> Kernel:
    rows, cols = f.expression.shape
    cells: list[tuple[int | str, ...]]
    if f.per_cable:
        shape: tuple[int | str, ...] = (rows, CABLE_COUNT) if f.cable_layout == "columns" else (
            CABLE_COUNT, rows)
        cells = [(r, CABLE) if f.cable_layout == "columns" else (CABLE, r) for r in range(rows)]
        entries = [f.expression[r, 0] for r in range(rows)]
    elif cols == 1 and not f.matrix:
        shape, cells, entries = (rows,), [(r,) for r in range(rows)], list(f.expression)
    else:
        shape = (rows, cols)
        cells = [(r, c) for r in range(rows) for c in range(cols)]
        entries = [f.expression[r, c] for r in range(rows) for c in range(cols)]
    replacements, reduced = sp.cse(entries, symbols=sp.numbered_symbols("_t"), order="canonical")
    cable_symbols = {s for a in f.arguments if a.kind == CABLES for s in a.symbols}
    used = f.expression.free_symbols
    return Kernel(
        name=f.name,
        summary=f.summary,
        arguments=f.arguments,
        inputs=tuple(Input(s, a, k) for a in f.arguments for k, s in enumerate(a.symbols) if s in used),
        temporaries=tuple(
            Temporary(s, e, d)
            for (s, e), d in zip(replacements, _cable_dependent(replacements, cable_symbols), strict=True)
        ),
        outputs=tuple(Output(c, e) for c, e in zip(cells, reduced, strict=True)),
        shape=shape,
        per_cable=f.per_cable,
        ops=sp.count_ops([e for _, e in replacements] + list(reduced)),
    )
