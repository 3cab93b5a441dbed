"""Identification of the platform's dynamic parameters from one recorded run.

Model
-----
The dynamics are linear in ρ: Y(q, q̇, q̈) ρ = M q̈ + c + g = K(q) u (the generated
regressor of ``model``, "rho7" or "rho10"; see :mod:`cablesim.model.parameters`). Stacking
the six equations of every sample gives W ρ = y with W (6N × k) the observation matrix
and y the measured generalised wrench K(q) u.

Data
----
What a lab records: poses q (or cable lengths, turned into poses by
:func:`cablesim.model.kinematics.forward_kinematics`) and tensions u, uniformly sampled.
Following Gautier's practice (Gautier, "Dynamic identification of robots with power
model", ICRA 1997; Gautier and Poignet, "Extended Kalman filtering and weighted least
squares dynamic identification of robot", Control Engineering Practice 2001):

* the poses (angles unwrapped) are low-pass filtered forwards and backwards, a zero-phase
  Butterworth filter of order :data:`FILTER_ORDER` at ``cutoff_hz`` (default
  :data:`DEFAULT_CUTOFF_HZ`: five times the band of the excitation that
  ``cablesim excite`` designs, so the filter passes the motion untouched and cuts the
  noise that differentiation amplifies), then differentiated by fourth-order central
  differences for q̇ and q̈;
* the tensions pass through the same filter (*parallel filtering*: both sides of
  W ρ = y then hold the same frequencies, and the filter's own lag, zero here, could not
  bias ρ either way);
* the filtered samples are decimated to about :data:`SAMPLES_PER_CUTOFF` times the
  cut-off (the filtered signals hold nothing above it), and :data:`EDGE_PERIODS`
  periods of the cut-off at both ends, where the zero-phase filter is least accurate,
  are dropped.

Methods
-------
* ``"ols"``: ordinary least squares, min |W ρ − y|².
* ``"wls"``: weighted least squares, each degree of freedom's equations divided by the
  standard deviation of its own OLS residuals (Gautier's weighting: newtons and
  newton-metres, well and badly modelled rows, count alike).
* ``"physical"``: the WLS problem over the physically consistent platforms only: the
  pseudo-inertia matrix J = [[½ tr(Ī) I₃ − Ī, h], [hᵀ, m]] (for ρ₇, h = 0 and only the
  3 × 3 block and m) written as J = L Lᵀ with L lower triangular, whose entries are the
  unknowns of :func:`scipy.optimize.least_squares`, started from the WLS estimate
  projected onto J ⪰ 0. J = L Lᵀ is positive semidefinite for every L, so m ≥ 0 and the
  triangle inequalities of the principal moments hold by construction, and positive
  definite unless the data put the platform exactly on the boundary (a flat plate,
  like the default robot's). An SDP solver would give the same optimum of this small
  convex problem (one 4 × 4 linear matrix inequality) at the price of two dependencies.

Identifiability
---------------
Parameters are compared on their physical scales D (from the robot's own ρ, which need
only be right to an order of magnitude: its mass m, m·r for first moments and its largest
principal moment of inertia, r the platform's largest anchor radius). With W D = U S Vᵀ,
the combination Vᵢ of the scaled parameters has standard deviation σ/sᵢ; a combination
known to worse than :data:`IDENTIFIED_SHARE` of its scale (or with sᵢ below
:data:`RANK_RTOL` × s₁) is not identified: along it the solution keeps the robot's own
value (what :meth:`IdentificationResult.predict` and the identified robot use), and
every parameter with a component along it beyond :data:`IDENTIFIED_SHARE` is reported
as NaN with its standard deviation, never as a value made of noise. ``base_parameters``
then names the combinations the data do determine. ``condition_number`` is s₁/s_k of the
scaled (and for WLS, weighted) W.

Standard deviations are σ² (WᵀW)⁻¹ on the identified subspace, σ² = |r|²/(rows − rank),
for the weighted rows in WLS (and the physical method, linearised at the WLS problem).
Filtered samples are correlated in time; decimation keeps that small, and the tests hold
the errors of simulated runs to bounds derived from these standard deviations.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.identification.plausibility import (
    BETTER_SHARE,
    DEGREES,
    as_radians,
    check_tensions,
    columns,
    length_units,
    typical_length,
)
from cablesim.model.parameters import (
    ParameterModel,
    about_center_of_mass,
    about_reference_point,
    inertia_matrix,
)
from cablesim.model.parameters import model as parameter_model
from cablesim.model.patterns import require_spatial
from cablesim.model.robot import CableRobot

__all__ = ["DEFAULT_CUTOFF_HZ", "METHODS", "IdentificationResult", "identify", "prepare"]

METHODS = ("ols", "wls", "physical")
DEFAULT_CUTOFF_HZ = 5.0
"""Default cut-off of the zero-phase low-pass filter (Hz): five times the band of
``cablesim excite``'s trajectories (:data:`cablesim.identification.excitation.BAND_HZ`)."""
FILTER_ORDER = 4  # Butterworth; forwards and backwards: order 8 in magnitude, zero phase
SAMPLES_PER_CUTOFF = 2.0  # decimated rate in multiples of the cut-off: Nyquist, noise nearly white
EDGE_PERIODS = 5.0  # cut-off periods dropped at each end: the padding transient decays by ~1e-5
SAMPLING_JITTER = 1e-3  # relative spread of the sample interval accepted as uniform
IDENTIFIED_SHARE = 0.1
"""A combination of parameters known to worse than this share of its physical scale is
not identified."""
RANK_RTOL = 1e-10  # singular values below this times the largest are zero whatever the noise
DEGREES_OF_FREEDOM = ("x", "y", "z", "theta1", "theta2", "theta3")  # the wrench's components
NOISE_FACTOR = 3.0  # a force residual within this many times the tension noise's is that noise
FORCE_MISFIT = 0.1
"""A fit that leaves more than this share of the measured force (RMS of |K u|'s force) unexplained
does not describe the data: a run of the robot leaves noise, well below 1 %."""


