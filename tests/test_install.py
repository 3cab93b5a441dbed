"""The wheel and the sdist as a user gets them: built from the tracked sources, installed
into a new virtual environment, imported and run from a folder outside the source tree.

An editable install (`make setup`) hides a package or a data file the wheel lacks; these
tests do not use it. The new environment gets cablesim from the wheel alone; its
dependencies come from this environment's site-packages through a .pth file (the same
versions, without fetching them again). The C library is built from the installed sources
into an empty cache folder.
"""

from __future__ import annotations

import ast
import importlib.metadata
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from pathlib import Path

import pytest

from cablesim.io.datafile import read_run
from tests.io.test_caspr import bodies_xml, cables_xml

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_FOLDERS = {"cablesim": "cablesim", "generated": "cablesim/generated"}  # source -> installed


def _tracked() -> list[str]:
    """Tracked files of the repository, or every file when it is no git checkout."""
    result = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True)
    if result.returncode == 0:
        return [name for name in result.stdout.decode().split("\0") if name]
    return [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file() and ".venv" not in p.parts]


def _installed_name(source: str) -> str | None:
    """Where a tracked file lands in the wheel, or None when it is not part of the package."""
    top, _, rest = source.partition("/")
    if top not in PACKAGE_FOLDERS or not rest:
        return None
    return f"{PACKAGE_FOLDERS[top]}/{rest}"


