"""Compiled kernels: the generated C library (``generated/c``) called through ctypes.

The library also holds the closed loop of ``cablesim/native/csrc`` (control laws, tension
distribution, plant, sensors, actuators, events, RK4), which the controllers and the
simulator call through :mod:`cablesim.native.calls`.

The NumPy functions of :mod:`cablesim.generated` are the pure path and the reference;
this module is the fast path for batches (one C call runs a whole batch, with no
intermediate arrays; :class:`cablesim.CableRobot`'s methods take it for a batch of
states whenever the library is :func:`available`) and the way the tests reach the C code. The library is built
with the system C compiler on first use (``$CC``, else ``cc``, ``gcc`` or ``clang``)
into a cache folder keyed by a hash of the sources, the compiler and its flags, so a
regenerated library is rebuilt and a stale one is never loaded::

    from cablesim.native import compiled
    mass_matrix = compiled.batch("dynamics", "mass_matrix")
    M = mass_matrix(q, params)            # as generated.dynamics.mass_matrix_batch: (N, 6, 6)

The cache folder is ``$CABLESIM_CACHE_DIR``, else ``$XDG_CACHE_HOME/cablesim``, else
``~/.cache/cablesim``. Without a compiler, :func:`library` raises
:class:`CompilerNotFound`; nothing else in cablesim needs one.

Every call checks its inputs' shapes (a wrong shape would make C read past an array):
states ``(N, k)`` for a batch (``(k,)`` for one state), ρ ``(p,)`` shared or ``(N, p)``
(p = 7 or 10, the size of the kernel's parameter model), cable arrays ``(n, 3)``.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import json
import os
import platform
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

HEADER, SOURCE, DESCRIPTION = "cablesim.h", "cablesim.c", "kernels.json"
# No contraction into fused multiply-adds, so results match NumPy's to the last bits;
# -fno-math-errno lets sqrt be one instruction, which changes no value. -O3 and the
# host's vector instructions vectorise the batches' sine and cosine (about 3x faster
# than libm's); compilers that refuse -march=native build without it.
FLAGS = ("-O3", "-std=c99", "-ffp-contract=off", "-fno-math-errno", "-fPIC", "-shared")
NATIVE = "-march=native"
COMPILERS = ("cc", "gcc", "clang")


class CompilerNotFound(RuntimeError):
    """No C compiler to build the generated library with."""


def source_dir() -> Path:
    return Path(str(resources.files("cablesim.generated") / "c"))


def loop_source_dir() -> Path:
    return Path(str(resources.files("cablesim.native") / "csrc"))


def _sources() -> list[Path]:
    """Every file the library is built from: the generated kernels, then the loop."""
    loop = loop_source_dir()
    return [source_dir() / HEADER, source_dir() / SOURCE, *sorted(loop.glob("*.h")),
            *sorted(loop.glob("*.c"))]


def find_compiler() -> str | None:
    """The C compiler to use: $CC if set, else the first of cc, gcc, clang on PATH."""
    if os.environ.get("CC"):
        return shutil.which(os.environ["CC"])
    return next((path for name in COMPILERS if (path := shutil.which(name))), None)


def cache_dir() -> Path:
    if os.environ.get("CABLESIM_CACHE_DIR"):
        return Path(os.environ["CABLESIM_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "cablesim"


def _host() -> str:
    """What -march=native depends on: the machine and, where Linux tells, its CPU features."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            features = next((line for line in cpuinfo if line.startswith(("flags", "Features"))), "")
    except OSError:
        features = platform.processor()
    return platform.machine() + features


def build(compiler: str, out_dir: Path) -> Path:
    """Compile the generated library into ``out_dir`` (atomically) and return its path.
    The file name is a hash of the sources, the compiler, its flags and the host, so a
    changed source or another machine sharing the folder never loads a stale library."""
    files = _sources()
    key = hashlib.sha256()
    for part in (compiler, *FLAGS, NATIVE, _host(), *(f.name + "\0" + f.read_text("utf-8") for f in files)):
        key.update(part.encode() + b"\0")
    target = out_dir / f"libcablesim-{key.hexdigest()[:16]}.so"
    if target.exists():
        return target
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out_dir) as tmp:
        partial = Path(tmp) / target.name
        failure: tuple[str, str] | None = None
        for flags in ((*FLAGS, NATIVE), FLAGS):  # compilers that refuse -march=native build without it
            failure = _compile(compiler, flags, [f for f in files if f.suffix == ".c"], Path(tmp), partial)
            if failure is None:
                break
        if failure is not None:
            raise RuntimeError(f"compiling cablesim's C library failed ({failure[0]}):\n{failure[1]}")
        os.replace(partial, target)  # another process may have won the race: same bytes
    return target


def _compile(compiler: str, flags: tuple[str, ...], sources: list[Path], tmp: Path, library_path: Path
             ) -> tuple[str, str] | None:
    """Every source to an object file, all at once (the generated kernels take most of the
    time, so the loop's files compile beside them), then the shared library. None on
    success, else the failed command and its messages."""
    compile_flags = [f for f in flags if f != "-shared"]
    include = ["-I", str(source_dir()), "-I", str(loop_source_dir())]
    objects = [tmp / f"{i}-{source.stem}.o" for i, source in enumerate(sources)]
    commands = [[compiler, *compile_flags, *include, "-c", str(source), "-o", str(target)]
                for source, target in zip(sources, objects, strict=True)]
    running = [subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
               for command in commands]
    messages = [process.communicate()[1] for process in running]
    for command, process, message in zip(commands, running, messages, strict=True):
        if process.returncode != 0:
            return " ".join(command), message
    link = [compiler, "-shared", *(str(o) for o in objects), "-o", str(library_path), "-lm"]
    result = subprocess.run(link, capture_output=True, text=True)
    return None if result.returncode == 0 else (" ".join(link), result.stderr)