@dataclass(frozen=True, eq=False)
class Samples:
    """Filtered, differentiated and decimated samples of a run."""

    t: np.ndarray  # (N,)
    q: np.ndarray  # (N, 6)
    qd: np.ndarray
    qdd: np.ndarray
    wrench: np.ndarray  # (N, 6) K(q) u from the filtered tensions
    tensions: np.ndarray  # (N, n) filtered


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """What :func:`identify` found. Parameters the data cannot identify are NaN in
    ``params`` (their standard deviation says how badly they are known)."""

    model: str
    method: str
    names: tuple[str, ...]
    params: np.ndarray  # (k,), NaN where not identifiable
    std: np.ndarray  # (k,)
    identifiable: np.ndarray  # (k,) bool
    rank: int  # identified combinations
    condition_number: float
    base_parameters: list[dict[str, Any]]  # the identified combinations, when some are not
    residual_rms: np.ndarray  # (6,) of W ρ − y on the identification data (N, N·m)
    wrench_rms: np.ndarray  # (6,) of y itself
    weights: np.ndarray  # (6,) σ of each degree of freedom's equations (WLS), or ones
    cutoff_hz: float
    samples: int  # after decimation
    robot: CableRobot = field(repr=False)
    solution: np.ndarray = field(repr=False)  # (k,) as used by predict (no NaN)
    singular_values: np.ndarray = field(repr=False)
    warnings: tuple[str, ...] = ()  # what in the data looks doubtful, but not impossible

    @property
    def force_misfit(self) -> float:
        """RMS of the force residual over the RMS of the measured force (0: explained)."""
        force = float(np.linalg.norm(self.wrench_rms[:3]))
        return float(np.linalg.norm(self.residual_rms[:3])) / force if force > 0 else math.inf

    @property
    def relative_std(self) -> np.ndarray:
        """std / |params| (inf for a parameter that is 0, NaN where not identifiable)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.std / np.abs(self.params)

    @property
    def parameter_model(self) -> ParameterModel:
        return parameter_model(self.model)

    def predict(self, times: ArrayLike, q: ArrayLike | None = None, *, lengths: ArrayLike | None = None
                ) -> np.ndarray:
        """The generalised wrench Y(q, q̇, q̈) ρ (N, 6) the identified platform needs along a
        run of poses (or lengths), filtered and differentiated as in identification, at
        every sample of ``times``."""
        t, poses = _times_and_poses(self.robot, times, q, lengths)
        smooth, qd, qdd = _filtered_states(t, poses, self.cutoff_hz)
        y = self.robot.regressor(smooth, qd, qdd, model=self.model)
        return y @ self.solution

    def wrenches(self, times: ArrayLike, q: ArrayLike | None, tensions: ArrayLike, *,
                 lengths: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, measured, predicted) of a run, after the filtering and decimation of
        identification: the sample times (M,), the measured generalised wrench K(q) u
        (M, 6) and the one the identified platform needs, Y(q, q̇, q̈) ρ (M, 6)."""
        samples = prepare(self.robot, times, q, tensions, cutoff_hz=self.cutoff_hz, lengths=lengths)
        y = self.robot.regressor(samples.q, samples.qd, samples.qdd, model=self.model)
        return samples.t, samples.wrench, y @ self.solution

    def validate(self, times: ArrayLike, q: ArrayLike | None, tensions: ArrayLike, *,
                 lengths: ArrayLike | None = None) -> dict[str, Any]:
        """Cross-validation on another run: the RMS per degree of freedom of the predicted
        against the measured wrench (N, N·m), and relative to the measured wrench's RMS."""
        t, measured, predicted = self.wrenches(times, q, tensions, lengths=lengths)
        rms = np.sqrt(np.mean((predicted - measured) ** 2, axis=0))
        scale = np.sqrt(np.mean(measured**2, axis=0))
        return {"residual_rms": _named(DEGREES_OF_FREEDOM, rms),
                "wrench_rms": _named(DEGREES_OF_FREEDOM, scale),
                "relative_residual": _named(DEGREES_OF_FREEDOM, rms / np.where(scale > 0, scale, 1.0)),
                "samples": int(t.size)}

    def summary(self) -> dict[str, Any]:
        """JSON-ready, parameters by name and wrench components by degree of freedom (NaN
        as None)."""
        return {
            "model": self.model,
            "method": self.method,
            "params": _named(self.names, self.params),
            "std": _named(self.names, self.std),
            "relative_std": _named(self.names, self.relative_std),
            "identifiable": dict(zip(self.names, self.identifiable.tolist(), strict=True)),
            "rank": self.rank,
            "condition_number": _json_number(self.condition_number),
            "base_parameters": self.base_parameters,
            "residual_rms": _named(DEGREES_OF_FREEDOM, self.residual_rms),
            "wrench_rms": _named(DEGREES_OF_FREEDOM, self.wrench_rms),
            "weights": _named(DEGREES_OF_FREEDOM, self.weights),
            "cutoff_hz": self.cutoff_hz,
            "samples": self.samples,
            "force_misfit": _json_number(self.force_misfit),
            "warnings": list(self.warnings),
        }

    def identified_params(self, fallback: ArrayLike) -> np.ndarray:
        """``params`` with ``fallback`` (a ρ of this model) where they are not identifiable."""
        return np.where(self.identifiable, self.params, np.asarray(fallback, dtype=float))


