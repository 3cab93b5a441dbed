"""The package's layers (docs/architecture.md): every module imports only from its own layer
or those below it, and the few packages that may touch C, matplotlib, Dask or Arrow are the
only ones that do. Read from the source with ``ast``: imports inside functions count (they
run), imports under ``if TYPE_CHECKING:`` do not (they never run)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cablesim"

# Bottom to top; a module may import its own layer and every layer below it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("cablesim.generated",),
    ("cablesim.checks", "cablesim.memory", "cablesim.jitcache", "cablesim.failures"),
    ("cablesim.native",),
    ("cablesim.tensions",),
    ("cablesim.model",),
    ("cablesim.analysis",),
    ("cablesim.planning",),
    ("cablesim.identification",),
    ("cablesim.control",),
    ("cablesim.sim",),
    ("cablesim.io",),
    ("cablesim.report",),
    ("cablesim.experiments",),
    ("cablesim.cli",),
)
# The package's own __init__ (lazy public names) and __main__ sit above every layer.
TOP = ("cablesim", "cablesim.__main__")
# Third-party packages only one layer may import.
ONLY_IN = {
    "ctypes": "cablesim.native",
    "matplotlib": "cablesim.report",
    "dask": "cablesim.experiments",
    "distributed": "cablesim.experiments",
    "pyarrow": "cablesim.experiments",
    "toppra": "cablesim.planning",
}
NEVER = ("sympy", "symengine")  # build time only: the runtime never imports a CAS


def layer_of(module: str) -> int:
    for index, members in enumerate(LAYERS):
        if any(module == m or module.startswith(m + ".") for m in members):
            return index
    if module in TOP:
        return len(LAYERS)
    raise AssertionError(f"{module} is in no layer: add it to LAYERS and docs/architecture.md")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_module(name: str) -> bool:
    path = PACKAGE.parent / name.replace(".", "/")
    return path.is_dir() or path.with_suffix(".py").exists()


def _type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def runtime_imports(source: str, module: str, is_package: bool) -> list[tuple[int, str]]:
    """(line, imported module) of every import that runs, relative ones resolved."""
    found: list[tuple[int, str]] = []

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _type_checking(child):
                for other in child.orelse:
                    visit(other)
                continue
            if isinstance(child, ast.Import):
                found.extend((child.lineno, alias.name) for alias in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = module.split(".")
                    base = base[: len(base) - child.level + (1 if is_package else 0)]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                found.append((child.lineno, target))
                # `from cablesim import x` imports the module cablesim.x when there is one
                found.extend((child.lineno, f"{target}.{alias.name}") for alias in child.names
                             if _is_module(f"{target}.{alias.name}"))
            visit(child)

    visit(ast.parse(source))
    return found


def problems(path: Path, source: str | None = None) -> list[str]:
    """What is wrong with the imports of the module at ``path`` (or of ``source`` as if it
    were that module)."""
    module = module_name(path)
    text = path.read_text() if source is None else source
    mine = layer_of(module)
    found = []
    for line, target in runtime_imports(text, module, path.name == "__init__.py"):
        where = f"{path.relative_to(PACKAGE.parent)}:{line}"
        top = target.split(".")[0]
        if top == "cablesim" and target not in TOP and layer_of(target) > mine:
            found.append(f"{where}: {module} (layer {mine}) imports {target} (layer {layer_of(target)}), "
                         "which is above it")
        if top in ONLY_IN and not (module == ONLY_IN[top] or module.startswith(ONLY_IN[top] + ".")):
            found.append(f"{where}: {module} imports {top}, which only {ONLY_IN[top]} may import")
        if top in NEVER:
            found.append(f"{where}: {module} imports {top}, a build-time package")
    return found


def modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_import_runs_down_the_layers():
    found = [problem for path in modules() for problem in problems(path)]
    assert not found, "\n".join(found)


@pytest.mark.parametrize("source, expected", [
    ("from cablesim.report import plots\n", "which is above it"),
    ("def f():\n    from cablesim.cli import main\n", "which is above it"),
    ("import ctypes\n", "only cablesim.native may import"),
    ("import matplotlib.pyplot\n", "only cablesim.report may import"),
    ("import pyarrow.parquet\n", "only cablesim.experiments may import"),
    ("import toppra\n", "only cablesim.planning may import"),
    ("import sympy\n", "a build-time package"),
])
def test_the_layer_check_finds_what_it_must(source, expected):
    """The check itself, on a model module that imports what it may not."""
    found = problems(PACKAGE / "model" / "robot.py", source)
    assert found and all(expected in problem for problem in found), found


def test_type_checking_imports_are_not_edges():
    source = "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from cablesim.sim.scenario import X\n"
    assert problems(PACKAGE / "model" / "robot.py", source) == []


def test_every_module_is_in_a_layer():
    for path in modules():
        layer_of(module_name(path))
