"""Where numba caches compiled code: a folder keyed by a hash of the sources it is built
from. numba keys its own cache on the file that defines a function only, so a module that
compiles the generated kernels would go on running the old kernels after ``make derive``;
a folder per hash of that module and ``generated/`` cannot.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from cablesim.generated import dynamics as _a_generated_module


def cache_folder(module_file: str | Path) -> str | None:
    """The cache folder for the compiled functions of ``module_file`` over the generated
    kernels, or None (numba's default) when no writable cache location exists."""
    sources = [Path(module_file), *sorted(Path(_a_generated_module.__file__).parent.glob("*.py"))]
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cablesim" / "numba"
    try:
        (root / digest).mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return str(root / digest)