# ------------------------------------------------------------------------ the data
def _times_and_poses(robot: CableRobot, times: ArrayLike, q: ArrayLike | None,
                     lengths: ArrayLike | None) -> tuple[np.ndarray, np.ndarray]:
    t = checks.finite_array("times", times)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"times must be a 1-D array of at least 2 sample times (s), got shape {t.shape}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise ValueError(f"times must increase, but times[{k}] = {t[k]} follows {t[k - 1]}")
    dt = float(np.median(steps))
    if np.max(np.abs(steps - dt)) > SAMPLING_JITTER * dt:
        k = int(np.argmax(np.abs(steps - dt)))
        raise ValueError(f"times must be uniformly sampled (the filter assumes it): the step from "
                         f"times[{k}] is {steps[k]:.6g} s, the median {dt:.6g} s; resample the run first")
    if q is not None and lengths is None:
        poses = checks.finite_array("q", q, checks.MAX_LENGTH_M)
    elif lengths is not None and q is None:
        from cablesim.model.kinematics import forward_kinematics

        found = forward_kinematics(robot, lengths, max_residual=1e-3)
        if np.asarray(found.q).shape != (t.size, 6):
            raise ValueError(f"lengths must have shape ({t.size}, {robot.n_cables}), one row per sample")
        if not np.all(found.converged):
            k = int(np.argmin(found.converged))
            units = length_units(robot, np.asarray(lengths, dtype=float), typical_length(robot))
            raise ValueError(f"the lengths of sample {k} (t = {t[k]} s) match no pose of the robot "
                             f"(residual {float(np.asarray(found.residual)[k]):.3g} m)"
                             + (f": {units}" if units else ""))
        poses = np.asarray(found.q)
    else:
        raise ValueError("give the poses q or the cable lengths, one of them")
    if poses.shape != (t.size, 6):
        raise ValueError(f"q must have shape ({t.size}, 6), one pose per sample time, got {poses.shape}")
    poses = poses.copy()
    poses[:, 3:] = np.unwrap(poses[:, 3:], axis=0)  # an angle crossing ±π is no jump to filter
    return t, poses


