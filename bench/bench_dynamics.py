"""Derivation time, and the generated dynamics against two baselines.

(a) `make derive`: ``python -m derive --out <tmp>`` in a new process, median of 3.
(b) M, c, K (n = 6, default robot geometry) and Y, one state and a batch of N = 10,000:
    the generated code (cablesim.generated.dynamics) against
    * ``sympy.lambdify(args, expr, modules="numpy", cse=True)`` of the same expressions
      (K: the one-cable column, called with the anchor columns as arrays so that it
      broadcasts over the cables; batches: every argument an array over the batch);
    * a plain NumPy implementation written by hand (R, P from np functions,
      blkdiag(m·I, Pᵀ Ī P), ...).
All three are checked to agree before they are timed. Targets: derive under 15 s; each
generated single-state function at most 0.5× the lambdified one's time; each batched one
no slower than the lambdified broadcast one.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import sympy as sp

from bench.timing import median_seconds, table
from cablesim import load_robot
from cablesim.generated import dynamics as gen
from derive import model

ROOT = Path(__file__).resolve().parent.parent
BATCH = 10_000
SEED = 7
DERIVE_TARGET_S = 15.0
SINGLE_TARGET = 0.5  # generated / lambdify, one state
BATCH_TARGET = 1.0  # generated / lambdify, N states


# ------------------------------------------------------------------ (a) derive
def derive_seconds(runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "derive", "--out", out], cwd=ROOT, check=True,
                           capture_output=True)
            times.append(time.perf_counter() - start)
    return sorted(times)[len(times) // 2]


# ------------------------------------------------------------ hand-written NumPy
def _rotation(t: np.ndarray) -> np.ndarray:
    """R = Rz(θ3) Ry(θ2) Rx(θ1) for t of shape (..., 3): (..., 3, 3)."""
    c, s = np.cos(t), np.sin(t)
    one, zero = np.ones_like(t[..., 0]), np.zeros_like(t[..., 0])
    rx = np.stack([one, zero, zero, zero, c[..., 0], -s[..., 0], zero, s[..., 0], c[..., 0]], -1)
    ry = np.stack([c[..., 1], zero, s[..., 1], zero, one, zero, -s[..., 1], zero, c[..., 1]], -1)
    rz = np.stack([c[..., 2], -s[..., 2], zero, s[..., 2], c[..., 2], zero, zero, zero, one], -1)
    shape = t.shape[:-1] + (3, 3)
    return rz.reshape(shape) @ ry.reshape(shape) @ rx.reshape(shape)


def _euler_rate(t: np.ndarray, rates: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """P(Θ) and, given Θ̇, Ṗ: (..., 3, 3) each."""
    c1, s1, c2, s2 = np.cos(t[..., 0]), np.sin(t[..., 0]), np.cos(t[..., 1]), np.sin(t[..., 1])
    zero, one = np.zeros_like(c1), np.ones_like(c1)
    p = np.stack([one, zero, -s2, zero, c1, s1 * c2, zero, -s1, c1 * c2], -1)
    p = p.reshape(t.shape[:-1] + (3, 3))
    if rates is None:
        return p, p
    d1, d2 = rates[..., 0], rates[..., 1]
    p_dot = np.stack([zero, zero, -c2 * d2,
                      zero, -s1 * d1, c1 * c2 * d1 - s1 * s2 * d2,
                      zero, -c1 * d1, -s1 * c2 * d1 - c1 * s2 * d2], -1)
    return p, p_dot.reshape(p.shape)


def _inertia(params: np.ndarray) -> np.ndarray:
    _, ixx, iyy, izz, ixy, ixz, iyz = params
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def numpy_mass_matrix(q: np.ndarray, params: np.ndarray) -> np.ndarray:
    p, _ = _euler_rate(q[..., 3:])
    out = np.zeros(q.shape[:-1] + (6, 6))
    out[..., [0, 1, 2], [0, 1, 2]] = params[0]
    out[..., 3:, 3:] = np.swapaxes(p, -1, -2) @ _inertia(params) @ p
    return out


def numpy_coriolis_vector(q: np.ndarray, qd: np.ndarray, params: np.ndarray) -> np.ndarray:
    rates = qd[..., 3:]
    p, p_dot = _euler_rate(q[..., 3:], rates)
    inertia = _inertia(params)
    omega = np.einsum("...ij,...j->...i", p, rates)
    euler = (np.einsum("ij,...jk,...k->...i", inertia, p_dot, rates)
             + np.cross(omega, omega @ inertia))  # Ī symmetric: Ī ω = ω Ī
    out = np.zeros(q.shape[:-1] + (6,))
    out[..., 3:] = np.einsum("...ji,...j->...i", p, euler)
    return out


def numpy_structure_matrix(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    r = _rotation(q[..., 3:])
    p, _ = _euler_rate(q[..., 3:])
    lines = b - q[..., None, :3] - a @ np.swapaxes(r, -1, -2)  # (..., n, 3)
    e = lines / np.linalg.norm(lines, axis=-1, keepdims=True)
    moments = np.cross(a, e @ r)  # a × Rᵀ e, (..., n, 3)
    return np.concatenate([np.swapaxes(e, -1, -2), np.swapaxes(p, -1, -2) @ np.swapaxes(moments,
                                                                                     -1, -2)], -2)


def _linear_inertia(v: np.ndarray) -> np.ndarray:
    """L(v) with Ī v = L(v) [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]: (..., 3, 6)."""
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    z = np.zeros_like(v0)
    return np.stack([np.stack([v0, z, z, v1, v2, z], -1),
                     np.stack([z, v1, z, v0, z, v2], -1),
                     np.stack([z, z, v2, z, v0, v1], -1)], -2)


def numpy_regressor(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, gravity: float) -> np.ndarray:
    rates = qd[..., 3:]
    p, p_dot = _euler_rate(q[..., 3:], rates)
    omega = np.einsum("...ij,...j->...i", p, rates)
    alpha = np.einsum("...ij,...j->...i", p, qdd[..., 3:]) + np.einsum("...ij,...j->...i", p_dot,
                                                                      rates)
    w = omega
    skew = np.stack([np.stack([np.zeros_like(w[..., 0]), -w[..., 2], w[..., 1]], -1),
                     np.stack([w[..., 2], np.zeros_like(w[..., 0]), -w[..., 0]], -1),
                     np.stack([-w[..., 1], w[..., 0], np.zeros_like(w[..., 0])], -1)], -2)
    rotational = np.swapaxes(p, -1, -2) @ (_linear_inertia(alpha) + skew @ _linear_inertia(omega))
    out = np.zeros(q.shape[:-1] + (6, 7))
    out[..., :3, 0] = qdd[..., :3]
    out[..., 2, 0] += gravity
    out[..., 3:, 1:] = rotational
    return out


# ------------------------------------------------------------------- lambdify
def _lambdified():
    """(single, batch) callables of the lambdified expressions, in the generated signatures."""
    q, qd, qdd, rho = list(model.q), list(model.qd), list(model.qdd), list(model.rho)
    anchors = list(model.anchor_platform) + list(model.anchor_base)
    g = model.generalised
    exprs = {
        "M": ([*q, *rho], g.mass_matrix),
        "c": ([*q, *qd, *rho], g.coriolis_vector),
        "K": ([*q, *anchors], g.structure_column),
        "Y": ([*q, *qd, *qdd, model.gravity], model.regressor),
    }
    # The batch form returns a flat list of entries (constants stay scalars) that is
    # broadcast into the output array: a Matrix of mixed arrays and scalars is ragged.
    single = {k: sp.lambdify(a, e, modules="numpy", cse=True) for k, (a, e) in exprs.items()}
    flat = {k: sp.lambdify(a, list(e), modules="numpy", cse=True) for k, (a, e) in exprs.items()}
    return single, flat


def _stack(entries: list, shape: tuple[int, ...], lead: tuple[int, ...]) -> np.ndarray:
    out = np.empty(lead + (len(entries),))
    for i, value in enumerate(entries):
        out[..., i] = value
    return out.reshape(lead + shape)


# ------------------------------------------------------------------------ run
def _cases(robot, rng: np.random.Generator):
    a, b = robot.platform_anchors, robot.base_anchors
    n = a.shape[0]
    params = robot.params.copy()
    params[4:] = [0.05, -0.03, 0.02]  # non-zero products of inertia, so no term is free
    gravity = robot.gravity
    q1 = np.array([0.1, -0.05, 1.0, 0.05, -0.08, 0.1])
    qd1, qdd1 = rng.normal(size=6), rng.normal(size=6)
    qn = q1 + 0.1 * rng.normal(size=(BATCH, 6))
    qdn, qddn = rng.normal(size=(BATCH, 6)), rng.normal(size=(BATCH, 6))
    single, flat = _lambdified()
    ac, bc = [a[:, k] for k in range(3)], [b[:, k] for k in range(3)]

    def cols(x):  # batch arguments for lambdify: one (N,) array per symbol
        return list(x.T)

    qn_cable = [x[:, None] for x in qn.T]  # (N, 1) against (n,) anchors
    return [
        ("M", (6, 6),
         lambda: gen.mass_matrix(q1, params),
         lambda: single["M"](*q1, *params),
         lambda: numpy_mass_matrix(q1, params),
         lambda: gen.mass_matrix_batch(qn, params),
         lambda: _stack(flat["M"](*cols(qn), *params), (6, 6), (BATCH,)),
         lambda: numpy_mass_matrix(qn, params)),
        ("c", (6,),
         lambda: gen.coriolis_vector(q1, qd1, params),
         lambda: single["c"](*q1, *qd1, *params),
         lambda: numpy_coriolis_vector(q1, qd1, params),
         lambda: gen.coriolis_vector_batch(qn, qdn, params),
         lambda: _stack(flat["c"](*cols(qn), *cols(qdn), *params), (6,), (BATCH,)),
         lambda: numpy_coriolis_vector(qn, qdn, params)),
        (f"K (n = {n})", (6, n),
         lambda: gen.structure_matrix(q1, a, b),
         lambda: np.array(flat["K"](*q1, *ac, *bc)),
         lambda: numpy_structure_matrix(q1, a, b),
         lambda: gen.structure_matrix_batch(qn, a, b),
         lambda: np.stack(np.broadcast_arrays(*flat["K"](*qn_cable, *ac, *bc)), axis=1),
         lambda: numpy_structure_matrix(qn, a, b)),
        ("Y", (6, 7),
         lambda: gen.regressor(q1, qd1, qdd1, gravity),
         lambda: single["Y"](*q1, *qd1, *qdd1, gravity),
         lambda: numpy_regressor(q1, qd1, qdd1, gravity),
         lambda: gen.regressor_batch(qn, qdn, qddn, gravity),
         lambda: _stack(flat["Y"](*cols(qn), *cols(qdn), *cols(qddn), gravity), (6, 7), (BATCH,)),
         lambda: numpy_regressor(qn, qdn, qddn, gravity)),
    ]


def _agree(name: str, *results: np.ndarray) -> None:
    reference = np.asarray(results[0], dtype=float)
    for other in results[1:]:
        other = np.asarray(other, dtype=float).reshape(reference.shape)
        if not np.allclose(other, reference, rtol=1e-10, atol=1e-10 * np.abs(reference).max()):
            raise AssertionError(f"{name}: the implementations disagree, benchmark is invalid")


def _us(seconds: float) -> str:
    return f"{seconds * 1e6:.1f}" if seconds < 1e-3 else f"{seconds * 1e6:,.0f}"


def run() -> str:
    rng = np.random.default_rng(SEED)
    robot = load_robot()
    derive = derive_seconds()
    derive_table = table(["what", "median (s)", "target", "met"], [[
        "`python -m derive --out <tmp>` (new process, 3 runs)", f"{derive:.2f}",
        f"< {DERIVE_TARGET_S:.0f} s", "yes" if derive < DERIVE_TARGET_S else "NO"]])
    rows = []
    for name, _, *fns in _cases(robot, rng):
        gen1, lam1, np1, genn, lamn, npn = fns
        _agree(f"{name} single", gen1(), lam1(), np1())
        _agree(f"{name} batch", genn(), lamn(), npn())
        for mode, (g, lam, hand), target in (
            ("1 state", (gen1, lam1, np1), SINGLE_TARGET),
            (f"N = {BATCH:,}", (genn, lamn, npn), BATCH_TARGET),
        ):
            tg, tl, tn = (median_seconds(f) for f in (g, lam, hand))
            rows.append([name, mode, _us(tg), _us(tl), _us(tn), f"{tg / tl:.2f}",
                         f"{tg / tn:.2f}", f"gen/lambdify ≤ {target}",
                         "yes" if tg / tl <= target else "NO"])
    headers = ["what", "states", "generated (µs)", "lambdify (µs)", "NumPy by hand (µs)",
               "gen/lambdify", "gen/NumPy", "target", "met"]
    return ("## Dynamics\n\n" + derive_table + "\nMedian time per call, default robot geometry "
            "(n = 6), all in this process.\n\n" + table(headers, rows))


def _main(out: Callable[[str], object] = print) -> None:
    out(run())


if __name__ == "__main__":
    _main()