def _build(tmp_path: Path, kind: str) -> Path:
    """A wheel, or an sdist, from a copy of the tracked sources (no build/ in the work tree)."""
    source = tmp_path / "src"
    if not source.exists():
        for name in _tracked():
            target = source / name
            if (ROOT / name).is_file():
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(ROOT / name, target)
    out = tmp_path / f"dist-{kind}"
    out.mkdir()
    if kind == "wheel":
        command = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                   "-w", str(out), str(source)]
    else:
        command = [sys.executable, "-c",
                   f"from setuptools import build_meta; build_meta.build_sdist({str(out)!r})"]
    result = subprocess.run(command, cwd=source, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    (built,) = out.iterdir()
    return built


def _new_environment(tmp_path: Path, wheel: Path) -> Path:
    """A virtual environment holding the wheel; returns its bin folder."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                               check=True, capture_output=True, text=True).stdout.strip())
    (site / "dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    result = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q",
                             "--no-deps", "--no-index", str(wheel)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return venv / "bin"


def _run(bin_dir: Path, cwd: Path, *args: str) -> str:
    env = {key: value for key, value in os.environ.items() if not key.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env |= {"PATH": f"{bin_dir}{os.pathsep}{env.get('PATH', '')}", "CABLESIM_CACHE_DIR": str(cwd / "cache"),
            "XDG_CACHE_HOME": str(cwd / "xdg-cache"), "MPLBACKEND": "Agg"}
    result = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, (f"{' '.join(args)} exited {result.returncode}:\n"
                                    f"{result.stdout}\n{result.stderr}")
    return result.stdout


def _every_command(bin_dir: Path, work: Path) -> None:
    """Each command of the command line once, on small inputs, as a user would chain them."""
    cablesim = str(bin_dir / "cablesim")
    assert re.match(r"cablesim \d", _run(bin_dir, work, cablesim, "--version"))
    assert "suspended8" in _run(bin_dir, work, cablesim, "robots")
    (work / "mine.toml").write_text(_run(bin_dir, work, cablesim, "robots", "--show", "default"))
    _run(bin_dir, work, cablesim, "check", "mine.toml")
    _run(bin_dir, work, cablesim, "reproduce", "--duration", "0.5", "--out", "paper")
    assert (work / "paper" / "fig07.png").is_file()
    _run(bin_dir, work, cablesim, "excite", "--duration", "4", "--out", "excitation")
    _run(bin_dir, work, cablesim, "simulate", "--controller", "inverse-dynamics", "--estimate", "table1",
         "--trajectory", "excitation/excitation.csv", "--record", "run.csv", "--out", "recorded")
    assert read_run(work / "recorded" / "run.csv").poses is not None
    _run(bin_dir, work, cablesim, "identify", "--data", "recorded/run.csv", "--out", "identified")
    _run(bin_dir, work, cablesim, "calibrate", "--data", "recorded/run.csv", "--out", "calibrated")
    _run(bin_dir, work, cablesim, "calibration-poses", "--robot", "cogiro", "--count", "12", "--out", "poses")
    _run(bin_dir, work, cablesim, "export", "c", "--robot", "suspended8", "--out", "suspended8.h")
    _run(bin_dir, work, cablesim, "show", "--out", "drawing")
    _run(bin_dir, work, cablesim, "workspace", "--resolution", "5", "--out", "workspace")
    _run(bin_dir, work, cablesim, "retime", "--grid", "300", "--out", "retimed")
    _run(bin_dir, work, cablesim, "simulate", "--controller", "inverse-dynamics", "--estimate", "table1",
         "--trajectory", "retimed/retimed.csv", "--out", "fast")
    (work / "sweep.toml").write_text('robot = "default"\ncontrollers = ["adaptive", "slotine-li"]\nruns = 2\n'
                                     'seed = 1\nduration = 0.5\n[vary]\n'
                                     '"platform.mass" = { uniform = [14.0, 16.0] }\n')
    _run(bin_dir, work, cablesim, "sweep", "sweep.toml", "--workers", "1", "--out", "sweep")
    assert json.loads((work / "sweep" / "cablesim-run.json").read_text())
    (work / "Test_bodies.xml").write_text(bodies_xml())
    (work / "Test_cables.xml").write_text(cables_xml())
    _run(bin_dir, work, cablesim, "import", "caspr", "Test_bodies.xml", "Test_cables.xml",
         "--out", "caspr.toml")
    _run(bin_dir, work, cablesim, "check", "caspr.toml")


def _import_every_module(bin_dir: Path, work: Path) -> None:
    code = ("import importlib, pkgutil, sys, cablesim\n"
            "names = [m.name for m in pkgutil.walk_packages(cablesim.__path__, 'cablesim.')\n"
            "         if not m.name.endswith('__main__')]  # which runs the command line\n"
            "for name in names: importlib.import_module(name)\n"
            "print(cablesim.__file__, len(names))")
    where, count = _run(bin_dir, work, str(bin_dir / "python"), "-c", code).split()
    assert Path(where).is_relative_to(bin_dir.parent), f"cablesim came from {where}, not the new environment"
    assert int(count) >= 30


@pytest.mark.slow
def test_the_wheel_holds_every_file_of_the_package_and_no_other_top_level(tmp_path):
    wheel = _build(tmp_path, "wheel")
    names = set(zipfile.ZipFile(wheel).namelist())
    wanted = {n for n in map(_installed_name, _tracked()) if n is not None}
    assert not wanted - names, f"tracked files the wheel lacks: {sorted(wanted - names)}"
    top_level = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert top_level == {"cablesim"}, top_level


@pytest.mark.slow
def test_the_installed_wheel_imports_and_runs_every_command(tmp_path):
    bin_dir = _new_environment(tmp_path, _build(tmp_path, "wheel"))
    work = tmp_path / "work"
    work.mkdir()
    _import_every_module(bin_dir, work)
    _every_command(bin_dir, work)
    assert any((work / "cache").rglob("*.so")), "the C library was not built from the installed sources"


@pytest.mark.slow
def test_the_sdist_holds_the_sources_and_builds_a_wheel_that_runs(tmp_path):
    sdist = _build(tmp_path, "sdist")
    with tarfile.open(sdist) as archive:
        names = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
        archive.extractall(tmp_path / "unpacked", filter="data")
    wanted = {n for n in _tracked() if _installed_name(n) is not None}
    assert not wanted - names, f"tracked files the sdist lacks: {sorted(wanted - names)}"
    (unpacked,) = (tmp_path / "unpacked").iterdir()
    out = tmp_path / "from-sdist"
    result = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                             "-w", str(out), str(unpacked)], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    (wheel,) = out.glob("*.whl")
    bin_dir = _new_environment(tmp_path, wheel)
    work = tmp_path / "work"
    work.mkdir()
    _import_every_module(bin_dir, work)
    _run(bin_dir, work, str(bin_dir / "cablesim"), "simulate", "--controller", "adaptive", "--estimate",
         "table2", "--duration", "0.5", "--out", "run")


def _third_party_imports() -> set[str]:
    """Top-level modules that cablesim's own files import, outside the standard library."""
    modules = set()
    for path in [*(ROOT / "cablesim").rglob("*.py"), *(ROOT / "generated").rglob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                modules |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                modules.add(node.module.split(".")[0])
    return modules - set(sys.stdlib_module_names) - {"cablesim"}


def _normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_imported_library_is_a_declared_dependency():
    """A runtime import of a package that pyproject.toml does not require works in the
    development environment and fails for every user of the wheel."""
    declared = set()
    for requirement in importlib.metadata.requires("cablesim") or []:
        if "extra ==" in requirement:
            continue
        match = re.match(r"([\w.-]+)(?:\[([\w,\s-]+)\])?", requirement)
        assert match, requirement
        name, extras = match.group(1), match.group(2) or ""
        declared.add(_normal(name))
        for extra in filter(None, map(str.strip, extras.split(","))):  # what dask[distributed] brings
            declared |= {_normal(re.match(r"[\w.-]+", r).group(0))  # type: ignore[union-attr]
                         for r in importlib.metadata.requires(name) or [] if f'extra == "{extra}"' in r}
    distributions = importlib.metadata.packages_distributions()
    undeclared = {module: distributions.get(module, ["?"]) for module in _third_party_imports()
                  if not {_normal(d) for d in distributions.get(module, [])} & declared}
    assert not undeclared, f"imported by cablesim but not in [project] dependencies: {undeclared}"
