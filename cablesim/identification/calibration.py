"""Geometric calibration: anchors and encoder offsets from measured poses and lengths.

Model
-----
Encoder k of cable i reads L_ki = |b_i − c_k − R_k a_i| + o_i: the geometric length at pose
q_k plus an unknown zero offset o_i. Given N poses (e.g. from a laser tracker) and their
lengths, :func:`calibrate` finds the base anchors b_i, platform anchors a_i and offsets
o_i (any subset) minimising Σ (model − L)², by Levenberg-Marquardt with the analytic Jacobian

    ∂L_ki/∂b_i = e_kiᵀ,   ∂L_ki/∂a_i = −e_kiᵀ R_k,   ∂L_ki/∂o_i = 1,   ∂L_ki/∂q_k = −K_k[:, i]ᵀ

(e_ki the unit cable vector, K the generalised structure matrix: virtual work). Over a
swivel pulley e_ki is the segment's direction and the same derivatives hold, the pulley
moving with its base anchor (its radius and axis are kept as the robot has them).

*Self-calibration*: with ``poses=None`` no external measurement exists and the poses are
estimated too, starting from forward kinematics with the nominal geometry. Lengths alone
are blind to the choice of the world frame (a rigid motion of every base anchor and pose
together: 6 combinations) and of the body frame (a rigid motion of every platform anchor
against the poses: 6 more), so at most the geometry up to those 12 combinations is
identifiable, and only with redundancy: each pose brings n − 6 equations beyond its own
6 unknowns. A 6-cable robot has none (forward kinematics fits any geometry exactly), so
nothing is identifiable from its lengths alone; an 8-cable robot gives 2 per pose, enough
for the offsets alone from a handful of poses, or for the anchors up to the 12 frame
combinations from about 25 varied poses.

Identifiability
---------------
Each Levenberg-Marquardt step solves the linearised problem by SVD of the column-scaled
Jacobian with singular values below :data:`RANK_RTOL` × the largest treated as zero: the
update then has no component along the unidentifiable combinations, which keep their nominal
values (a minimum-norm correction). At the solution the null space is reported, not
hidden: every direction of it that is one of the known degeneracies is named (both
anchors of a cable moved together when the poses share one orientation; an offset
against its anchors along a cable that never changes direction; the world and body
frames of self-calibration), and any other direction is listed by its largest
parameters.

Uncertainty: the covariance σ² (JᵀJ)⁺ on the identifiable subspace, with σ the given
length noise or else estimated from the final residuals, RSS / (N·n − rank). It accounts
for noise in the lengths only: poses measured with noise (errors in the variables) make
the true scatter somewhat larger than reported. A parameter
with a component along the null space is marked not identifiable; its standard deviation
is that of the minimum-norm estimate.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks, memory
from cablesim.identification import plausibility
from cablesim.model.geometry import robot_size
from cablesim.model.patterns import require_spatial
from cablesim.model.robot import CableRobot

__all__ = ["ESTIMABLE", "CalibrationResult", "PoseDesign", "calibrate", "design_poses", "with_geometry"]

ESTIMABLE = ("base_anchors", "platform_anchors", "length_offsets")
RANK_RTOL = 1e-8
"""Singular values of the column-scaled Jacobian below this × the largest count as zero."""
NULL_TOL = 1e-6
"""A named combination is a degeneracy when its projection off the null space is below this
(relative); a parameter is unidentifiable when its null-space component exceeds it."""
MAX_ITERATIONS = 50
STEP_TOL = 1e-12
"""Levenberg-Marquardt stops when its step is below this relative to the parameters..."""
COST_RTOL = 1e-10
"""... or when a step lowers the squared residual by less than this share of it."""
INITIAL_DAMPING = 1e-4
"""Levenberg-Marquardt's first μ, relative to the largest squared singular value."""
SVD_FLOPS_PER_S = 5e8
"""What a dense SVD achieves on a modest shared machine (4mn² + 8n³ flops for m × n), for the
run time that self-calibration is refused beyond."""
TYPICAL_ITERATIONS = 10  # Levenberg-Marquardt steps of a calibration that converges
MAX_SECONDS = 120.0
"""Calibrations whose estimated run time is beyond this are refused with the estimate."""
WEAK_FACTOR = 10.0
"""A combination of parameters whose σ exceeds this times the length noise's is weakly
determined: the poses amplify the noise tenfold along it."""
MAX_WEAK = 6  # weak combinations named (the weakest first)
START_RESIDUAL = 0.1
"""m: the largest RMS residual of the nominal geometry's forward kinematics accepted as a
start for self-calibration."""
_AXES = "xyz"
_POSE_NAMES = ("x", "y", "z", "theta1", "theta2", "theta3")