def _low_pass(t: np.ndarray, cutoff_hz: float):
    from scipy import signal

    rate = 1.0 / float(np.median(np.diff(t)))
    if not (math.isfinite(cutoff_hz) and 0 < cutoff_hz < 0.5 * rate):
        raise ValueError(f"cutoff_hz must be positive and below the Nyquist frequency {0.5 * rate:g} Hz "
                         f"of the samples, got {cutoff_hz}")
    # Second-order sections: at a cut-off far below the sample rate the transfer function's
    # polynomial coefficients lose the filter to rounding (errors of 1e-5 on a sine).
    sections = signal.butter(FILTER_ORDER, cutoff_hz, fs=rate, output="sos")
    pad = 3 * (2 * len(sections) + 1)  # sosfiltfilt's default edge padding
    if t.size <= pad:
        raise ValueError(f"the run has {t.size} samples; the filter needs more than {pad}")

    def apply(x: np.ndarray) -> np.ndarray:
        return signal.sosfiltfilt(sections, x, axis=0)

    return apply, rate


def _derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """d/dt along axis 0 of uniform samples: the fourth-order central difference
    (−x₊₂ + 8x₊₁ − 8x₋₁ + x₋₂)/(12 dt) inside (its error, dt⁴/30 x⁽⁵⁾, is far below the
    second-order one's at the rates a lab records), second order at the two ends (which
    identification drops)."""
    out = np.gradient(x, dt, axis=0)
    out[2:-2] = (x[:-4] - 8 * x[1:-3] + 8 * x[3:-1] - x[4:]) / (12 * dt)
    return out


def _filtered_states(t: np.ndarray, poses: np.ndarray, cutoff_hz: float):
    apply, _ = _low_pass(t, cutoff_hz)
    smooth = apply(poses)
    dt = float(t[-1] - t[0]) / (t.size - 1)
    qd = _derivative(smooth, dt)
    return smooth, qd, _derivative(qd, dt)


def prepare(robot: CableRobot, times: ArrayLike, q: ArrayLike | None, tensions: ArrayLike, *,
            cutoff_hz: float | None = None, lengths: ArrayLike | None = None) -> Samples:
    """The samples identification uses: poses and tensions low-pass filtered alike,
    velocities and accelerations by central differences, edges dropped, decimated."""
    cutoff = DEFAULT_CUTOFF_HZ if cutoff_hz is None else float(cutoff_hz)
    t, poses = _times_and_poses(robot, times, q, lengths)
    u = checks.finite_array("tensions", tensions, checks.MAX_FORCE_N)
    if u.shape != (t.size, robot.n_cables):
        raise ValueError(f"tensions must have shape ({t.size}, {robot.n_cables}), one tension per cable "
                         f"and sample, got {u.shape}")
    apply, rate = _low_pass(t, cutoff)
    smooth, qd, qdd = _filtered_states(t, poses, cutoff)
    u = apply(u)
    step = max(1, math.floor(rate / (SAMPLES_PER_CUTOFF * cutoff) * (1 + 1e-9)))  # rate carries rounding
    edge = EDGE_PERIODS / cutoff
    keep = np.flatnonzero((t >= t[0] + edge) & (t <= t[-1] - edge))[::step]
    if keep.size < 2:
        raise ValueError(f"the run lasts {t[-1] - t[0]:.3g} s: too short for a filter at {cutoff:g} Hz, "
                         f"whose first and last {edge:.3g} s are dropped")
    checks.away_from_euler_singularity(smooth[keep])
    wrench = np.einsum("kij,kj->ki", robot.structure_matrix(smooth[keep]), u[keep])
    return Samples(t[keep], smooth[keep], qd[keep], qdd[keep], wrench, u[keep])


