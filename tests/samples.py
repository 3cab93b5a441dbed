"""Sample motions and platforms shared by the tests of several packages (identification,
the command line, data files): seeded, written once."""

from __future__ import annotations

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