def with_geometry(robot: CableRobot, platform_anchors: ArrayLike, base_anchors: ArrayLike,
                  name: str | None = None) -> CableRobot:
    """A copy of ``robot`` with other anchors (same platform, gravity, tension limits and
    pulleys: each pulley moves with its base anchor)."""
    return robot.replace(platform_anchors=platform_anchors, base_anchors=base_anchors,
                          name=name or robot.name)


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """What :func:`calibrate` found; dict entries per estimated quantity."""

    robot: CableRobot  # the calibrated geometry
    # base_anchors (n, 3), platform_anchors (n, 3), length_offsets (n,), poses (N, 6) if estimated
    estimates: dict[str, np.ndarray]
    std: dict[str, np.ndarray]  # standard deviations, same shapes (m, rad)
    identifiable: dict[str, np.ndarray]  # bool, same shapes
    residual_before: np.ndarray  # (N, n) model − measured lengths with the nominal geometry, zero offsets (m)
    residual_after: np.ndarray  # (N, n) with the estimates (m)
    unidentifiable: list[str]  # the combinations the data cannot identify, named
    weak: list[dict[str, Any]]  # identified but poorly: {"combination", "std"} (m), weakest first
    warnings: list[str]  # what makes the estimates doubtful
    rank: int
    n_parameters: int
    noise: float  # σ of the length residuals behind ``std`` (m)
    iterations: int
    self_calibration: bool
    singular_values: np.ndarray = field(repr=False)  # of the column-scaled Jacobian

    def rms_per_cable(self, after: bool = True) -> np.ndarray:
        """(n,) RMS residual of each cable over the poses (m)."""
        residual = self.residual_after if after else self.residual_before
        return np.sqrt(np.mean(residual ** 2, axis=0))

    def summary(self) -> dict[str, Any]:
        """JSON-ready: residuals before and after, estimates with standard deviations."""
        estimates = {
            name: {"value": _json(self.estimates[name]), "std": _json(self.std[name]),
                   "identifiable": self.identifiable[name].tolist()}
            for name in self.estimates if name != "poses"
        }
        return {
            "self_calibration": self.self_calibration,
            "poses": int(self.residual_after.shape[0]),
            "cables": int(self.residual_after.shape[1]),
            "parameters": self.n_parameters,
            "rank": self.rank,
            "iterations": self.iterations,
            "noise_m": self.noise if math.isfinite(self.noise) else None,
            "rms_before_m": float(np.sqrt(np.mean(self.residual_before ** 2))),
            "rms_after_m": float(np.sqrt(np.mean(self.residual_after ** 2))),
            "rms_per_cable_before_m": _json(self.rms_per_cable(after=False)),
            "rms_per_cable_after_m": _json(self.rms_per_cable()),
            "estimates": estimates,
            "unidentifiable": self.unidentifiable,
            "weak_combinations": self.weak,
            "warnings": self.warnings,
        }

    def corrections(self, robot: CableRobot) -> dict[str, np.ndarray]:
        """Each estimate less the nominal ``robot``'s value (offsets: less zero), in m."""
        nominal = {"base_anchors": robot.base_anchors, "platform_anchors": robot.platform_anchors,
                   "length_offsets": np.zeros(robot.n_cables)}
        return {k: self.estimates[k] - nominal[k] for k in self.estimates if k != "poses"}


# ------------------------------------------------------------------ the parameters
@dataclass(frozen=True)
class _Layout:
    """Where each estimated block sits in the parameter vector."""

    blocks: tuple[tuple[str, int, tuple[int, ...]], ...]  # (name, offset, shape)

    @classmethod
    def of(cls, estimate: Sequence[str], n: int, poses: int | None) -> _Layout:
        shapes: dict[str, tuple[int, ...]] = {
            "base_anchors": (n, 3), "platform_anchors": (n, 3), "length_offsets": (n,)}
        if poses is not None:
            shapes["poses"] = (poses, 6)
        blocks, offset = [], 0
        for name in [*estimate, *(["poses"] if poses is not None else [])]:
            shape = shapes[name]
            blocks.append((name, offset, shape))
            offset += math.prod(shape)
        return cls(tuple(blocks))

    @property
    def size(self) -> int:
        _, offset, shape = self.blocks[-1]
        return offset + math.prod(shape)

    def index(self, name: str) -> np.ndarray | None:
        """Flat parameter indices of a block, shaped like it; None if not estimated."""
        for block, offset, shape in self.blocks:
            if block == name:
                return offset + np.arange(math.prod(shape)).reshape(shape)
        return None

    def split(self, x: np.ndarray) -> dict[str, np.ndarray]:
        return {name: x[offset:offset + math.prod(shape)].reshape(shape)
                for name, offset, shape in self.blocks}

    def names(self) -> list[str]:
        """b3.x, a3.x, o3, q12.theta1: a name per parameter, cables and poses from 1."""
        out = []
        for name, _, shape in self.blocks:
            for flat in range(math.prod(shape)):
                if name == "length_offsets":
                    out.append(f"o{flat + 1}")
                    continue
                row, col = divmod(flat, shape[1])
                label = {"base_anchors": "b", "platform_anchors": "a", "poses": "q"}[name]
                coordinate = _POSE_NAMES[col] if name == "poses" else _AXES[col]
                out.append(f"{label}{row + 1}.{coordinate}")
        return out