# ------------------------------------------------------------------- the estimate
def parameter_scales(robot: CableRobot, model: ParameterModel) -> np.ndarray:
    """D (k,): the physical scale of each parameter, from the robot's own platform."""
    central, _ = about_center_of_mass(robot.params)
    mass = float(central[0])
    radius = float(np.max(np.linalg.norm(robot.platform_anchors, axis=1)))
    inertia = float(np.max(np.linalg.eigvalsh(inertia_matrix(central))))
    scales = np.full(model.size, inertia)
    scales[model.mass_index] = mass
    if model.first_moment_index is not None:
        scales[list(model.first_moment_index)] = mass * radius
    return scales


def nominal_params(robot: CableRobot, model: ParameterModel) -> np.ndarray:
    """The robot's own platform in ``model``: what a combination the data cannot identify
    keeps (a 7-parameter view of an offset platform drops its centre of mass)."""
    central, center = about_center_of_mass(robot.params)
    return about_reference_point(central, center) if model.first_moment_index is not None else central


@dataclass(frozen=True)
class _Solve:
    """A (weighted) linear least-squares solve on the identified subspace."""

    solution: np.ndarray
    covariance: np.ndarray
    identifiable: np.ndarray
    rank: int
    condition_number: float
    singular_values: np.ndarray
    null: np.ndarray  # (k, k − rank) unidentified directions, in scaled coordinates
    identified: np.ndarray  # (k, rank)
    sigma: float


def _solve(w: np.ndarray, y: np.ndarray, scales: np.ndarray, prior: np.ndarray) -> _Solve:
    """Least squares on the identified subspace; along the combinations the data do not
    identify the solution keeps ``prior`` (a minimum-norm correction of it)."""
    u, s, vt = np.linalg.svd(w * scales, full_matrices=False)
    keep = s > RANK_RTOL * s[0]
    start = prior / scales
    rest = y - w @ prior
    theta = start + vt[keep].T @ ((u[:, keep].T @ rest) / s[keep])
    residual = y - w @ (scales * theta)
    dof = max(1, y.size - int(keep.sum()))
    sigma = float(np.linalg.norm(residual) / math.sqrt(dof))
    keep &= sigma / np.where(s > 0, s, np.inf) <= IDENTIFIED_SHARE
    rank = int(keep.sum())
    theta = start + vt[keep].T @ ((u[:, keep].T @ rest) / s[keep])
    identified, null = vt[keep].T, vt[~keep].T
    covariance = (identified / s[keep] ** 2) @ identified.T * sigma**2
    identifiable = np.linalg.norm(null, axis=1) <= IDENTIFIED_SHARE
    return _Solve(
        solution=scales * theta,
        covariance=covariance * np.outer(scales, scales),
        identifiable=identifiable,
        rank=rank,
        condition_number=float(s[0] / s[keep][-1]) if rank else math.inf,
        singular_values=s,
        null=null,
        identified=identified,
        sigma=sigma,
    )


def _base_parameters(solve: _Solve, names: tuple[str, ...], scales: np.ndarray) -> list[dict[str, Any]]:
    """The combinations the data identify, as base parameters β_b = ρ_b + Σ k_bd ρ_d: the
    independent parameters b chosen by QR with column pivoting of the identified
    subspace, the others d folded into them (empty when every parameter is identified)."""
    if solve.rank == len(names):
        return []
    from scipy.linalg import qr

    basis = solve.identified.T  # (rank, k): the identified combinations of scaled parameters
    _, _, order = qr(basis, pivoting=True)
    base, dependent = np.sort(order[:solve.rank]), np.sort(order[solve.rank:])
    folding = np.linalg.solve(basis[:, base], basis[:, dependent])  # θ_b-equivalents of θ_d
    coefficients = folding * scales[base][:, None] / scales[dependent][None, :]
    out = []
    for row, b in enumerate(base):
        terms = {names[b]: 1.0}
        terms |= {names[d]: float(c) for d, c in zip(dependent, coefficients[row], strict=True)
                  if abs(c) > 1e-9 * max(1.0, float(np.max(np.abs(coefficients[row]))))}
        weights = np.zeros(len(names))
        for name, c in terms.items():
            weights[names.index(name)] = c
        value = float(weights @ solve.solution)
        std = float(math.sqrt(max(0.0, weights @ solve.covariance @ weights)))
        expression = " ".join(f"{'+' if c >= 0 else '−'} {abs(c):.6g}·{n}" if n != names[b] else n
                              for n, c in terms.items())
        out.append({"combination": expression, "terms": terms, "value": value, "std": std})
    return out


