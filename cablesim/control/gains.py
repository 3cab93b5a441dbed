"""The gains of the control laws: their type and checks, and the gains and estimates that
scale with the robot.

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

The step size these gains allow is :mod:`cablesim.control.stability`'s.

Robust modifications of both adaptive laws (:class:`Adaptation`, a robot file's
``[control.adaptation]``, docs/model.md): a leakage towards the initial estimate ρ₀
(σ- or e-modification), a dead zone on the law's error (:func:`dead_zone_for_noise` sizes
it from the pose sensor's noise), and adaptation from commands the cables did not realise
with the wrench deficit's error removed; and composite adaptation of Slotine-Li (Slotine
and Li 1989): the tracking term plus the prediction error of a filtered model that needs no
measured acceleration. None is on by default.

A disturbance observer that any law can add (:class:`Observer`, a robot file's
``[control.observer]``, docs/model.md): the estimate d̂ of the external generalised wrench
plus the model's error, from the tensions and the measured motion without q̈, subtracted from
the law's wrench. Off by default.

Model predictive control's horizon and weights (:class:`MpcGains`, a robot file's
``[control.mpc]``, docs/model.md); its feedback gains are inverse dynamics' kp and kd.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.control.stability import lyapunov_matrix
from cablesim.model import statics
from cablesim.model.parameters import (
    MODELS,
    about_center_of_mass,
    about_reference_point,
    inertia_matrix,
    model_of,
)
from cablesim.model.robot import CableRobot
from cablesim.native.structs import MPC_MAX_HORIZON, MPC_MAX_VARIABLES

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


# Diagonals of the gain matrices (length, unit) and the projection's two bounds.
# gamma_inv has one rate per platform parameter: its size is that of the parameter model (0).
GAIN_SIZES = {"kp": (6, "1/s²"), "kd": (6, "1/s"), "lyapunov_q": (12, ""), "gamma_inv": (0, ""),
              "slotine_lambda": (6, "1/s"), "slotine_kd": (6, "")}


_GAIN_REASONS = {
    "kp": "positive K_P and K_D make q̃̈ + K_D q̃̇ + K_P q̃ = 0 stable",
    "kd": "positive K_P and K_D make q̃̈ + K_D q̃̇ + K_P q̃ = 0 stable",
    "lyapunov_q": "Q of Aᵀ P_L + P_L A = −Q must be positive definite",
    "gamma_inv": "the adaptation rates Γ⁻¹ must be positive definite",
    "slotine_lambda": "a positive Λ makes the sliding surface s = q̃̇ + Λ q̃ stable",
    "slotine_kd": "a positive K_D makes s → 0 stable",
}


PROJECTION_LIMITS = {"min_mass": (checks.MAX_MASS_KG, "kg"),
                     "min_inertia_eigenvalue": (checks.MAX_INERTIA_KG_M2, "kg·m²")}


# Positive, and bounded both ways, given or derived from the platform (whose limits keep
# the derived ones far inside): beyond these a gain is a typing error.
MIN_GAIN, MAX_GAIN = 1e-100, 1e100


def check_gain(name: str, value: ArrayLike, *, bounded: bool, params_size: int | None = None
               ) -> np.ndarray | float:
    """A gain of :class:`ControlGains` (``name`` ends with its field): positive and
    finite, and with ``bounded`` (a robot file) within the limits of the format; the
    adaptation rates one per parameter (``params_size`` of them, or of either model)."""
    field = name.rsplit(".", 1)[-1]
    if field in PROJECTION_LIMITS:
        high, unit = PROJECTION_LIMITS[field]
        number = checks.finite_scalar(name, value)
        high = high if bounded else math.inf
        return float(checks.in_range(name, number, 0.0, high, open_low=True, unit=unit))
    size, unit = GAIN_SIZES[field]
    array = checks.finite_array(name, value)
    sizes = [size] if size else [params_size] if params_size else [m.size for m in MODELS.values()]
    if array.ndim != 1 or array.shape[0] not in sizes:
        count = " or ".join(map(str, sizes))
        why = " (one per platform parameter)" if not size else ""
        raise ValueError(f"{name} must be a list of {count} numbers{why}, got shape {array.shape}")
    try:
        if bounded:
            return checks.in_range(name, array, MIN_GAIN, MAX_GAIN, unit=unit)
        return checks.in_range(name, array, 0.0, math.inf, open_low=True, unit=unit)
    except ValueError as error:
        raise ValueError(f"{error} ({_GAIN_REASONS[field]})") from None


def check_gains(name: str, gains: object) -> None:
    """Every field of ``gains`` (a :class:`ControlGains` called ``name``) positive and
    finite. The Python API takes any such gains (a test may drive a loop to blow up on
    purpose); robot files also bound them."""
    if not isinstance(gains, ControlGains):
        raise TypeError(f"{name} must be a ControlGains, got {checks.short(gains)}")
    for field in dataclasses.fields(gains):
        if field.name in ("adaptation", "observer"):
            kind = Adaptation if field.name == "adaptation" else Observer
            if not isinstance(getattr(gains, field.name), kind):
                raise TypeError(f"{name}.{field.name} must be an {kind.__name__}, got "
                                f"{checks.short(getattr(gains, field.name))}")
            continue
        if field.name in ("pid", "mpc"):
            table = PidGains if field.name == "pid" else MpcGains
            if not isinstance(getattr(gains, field.name), table):
                raise TypeError(f"{name}.{field.name} must be a {table.__name__}, got "
                                f"{checks.short(getattr(gains, field.name))}")
            continue
        check_gain(f"{name}.{field.name}", getattr(gains, field.name), bounded=False)


MODIFICATIONS = ("none", "sigma", "e")  # the leakage: none, σ (ρ̂ − ρ₀), ν |ε| (ρ̂ − ρ₀)
SATURATIONS = ("freeze", "deficit")  # a command not realised: ρ̂ not adapted, or on ε − ε_Δ
SENSOR_NOISE = "sensor-noise"  # dead_zone sized by dead_zone_for_noise from the run's pose sensor
DEAD_ZONE_FACTOR = 3.0  # the zone, in root-mean-squares of |ε| that the sensor noise alone makes
MAX_DEAD_ZONE_FACTOR = 100.0
MAX_FILTER_HZ = 1e6  # composite adaptation's filter; the control rate bounds it below rate_hz / 2


@dataclass(frozen=True)
class Adaptation:
    """The robust modifications of both adaptive laws (docs/model.md), with W and ε the
    law's regressor and error (the paper's law: Φ = M̂⁻¹ Y and Bᵀ P_L ξ; Slotine-Li: Y and s):

        ρ̂̇ = −Γ⁻¹ (Wᵀ ε + ℓ (ρ̂ − ρ₀)),   ℓ = σ ("sigma"), ν |ε| ("e"), 0 ("none"),

    ρ₀ the estimate the controller starts from; ρ̂̇ = 0 while |ε| ≤ ``dead_zone`` (a number
    in ε's units, or :data:`SENSOR_NOISE`: ``dead_zone_factor`` times the root-mean-square
    |ε| of the sensor noise, :func:`dead_zone_for_noise`, resolved when the scenario makes
    its controller); ``saturation`` "freeze" does not adapt from a command the cables did
    not realise (today's rule, docs/loop.md), "deficit" adapts from it on ε with the error
    of the wrench deficit removed. ``composite`` (Slotine-Li only, a sampled controller)
    adds the prediction error of the model filtered at ``filter_hz``,

        ρ̂̇ = −Γ⁻¹ (Yᵀ s + Wᵀ R (W ρ̂ − τ_f) + ℓ (ρ̂ − ρ₀)),   R = ``prediction_gain`` · K_D⁻¹,

    W and τ_f the regressor and the cables' wrench K clip(u) through λ_f / (s + λ_f),
    λ_f = 2π ``filter_hz`` (W from the momentum, without q̈; cablesim_loop.h's cs_filter);
    the dead zone then stops the tracking term only. The default is today's laws, bit for
    bit. Raises ValueError naming the field, its value and its limit."""

    modification: str = "none"
    sigma: float = 0.0  # σ of modification "sigma", in the units of Wᵀ ε per unit of ρ
    nu: float = 0.0  # ν of modification "e": ℓ = ν |ε|
    dead_zone: float | str = 0.0  # |ε| at or below it: no adaptation; 0: none
    dead_zone_factor: float = DEAD_ZONE_FACTOR  # with dead_zone = SENSOR_NOISE
    saturation: str = "freeze"
    composite: bool = False  # Slotine-Li's prediction error term
    filter_hz: float = 0.0  # Hz, the filters' bandwidth λ_f / 2π, with composite
    prediction_gain: float = 0.0  # r of R = r K_D⁻¹ (dimensionless), with composite

    def __post_init__(self) -> None:
        for field, choices in (("modification", MODIFICATIONS), ("saturation", SATURATIONS)):
            value = getattr(self, field)
            if not isinstance(value, str) or value not in choices:
                raise ValueError(f"adaptation.{field} must be one of {', '.join(map(repr, choices))}, got "
                                 f"{checks.short(value)}")
        for field in ("sigma", "nu"):
            value = checks.in_range(f"adaptation.{field}", checks.finite_scalar(f"adaptation.{field}",
                                                                                getattr(self, field)),
                                    0.0, MAX_GAIN)
            object.__setattr__(self, field, float(value))
        needs = {"sigma": "sigma", "e": "nu"}.get(self.modification)
        for field in ("sigma", "nu"):
            if field == needs and getattr(self, field) <= 0:
                raise ValueError(f"adaptation.{field} must be a positive leakage (above 0, at most "
                                 f"{MAX_GAIN:g}) with modification = {self.modification!r}, got "
                                 f"{getattr(self, field):g}")
            if field != needs and getattr(self, field) != 0:
                owner = "sigma" if field == "sigma" else "e"
                raise ValueError(f"adaptation.{field} = {getattr(self, field):g} is the leakage of "
                                 f"modification = {owner!r}, but modification is {self.modification!r}")
        if isinstance(self.dead_zone, str):
            if self.dead_zone != SENSOR_NOISE:
                raise ValueError(f"adaptation.dead_zone must be a number (≥ 0, in the units of the law's "
                                 f"error) or {SENSOR_NOISE!r}, got {self.dead_zone!r}")
        else:
            zone = checks.finite_scalar("adaptation.dead_zone", self.dead_zone)
            object.__setattr__(self, "dead_zone", float(checks.in_range("adaptation.dead_zone", zone, 0.0,
                                                                        MAX_GAIN)))
        factor = checks.finite_scalar("adaptation.dead_zone_factor", self.dead_zone_factor)
        object.__setattr__(self, "dead_zone_factor", float(checks.in_range(
            "adaptation.dead_zone_factor", factor, 0.0, MAX_DEAD_ZONE_FACTOR, open_low=True)))
        if not isinstance(self.composite, bool):
            raise ValueError(f"adaptation.composite must be true or false, got "
                             f"{checks.short(self.composite)}")
        for field, high, unit in (("filter_hz", MAX_FILTER_HZ, "Hz"), ("prediction_gain", MAX_GAIN, "")):
            value = float(checks.in_range(f"adaptation.{field}", checks.finite_scalar(
                f"adaptation.{field}", getattr(self, field)), 0.0, high, unit=unit))
            object.__setattr__(self, field, value)
            if self.composite and value <= 0:
                raise ValueError(f"adaptation.{field} must be positive (above 0, at most {high:g}"
                                 f"{' ' + unit if unit else ''}) with composite = true, got {value:g}")
            if not self.composite and value != 0:
                raise ValueError(f"adaptation.{field} = {value:g} sets composite adaptation, but composite "
                                 "is false: set composite = true or leave it out")

    @property
    def leakage(self) -> float:
        """σ or ν, whichever the modification uses (0 for none)."""
        return {"sigma": self.sigma, "e": self.nu}.get(self.modification, 0.0)

    @property
    def filter_bandwidth(self) -> float:
        """λ_f = 2π filter_hz (rad/s) of composite adaptation's filters."""
        return 2 * math.pi * self.filter_hz

    def check_rate(self, rate_hz: float | None) -> None:
        """ValueError unless composite adaptation's filters can run at a controller's rate:
        one sample per control period (rate_hz, not None) and filter_hz below rate_hz / 2."""
        if not self.composite:
            return
        if rate_hz is None:
            raise ValueError("adaptation.composite = true needs a sampled controller (control.rate_hz, or "
                             "rate_hz of the controller): its filters advance once per control period, "
                             "got a controller at every RK stage")
        if self.filter_hz >= rate_hz / 2:
            raise ValueError(f"adaptation.filter_hz must be below half the control rate ({rate_hz / 2:g} Hz "
                             f"at rate_hz = {rate_hz:g}), got {self.filter_hz:g} Hz")

    @property
    def is_default(self) -> bool:
        return self == Adaptation()


MAX_OBSERVER_HZ = 1e6  # the disturbance observer; the control rate bounds it below rate_hz / 2


@dataclass(frozen=True)
class Observer:
    """The momentum-based disturbance observer (docs/model.md), off at ``bandwidth_hz`` = 0:
    at each control sample d̂ = W ρ̂ − τ_f, the filters of composite adaptation at
    λ_O = 2π ``bandwidth_hz`` (cablesim_loop.h's cs_disturbance_sample), the model's ρ̂
    the controller's estimate; a step of external wrench τ is estimated as
    τ (1 − exp(−λ_O t)). Every law then asks the cables for its wrench less d̂, and an
    adaptive law adapts with d̂ taken out of its error as a wrench deficit (so that ρ̂ still
    learns what d̂ absorbs). Raises ValueError naming the field, its value and its limit."""

    bandwidth_hz: float = 0.0  # Hz, λ_O / 2π; 0: no observer

    def __post_init__(self) -> None:
        value = checks.finite_scalar("observer.bandwidth_hz", self.bandwidth_hz)
        object.__setattr__(self, "bandwidth_hz", float(checks.in_range(
            "observer.bandwidth_hz", value, 0.0, MAX_OBSERVER_HZ, unit="Hz")))

    @property
    def on(self) -> bool:
        return self.bandwidth_hz > 0

    @property
    def bandwidth(self) -> float:
        """λ_O = 2π bandwidth_hz (rad/s)."""
        return 2 * math.pi * self.bandwidth_hz

    def check_rate(self, rate_hz: float | None) -> None:
        """ValueError unless the observer can run with a controller: sampled (rate_hz not
        None; its filters advance once per control period) and bandwidth_hz below
        rate_hz / 2."""
        if not self.on:
            return
        if rate_hz is None:
            raise ValueError("observer.bandwidth_hz > 0 needs a sampled controller (control.rate_hz, or "
                             "rate_hz of the controller): its filters advance once per control period, "
                             "got a controller at every RK stage")
        if self.bandwidth_hz >= rate_hz / 2:
            raise ValueError(f"observer.bandwidth_hz must be below half the control rate ({rate_hz / 2:g} Hz "
                             f"at rate_hz = {rate_hz:g}), got {self.bandwidth_hz:g} Hz")


def observer_noise_covariance(period: float, gains: ArrayLike) -> np.ndarray:
    """The steady-state covariance (3, 3) of the kinematic observer's error in [p, v, a] per
    unit variance of white noise on its pose samples: the fading-memory filter of
    docs/loop.md with sample period ``period`` (s) and gains (g, h, k). Its error obeys
    e ← (I − L H) F e + L n, so the covariance P solves P = A P Aᵀ + L Lᵀ with A = (I − L H) F
    (a discrete Lyapunov equation, solved by SciPy)."""
    from scipy.linalg import solve_discrete_lyapunov

    g, h, k = (float(x) for x in np.asarray(gains, dtype=float))
    t = float(period)
    f = np.array([[1.0, t, t * t / 2], [0.0, 1.0, t], [0.0, 0.0, 1.0]])
    gain = np.array([[g], [h / t], [2 * k / t**2]])
    a = (np.eye(3) - gain @ np.array([[1.0, 0.0, 0.0]])) @ f
    covariance = solve_discrete_lyapunov(a, gain @ gain.T)
    return 0.5 * (covariance + covariance.T)


def error_weights(law: str, gains: ControlGains) -> np.ndarray:
    """E (6, 12) with the law's error ε = E ξ, ξ = [q̃; q̃̇]: Bᵀ P_L for the paper's law,
    [Λ, I] for Slotine-Li (docs/model.md)."""
    if law == "adaptive":
        return lyapunov_matrix(gains.kp, gains.kd, gains.lyapunov_q)[6:, :]
    if law == "slotine-li":
        return np.hstack([np.diag(gains.slotine_lambda), np.eye(6)])
    raise ValueError(f"law must be 'adaptive' or 'slotine-li' (the adaptive laws), got {checks.short(law)}")


def dead_zone_for_noise(law: str, gains: ControlGains, pose_noise_std: ArrayLike, *,
                        observer: np.ndarray | None, factor: float = DEAD_ZONE_FACTOR) -> float:
    """The dead zone on |ε| that white pose noise alone crosses rarely: ``factor`` times the
    root-mean-square of |ε| the noise makes, √(tr(E Σ Eᵀ)) with E = :func:`error_weights`
    and Σ the covariance of ξ's measurement error. ``pose_noise_std`` (6,) is the noise per
    coordinate (m, rad); ``observer`` the per-unit covariance of the estimator
    (:func:`observer_noise_covariance`), or None for the plant's true rates (the pose's
    noise only). Only the measurement is counted, not the motion the noise then causes;
    ``factor`` = 3 keeps |ε| of Gaussian noise inside the zone but for a fraction of order
    1e-4 of the samples or less (a χ distribution with up to 12 degrees of freedom)."""
    noise = checks.finite_array("pose_noise_std", pose_noise_std)
    if noise.shape != (6,) or np.any(noise < 0):
        raise ValueError(f"pose_noise_std must be 6 standard deviations ≥ 0, got "
                         f"{checks.short(noise.tolist())}")
    checks.in_range("factor", checks.finite_scalar("factor", factor), 0.0, MAX_DEAD_ZONE_FACTOR,
                    open_low=True)
    unit = np.array([[1.0, 0.0], [0.0, 0.0]]) if observer is None else np.asarray(observer)[:2, :2]
    sigma = np.zeros((12, 12))
    variance = noise**2
    sigma[:6, :6], sigma[:6, 6:] = np.diag(variance * unit[0, 0]), np.diag(variance * unit[0, 1])
    sigma[6:, :6], sigma[6:, 6:] = np.diag(variance * unit[1, 0]), np.diag(variance * unit[1, 1])
    weights = error_weights(law, gains)
    return float(factor * math.sqrt(max(0.0, float(np.trace(weights @ sigma @ weights.T)))))


# The cable-space PID's gains (PidGains): field, upper limit, unit. Beyond the limits a
# gain is a typing error: k_P = 100 winds a hundred times the error.
PID_GAINS = (("kp", 100.0, ""), ("ki", 1e4, "1/s"), ("kd", 10.0, "s"), ("integral_limit", 1e3, "m·s"))


@dataclass(frozen=True)
class PidGains:
    """The cable-space PID's gains (a robot file's ``[control.pid]``; docs/cables.md), each one
    number for every cable or one per cable, on the cable's length error e = l̂(q_d) − l̂(q):

        L0_c = l̂(q_d) EA_c/(EA_c + u) + k_P e + k_I clip(∫e, ±I_max) + k_D ė.

    They are **commanded-length corrections**, not tensions: a winch that winds length takes
    a length set-point, and a length error turned into a length needs no model of the
    cable, where tension gains (N/m) would have to be divided by the model's EA/L to become
    the length the winch is given (wrong with the EA, and impossible without compensation).
    On a cable of stiffness EA/L a length correction k_P e changes its tension by
    (EA/L) k_P e: the platform holds a load as on cables (1 + k_P) times as stiff. ``kp``
    (m/m, dimensionless) ≥ 0, ``ki`` (1/s) ≥ 0, ``kd`` (s) ≥ 0; ``integral_limit`` I_max
    (m·s) > 0 stops ∫e growing beyond ±I_max (anti-windup). The defaults are fixed numbers
    that suit the default robot; :func:`design_pid_gains` derives k_P, k_I, k_D from a
    robot and its drums, as a robot file on length winches does for the gains it leaves
    out. Raises ValueError naming the field, its value and its limit."""

    kp: float | tuple[float, ...] = 0.5
    ki: float | tuple[float, ...] = 5.0
    kd: float | tuple[float, ...] = 0.0
    integral_limit: float | tuple[float, ...] = 0.01

    def __post_init__(self) -> None:
        for field, high, unit in PID_GAINS:
            value = checks.finite_array(f"pid.{field}", getattr(self, field))
            if value.ndim > 1 or value.size == 0:
                raise ValueError(f"pid.{field} must be one number or one per cable, got shape {value.shape}")
            checks.in_range(f"pid.{field}", value, 0.0, high, open_low=field == "integral_limit", unit=unit)
            object.__setattr__(self, field, float(value) if value.ndim == 0 else tuple(map(float, value)))

    def per_cable(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(k_P, k_I, k_D, I_max), each (n,); ValueError for a list of another length."""
        out = []
        for field, *_ in PID_GAINS:
            value = np.asarray(getattr(self, field), dtype=float)
            if value.ndim == 1 and value.size != n:
                raise ValueError(f"pid.{field} has {value.size} values, but the robot has {n} cables: give "
                                 "one number or one per cable")
            out.append(np.broadcast_to(value, (n,)).copy())
        return out[0], out[1], out[2], out[3]

    @property
    def is_default(self) -> bool:
        return self == PidGains()


MAX_MPC_WEIGHT = 1e6  # a residual weight beyond this is a typing error (they are relative)
MAX_MPC_NULL_SPACE_WEIGHT = 1e3  # (m/s²)² per N²: beyond it the null space outweighs tracking


@dataclass(frozen=True)
class MpcGains:
    """Model predictive control's QP (a robot file's ``[control.mpc]``; docs/model.md): over
    ``horizon`` N control periods, the cost Σ_k ‖r_k‖²_W + ν Σ_k ‖N_k (u_k − t_k)‖² with r_k
    the residual of inverse dynamics' error dynamics (m/s², rad/s²). ``weights`` (6, ≥ 0,
    not all 0) weigh its coordinates x, y, z, θ1, θ2, θ3; ``null_space_weight`` ν > 0
    ((m/s²)² per N²) the tensions' part that moves no wrench, kept small beside the residual
    (M̂⁻¹ K is about 1/m per N). Neither changes the command while no bound is active (it
    is inverse dynamics' then); they decide what gives when the limits bind. Raises
    ValueError naming the field, its value and its limit."""

    horizon: int = 10
    weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    null_space_weight: float = 1e-5

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int | np.integer):
            raise ValueError(f"mpc.horizon must be a whole number of control periods, got "
                             f"{checks.short(self.horizon)}")
        checks.in_range("mpc.horizon", float(self.horizon), 1.0, float(MPC_MAX_HORIZON), unit="periods")
        weights = checks.finite_array("mpc.weights", self.weights)
        if weights.shape != (6,):
            raise ValueError(f"mpc.weights must be 6 numbers (x, y, z, θ1, θ2, θ3), got shape "
                             f"{weights.shape}")
        checks.in_range("mpc.weights", weights, 0.0, MAX_MPC_WEIGHT)
        if not weights.any():
            raise ValueError("mpc.weights are all 0: give at least one coordinate a positive weight")
        nu = checks.finite_scalar("mpc.null_space_weight", self.null_space_weight)
        checks.in_range("mpc.null_space_weight", nu, 0.0, MAX_MPC_NULL_SPACE_WEIGHT, open_low=True,
                        unit="(m/s²)²/N²")
        object.__setattr__(self, "horizon", int(self.horizon))
        object.__setattr__(self, "weights", tuple(map(float, weights)))
        object.__setattr__(self, "null_space_weight", float(nu))

    def check_size(self, n_cables: int) -> None:
        """ValueError unless the QP's n · N tensions fit the C solver (MPC_MAX_VARIABLES)."""
        if n_cables * self.horizon > MPC_MAX_VARIABLES:
            raise ValueError(f"mpc.horizon = {self.horizon} with {n_cables} cables makes a QP of "
                             f"{n_cables * self.horizon} tensions, above the C solver's {MPC_MAX_VARIABLES}: "
                             f"use a horizon of at most {MPC_MAX_VARIABLES // n_cables}")

    def run_problem(self, n_cables: int, rate_hz: float | None, observer: Observer) -> str | None:
        """Why an mpc controller cannot run with these gains on n cables at ``rate_hz``
        (None: at every RK stage) with ``observer``, or None: the law, and a sweep before
        its runs, ask this one question."""
        if rate_hz is None:
            return ("the mpc law solves a QP each control period over a horizon of such periods: it needs a "
                    "sampled controller (rate_hz, a robot file's [control] rate_hz)")
        if observer.on:
            return "the mpc law takes no disturbance observer: set observer.bandwidth_hz = 0"
        try:
            self.check_size(n_cables)
        except ValueError as error:
            return str(error)
        return None

    @property
    def is_default(self) -> bool:
        return self == MpcGains()


@dataclass(frozen=True, eq=False)
class ControlGains:
    """Gains of the controllers (diagonal matrices as their diagonals); a controller
    checks them (:func:`check_gains`) when it is made."""

    kp: np.ndarray  # (6,) 1/s²
    kd: np.ndarray  # (6,) 1/s
    lyapunov_q: np.ndarray  # (12,) Q of Aᵀ P_L + P_L A = −Q
    gamma_inv: np.ndarray  # (7,) or (10,) adaptation rates Γ⁻¹, one per platform parameter
    slotine_lambda: np.ndarray  # (6,) 1/s
    slotine_kd: np.ndarray  # (6,) N·s/m, N·m·s/rad
    min_mass: float  # projection: m̂ ≥ min_mass (kg)
    min_inertia_eigenvalue: float  # projection: eig(Î) ≥ this (kg·m²)
    adaptation: Adaptation = Adaptation()  # robust modifications of the adaptive laws; none by default
    observer: Observer = Observer()  # the disturbance observer; none by default
    pid: PidGains = PidGains()  # the cable-space PID's, on winches that wind length
    mpc: MpcGains = MpcGains()  # model predictive control's horizon and weights

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ControlGains):
            return NotImplemented
        tables = ("adaptation", "observer", "pid", "mpc")  # dataclasses of their own; the rest are arrays
        return all(getattr(self, name) == getattr(other, name) for name in tables) and all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name))
            for f in dataclasses.fields(self) if f.name not in tables)


