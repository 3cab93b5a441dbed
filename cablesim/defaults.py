"""Gains and estimates that scale with the robot, and the step size they allow.

A robot file may set any gain of its ``[control]`` table; every gain it does not set is
derived here from the platform of ``[platform]`` (m, Ī) and gravity, so that each law
behaves alike on a 125 g platform and on a 30 t one. Gains the file sets are used as
given, and derived gains build on them (a file that sets kp gets the Lyapunov weights of
its kp). The paper's default robot sets every gain and its estimate, so nothing here
touches its results.

Gains (diagonal matrices as their diagonals; M_d = [m, m, m, Ixx, Iyy, Izz] is the
diagonal of the mass matrix at Θ = 0):

* Mass-normalised laws, from a closed-loop natural frequency ω (:data:`NATURAL_FREQUENCY`,
  or √kp of a kp the file sets, per degree of freedom) and damping ζ (:data:`DAMPING`):
  kp = ω², kd = 2ζω, so q̃̈ + kd q̃̇ + kp q̃ = 0 for any mass; Slotine-Li's λ = ω.
* Force-unit gains scale with the platform: Slotine-Li's K_D = 2ζω·M_d, so its sliding
  variable s obeys M ṡ = −K_D s (decays at 2ζω) whatever the mass.
* Adaptation rates Γ⁻¹ from an adaptation time constant τ_a = :data:`ADAPTATION_PERIODS`/ω.
  Near convergence, with the tracking errors settled (τ_a ≫ 1/ω), a mass estimate error m̃
  decays as exp(−t/τ) with, for Slotine-Li, τ = K_D,z/(γ_m a²) (K_D s ≈ Y ρ̃ and
  ρ̂̇ = −Γ⁻¹ Yᵀ s), and for the paper's law τ = 2 m² kp²/(γ_m q_1 a²) (kp q̃ ≈ M̂⁻¹ Y ρ̃,
  ρ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P ξ with p_12 = q_1/(2 kp) from Aᵀ P + P A = −Q); a is the acceleration
  that excites the parameter, gravity g for the mass. Hence γ_m = K_D,z/(τ_a g²), and the
  Lyapunov weights q_1 = 2 M_d² kp²/K_D (per degree of freedom), q_2 = q_1/kp give the
  paper's law the same τ_a with the same Γ⁻¹ (one ``gamma_inv`` serves both laws). The
  inertia rates use τ_a of the rotations at a characteristic angular acceleration
  :data:`ANGULAR_ACCELERATION`, with the mean rotational K_D/τ_a.
* Projection bounds relative to the platform: m̂ ≥ :data:`MIN_MASS_SHARE`·m and
  eig(Î) ≥ :data:`MIN_INERTIA_SHARE`·(smallest principal moment), which keep the true
  platform and the default estimate well inside.

Default estimate (a file without ``[estimate]``): the platform with its mass
:data:`ESTIMATE_MASS_SHARE` of the true one and its inertia tensor
:data:`ESTIMATE_INERTIA_SHARE` of it: a platform that was weighed (to a few percent) and
whose inertia comes from a model. Never an absolute mass. With ω = 20 rad/s, inverse
dynamics from this estimate sags by (m − m̂) g/(m̂ ω²) = 0.5 mm, and the adaptive laws
remove the error.

Step size: :func:`check_step_size` refuses a step that makes RK4 unstable on the fastest
mode of the closed loop (:func:`closed_loop_modes`: the error loops, Slotine-Li's sliding
variable, and the adaptation loops with the excitation of the path), naming dt, the mode
and the gains behind it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from cablesim.parameters import about_center_of_mass, about_reference_point, inertia_matrix, model_of

if TYPE_CHECKING:
    from cablesim.controllers import Controller

NATURAL_FREQUENCY = 20.0  # ω, rad/s
DAMPING = 1.0  # ζ, critical
ADAPTATION_PERIODS = 10.0  # τ_a = ADAPTATION_PERIODS / ω
ANGULAR_ACCELERATION = 1.0  # rad/s², what excites the inertia estimates
MIN_MASS_SHARE = 0.01
MIN_INERTIA_SHARE = 0.01
ESTIMATE_MASS_SHARE = 0.98
ESTIMATE_INERTIA_SHARE = 1.1
# Without gravity the mass is excited by the motion: a characteristic acceleration (m/s²).
ACCELERATION_WITHOUT_GRAVITY = 1.0

GAIN_KEYS = ("kp", "kd", "lyapunov_q", "gamma_inv", "slotine_lambda", "slotine_kd", "min_mass",
             "min_inertia_eigenvalue")


def mass_diagonal(params: np.ndarray) -> np.ndarray:
    """M_d = [m, m, m, Ixx, Iyy, Izz]: the diagonal of M at Θ = 0 (the inertia about the
    pose's reference point)."""
    model = model_of(params)
    return np.concatenate([[model.mass(params)] * 3, np.diag(model.inertia(params))])


def derive_gains(params: np.ndarray, gravity: float, given: dict[str, Any] | None = None) -> dict[str, Any]:
    """Every gain of ``ControlGains``: those in ``given`` as they are, the others derived
    from the platform ρ and gravity as the module docstring says."""
    given = dict(given or {})
    unknown = set(given) - set(GAIN_KEYS)
    if unknown:
        raise ValueError(f"unknown gains {sorted(unknown)}; expected some of {list(GAIN_KEYS)}")
    rho = np.asarray(params, dtype=float)
    m_d = mass_diagonal(rho)
    gains: dict[str, Any] = {}

    def take(key: str, derived) -> Any:
        gains[key] = given[key] if key in given else derived()
        return gains[key]

    kp = take("kp", lambda: np.full(6, NATURAL_FREQUENCY**2))
    omega = np.sqrt(kp)  # per degree of freedom: the file's kp sets its natural frequency
    take("kd", lambda: 2 * DAMPING * omega)
    take("slotine_lambda", lambda: omega)
    slotine_kd = take("slotine_kd", lambda: 2 * DAMPING * omega * m_d)
    weights = 2 * m_d**2 * kp**2 / slotine_kd
    take("lyapunov_q", lambda: np.concatenate([weights, weights / kp]))
    tau = ADAPTATION_PERIODS / omega
    accel = gravity if gravity > 0 else ACCELERATION_WITHOUT_GRAVITY
    rotation_rate = float(np.mean(slotine_kd[3:] / tau[3:])) / ANGULAR_ACCELERATION**2
    take("gamma_inv", lambda: _adaptation_rates(rho, float(slotine_kd[2] / tau[2]) / accel**2, rotation_rate,
                                                float(np.mean(slotine_kd[3:] / tau[3:])) / accel**2))
    central, _ = about_center_of_mass(rho)
    take("min_mass", lambda: MIN_MASS_SHARE * float(rho[model_of(rho).mass_index]))
    take("min_inertia_eigenvalue",
         lambda: MIN_INERTIA_SHARE * float(np.linalg.eigvalsh(inertia_matrix(central))[0]))
    return gains


def _adaptation_rates(rho: np.ndarray, mass_rate: float, inertia_rate: float,
                      first_moment_rate: float) -> np.ndarray:
    """Γ⁻¹ in the layout of ρ's model. A first moment h is excited by gravity through the
    moment g (h × Rᵀ e_z) of the weight about O, so its rate is the rotations' K_D/τ_a
    over g², as the mass's is the vertical one's."""
    model = model_of(rho)
    rates = np.full(model.size, inertia_rate)
    rates[model.mass_index] = mass_rate
    if model.first_moment_index is not None:
        rates[list(model.first_moment_index)] = first_moment_rate
    return rates


def rates_for_model(gamma_inv: np.ndarray, params: np.ndarray, gravity: float) -> np.ndarray:
    """Adaptation rates given for one parameter model, in the layout of ρ = ``params``'s: the
    same rates for m and Ī, and for first moments the given rates lack, the inertia's mean
    rate times (α/g)², the ratio at which :func:`derive_gains` sets them (a first moment is
    excited by gravity where an inertia is by the angular acceleration α)."""
    rates = np.asarray(gamma_inv, dtype=float)
    source, target = model_of(rates, "gamma_inv"), model_of(params)
    if source is target:
        return rates.copy()
    inertia = [source.inertia_index[r][c] for r in range(3) for c in range(r, 3)]
    out = np.empty(target.size)
    out[target.mass_index] = rates[source.mass_index]
    for r in range(3):
        for c in range(r, 3):
            out[target.inertia_index[r][c]] = rates[source.inertia_index[r][c]]
    if target.first_moment_index is not None:
        accel = gravity if gravity > 0 else ACCELERATION_WITHOUT_GRAVITY
        scale = (ANGULAR_ACCELERATION / accel) ** 2
        out[list(target.first_moment_index)] = float(np.mean(rates[inertia])) * scale
    return out


def default_estimate(params: np.ndarray) -> np.ndarray:
    """ρ̂ for a robot file without [estimate]: ESTIMATE_MASS_SHARE of the mass and
    ESTIMATE_INERTIA_SHARE of the inertia tensor about the centre of mass (every entry), the
    centre of mass where it is."""
    rho = np.asarray(params, dtype=float)
    central, center = about_center_of_mass(rho)
    central = np.concatenate([[ESTIMATE_MASS_SHARE * central[0]], ESTIMATE_INERTIA_SHARE * central[1:]])
    return central if model_of(rho).first_moment_index is None else about_reference_point(central, center)


# ------------------------------------------------------------------------ step size
# RK4 applied to ẋ = λx multiplies x by R(λ dt) each step.
def rk4_amplification(z: complex) -> complex:
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


@dataclass(frozen=True)
class Mode:
    """An eigenvalue of the linearised closed loop and what sets it."""

    eigenvalue: complex  # 1/s
    origin: str

    def longest_step(self) -> float:
        """The largest dt with |R(λ dt)| ≤ 1 (bisection; RK4's region meets a ray into the
        left half-plane in one segment from the origin)."""
        lam = self.eigenvalue
        if lam.real >= 0:  # not damped by the loop: no step makes it decay
            return math.inf
        low, high = 0.0, 3.0 / abs(lam)  # the region ends within |z| < 2.97
        for _ in range(60):
            middle = 0.5 * (low + high)
            stable = abs(rk4_amplification(lam * middle)) <= 1
            low, high = (middle, high) if stable else (low, middle)
        return low


NAMES = ("x", "y", "z", "θ1", "θ2", "θ3")


def closed_loop_modes(controller: Controller) -> list[Mode]:
    """Eigenvalues of the controller's closed loop on the true platform, linearised at the
    start of its trajectory: each degree of freedom's error loop (for inverse dynamics and
    the paper's law with its gains scaled by M̂/M of the controller's estimate),
    Slotine-Li's sliding surface and sliding variable, and, for the adaptive laws, each
    loop with its parameter estimate adapting (frozen coefficients: the mass excited by
    gravity plus the path's largest vertical acceleration, Ixx, Iyy, Izz by its largest
    angular acceleration about x, y, z, about the true parameters)."""
    robot, gains = controller.robot, controller.gains
    trajectory = controller.trajectory
    q0, _, _ = trajectory.evaluate(0.0)
    _, _, qdd = trajectory.evaluate(np.linspace(0.0, trajectory.duration, 201))
    excitation = np.max(np.abs(qdd), axis=0)
    excitation[:3] += robot.gravity
    mass_matrix = robot.mass_matrix(q0)
    m_d = np.diag(mass_matrix)
    modes: list[Mode] = []

    def add(matrix: np.ndarray, origin: str) -> None:
        modes.extend(Mode(complex(v), origin) for v in np.linalg.eigvals(np.atleast_2d(matrix)))

    # The estimated parameter each degree of freedom excites most: m for z, Ixx, Iyy, Izz
    # (where the robot's parameter model keeps them).
    layout = robot.model
    adapting = {2: layout.mass_index, **{3 + k: layout.inertia_index[k][k] for k in range(3)}}
    if controller.name in ("inverse-dynamics", "adaptive"):
        ratio = np.diag(robot.mass_matrix(q0, controller.estimate)) / m_d
        for i, name in enumerate(NAMES):
            kp, kd = gains.kp[i], gains.kd[i]
            add(np.array([[0.0, 1.0], [-ratio[i] * kp, -ratio[i] * kd]]),
                f"error loop of {name} from kp[{i}] = {kp:.4g}, kd[{i}] = {kd:.4g}")
    if controller.name == "adaptive":
        p = controller.lyapunov  # type: ignore[attr-defined]
        for i, j in adapting.items():
            gamma, b = float(gains.gamma_inv[j]), excitation[i] / m_d[i]
            add(np.array([[0.0, 1.0, 0.0], [-gains.kp[i], -gains.kd[i], b],
                          [-gamma * b * p[i, 6 + i], -gamma * b * p[6 + i, 6 + i], 0.0]]),
                f"error loop of {NAMES[i]} with estimate {j} adapting, from gamma_inv[{j}] = "
                f"{gamma:.4g}, lyapunov_q[{i}] = {gains.lyapunov_q[i]:.4g}, lyapunov_q[{6 + i}] = "
                f"{gains.lyapunov_q[6 + i]:.4g} (excitation {excitation[i]:.3g})")
    if controller.name == "slotine-li":
        for i, name in enumerate(NAMES):
            lam = gains.slotine_lambda[i]
            add(np.array([-lam]), f"sliding surface of {name} from slotine_lambda[{i}] = {lam:.4g}")
        add(-np.linalg.solve(mass_matrix, np.diag(gains.slotine_kd)),
            f"sliding variable from slotine_kd = {[float(f'{v:.4g}') for v in gains.slotine_kd]} "
            "over the platform's mass matrix")
        for i, j in adapting.items():
            gamma, kd, a = float(gains.gamma_inv[j]), float(gains.slotine_kd[i]), excitation[i]
            add(np.array([[-gains.slotine_lambda[i], 1.0, 0.0], [0.0, -kd / m_d[i], a / m_d[i]],
                          [0.0, -gamma * a, 0.0]]),
                f"sliding variable of {NAMES[i]} with estimate {j} adapting, from gamma_inv[{j}] = "
                f"{gamma:.4g}, slotine_kd[{i}] = {kd:.4g} (excitation {a:.3g})")
    return modes


def check_step_size(controller: Controller, dt: float) -> None:
    """ValueError if RK4 with step ``dt`` is unstable on a mode of the closed loop."""
    modes = closed_loop_modes(controller)
    if not modes:
        return
    worst = min(modes, key=Mode.longest_step)
    longest = worst.longest_step()
    if dt > longest:
        lam = worst.eigenvalue
        shown = f"{lam.real:.4g}" if abs(lam.imag) < 1e-9 * abs(lam) else f"{lam:.4g}"
        raise ValueError(
            f"dt = {dt:g} s is too long for RK4 on the fastest closed-loop mode of {controller.name} "
            f"on {controller.robot.name!r}: λ = {shown} 1/s, the {worst.origin}; RK4 is stable while "
            f"|1 + z + z²/2 + z³/6 + z⁴/24| ≤ 1 for z = λ·dt (|λ|·dt ≤ 2.79 for a real λ), so use "
            f"dt ≤ {longest:.3g} s or smaller gains"
        )
