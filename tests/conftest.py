"""Shared fixtures: seeded samplers of states, platforms and geometries, and a NumPy
reference of the kinematics written from ``docs/model.md`` (not from the code
under test).

Every random draw goes through ``np.random.default_rng`` with a fixed seed, so a failure
reproduces exactly.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent
# derive/ is a build-time package at the top of the repository, not installed: make it
# importable however pytest is started.
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SEED = 20240611

# Property-based tests (tests/test_fuzz_*.py): derandomized, so a run is reproducible and a
# failure shows again; no example database, no deadline (the machine is shared and noisy).
# `make test` runs the default count, `make test-all` sets HYPOTHESIS_PROFILE=thorough.
settings.register_profile("default", max_examples=200, derandomize=True, database=None, deadline=None)
settings.register_profile("thorough", max_examples=3000, derandomize=True, database=None, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

# ρ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] of Table 1 (DEFAULT_ROBOT.md).
TABLE1 = np.array([15.0, 1.25, 0.75, 2.0, 0.0, 0.0, 0.0])


# ----------------------------------------------------------------- NumPy reference
def rot_x(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation(q: np.ndarray) -> np.ndarray:
    """R = Rz(θ3)·Ry(θ2)·Rx(θ1), body to world (ERRATA, eq. 3)."""
    return rot_z(q[5]) @ rot_y(q[4]) @ rot_x(q[3])


def euler_rate(q: np.ndarray) -> np.ndarray:
    """P(Θ) of eq. 5: ω_body = P Θ̇."""
    t1, t2 = q[3], q[4]
    s1, c1, s2, c2 = np.sin(t1), np.cos(t1), np.sin(t2), np.cos(t2)
    return np.array([[1.0, 0.0, -s2], [0.0, c1, s1 * c2], [0.0, -s1, c1 * c2]])


def inertia(params: np.ndarray) -> np.ndarray:
    """Ī with the products of inertia as tensor entries."""
    _, ixx, iyy, izz, ixy, ixz, iyz = params
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def omega_body(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    return euler_rate(q) @ qd[3:]


def kinetic_energy(q: np.ndarray, qd: np.ndarray, params: np.ndarray) -> float:
    w = omega_body(q, qd)
    return 0.5 * params[0] * qd[:3] @ qd[:3] + 0.5 * w @ inertia(params) @ w


def cable_vectors(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, 3) rows l_i = b_i − c − R a_i."""
    return b - q[:3] - a @ rotation(q).T


def cable_lengths(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(cable_vectors(q, a, b), axis=1)


@dataclass(frozen=True)
class Reference:
    """The NumPy reference above, handed to tests as a fixture."""

    rotation = staticmethod(rotation)
    euler_rate = staticmethod(euler_rate)
    inertia = staticmethod(inertia)
    omega_body = staticmethod(omega_body)
    kinetic_energy = staticmethod(kinetic_energy)
    cable_vectors = staticmethod(cable_vectors)
    cable_lengths = staticmethod(cable_lengths)


# ------------------------------------------------------------------------ samplers
@dataclass
class Sampler:
    """Random inputs, all from one seeded generator."""

    rng: np.random.Generator

    def params(self) -> np.ndarray:
        """A physical platform with non-zero products of inertia (positive definite Ī)."""
        mass = self.rng.uniform(2.0, 20.0)
        a = self.rng.normal(size=(3, 3))
        tensor = a @ a.T + 0.3 * np.eye(3)
        diagonal = np.diag(tensor)
        products = [tensor[0, 1], tensor[0, 2], tensor[1, 2]]
        return np.array([mass, *diagonal, *products])

    def params10(self) -> np.ndarray:
        """A physical platform in the 10-parameter model: the centre of mass up to 0.3 m
        off the reference point O, the inertia about O by the parallel-axis theorem."""
        rho7 = self.params()
        mass, c = rho7[0], self.rng.uniform(-0.3, 0.3, size=3)
        about_o = inertia(rho7) + mass * (c @ c * np.eye(3) - np.outer(c, c))
        return np.array([mass, *(mass * c), *np.diag(about_o), about_o[0, 1], about_o[0, 2],
                         about_o[1, 2]])

    def geometry(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(platform anchors (n, 3), base anchors (n, 3)): base above, spread around."""
        a = self.rng.uniform(-0.5, 0.5, size=(n, 3))
        phi = np.sort(self.rng.uniform(0.0, 2 * np.pi, size=n))
        radius = self.rng.uniform(2.0, 3.0, size=n)
        b = np.column_stack([radius * np.cos(phi), radius * np.sin(phi),
                             self.rng.uniform(2.5, 3.5, size=n)])
        return a, b

    def pose(self, size: int | None = None) -> np.ndarray:
        shape = (6,) if size is None else (size, 6)
        low = np.array([-0.5, -0.5, 0.5, -1.2, -1.2, -np.pi])
        high = np.array([0.5, 0.5, 1.5, 1.2, 1.2, np.pi])
        return self.rng.uniform(low, high, size=shape)

    def velocity(self, size: int | None = None, scale: float = 1.5) -> np.ndarray:
        shape = (6,) if size is None else (size, 6)
        return scale * self.rng.normal(size=shape)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(SEED)


@pytest.fixture
def sample() -> Sampler:
    return Sampler(np.random.default_rng(SEED))


@pytest.fixture(scope="session")
def ref() -> Reference:
    return Reference()


# ----------------------------------------------------------------------- markers
# `compiler`: the test builds or runs C (the closed loop, the compiled kernels, the
# sanitizers); without a C compiler and without a library already built it is skipped
# with the reason, not failed. `sympy`: the test needs the derivation's CAS (the
# `derive` extra); those modules skip themselves with pytest.importorskip.
def _no_compiler_reason() -> str | None:
    from cablesim.native import compiled

    if compiled.find_compiler() is not None:
        return None
    where = f"$CC = {os.environ['CC']!r} is no program" if os.environ.get("CC") else "no C compiler on PATH"
    return f"needs a C compiler ({where}; install gcc or clang, or set $CC)"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    needs_compiler = [item for item in items if item.get_closest_marker("compiler")]
    reason = _no_compiler_reason() if needs_compiler else None
    if reason:
        for item in needs_compiler:
            item.add_marker(pytest.mark.skip(reason=reason))


def _has_sympy() -> bool:
    try:
        import sympy  # noqa: F401
    except ImportError:
        return False
    return True


_SKIPPED_FOR_SYMPY: list[str] = []


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Without SymPy, modules marked `sympy` are not even imported (they import it at the top)."""
    if collection_path.name.startswith("test_") and collection_path.suffix == ".py" and not _has_sympy() \
            and "pytestmark = pytest.mark.sympy" in collection_path.read_text():
        _SKIPPED_FOR_SYMPY.append(collection_path.name)
        return True
    return None


def pytest_terminal_summary(terminalreporter: Any) -> None:
    if _SKIPPED_FOR_SYMPY:
        names = ", ".join(sorted(_SKIPPED_FOR_SYMPY))
        terminalreporter.write_line(f"skipped {len(_SKIPPED_FOR_SYMPY)} modules that need SymPy "
                                    f"(pip install -e '.[derive]'): {names}")