def _physical(w: np.ndarray, y: np.ndarray, start: np.ndarray, model: ParameterModel) -> np.ndarray:
    """min |W ρ(L) − y|² over J = L Lᵀ (see the module docstring), from the projection of
    ``start`` onto J ⪰ 0."""
    from scipy.optimize import least_squares

    size = 4 if model.first_moment_index is not None else 3
    pseudo = model.pseudo_inertia(start)
    values, vectors = np.linalg.eigh(pseudo[:size, :size] if size == 3 else pseudo)
    floor = 1e-6 * max(float(values[-1]), 1e-12)
    projected = (vectors * np.maximum(values, floor)) @ vectors.T
    rows, cols = np.tril_indices(size)

    def params(x: np.ndarray) -> np.ndarray:
        factor = np.zeros((size, size))
        factor[rows, cols] = x[:rows.size]
        j = factor @ factor.T
        if size == 3:  # ρ₇: Σ from L, m separately (h = 0)
            full = np.zeros((4, 4))
            full[:3, :3] = j
            full[3, 3] = x[-1] ** 2
            j = full
        return model.from_pseudo_inertia(j)

    x0 = list(np.linalg.cholesky(projected)[rows, cols])
    if size == 3:
        x0.append(math.sqrt(max(float(model.mass(start)), floor)))
    def residual(x: np.ndarray) -> np.ndarray:
        return w @ params(x) - y

    fit = least_squares(residual, np.array(x0), method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15,
                        max_nfev=2000 * len(x0))
    return params(fit.x)


def identify(
    robot: CableRobot,
    times: ArrayLike,
    q: ArrayLike | None,
    tensions: ArrayLike,
    model: str = "rho10",
    method: str = "wls",
    cutoff_hz: float | None = None,
    lengths: ArrayLike | None = None,
) -> IdentificationResult:
    """The platform's dynamic parameters from a run of poses and tensions.

    Args:
        robot: the robot that made the run: its geometry (structure matrix), gravity, and
            its own platform as the scale of each parameter (see the module docstring).
        times: (N,) sample times (s), uniformly sampled.
        q: (N, 6) measured poses [x, y, z, θ1, θ2, θ3] (m, rad) of the platform's
            reference point, or None when ``lengths`` are given.
        tensions: (N, n) measured cable tensions (N).
        model: "rho10" (mass, first moments, inertia about the reference point) or "rho7"
            (mass and inertia about the centre of mass, which the pose must then be).
        method: "ols", "wls" or "physical" (physically consistent WLS).
        cutoff_hz: the low-pass filter's cut-off (default :data:`DEFAULT_CUTOFF_HZ`).
        lengths: (N, n) measured cable lengths (m) instead of q: forward kinematics gives
            the poses.

    Returns:
        :class:`IdentificationResult`.
    """
    require_spatial(robot.pattern, "identification")
    parameter_model(model)  # an unknown model is refused before any work
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    samples = prepare(robot, times, q, tensions, cutoff_hz=cutoff_hz, lengths=lengths)
    warnings = check_tensions(tensions)
    cutoff = DEFAULT_CUTOFF_HZ if cutoff_hz is None else float(cutoff_hz)
    result = _identify(robot, samples, model, method, cutoff, tuple(warnings))
    # Data that cannot come from this robot: said, not fitted.
    converted = None if q is None else as_radians(checks.finite_array("q", q))
    if converted is not None:
        other = _identify(robot, prepare(robot, times, converted, tensions, cutoff_hz=cutoff), model,
                          "ols", cutoff, ())
        if other.force_misfit <= BETTER_SHARE * result.force_misfit:
            raise ValueError(DEGREES.format(largest=float(np.max(np.abs(np.asarray(q)[:, 3:]))))
                             + f": read as degrees they explain the measured force to "
                             f"{100 * other.force_misfit:.2g} % instead of {100 * result.force_misfit:.2g} %")
    if result.force_misfit > FORCE_MISFIT:
        force, residual = np.linalg.norm(result.wrench_rms[:3]), np.linalg.norm(result.residual_rms[:3])
        sigma, noise = _tension_noise(robot, times, tensions, samples, cutoff)
        if residual <= NOISE_FACTOR * noise:  # noise the filter lets through, not a misfit
            return dataclasses.replace(result, warnings=result.warnings + (
                f"the tensions' noise (σ ≈ {np.median(sigma):.3g} N per cable, {noise:.3g} N on the force "
                f"after the filter) leaves {100 * result.force_misfit:.0f} % of the measured force "
                f"({force:.4g} N RMS) unexplained: this run hardly tells the platform; record larger "
                "motions or less noisy tensions",))
        raise ValueError(
            f"the data do not fit robot {robot.name!r}: the best platform leaves "
            f"{100 * result.force_misfit:.0f} % of the measured force K(q) u unexplained (residual "
            f"{residual:.4g} N RMS against {force:.4g} N, {residual / noise:.3g} times what the tensions' "
            f"noise of about {np.median(sigma):.3g} N per cable leaves). Were the data recorded on another "
            f"robot, the tension columns {columns('u', robot.n_cables)} in another order than its "
            "[[cables]], or the poses in another frame?")
    return result