class _Problem:
    """Residuals and Jacobian of the lengths at a parameter vector."""

    def __init__(self, robot: CableRobot, layout: _Layout, poses: np.ndarray | None,
                 lengths: np.ndarray) -> None:
        self.robot, self.layout, self.poses, self.lengths = robot, layout, poses, lengths

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        parts = self.layout.split(x)
        a = parts.get("platform_anchors", self.robot.platform_anchors)
        b = parts.get("base_anchors", self.robot.base_anchors)
        offsets = parts.get("length_offsets", np.zeros(self.robot.n_cables))
        poses = parts["poses"] if "poses" in parts else self.poses
        assert poses is not None
        return a, b, offsets, poses

    def residual(self, x: np.ndarray) -> np.ndarray:
        a, b, offsets, poses = self.unpack(x)
        return (with_geometry(self.robot, a, b).cable_lengths(poses) + offsets - self.lengths).ravel()

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        a, b, _, poses = self.unpack(x)
        robot = with_geometry(self.robot, a, b)
        count, n = self.lengths.shape
        vectors = robot.cable_vectors(poses)
        units = vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)  # (N, n, 3)
        rows = np.arange(count * n).reshape(count, n)
        jac = np.zeros((count * n, self.layout.size))
        cable = np.broadcast_to(np.arange(n), (count, n))
        if (index := self.layout.index("base_anchors")) is not None:
            for j in range(3):
                jac[rows, index[cable, j]] = units[..., j]
        if (index := self.layout.index("platform_anchors")) is not None:
            rotated = -np.einsum("kij,kcj->kci", np.transpose(robot.rotation_matrix(poses), (0, 2, 1)),
                                 units)  # −Rᵀ e: (N, n, 3)
            for j in range(3):
                jac[rows, index[cable, j]] = rotated[..., j]
        if (index := self.layout.index("length_offsets")) is not None:
            jac[rows, index[cable]] = 1.0
        if (index := self.layout.index("poses")) is not None:
            structure = robot.structure_matrix(poses)  # (N, 6, n)
            for j in range(6):
                jac[rows, index[:, j][:, None]] = -structure[:, j, :]
        return jac


