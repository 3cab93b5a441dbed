"""Sample motions and platforms shared by the tests of several packages (identification,
the command line, data files): seeded, written once."""

from __future__ import annotations

import itertools

import numpy as np

RATE_HZ = 500.0
DURATION_S = 20.0
FREQUENCIES_HZ = np.array([0.1, 0.2, 0.3, 0.5])
# A platform with products of inertia, its centre of mass off the anchors' reference point.
PLATFORM7 = np.array([15.0, 1.3, 0.8, 1.9, 0.05, -0.04, 0.03])
CENTER = np.array([0.03, -0.02, 0.06])


def multisine(rng, amplitude=(0.05, 0.05, 0.05, 0.06, 0.06, 0.06), rotate=True):
    """(t, q, q̇, q̈): sums of sines about the pose [0, 0, 1, 0, 0, 0]."""
    t = np.arange(0.0, DURATION_S, 1.0 / RATE_HZ)
    w = 2 * np.pi * FREQUENCIES_HZ
    gains = rng.normal(size=(6, w.size)) * np.array(amplitude)[:, None] / 2
    phases = rng.uniform(0, 2 * np.pi, (6, w.size))
    if not rotate:
        gains[3:] = 0.0
    arg = w[None, None, :] * t[:, None, None] + phases[None]
    q = np.sum(gains * np.sin(arg), axis=2) + np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    qd = np.sum(gains * w * np.cos(arg), axis=2)
    qdd = -np.sum(gains * w**2 * np.sin(arg), axis=2)
    return t, q, qd, qdd


def wide_optimal_face(rng, n: int, largest: bool):
    """(K, w, lower, upper, face_upper): a linear program of tensions of ``n`` cables whose
    optimal face is a whole region, known by construction, for ``"min-1-norm"`` or (with
    ``largest``) ``"min-inf-norm"``: its optimal tensions are the admissible ones within
    [lower, face_upper], so that the least 2-norm of them is min-2-norm's on those bounds.

    1-norm: a set S of 7 … n cables all with 1 in K's row 2, the others with less (at most
    0.5): y = e_2 prices the cables of S at zero, the others above, so every admissible u
    with the others at their lower limit has the least total. ∞-norm: cable 0 alone has a
    row-0 force, so the wrench sets it to t* = w_0, which the others stay below."""
    K = rng.normal(size=(6, n))
    lower = rng.uniform(0.0, 5.0, n)
    upper = lower + rng.uniform(20.0, 60.0, n)
    if largest:
        K[0] = 0.0
        K[0, 0] = 1.0
        least = lower[0] + 0.8 * (upper[0] - lower[0])
        face_upper = np.minimum(upper, least)
        u = np.r_[least, rng.uniform(lower[1:], lower[1:] + 0.9 * (face_upper[1:] - lower[1:]))]
    else:
        S = rng.permutation(n) < rng.integers(7, n + 1)
        K[2] = np.where(S, 1.0, rng.uniform(0.0, 0.5, n))
        face_upper = np.where(S, upper, lower)
        u = rng.uniform(lower, face_upper)
    return K, K @ u, lower, upper, face_upper


def tension_vertices(K, wrench, lower, upper) -> np.ndarray:
    """Every vertex of {K u = w, lower <= u <= upper} by brute force (rows): n - 6 cables at a
    bound, the other six solved, kept where within the bounds."""
    n = K.shape[1]
    found = []
    for held in itertools.combinations(range(n), n - 6):
        free = [i for i in range(n) if i not in held]
        for sides in itertools.product((lower, upper), repeat=n - 6):
            u = np.zeros(n)
            u[list(held)] = [side[i] for side, i in zip(sides, held, strict=True)]
            u[free] = np.linalg.solve(K[:, free], wrench - K[:, list(held)] @ u[list(held)])
            if np.all(u >= lower - 1e-9) and np.all(u <= upper + 1e-9):
                found.append(u)
    return np.array(found)