# The cable-space PID's gain design (design_pid_gains): the search's start grid and the
# optimiser's tolerances on the gains' logarithms and on the decay rate (1/s).
PID_DESIGN_GRID = {"kp": (0.0, 0.5, 1.0, 2.0), "ki": (1.0, 3.0, 10.0, 30.0),
                   "kd": (1e-3, 3e-3, 1e-2, 3e-2, 0.1)}
PID_DESIGN_XATOL, PID_DESIGN_FATOL, PID_DESIGN_ITERATIONS = 1e-3, 1e-4, 600


DRUM_FIELDS = ("radius", "inertia", "friction", "bandwidth_hz")


@dataclass(frozen=True)
class Drums:
    """The winches that wind length as the PID's design sees them (cablesim.sim.plant.Actuators'
    drum fields), each one number for every drum or one per cable: radius r (m), inertia J
    (kg·m²), viscous friction b (N·m·s/rad) and the position loop's bandwidth (Hz); along its
    cable each drum is a mass J/r² with friction b/r²."""

    radius: float | tuple[float, ...]
    inertia: float | tuple[float, ...]
    friction: float | tuple[float, ...]
    bandwidth_hz: float | tuple[float, ...]

    def __post_init__(self) -> None:
        for field in DRUM_FIELDS:
            value = checks.finite_array(f"drums.{field}", getattr(self, field))
            if value.ndim > 1 or value.size == 0:
                raise ValueError(f"drums.{field} must be one number or one per cable, got shape "
                                 f"{value.shape}")
            checks.in_range(f"drums.{field}", value, 0.0, math.inf, open_low=field != "friction")
            object.__setattr__(self, field, float(value) if value.ndim == 0 else tuple(map(float, value)))

    def per_cable(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(r, J, b, bandwidth), each (n,); ValueError for a list of another length."""
        out = []
        for field in DRUM_FIELDS:
            value = np.asarray(getattr(self, field), dtype=float)
            if value.ndim == 1 and value.size != n:
                raise ValueError(f"drums.{field} has {value.size} values, but the robot has {n} cables")
            out.append(np.broadcast_to(value, (n,)).copy())
        return out[0], out[1], out[2], out[3]


def pid_linearised_loop(robot: CableRobot, q: ArrayLike, drums: Drums, gains: PidGains) -> np.ndarray:
    """The cable-space PID's closed loop on winches that wind length, linearised about the
    platform held at rest at pose q (:func:`cablesim.model.statics.static_analysis`: the
    distribution's tensions t for its weight, the wound lengths L0 that give them), with the
    true platform as the model (the feed-forward u = t), ideal sensors and the torque limit
    not reached. State [δq, δq̇, δL0, δL̇0, ξ] (12 + 2n + 6), the matrix A of d/dt x = A x:

        M δq̈ = −K_s δq − C δq̇ + K δt_L,           δt_L = −D_L δL0 − D_c δL̇0,
        δt = −D_E Kᵀ δq − D_c Kᵀ δq̇ + δt_L,
        m δL̈0 = δt + m ω² (δL0_c − δL0) + 2 m ω (δL̇0_c − δL̇0) − (b/r²) δL̇0,
        δL0_c = k_P Kᵀ δq + k_D Kᵀ δq̇ + k_I Kᵀ ξ,  δL̇0_c = k_P Kᵀ δq̇ + k_I Kᵀ δq,  ξ̇ = δq,

    K_s and C the platform's stiffness (total: elastic and geometric, lengths held) and
    damping matrices, D_E = EA/L0, D_L = (EA + t)/L0 and D_c = c/L0 per cable (diagonal), m =
    J/r², ω = 2π·bandwidth, gains diagonal (one or one per cable). The length error is
    e = Kᵀ δq to first order (l̇ = −Kᵀ q̇), so the integrals ∫e stay in the range of Kᵀ: ∫e =
    Kᵀ ξ. Their other n − 6 components, the integrals of internal tensions, are constants of
    the linearised loop (zero eigenvalues that nothing drives: N e = 0 for N the projector
    onto K's null space) and are left out, as ξ is where k_I = 0 on every cable (A is then
    12 + 2n square). ValueError where static_analysis refuses q
    (cables not all elastic, q outside the wrench-feasible workspace)."""
    return _pid_loop(robot, q, drums)(gains)


def _pid_loop(robot: CableRobot, q: ArrayLike, drums: Drums) -> Callable[[PidGains], np.ndarray]:
    """:func:`pid_linearised_loop` at q for any gains: what does not depend on them (the
    static analysis, the platform's and the drums' blocks) computed once."""
    analysis = statics.static_analysis(robot, q)
    pose, lengths, tensions = analysis.equilibrium.q, analysis.lengths, analysis.rigid_tensions
    n = robot.n_cables
    ea = np.array([m.axial_stiffness for m in robot.cable_models])
    damping = np.array([m.damping or 0.0 for m in robot.cable_models])
    K = robot.structure_matrix(pose)
    inverse_mass = np.linalg.inv(robot.mass_matrix(pose))
    d_e, d_l, d_c = ea / lengths, (ea + tensions) / lengths, damping / lengths
    radius, inertia, friction, bandwidth = drums.per_cable(n)
    mass = inertia / radius**2  # (n,): each drum its own
    omega = 2 * math.pi * bandwidth
    dim = 12 + 2 * n + 6
    q_, v_, l_, r_, i_ = (slice(0, 6), slice(6, 12), slice(12, 12 + n), slice(12 + n, 12 + 2 * n),
                          slice(12 + 2 * n, dim))
    base = np.zeros((dim, dim))
    base[q_, v_] = np.eye(6)
    base[v_, q_] = -inverse_mass @ analysis.stiffness.total
    base[v_, v_] = -inverse_mass @ analysis.damping
    base[v_, l_] = -inverse_mass @ K * d_l
    base[v_, r_] = -inverse_mass @ K * d_c
    base[l_, r_] = np.eye(n)
    per_mass = K.T / mass[:, None]
    base[r_, q_] = -d_e[:, None] * per_mass
    base[r_, v_] = -d_c[:, None] * per_mass
    base[r_, l_] = -np.diag((d_l + mass * omega**2) / mass)
    base[r_, r_] = -np.diag((d_c + 2 * mass * omega + friction / radius**2) / mass)
    base[i_, q_] = np.eye(6)
    loop, rate_loop = (mass * omega**2)[:, None], (2 * mass * omega)[:, None]  # the drums' PD, per row

    def matrix(gains: PidGains) -> np.ndarray:
        kp, ki, kd, _ = (g[:, None] for g in gains.per_cable(n))
        a = base.copy()
        a[r_, q_] += (loop * kp + rate_loop * ki) * per_mass
        a[r_, v_] += (loop * kd + rate_loop * kp) * per_mass
        a[r_, i_] = loop * ki * per_mass
        return a if np.any(ki) else a[:12 + 2 * n, :12 + 2 * n]  # without an integral ξ does nothing

    return matrix


def pid_decay_rate(robot: CableRobot, q: ArrayLike, drums: Drums, gains: PidGains) -> float:
    """−max Re λ of :func:`pid_linearised_loop` (1/s): how fast its slowest mode decays;
    negative where the loop is unstable."""
    return float(-np.linalg.eigvals(pid_linearised_loop(robot, q, drums, gains)).real.max())


def design_pid_gains(robot: CableRobot, q: ArrayLike, drums: Drums,
                     given: dict[str, Any] | None = None) -> PidGains:
    """The cable-space PID's gains for a robot on elastic cables and its drums: those of
    ``given`` (PidGains fields) as they are, the other gains of k_P, k_I, k_D one number
    each, chosen to maximise the decay rate of the slowest mode of the loop linearised at
    the pose q (:func:`pid_decay_rate`: the platform's mass and inertia, the cables' EA/L0
    and damping, the drums' J/r², friction and position-loop bandwidth all enter it): the
    best point of :data:`PID_DESIGN_GRID`, then Nelder-Mead on (k_P, ln k_I, ln k_D) within
    the limits of :class:`PidGains`. The integral limit is taken as given or PidGains'.
    The loop's poles are placed as far left as its slowest one can go: a lightly damped
    platform mode on soft cables gets the k_D that damps it and the k_I it then allows
    (an integral without damping destabilises it: docs/cables.md). Deterministic; the
    result is not checked for robustness beyond q (check it along a trajectory with
    :func:`pid_decay_rate`). ValueError as pid_linearised_loop, or for an unknown field."""
    import scipy.optimize

    given = dict(given or {})
    fields = {field for field, *_ in PID_GAINS}
    if set(given) - fields:
        raise ValueError(f"unknown pid gains {sorted(set(given) - fields)}; expected some of "
                         f"{sorted(fields)}")
    free = [key for key in ("kp", "ki", "kd") if key not in given]
    limits = {field: high for field, high, _ in PID_GAINS}

    def gains_of(values: dict[str, float]) -> PidGains:
        return PidGains(**{**given, **values})

    loop = _pid_loop(robot, q, drums)

    def rate(values: dict[str, float]) -> float:
        return float(-np.linalg.eigvals(loop(gains_of(values))).real.max())

    if not free:
        return gains_of({})
    grid = [dict(zip(free, point, strict=True))
            for point in itertools.product(*(PID_DESIGN_GRID[key] for key in free))]
    start = max(grid, key=rate)

    def values_of(x: np.ndarray) -> dict[str, float]:
        out = {}
        for key, value in zip(free, x, strict=True):  # k_P as it is (it may be 0), k_I and k_D by logarithm
            out[key] = float(np.clip(value if key == "kp" else math.exp(min(value, 50.0)), 0.0, limits[key]))
        return out

    x0 = np.array([start[key] if key == "kp" else math.log(start[key]) for key in free])
    found = scipy.optimize.minimize(lambda x: -rate(values_of(x)), x0, method="Nelder-Mead",
                                    options={"xatol": PID_DESIGN_XATOL, "fatol": PID_DESIGN_FATOL,
                                             "maxiter": PID_DESIGN_ITERATIONS})
    best = values_of(found.x) if -found.fun >= rate(start) else start
    return gains_of(best)