def _tension_noise(robot: CableRobot, times: ArrayLike, tensions: ArrayLike, samples: Samples,
                   cutoff: float) -> tuple[np.ndarray, float]:
    """(σ of each cable's tension noise, RMS of the force noise it leaves after the filter), for
    white noise: σ from what the filter removes, the share 2 f_c / f_s of its power left in."""
    t, u = np.asarray(times, dtype=float), np.asarray(tensions, dtype=float)
    apply, rate = _low_pass(t, cutoff)
    edge = int(EDGE_PERIODS / cutoff * rate)
    share = min(1.0, 2.0 * cutoff / rate)
    removed = (u - apply(u))[edge:-edge or None]
    sigma = np.std(removed, axis=0) / math.sqrt(max(1e-12, 1.0 - share))
    structure = robot.structure_matrix(samples.q)[:, :3, :]  # (N, 3, n)
    force = math.sqrt(float(np.mean(np.sum(structure**2 * (sigma**2 * share), axis=(1, 2)))))
    return sigma, max(force, 1e-300)


def _identify(robot: CableRobot, samples: Samples, model: str, method: str, cutoff: float,
              warnings: tuple[str, ...]) -> IdentificationResult:
    target = parameter_model(model)
    regressor = robot.regressor(samples.q, samples.qd, samples.qdd, model=model)  # (N, 6, k)
    if regressor.shape[0] * 6 < target.size:
        raise ValueError(f"{regressor.shape[0]} samples give fewer equations than the {target.size} "
                         "parameters")
    scales = parameter_scales(robot, target)
    prior = nominal_params(robot, target)
    w, y = regressor.reshape(-1, target.size), samples.wrench.reshape(-1)
    solve = _solve(w, y, scales, prior)
    weights = np.ones(6)
    if method != "ols":
        residual = (y - w @ solve.solution).reshape(-1, 6)
        weights = np.sqrt(np.sum(residual**2, axis=0) / max(1.0, residual.shape[0] - target.size / 6))
        weights = np.where(weights > 0, weights, max(float(weights.max()), 1e-300))
        row_weights = np.tile(1.0 / weights, regressor.shape[0])
        w, y = w * row_weights[:, None], y * row_weights
        solve = _solve(w, y, scales, prior)
    solution = solve.solution
    if method == "physical":
        solution = _physical(w, y, solution, target)
    std = np.sqrt(np.maximum(np.diag(solve.covariance), 0.0))
    residual = samples.wrench - regressor @ solution
    return IdentificationResult(
        model=model, method=method, names=target.names,
        params=np.where(solve.identifiable, solution, np.nan), std=std, identifiable=solve.identifiable,
        rank=solve.rank, condition_number=solve.condition_number,
        base_parameters=_base_parameters(solve, target.names, scales),
        residual_rms=np.sqrt(np.mean(residual**2, axis=0)),
        wrench_rms=np.sqrt(np.mean(samples.wrench**2, axis=0)),
        weights=weights, cutoff_hz=cutoff,
        samples=int(samples.t.size), robot=robot, solution=solution, singular_values=solve.singular_values,
        warnings=warnings,
    )


def _named(names: tuple[str, ...], values: ArrayLike) -> dict[str, float | None]:
    return {n: _json_number(float(v)) for n, v in zip(names, np.asarray(values, dtype=float), strict=True)}


def _json_number(value: float) -> float | None:
    return value if math.isfinite(value) else None
