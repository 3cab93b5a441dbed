"""The C backend: every kernel as a C99 function of one header and one source.

Conventions of the emitted code (the header repeats them for its readers):

* no heap allocation, no global state; inputs are ``const``, the caller provides ``out``
  and every entry of it is written (zeros included);
* arrays are row-major: a (6, n) structure matrix has entry (r, i) at ``out[n*r + i]``,
  cable arrays (n, 3) have cable i's row at ``a[3*i + 0..2]``;
* ``name_batch`` evaluates the same terms at ``count`` states laid out one after another
  (states (count, 6), output (count, ...)); a ``params_stride`` of 0 shares one ρ across
  the batch, ρ's size (7 or 10) reads one row per state. It takes the sines and cosines of the angles in
  blocks from ``cablesim_sincos`` (a polynomial that compilers vectorise, within 1 ulp of
  libm), which makes it 1.5-2x faster than calling libm per state; the one-state
  functions call libm.

The C symbols are ``<prefix>_<module>_<name>``, so the structure matrix of both forms
can live in one library; the prefix is ``cablesim`` for the spatial library and
``cablesim_<pattern>`` for a motion pattern's (``cablesim_1r2t_sincos`` its sine-cosine),
so all of them link into one program.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from math import prod

import mpmath
import sympy as sp
from sympy.printing.c import C99CodePrinter

from derive.codegen.kernel import (
    CABLE,
    CABLE_COUNT,
    CABLES,
    PARAMS,
    SCALAR,
    STATE,
    Argument,
    Kernel,
    sections,
)
from derive.codegen.templating import SCRIPT, render

DESCRIPTION = "kernels.json"
HEADER_TEMPLATE = "c/header.h.jinja"
SOURCE_TEMPLATE = "c/source.c.jinja"
PREFIX = "cablesim"
COMMENT = "/* {} */"


class _Printer(C99CodePrinter):
    """C99 with squares as products and 1/sqrt as such (not pow(x, -1.0/2.0))."""

    def _print_Pow(self, expr: sp.Pow) -> str:
        base = self.parenthesize(expr.base, sp.printing.precedence.PRECEDENCE["Mul"])
        if expr.exp == 2:
            return f"{base}*{base}"
        if expr.exp == sp.Rational(-1, 2):
            return f"1.0/sqrt({self._print(expr.base)})"
        return str(super()._print_Pow(expr))


def _sincos_constants() -> dict:
    """Constants of cablesim_sincos, computed here at 100 digits and rounded once to double:
    π/2 in three pieces (Cody-Waite: the first two of 33 bits, so n·piece is exact for
    |n| < 2^20) and the Taylor coefficients of sin and cos on [−π/4, π/4] up to degree 18,
    whose truncation error (< 1e-19) is far below the rounding of the result."""
    with mpmath.workdps(100):
        half_pi, pieces = mpmath.pi / 2, []
        rest = half_pi
        for bits in (33, 33, 53):
            exponent = int(mpmath.floor(mpmath.log(abs(rest), 2)))
            scale = mpmath.mpf(2) ** (bits - 1 - exponent)
            pieces.append(mpmath.nint(rest * scale) / scale)
            rest -= pieces[-1]
        return {
            "pio2": [repr(float(p)) for p in pieces],
            "two_over_pi": repr(float(2 / mpmath.pi)),
            "sin": [repr(float((-1) ** j / mpmath.factorial(2 * j + 1))) for j in range(1, 9)],
            "cos": [repr(float((-1) ** j / mpmath.factorial(2 * j))) for j in range(2, 10)],
            # |x| below this (2^19 π/2) takes the polynomial; larger, inf and nan take libm
            "limit": repr(float(2**19 * half_pi)),
        }


def symbol(module: str, name: str, prefix: str = PREFIX) -> str:
    return f"{prefix}_{module}_{name}"


def _extent(dim: int | str) -> str:
    return "n" if dim == CABLE_COUNT else str(dim)


def _output_size(k: Kernel) -> str:
    """Entries of one state's output, as a C expression."""
    fixed = prod(d for d in k.shape if isinstance(d, int))
    return f"{fixed}*n" if CABLE_COUNT in k.shape else str(fixed)


def _flat(cell: tuple[int | str, ...], shape: tuple[int | str, ...]) -> str:
    """Row-major offset of ``cell`` in an array of ``shape``, as a C expression."""
    offset, terms = 0, []
    for d, index in enumerate(cell):
        fixed = prod(s for s in shape[d + 1:] if isinstance(s, int))
        symbolic = CABLE_COUNT in shape[d + 1:]
        if index == CABLE:
            terms.append("*".join(([str(fixed)] if fixed != 1 else []) + ["_i"]))
        elif symbolic:
            if index:
                terms.append(f"{fixed * int(index)}*n" if fixed * int(index) != 1 else "n")
        else:
            offset += fixed * int(index)
    return " + ".join(terms + ([str(offset)] if offset or not terms else []))


