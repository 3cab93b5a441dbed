"""Excitation: a motion whose recording identifies the platform well.

Trajectory
----------
A band-limited Fourier series per coordinate (Swevers, Ganseman, Tükel, De Schutter and
Van Brussel, "Optimal robot excitation and identification", IEEE Trans. Robotics and
Automation 13(5), 1997): with ω = 2π/T,

    q_j(t) = h_j + Σ_{l=1..L} [ a_jl/(l ω) sin(l ω t) − b_jl/(l ω) (cos(l ω t) − 1) ],

so q(0) = q(T) = h (the home pose), and the constraints Σ_l a_jl = 0 and Σ_l l b_jl = 0
(imposed by solving for a_j1 and b_j1) put the platform at rest, q̇ = q̈ = 0, at both ends.
The period T divides the duration into whole periods of about :data:`PERIOD_S`; the
harmonics reach at most :data:`BAND_HZ`, a fifth of the identification filter's default
cut-off, so the filter passes the motion untouched.

Criterion
---------
With W (6S × k) the regressor stacked at S samples of one period, each column scaled by
its parameter's physical scale (:func:`cablesim.identification.dynamics.parameter_scales`),
the coefficients minimise

    cond(W) / cond(W₀) + σ_min(W₀) / σ_min(W)

(W₀ that of the starting guess): cond(W) makes the errors of the parameters alike, and the
1/σ_min term keeps the whole matrix large against the noise (a small motion can be well
conditioned and still drown in it). Each term is 1 at the start.

Constraints, at :data:`CONSTRAINT_SAMPLES` poses per period: the dynamic capacity margin
(the tensions for M q̈ + c + g of the robot's own platform inside their limits,
:func:`cablesim.analysis.workspace.trajectory_margins` with ``dynamic=True``) at least
:data:`MARGIN_SHARE` of the static margin at the home pose (what the robot has to spare
there, in its own scale), the position inside the frame a run must stay in (the robot
file's [simulation] frame, by default :func:`cablesim.model.geometry.default_bounds`: the
base anchors' box above the floor) by :data:`BOX_CLEARANCE` of its size, and
every angle within ±:data:`ANGLE_LIMIT_DEG`, far from the Euler singularity at θ2 = ±90°.
SLSQP (scipy) solves, in coefficients measured in units of :data:`UNIT_AMPLITUDE` (so that
every variable and the criterion are of order one), from a small random motion (seeded)
about the home pose; the result is checked on the finer grid of
:func:`cablesim.analysis.workspace.require_feasible_path` before it is returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim.identification.dynamics import parameter_scales
from cablesim.model.geometry import default_bounds
from cablesim.model.parameters import model as parameter_model
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import SampledTrajectory, Trajectory

__all__ = ["BAND_HZ", "Excitation", "FourierTrajectory", "design_excitation"]

BAND_HZ = 1.0
"""Highest harmonic of a designed excitation (Hz)."""
PERIOD_S = 10.0  # the period aimed at: long enough for slow, large motions
MAX_HARMONICS = 5
CRITERION_SAMPLES = 100  # poses per period in W
CONSTRAINT_SAMPLES = 200  # poses per period where the constraints are imposed
GRID_SHARE = 0.99  # of the box and angle limits imposed on those poses: between them the path bulges
MARGIN_SHARE = 0.25  # capacity margin kept, as a share of the home pose's static margin
BOX_CLEARANCE = 0.1  # of the frame's size, kept from each of its faces (the floor among them)
ANGLE_LIMIT_DEG = 30.0  # |θ1|, |θ2|, |θ3|: tilts a platform survives, far from θ2 = ±90°
# The optimiser's unit of each coordinate's coefficients: an excursion of this size (m, rad).
UNIT_AMPLITUDE = (0.1, 0.1, 0.1, math.radians(5.0), math.radians(5.0), math.radians(5.0))
START_SHARE = 0.1  # the random start's coefficients, in those units
MAX_ITERATIONS = 200
TABLE_RATE_HZ = 200.0  # poses per second in the trajectory file


@dataclass(frozen=True, eq=False)
class FourierTrajectory(Trajectory):
    """The excitation's Fourier series (module docstring): home pose h (6,), period T,
    free coefficients a_jl, b_jl for l = 2..L (6, L − 1) each, repeated ``periods`` times."""

    home: np.ndarray
    period: float
    a: np.ndarray
    b: np.ndarray
    periods: int = 1

    @property
    def duration(self) -> float:  # type: ignore[override]
        return self.period * self.periods

    @property
    def harmonics(self) -> int:
        return self.a.shape[1] + 1

    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """(a, b) (6, L) with the rest constraints solved for the first harmonic."""
        orders = np.arange(2, self.harmonics + 1)
        a = np.column_stack([-self.a.sum(axis=1), self.a])
        b = np.column_stack([-(self.b * orders).sum(axis=1), self.b])
        return a, b

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b = self.coefficients()
        w = 2 * math.pi / self.period
        lw = w * np.arange(1, self.harmonics + 1)
        inside = (t >= 0.0) & (t <= self.duration)
        phase = np.clip(t, 0.0, self.duration)[:, None] * lw  # (N, L)
        sin, cos = np.sin(phase), np.cos(phase)
        q = self.home + sin @ (a / lw).T - (cos - 1.0) @ (b / lw).T
        qd = cos @ a.T + sin @ b.T
        qdd = -sin @ (a * lw).T + cos @ (b * lw).T
        return q, np.where(inside[:, None], qd, 0.0), np.where(inside[:, None], qdd, 0.0)

    def describe(self) -> dict:
        a, b = self.coefficients()
        return {"kind": "fourier", "home": self.home.tolist(), "period": self.period, "periods": self.periods,
                "harmonics": self.harmonics, "a": a.tolist(), "b": b.tolist()}

    def sampled(self, rate_hz: float = TABLE_RATE_HZ) -> SampledTrajectory:
        """The poses at ``rate_hz``, as the trajectory file holds them."""
        count = int(round(self.duration * rate_hz))
        times = np.linspace(0.0, self.duration, count + 1)
        return SampledTrajectory(times, self.evaluate(times)[0])


@dataclass(frozen=True, eq=False)
class Excitation:
    """What :func:`design_excitation` found."""

    trajectory: FourierTrajectory
    model: str
    condition_number: float  # of the scaled W of the designed motion
    start_condition_number: float  # of the starting guess
    robot_condition_number: float  # of the robot file's own trajectory over the same time
    sigma_min: float  # smallest singular value of the scaled W over √(samples)
    start_sigma_min: float
    margin_min_N: float  # dynamic capacity margin along the designed motion
    iterations: int
    message: str

    def summary(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "condition_number": self.condition_number,
            "start_condition_number": self.start_condition_number,
            "robot_trajectory_condition_number": _finite(self.robot_condition_number),
            "sigma_min": self.sigma_min,
            "start_sigma_min": self.start_sigma_min,
            "margin_min_N": self.margin_min_N,
            "iterations": self.iterations,
            "optimizer": self.message,
            "trajectory": self.trajectory.describe(),
        }


def scaled_regressor(robot: CableRobot, trajectory: Trajectory, model: str, samples: int,
                     duration: float | None = None) -> np.ndarray:
    """W (6S × k) of a trajectory at ``samples`` times, columns scaled by the parameters'
    physical scales: what identification of the motion's recording would solve."""
    target = parameter_model(model)
    end = trajectory.duration if duration is None else duration
    times = np.linspace(0.0, end, samples)
    q, qd, qdd = trajectory.evaluate(times)
    w = robot.regressor(q, qd, qdd, model=model).reshape(-1, target.size)
    return w * parameter_scales(robot, target)