# ------------------------------------------------------------ named degeneracies
def _named_candidates(robot: CableRobot, layout: _Layout, a: np.ndarray, b: np.ndarray,
                      poses: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """The degeneracies this module knows, as vectors in parameter space; a candidate that
    needs a block that is not estimated is left out (fixing that block identifies it)."""
    n, size = robot.n_cables, layout.size
    out: list[tuple[str, np.ndarray]] = []
    base, platform = layout.index("base_anchors"), layout.index("platform_anchors")
    offsets, pose_index = layout.index("length_offsets"), layout.index("poses")
    rotations = with_geometry(robot, a, b).rotation_matrix(poses)
    if pose_index is None:
        vectors = with_geometry(robot, a, b).cable_vectors(poses)
        mean_unit = np.mean(vectors / np.linalg.norm(vectors, axis=-1, keepdims=True), axis=0)
        for i in range(n):
            if base is not None and platform is not None:
                for j in range(3):
                    v = np.zeros(size)
                    v[base[i]] = np.eye(3)[j]
                    v[platform[i]] = rotations[0].T @ np.eye(3)[j]
                    out.append((f"cable {i + 1}: b{i + 1} and a{i + 1} moved together along world "
                                f"{_AXES[j]} (every pose has the same orientation)", v))
            if offsets is not None and base is not None:
                v = np.zeros(size)
                v[base[i]], v[offsets[i]] = mean_unit[i], -1.0
                out.append((f"cable {i + 1}: offset o{i + 1} against b{i + 1} along the cable "
                            "(the cable keeps one direction)", v))
            if offsets is not None and platform is not None:
                v = np.zeros(size)
                v[platform[i]], v[offsets[i]] = -rotations[0].T @ mean_unit[i], -1.0
                out.append((f"cable {i + 1}: offset o{i + 1} against a{i + 1} along the cable "
                            "(the cable keeps one direction and the platform its orientation)", v))
        return out
    # Self-calibration: the world frame and the body frame.
    from cablesim.generated import kinematics as _kin

    inverse_rates = np.linalg.inv(_kin.euler_rate_matrix_batch(poses))  # Θ̇ = P⁻¹ ω_body
    for j in range(3):
        axis = np.eye(3)[j]
        if base is not None:
            v = np.zeros(size)
            v[base] = axis
            v[pose_index[:, :3]] = axis
            out.append((f"the world frame's origin along {_AXES[j]} (every base anchor and pose "
                        "moved together)", v))
            v = np.zeros(size)
            v[base] = np.cross(axis, b)
            v[pose_index[:, :3]] = np.cross(axis, poses[:, :3])
            v[pose_index[:, 3:]] = np.einsum("kij,kj->ki", inverse_rates,
                                             np.einsum("kji,j->ki", rotations, axis))
            out.append((f"the world frame's orientation about {_AXES[j]} (every base anchor and "
                        "pose turned together)", v))
        if platform is not None:
            v = np.zeros(size)
            v[platform] = axis
            v[pose_index[:, :3]] = -rotations @ axis
            out.append((f"the body frame's origin along body {_AXES[j]} (every platform anchor "
                        "moved against the poses)", v))
            v = np.zeros(size)
            v[platform] = np.cross(axis, a)
            v[pose_index[:, 3:]] = -inverse_rates @ axis
            out.append((f"the body frame's orientation about body {_AXES[j]} (every platform "
                        "anchor turned against the poses)", v))
    return out


def _describe_null(layout: _Layout, scale: np.ndarray, null: np.ndarray,
                   candidates: list[tuple[str, np.ndarray]], limit: int = 12) -> list[str]:
    """Name the null space (columns of ``null``, orthonormal in scaled coordinates)."""
    named, basis = [], np.zeros((null.shape[0], 0))
    for label, vector in candidates:
        v = scale * vector
        v /= np.linalg.norm(v)
        if np.linalg.norm(v - null @ (null.T @ v)) > NULL_TOL:
            continue  # the data identify it
        if basis.shape[1] and np.linalg.norm(v - basis @ (basis.T @ v)) < NULL_TOL:
            continue  # a combination of those already named
        named.append(label)
        w = v - basis @ (basis.T @ v)
        basis = np.column_stack([basis, w / np.linalg.norm(w)])
    rest = null - basis @ (basis.T @ null)
    u, s, _ = np.linalg.svd(rest, full_matrices=False)
    others = u[:, s > 0.5]  # orthonormal basis of what the named ones leave
    names = layout.names()
    described = []
    for column in others.T[:limit]:
        vector = column / scale
        vector /= np.max(np.abs(vector))
        top = np.argsort(-np.abs(vector))[:6]
        terms = " ".join(f"{'+' if vector[k] > 0 else '−'} {abs(vector[k]):.3g}·{names[k]}"
                         for k in top if abs(vector[k]) >= 0.05)
        described.append(f"the combination {terms.lstrip('+ ')}")
    if others.shape[1] > limit:
        described.append(f"and {others.shape[1] - limit} more combinations")
    return named + described


# ------------------------------------------------------------------------ the API
def calibrate(
    robot: CableRobot,
    poses: ArrayLike | None,
    lengths: ArrayLike,
    estimate: Iterable[str] = ESTIMABLE,
    *,
    noise: float | None = None,
) -> CalibrationResult:
    """The geometry that best explains measured lengths at measured (or unknown) poses.

    Args:
        robot: the nominal robot (the starting point; its platform and limits are kept).
        poses: (N, 6) measured poses [x, y, z, θ1, θ2, θ3] (m, rad), or None to
            self-calibrate from the lengths alone (the poses are then estimated too).
        lengths: (N, n) encoder lengths (m), each with an unknown zero offset.
        estimate: which of "base_anchors", "platform_anchors", "length_offsets" to fit;
            the others keep the robot's values (offsets: zero).
        noise: standard deviation of the length measurements (m) behind the reported
            standard deviations; None estimates it from the residuals.

    Returns:
        :class:`CalibrationResult`.
    """
    require_spatial(robot.pattern, "calibration")
    n = robot.n_cables
    wanted = tuple(estimate) if not isinstance(estimate, str) else (estimate,)
    unknown = [e for e in wanted if e not in ESTIMABLE]
    if unknown or not wanted or len(set(wanted)) != len(wanted):
        raise ValueError(f"estimate must name some of {', '.join(ESTIMABLE)} once each, "
                         f"got {list(wanted)}")
    wanted = tuple(e for e in ESTIMABLE if e in wanted)
    measured = checks.finite_array("lengths", lengths)
    if measured.ndim != 2 or measured.shape[1] != n:
        raise ValueError(f"lengths must have shape (N, {n}), one row per pose and one length per "
                         f"cable, got {measured.shape}")
    if noise is not None and not (isinstance(noise, int | float) and math.isfinite(noise) and noise > 0):
        raise ValueError(f"noise must be a positive standard deviation (m) or None, got {noise!r}")
    count = measured.shape[0]
    geometry = sum(3 * n if e != "length_offsets" else n for e in wanted)
    unknowns = geometry + (6 * count if poses is None else 0)
    memory.require(3 * 8.0 * count * n * unknowns, f"calibration from {count} poses",
                   "pass fewer poses (e.g. every k-th)")
    seconds = run_time(count * n, unknowns)
    if seconds > MAX_SECONDS:
        # the largest count of poses that fits the time, for the message
        fits = next((k for k in range(count, 0, -1)
                     if run_time(k * n, geometry + (6 * k if poses is None else 0)) <= MAX_SECONDS), 1)
        raise ValueError(
            f"{'self-' if poses is None else ''}calibration from {count} poses fits {unknowns} unknowns"
            f"{' (6 per pose, as the poses are estimated too)' if poses is None else ''}: each step "
            f"solves a dense {count * n} × {unknowns} problem, about {seconds / TYPICAL_ITERATIONS:.0f} s, "
            f"the calibration about {seconds / 60:.0f} min; pass at most {fits} poses (e.g. one sample "
            f"in {math.ceil(count / fits)}; `calibrate --poses {fits}`), which also keeps the fit from "
            "following the noise")
    from cablesim.model.kinematics import canonical_angles, forward_kinematics  # numba: only when used

    if poses is None:
        units = plausibility.length_units(robot, measured, plausibility.typical_length(robot))
        if units is not None:
            raise ValueError(units)
        start = forward_kinematics(robot, measured, warm_start=False, max_residual=START_RESIDUAL)
        if not np.all(start.converged):
            k = int(np.flatnonzero(~np.asarray(start.converged))[0])
            raise ValueError(
                f"self-calibration needs a start: forward kinematics with the nominal geometry "
                f"fits lengths[{k}] only to an RMS residual of {np.asarray(start.residual)[k]:.3g} m "
                f"(> {START_RESIDUAL} m); measure the poses or correct the nominal robot")
        known_poses, start_poses = None, np.asarray(start.q)
    else:
        known_poses = checks.finite_array("poses", poses)
        if known_poses.shape != (count, 6):
            raise ValueError(f"poses must have shape ({count}, 6), one pose per row of lengths, "
                             f"got {known_poses.shape}")
        checks.away_from_euler_singularity(known_poses)
        plausibility.check_lengths(robot, known_poses, measured)
        start_poses = None
    layout = _Layout.of(wanted, n, None if known_poses is not None else count)
    problem = _Problem(robot, layout, known_poses, measured)
    initial = {"base_anchors": robot.base_anchors, "platform_anchors": robot.platform_anchors,
               "length_offsets": np.zeros(n)}
    if start_poses is not None:
        initial["poses"] = start_poses
    x = np.concatenate([np.ravel(initial[name]) for name, _, _ in layout.blocks])
    before = problem.residual(x).reshape(count, n)
    x, r, cost, iterations = _levenberg_marquardt(problem, x)

    jac = problem.jacobian(x)
    scale = _column_scale(jac)
    # All of V when there are fewer equations than parameters: its last rows span the rest
    # of the null space.
    _, s, vt = np.linalg.svd(jac / scale, full_matrices=jac.shape[0] < jac.shape[1])
    rank = int(np.sum(s > RANK_RTOL * s[0]))
    null = vt[rank:].T
    dof = count * n - rank
    sigma = float(noise) if noise is not None else (math.sqrt(cost / dof) if dof > 0 else math.nan)
    covariance_diag = np.sum((vt[:rank].T / s[:rank]) ** 2, axis=1) / scale ** 2
    std = sigma * np.sqrt(covariance_diag)
    unidentifiable_mask = np.linalg.norm(null, axis=1) > NULL_TOL

    a, b, offsets, fitted_poses = problem.unpack(x)
    rms_after, frame = float(np.sqrt(cost / r.size)), robot_size(robot.base_anchors)
    if rms_after > plausibility.MISFIT_SHARE * frame:
        raise ValueError(
            f"the calibrated geometry still misses the lengths by {rms_after:.4g} m RMS, "
            f"{100 * rms_after / frame:.2g} % of robot {robot.name!r}'s {frame:.4g} m frame: the data "
            "do not fit this robot (another robot's, lengths or angles in other units, or poses in "
            "another frame?)")
    names = _describe_null(layout, scale, null, _named_candidates(robot, layout, a, b, fitted_poses))
    estimates = layout.split(x)
    if "poses" in estimates:
        estimates["poses"] = canonical_angles(estimates["poses"])
    weak = _weak_combinations(layout, scale, s[:rank], vt[:rank], sigma)
    initial_split = layout.split(np.concatenate([np.ravel(initial[k]) for k, _, _ in layout.blocks]))
    fitted = math.sqrt(cost / dof) if dof > 0 else math.nan  # the residual's own σ
    warnings = _warnings(layout, estimates, initial_split, layout.split(std), fitted, noise, frame)
    return CalibrationResult(
        robot=with_geometry(robot, a, b, name=f"{robot.name}-calibrated"),
        estimates={k: v.copy() for k, v in estimates.items()},
        std=layout.split(std),
        identifiable={k: ~v for k, v in layout.split(unidentifiable_mask).items()},
        residual_before=before,
        residual_after=r.reshape(count, n),
        unidentifiable=names,
        weak=weak,
        warnings=warnings,
        rank=rank,
        n_parameters=layout.size,
        noise=sigma,
        iterations=iterations,
        self_calibration=known_poses is None,
        singular_values=s,
    )


@dataclass(frozen=True, eq=False)
class PoseDesign:
    """What :func:`design_poses` chose: the poses to measure and what they promise."""

    poses: np.ndarray  # (count, 6) m, rad
    condition_number: float  # of the column-scaled calibration Jacobian at these poses
    random_condition_number: float  # of as many random wrench-feasible poses
    std_per_noise: dict[str, np.ndarray]  # σ of each estimate per metre of length noise
    random_std_per_noise: dict[str, np.ndarray]  # the same for the random poses
    candidates: int

    def summary(self) -> dict[str, Any]:
        def medians(std: dict[str, np.ndarray]) -> dict[str, float]:
            return {k: float(np.median(v)) for k, v in std.items()}

        return {"poses": int(self.poses.shape[0]), "candidates": self.candidates,
                "condition_number": self.condition_number,
                "random_condition_number": self.random_condition_number,
                "median_std_per_noise": medians(self.std_per_noise),
                "random_median_std_per_noise": medians(self.random_std_per_noise)}


def design_poses(robot: CableRobot, count: int, rng: np.random.Generator,
                 estimate: Iterable[str] = ESTIMABLE, *, candidates: int = 2000,
                 tilt: float = 0.3) -> PoseDesign:
    """``count`` poses to measure for calibrating ``estimate``: of ``candidates`` random
    wrench-feasible poses (:func:`cablesim.analysis.workspace.feasible_poses`, angles within ±tilt
    rad), those chosen one by one to maximise the determinant of the information matrix
    JᵀJ of the column-scaled Jacobian (D-optimal design, greedy: each pose adds the most
    log det(I + J_k F⁻¹ J_kᵀ)), which shrinks every σ together and keeps the condition
    number low. A start F = ε I lets the first poses be chosen before JᵀJ has full rank.
    The candidates keep off the frame's faces by the excitation's clearance."""
    from cablesim.analysis.workspace import feasible_poses
    from cablesim.identification.excitation import BOX_CLEARANCE
    from cablesim.model.geometry import default_bounds

    wanted = tuple(e for e in ESTIMABLE if e in tuple(estimate))
    layout = _Layout.of(wanted, robot.n_cables, None)
    n, size = robot.n_cables, layout.size
    if not (isinstance(count, int) and count * n >= size):
        raise ValueError(f"count must be an integer of at least {math.ceil(size / n)} poses (each gives "
                         f"{n} lengths for {size} parameters), got {count!r}")
    if not (isinstance(candidates, int) and candidates >= count):
        raise ValueError(f"candidates must be an integer of at least count = {count}, got {candidates!r}")
    # Kept off the frame's faces (the floor among them) as excitations are: the design goes
    # to the edges of what it is given, where a platform of some size would touch.
    frame = np.array(default_bounds(robot))
    inner = frame + BOX_CLEARANCE * np.outer(frame[:, 1] - frame[:, 0], [1.0, -1.0])
    pool = np.zeros((0, 6))
    while len(pool) < candidates:
        more = feasible_poses(robot, candidates, rng, tilt=tilt)
        inside = np.all((more[:, :3] >= inner[:, 0]) & (more[:, :3] <= inner[:, 1]), axis=1)
        if not inside.any():
            raise ValueError(f"robot {robot.name!r} holds its platform nowhere inside its frame less "
                             f"{100 * BOX_CLEARANCE:g} % of its size at each face")
        pool = np.concatenate([pool, more[inside]])[:candidates]
    x = np.concatenate([np.ravel({"base_anchors": robot.base_anchors, "platform_anchors":
                                  robot.platform_anchors, "length_offsets": np.zeros(n)}[name])
                        for name, _, _ in layout.blocks])
    jac = _Problem(robot, layout, pool, np.zeros((candidates, n))).jacobian(x)
    scaled = (jac / _column_scale(jac)).reshape(candidates, n, size)
    information = 1e-6 * np.trace(scaled.reshape(-1, size).T @ scaled.reshape(-1, size)) / (size * candidates)
    fisher = information * np.eye(size)
    chosen: list[int] = []
    free = np.ones(candidates, dtype=bool)
    for _ in range(count):
        inverse = np.linalg.inv(fisher)
        gain = (scaled.reshape(-1, size) @ inverse).reshape(scaled.shape) @ scaled.transpose(0, 2, 1)
        _, logdet = np.linalg.slogdet(np.eye(n) + gain)
        logdet[~free] = -np.inf
        best = int(np.argmax(logdet))
        chosen.append(best)
        free[best] = False
        fisher += scaled[best].T @ scaled[best]
    poses = pool[chosen]

    def promise(at: np.ndarray) -> tuple[float, dict[str, np.ndarray]]:
        j = _Problem(robot, layout, at, np.zeros((len(at), n))).jacobian(x)
        column = _column_scale(j)
        _, values, vt = np.linalg.svd(j / column, full_matrices=False)
        std = np.sqrt(np.sum((vt.T / values) ** 2, axis=1)) / column
        return float(values[0] / values[-1]), layout.split(std)

    designed, designed_std = promise(poses)
    random, random_std = promise(pool[:count])  # the pool is random: its first poses are a random draw
    return PoseDesign(poses=poses, condition_number=designed, random_condition_number=random,
                      std_per_noise=designed_std, random_std_per_noise=random_std, candidates=candidates)


def run_time(rows: int, unknowns: int) -> float:
    """Estimated seconds of a calibration solving ``rows`` × ``unknowns`` densely (one SVD per
    Levenberg-Marquardt step, :data:`TYPICAL_ITERATIONS` of them)."""
    m, k = max(rows, unknowns), min(rows, unknowns)
    return TYPICAL_ITERATIONS * (4.0 * m * k * k + 8.0 * k**3) / SVD_FLOPS_PER_S


def _weak_combinations(layout: _Layout, scale: np.ndarray, s: np.ndarray, vt: np.ndarray, sigma: float
                       ) -> list[dict[str, Any]]:
    """The unit-norm combinations of the geometry's parameters (m) whose σ exceeds
    :data:`WEAK_FACTOR` times the length noise's, weakest first: the eigenvectors of the
    geometry's covariance (the estimated poses, if any, marginalised) on the identified
    subspace of the scaled Jacobian's SVD."""
    if not (math.isfinite(sigma) and sigma > 0) or s.size == 0:
        return []
    names = layout.names()
    geometry = np.flatnonzero([not name.startswith("q") for name in names])
    factor = (vt.T / s)[geometry] / scale[geometry, None]  # covariance = σ² factor factorᵀ
    variances, vectors = np.linalg.eigh(sigma**2 * factor @ factor.T)
    out: list[dict[str, Any]] = []
    for variance, c in zip(variances[::-1], vectors.T[::-1], strict=True):
        std = math.sqrt(max(float(variance), 0.0))
        if std <= WEAK_FACTOR * sigma or len(out) == MAX_WEAK:
            break
        c = c * np.sign(c[np.argmax(np.abs(c))])
        top = np.argsort(-np.abs(c))[:4]
        terms = " ".join(f"{'+' if c[k] > 0 else '−'} {abs(c[k]):.2f}·{names[geometry[k]]}" for k in top
                         if abs(c[k]) >= 0.1)
        out.append({"combination": terms.lstrip("+ "), "std": std})
    return out


def _warnings(layout: _Layout, estimates: dict[str, np.ndarray], nominal: dict[str, np.ndarray],
              std: dict[str, np.ndarray], fitted: float, noise: float | None, frame: float) -> list[str]:
    """What makes the estimates doubtful: σ larger than the corrections they claim, offsets
    beyond the robot's size, a residual far above the stated noise."""
    out = []
    names = [name for name, _, _ in layout.blocks if name != "poses"]
    corrections = np.concatenate([np.ravel(estimates[k] - nominal[k]) for k in names])
    deviations = np.concatenate([np.ravel(std[k]) for k in names])
    unresolved = np.abs(corrections) < deviations
    if np.mean(unresolved) > 0.5:
        out.append(f"{int(unresolved.sum())} of {unresolved.size} corrections are smaller than their own σ "
                   f"(median correction {1e3 * np.median(np.abs(corrections)):.3g} mm, median σ "
                   f"{1e3 * np.median(deviations):.3g} mm): these poses cannot resolve them; the "
                   "calibrated robot is not known to be better than the nominal one (see the weak "
                   "combinations; measure more varied poses, e.g. from `cablesim calibration-poses`)")
    if "length_offsets" in estimates and np.max(np.abs(estimates["length_offsets"])) > frame:
        out.append(f"encoder offsets up to {np.max(np.abs(estimates['length_offsets'])):.4g} m, beyond the "
                   f"robot's {frame:.4g} m frame: are the lengths l1 … ln in metres?")
    if noise is not None and fitted > 3.0 * noise:
        out.append(f"the residual ({fitted:.3g} m RMS) is {fitted / noise:.2g} times the stated noise "
                   f"({noise:.3g} m): the model does not explain the data to its noise (poses measured "
                   "with larger errors, an elastic cable, or another robot's data?)")
    return out


def _levenberg_marquardt(problem: _Problem, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Minimise the squared residuals from x: (x, residual, cost, iterations).

    Levenberg-Marquardt in the basis of the column-scaled Jacobian's SVD: the step
    −V diag(s / (s² + μ)) Uᵀ r on the singular values above the rank threshold, so that
    the unidentifiable combinations never move and weakly identified ones are damped
    until the data pull them; one SVD per iteration serves every trial damping μ
    (Nielsen's update). Near a solution μ vanishes and the steps are Gauss-Newton's."""
    r = problem.residual(x)
    cost = float(r @ r)
    damping, growth, iterations = -1.0, 2.0, 0
    while iterations < MAX_ITERATIONS:
        iterations += 1
        jac = problem.jacobian(x)
        scale = _column_scale(jac)
        u, s, vt = np.linalg.svd(jac / scale, full_matrices=False)
        rank = int(np.sum(s > RANK_RTOL * s[0]))
        s, projected, basis = s[:rank], u[:, :rank].T @ r, vt[:rank].T
        if damping < 0:
            damping = INITIAL_DAMPING * s[0] ** 2
        for _ in range(40):
            shrink = damping / (s**2 + damping)
            step = -(basis @ (s / (s**2 + damping) * projected)) / scale
            trial = x + step
            r_trial = problem.residual(trial)
            cost_trial = float(r_trial @ r_trial)
            predicted = float(np.sum(projected**2 * (1.0 - shrink**2)))
            ratio = (cost - cost_trial) / predicted if predicted > 0 else -1.0
            if ratio > 0:
                break
            damping *= growth
            growth *= 2.0
        else:
            break  # no damping gives descent: a minimum at rounding level
        small = np.max(np.abs(step)) <= STEP_TOL * (1.0 + np.max(np.abs(x)))
        stalled = cost - cost_trial <= COST_RTOL * cost  # noisy data: the residual's floor
        x, r, cost = trial, r_trial, cost_trial
        damping *= max(1.0 / 3.0, 1.0 - (2.0 * ratio - 1.0) ** 3)
        growth = 2.0
        if small or stalled:
            break
    return x, r, cost, iterations


def _json(array: np.ndarray) -> list:
    """Nested lists with None where a value is not finite (JSON has no NaN)."""
    out = np.asarray(array, dtype=object)
    out[~np.isfinite(np.asarray(array, dtype=float))] = None
    return out.tolist()


def _column_scale(jac: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(jac, axis=0)
    return np.where(norms > 0, norms, 1.0)