def _layout(k: Kernel) -> str:
    dims = ", ".join(_extent(d) for d in k.shape)
    if len(k.shape) == 1:
        return f"({dims},), entry r at out[r]"
    rows, cols = k.shape
    if cols == CABLE_COUNT:
        return f"({dims}) row-major, entry (r, i) at out[n*r + i]: column i is cable i's"
    if rows == CABLE_COUNT:
        return f"({dims}) row-major, entry (i, c) at out[{cols}*i + c]: row i is cable i's"
    return f"({dims}) row-major, entry (r, c) at out[{cols}*r + c]"


def _parameters(k: Kernel, batched: bool) -> list[dict]:
    """The C parameters in order, each with its declaration, name and documentation."""
    params = []

    def add(decl: str, doc: str) -> None:
        params.append({"decl": decl, "name": decl.split(" ")[-1].lstrip("*").split("[")[0], "doc": doc})

    if batched:
        add("size_t count", "number of states in the batch")
    for a in k.arguments:
        if a is k.cables:
            add("size_t n", "number of cables")
        if a.kind == SCALAR:
            add(f"double {a.name}", a.description)
        elif a.kind == CABLES:
            add(f"const double *{a.name}", f"(n, {a.size}) {a.description}")
        elif not batched:
            add(f"const double {a.name}[{a.size}]", f"({a.size},) {a.description}")
        elif a.kind == STATE:
            add(f"const double *{a.name}", f"(count, {a.size}) {a.description}")
        else:
            add(f"const double *{a.name}", f"({a.size},) or (count, {a.size}) {a.description}")
            add(f"size_t {a.name}_stride", f"0: one {a.name} shared by every state; {a.size}: row k "
                f"at {a.name} + {a.size}*k")
    size = _output_size(k)
    if batched:
        add("double *out", f"(count, {size}): state k's output at out + {size}*k, {_layout(k)}")
    else:
        add(f"double out[{size}]" if CABLE_COUNT not in k.shape else "double *out", _layout(k))
    return params


def _trig_inputs(k: Kernel) -> list[sp.Symbol]:
    """State inputs whose sine or cosine the kernel takes (in input order)."""
    state = {i.symbol for i in k.inputs if i.argument.kind == STATE}
    found = {f.args[0] for e in _expressions(k) for f in e.atoms(sp.sin, sp.cos) if f.args[0] in state}
    return [i.symbol for i in k.inputs if i.symbol in found]


def _expressions(k: Kernel) -> list[sp.Expr]:
    return [t.expression for t in k.temporaries] + [o.expression for o in k.outputs]


def _body(k: Kernel, batched: bool) -> dict:
    """The lines of one state's evaluation: "pre" once per state (the pose terms of a cable
    function), "loop" once per cable. The batch form reads state k of each array and takes
    sin and cos of the angles from the blocks that cablesim_sincos filled."""
    printer = _Printer()
    trig = _trig_inputs(k) if batched else []
    given = {f(s): sp.Symbol(f"{f.__name__}_{s}") for s in trig for f in (sp.sin, sp.cos)}
    expressions = [e.xreplace(given) for e in _expressions(k)]
    referenced = set().union(*(e.free_symbols for e in expressions))

    def bind(a: Argument, index: int) -> str:
        if a.kind == CABLES:
            return f"{a.name}[{a.size}*_i + {index}]"
        if batched:
            row = f"{a.size}*_k" if a.kind == STATE else f"{a.name}_stride*_k"
            return f"{a.name}[{row} + {index}]"
        return f"{a.name}[{index}]"

    temps = [(t.per_cable, f"const double {t.symbol} = {printer.doprint(e)};")
             for t, e in zip(k.temporaries, expressions[:len(k.temporaries)], strict=True)]
    offset = f"{_output_size(k)}*_k + " if batched else ""
    outs = [f"out[{offset}{_flat(o.cell, k.shape)}] = {printer.doprint(e)};"
            for o, e in zip(k.outputs, expressions[len(k.temporaries):], strict=True)]
    binds = [(i.argument.kind == CABLES, f"const double {i.symbol} = {bind(i.argument, i.index)};")
             for i in k.inputs if i.argument.kind != SCALAR and i.symbol in referenced]
    # (a kernel may take only the cosine of an angle, e.g. cos² θ1 of the 2R3T mass matrix)
    binds += [(False, f"const double {f}_{s} = {f}_{s}_block[_j];") for s in trig for f in ("sin", "cos")
              if sp.Symbol(f"{f}_{s}") in referenced]
    # The template's and the bodies' own locals (_start, _size, _j, _k, _i) begin with an
    # underscore, as the CSE temporaries do: an input named so, or like an argument, would
    # shadow one (-Wshadow), so the derivation refuses it.
    clashing = sorted(str(i.symbol) for i in k.inputs if i.argument.kind != SCALAR  # itself an argument
                      and (str(i.symbol).startswith("_")
                           or str(i.symbol) in {p["name"] for p in _parameters(k, batched)}))
    if clashing:
        raise ValueError(f"{k.name}: input symbols {clashing} would shadow a C argument or local")
    if k.per_cable:
        return {"pre": sections(COMMENT, [line for c, line in binds if not c],
                                [line for c, line in temps if not c], []),
                "loop": sections(COMMENT, [line for c, line in binds if c],
                                 [line for c, line in temps if c], outs)}
    return {"pre": sections(COMMENT, [line for _, line in binds], [line for _, line in temps], outs),
            "loop": []}