def _singular(w: np.ndarray) -> np.ndarray:
    return np.linalg.svd(w, compute_uv=False)


def design_excitation(robot: CableRobot, duration: float, home: np.ndarray, *, model: str = "rho10",
                      seed: int = 0, compare_with: Trajectory | None = None,
                      frame: ArrayLike | None = None) -> Excitation:
    """An excitation of ``duration`` s for ``robot`` from and to rest at ``home`` (see the
    module docstring), designed for identifying ``model``, inside ``frame`` (((x0, x1),
    (y0, y1), (z0, z1)) m; default: the robot's, :func:`cablesim.model.geometry.default_bounds`);
    ``compare_with`` (e.g. the robot file's trajectory) gets its condition number reported beside."""
    from scipy.optimize import minimize

    from cablesim.analysis.workspace import capacity_margin_batch, require_feasible_path, trajectory_margins

    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration}")
    home = np.asarray(home, dtype=float)
    periods = max(1, round(duration / PERIOD_S))
    period = duration / periods
    harmonics = min(MAX_HARMONICS, math.floor(BAND_HZ * period))
    if harmonics < 2:
        raise ValueError(f"a duration of {duration:g} s allows {harmonics} harmonic(s) below {BAND_HZ:g} Hz; "
                         "an excitation needs at least 2: make it longer")
    static = float(capacity_margin_batch(robot, home[None])[0])
    if not static > 0:
        raise ValueError(f"the home pose {np.round(home, 4).tolist()} is outside the wrench-feasible "
                         f"workspace (capacity margin {static:.3g} N): start from a pose inside it")
    margin_floor = MARGIN_SHARE * static
    walls = np.array(default_bounds(robot) if frame is None else frame, dtype=float)  # (3, 2)
    size = walls[:, 1] - walls[:, 0]
    box = walls + BOX_CLEARANCE * np.outer(size, [1.0, -1.0])
    inner = box + (1 - GRID_SHARE) * np.outer(box[:, 1] - box[:, 0], [0.5, -0.5])
    if np.any(home[:3] < box[:, 0]) or np.any(home[:3] > box[:, 1]) or np.any(
            np.abs(home[3:]) > math.radians(ANGLE_LIMIT_DEG)):
        raise ValueError(f"the home pose {np.round(home, 4).tolist()} must lie in the robot's frame "
                         f"{box.tolist()} m with its angles within ±{ANGLE_LIMIT_DEG:g}°")
    rng = np.random.default_rng(seed)
    shape = (6, harmonics - 1)
    # Coefficient (a or b) of harmonic l that moves coordinate j by about UNIT_AMPLITUDE[j].
    orders = np.arange(2, harmonics + 1)
    unit = np.array(UNIT_AMPLITUDE)[:, None] * (2 * math.pi / period) * orders[None, :] / harmonics
    start = START_SHARE * rng.normal(size=(2, *shape))

    def trajectory(x: np.ndarray) -> FourierTrajectory:
        a, b = x.reshape(2, *shape) * unit
        return FourierTrajectory(home, period, a, b)

    w0 = _singular(scaled_regressor(robot, trajectory(start.ravel()), model, CRITERION_SAMPLES))
    cond0, sigma0 = w0[0] / w0[-1], w0[-1]

    def objective(x: np.ndarray) -> float:
        s = _singular(scaled_regressor(robot, trajectory(x), model, CRITERION_SAMPLES))
        return float((s[0] / s[-1]) / cond0 + sigma0 / s[-1])

    times = np.linspace(0.0, period, CONSTRAINT_SAMPLES)

    def constraints(x: np.ndarray) -> np.ndarray:
        path = trajectory(x)
        margin = trajectory_margins(robot, path, times=times, dynamic=True).margin
        q = path.evaluate(times)[0]
        room = np.concatenate([q[:, :3] - inner[:, 0], inner[:, 1] - q[:, :3]], axis=1) / np.tile(size, 2)
        return np.concatenate([(margin - margin_floor) / static, room.ravel(),
                               (GRID_SHARE * math.radians(ANGLE_LIMIT_DEG) - np.abs(q[:, 3:])).ravel()])

    fit = minimize(objective, start.ravel(), method="SLSQP",
                   constraints=[{"type": "ineq", "fun": constraints}],
                   options={"maxiter": MAX_ITERATIONS, "ftol": 1e-6})
    x = fit.x if np.all(constraints(fit.x) >= -1e-6) else start.ravel()
    one = trajectory(x)
    designed = FourierTrajectory(home, period, one.a, one.b, periods=periods)
    require_feasible_path(robot, designed)
    s = _singular(scaled_regressor(robot, designed, model, CRITERION_SAMPLES * periods))
    reference = math.nan
    if compare_with is not None:
        r = _singular(scaled_regressor(robot, compare_with, model, CRITERION_SAMPLES * periods))
        reference = float(r[0] / r[-1]) if r[-1] > 0 else math.inf
    return Excitation(
        trajectory=designed, model=model, condition_number=float(s[0] / s[-1]),
        start_condition_number=float(cond0), robot_condition_number=reference,
        sigma_min=float(s[-1] / math.sqrt(CRITERION_SAMPLES * periods)),
        start_sigma_min=float(sigma0 / math.sqrt(CRITERION_SAMPLES)),
        margin_min_N=trajectory_margins(robot, designed, dynamic=True).margin_min_N,
        iterations=int(fit.nit), message=str(fit.message),
    )


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None