@functools.cache
def library() -> ctypes.CDLL:
    """The C library (generated kernels and the closed loop), built on first use."""
    compiler = find_compiler()
    if compiler is None:
        where = f"$CC = {os.environ['CC']!r} is no program" if os.environ.get("CC") else "no C compiler found"
        raise CompilerNotFound(
            f"{where}: cablesim's controllers and simulator run in C, built once on "
            "first use. Install one (Debian/Ubuntu: sudo apt install gcc; Fedora: sudo dnf "
            "install gcc; macOS: xcode-select --install) or point $CC at one. The NumPy "
            "functions of cablesim.generated need none."
        )
    return ctypes.CDLL(str(build(compiler, cache_dir())))


@functools.cache
def available() -> bool:
    """Whether the C library loads here (built now if need be): the batch methods of
    :class:`cablesim.CableRobot` run it then, and the NumPy kernels where no compiler is."""
    try:
        library()
    except (CompilerNotFound, RuntimeError, OSError):
        return False
    return True


@functools.cache
def _description() -> dict[tuple[str, str], dict]:
    document = json.loads((source_dir() / DESCRIPTION).read_text("utf-8"))
    return {(k["module"], k["name"]): k for k in document["kernels"]}


def kernels() -> list[tuple[str, str]]:
    """(module, name) of every compiled kernel."""
    return list(_description())


def _describe(module: str, name: str) -> dict:
    try:
        return _description()[module, name]
    except KeyError:
        known = ", ".join(f"{m}.{n}" for m, n in _description())
        raise ValueError(f"no generated kernel {module}.{name}; the kernels are {known}") from None


def _array(name: str, value: ArrayLike, shape: tuple[int | None, ...], what: str) -> np.ndarray:
    array = np.ascontiguousarray(value, dtype=float)
    if array.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, array.shape,
                                                                                 strict=True)):
        expected = "(" + ", ".join("N" if s is None else str(s) for s in shape) + (",)" if len(shape) == 1
                                                                               else ")")
        raise ValueError(f"{name} must be {what} of shape {expected}, got shape {array.shape}")
    return array


def _pointer(array: np.ndarray) -> ctypes.c_void_p:
    return ctypes.c_void_p(array.ctypes.data)


def _wrap(module: str, name: str, batched: bool) -> Callable[..., np.ndarray]:
    spec = _describe(module, name)
    function = getattr(library(), spec["symbol"] + ("_batch" if batched else ""))
    function.restype = None
    arguments = spec["arguments"]
    shape = spec["shape"]

    def call(*values: ArrayLike) -> np.ndarray:
        if len(values) != len(arguments):
            names = ", ".join(a["name"] for a in arguments)
            raise TypeError(f"{module}.{name} takes {len(arguments)} arguments ({names}), got {len(values)}")
        keep: list[np.ndarray] = []  # the arrays whose memory the pointers refer to
        args: list[object] = []
        count = None
        if batched:
            first = next(v for a, v in zip(arguments, values, strict=True) if a["kind"] == "state")
            count = int(np.shape(first)[0]) if np.ndim(first) == 2 else None  # else refused below
            args.append(ctypes.c_size_t(count or 0))
        cables = None
        for a, value in zip(arguments, values, strict=True):
            kind, size, arg = a["kind"], a["size"], a["name"]
            if kind == "scalar":
                scalar = float(value)  # type: ignore[arg-type]
                args.append(ctypes.c_double(scalar))
                continue
            if kind == "cables":
                array = _array(arg, value, (None, size), "one row per cable")
                if cables is None:
                    cables = array.shape[0]
                    args.append(ctypes.c_size_t(cables))
                elif array.shape[0] != cables:
                    raise ValueError(f"{arg} has {array.shape[0]} rows, the other anchors {cables}")
            elif not batched:
                array = _array(arg, value, (size,), "one state")
            elif kind == "state":
                array = _array(arg, value, (count, size), "a batch, one state per row")
            else:  # params: shared by the batch, or one row per state
                shared = np.ndim(value) == 1
                array = _array(arg, value, (size,) if shared else (count, size),
                               f"({size},) or one row per state")
            keep.append(array)
            args.append(_pointer(array))
            if batched and kind == "params":
                args.append(ctypes.c_size_t(0 if array.ndim == 1 else size))
        dims = tuple(int(cables or 0) if d == "n" else int(d) for d in shape)
        out = np.empty(((count or 0,) if batched else ()) + dims)
        function(*args, _pointer(out))
        return out

    call.__name__ = name + ("_batch" if batched else "")
    call.__doc__ = f"The compiled {module}.{call.__name__}: same arguments and result as the NumPy one."
    return call


@functools.cache
def batch(module: str, name: str) -> Callable[..., np.ndarray]:
    """The compiled ``generated.<module>.<name>_batch``: same arguments, same (N, ...) result."""
    return _wrap(module, name, batched=True)


@functools.cache
def single(module: str, name: str) -> Callable[..., np.ndarray]:
    """The compiled one-state ``generated.<module>.<name>``."""
    return _wrap(module, name, batched=False)