def _unused(k: Kernel, batched: bool) -> list[str]:
    """(void) casts for the arguments a kernel does not read (e.g. q of the gravity vector,
    and with ρ the batch's stride of it: a point mass's c reads no ρ)."""
    used = {i.argument.name for i in k.inputs}
    return [f"(void){name};" for a in k.arguments if a.name not in used
            for name in (a.name, *([f"{a.name}_stride"] if batched and a.kind == PARAMS else []))]


def _block(prefix: str) -> str:
    """The macro of the states per block of sines and cosines."""
    return f"{prefix.upper()}_BLOCK"


def _blocks(k: Kernel, prefix: str) -> dict:
    """The batch's sine and cosine blocks: their declarations and the calls that fill them."""
    trig, block = _trig_inputs(k), _block(prefix)
    inputs = {i.symbol: i for i in k.inputs}
    return {
        "declare": [f"double sin_{s}_block[{block}], cos_{s}_block[{block}];" for s in trig],
        "fill": [f"{prefix}_sincos(_size, {inputs[s].argument.name} + {inputs[s].argument.size}*_start + "
                 f"{inputs[s].index}, {inputs[s].argument.size}, sin_{s}_block, cos_{s}_block);"
                 for s in trig],
    }


def _context(module: str, k: Kernel, prefix: str) -> dict:
    name = symbol(module, k.name, prefix)
    return {
        "name": name,
        "summary": k.summary,
        "ops": k.ops,
        "single": _parameters(k, batched=False),
        "batch": _parameters(k, batched=True),
        "unused": _unused(k, batched=False),
        "batch_unused": _unused(k, batched=True),
        "body": _body(k, batched=False),
        "batch_body": _body(k, batched=True),
        "blocks": _blocks(k, prefix),
        "block": _block(prefix),
    }


def _layout_macros(module: str, layout: Mapping, prefix: str) -> dict:
    """The names and values of the macros that give a module's ρ layout to C code."""
    prefix = f"{prefix}_{module}".upper()
    first, inertia = layout.get("first_moment"), layout.get("inertia")
    return {"macro": f"{prefix}_PARAMS", "names": list(layout["names"]),
            "mass": (f"{prefix}_MASS", layout["mass"]),
            "first_moment": None if first is None else (f"{prefix}_FIRST_MOMENT", list(first)),
            "inertia": None if inertia is None else (f"{prefix}_INERTIA", [k for row in inertia
                                                                             for k in row])}


def describe(modules: Mapping[str, tuple[str, Sequence[Kernel]]], prefix: str = PREFIX) -> str:
    """kernels.json: each C function's argument kinds and sizes and output shape, for a
    foreign-function caller (cablesim.native.compiled) that cannot read the header."""
    kernels = [
        {
            "module": module,
            "name": k.name,
            "symbol": symbol(module, k.name, prefix),
            "arguments": [{"name": a.name, "kind": a.kind, "size": a.size} for a in k.arguments],
            "shape": list(k.shape),
            "ops": k.ops,
        }
        for module, (_, kernels) in modules.items()
        for k in kernels
    ]
    head = json.dumps({"generated_by": SCRIPT, "sympy_version": sp.__version__})[:-1]
    rows = ",\n  ".join(json.dumps(k, ensure_ascii=False) for k in kernels)
    return f'{head},\n "kernels": [\n  {rows}\n ]\n}}\n'


def render_library(modules: Mapping[str, tuple[str, Sequence[Kernel]]], *, docstring: str,
                   parameters: Mapping[str, Mapping], prefix: str = PREFIX) -> dict[str, str]:
    """File name -> text of the header, the source and the kernel description;
    ``parameters`` is the layout of the ρ that the kernels of a module take (its names and
    the indices of m and, where the model has them all, of m·c and Ī, as
    derive.build.parameter_layouts gives them). Every C name begins with ``prefix`` (the
    header and source are ``<prefix>.h`` and ``<prefix>.c``), so libraries of several
    motion patterns link into one program."""
    sections = [{"module": m, "doc": doc, "functions": [_context(m, k, prefix) for k in kernels],
                 "params": _layout_macros(m, parameters[m], prefix) if m in parameters else None}
                for m, (doc, kernels) in modules.items()]
    header = f"{prefix}.h"
    return {
        header: render(HEADER_TEMPLATE, docstring=docstring, header=header, sections=sections, prefix=prefix),
        f"{prefix}.c": render(SOURCE_TEMPLATE, docstring=docstring, header=header, sections=sections,
                              sincos=_sincos_constants(), prefix=prefix),
        DESCRIPTION: describe(modules, prefix),
    }
