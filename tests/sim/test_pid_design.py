"""The cable-space PID's linearised loop and gain design (cablesim.control.gains,
docs/cables.md): the library's closed-form linearisation against finite differences of the
NumPy oracle's closed loop (tests/oracle.py), what makes CoGiRo on Dyneema-like cables
diverge with the fixed gains (an integral without damping on its slow platform modes, not
the integrals of internal tensions: projecting them out leaves the spectrum as it is), the
designed gains stable along each trajectory and tracking on the built-in robots, and the
robot file designing the gains it leaves out."""

import dataclasses
from importlib import resources

import numpy as np
import pytest

from cablesim.control.gains import Drums, PidGains, design_pid_gains, pid_decay_rate, pid_linearised_loop
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.cables import make_model
from cablesim.sim.plant import LENGTH_WINCH_DEFAULTS, Actuators, Plant
from cablesim.sim.simulator import simulate
from tests import oracle

DRUMS = Drums(LENGTH_WINCH_DEFAULTS["drum_radius"], LENGTH_WINCH_DEFAULTS["drum_inertia"],
              LENGTH_WINCH_DEFAULTS["drum_friction"], LENGTH_WINCH_DEFAULTS["position_bandwidth_hz"])
CABLES = {"Dyneema-like": 1e5, "steel-like": 1e6}  # EA, N
DAMPING = 50.0  # N·s


def elastic_robot(name, ea):
    cfg = robot_file.load(name)
    return cfg, cfg.robot.replace(cable_models=make_model("elastic", axial_stiffness=ea, damping=DAMPING))


def oracle_loop(robot, pid, q_star, *, project=False):
    """The Jacobian (12 + 3n square) of the oracle's closed loop [q, q̇, L0, L̇0, ∫e] by central
    differences about the platform held at q_star (the feed-forward the distribution's
    tensions there, the drums at the lengths that give them, ∫e = 0); ``project``
    integrates P e instead of e, P = Kᵀ (K Kᵀ)⁻¹ K at q_star, the projector onto the length
    errors a pose error makes (the range of Kᵀ), which removes internal tensions from ∫e."""
    n = robot.n_cables
    cfg_gains = robot_file.load().gains
    law = oracle.NumpyLaw("pid", robot, dataclasses.replace(cfg_gains, pid=pid))
    ea = np.array([m.axial_stiffness for m in robot.cable_models])
    winches = oracle.Winches(ea, [DAMPING] * n, ea, DRUMS.radius, DRUMS.inertia, DRUMS.friction,
                             DRUMS.bandwidth_hz, 1e12)
    rest = np.zeros(6)
    desired = (np.asarray(q_star, float), rest, rest)
    u, _ = law.command(desired[0], rest, desired, robot.params)
    K = robot.structure_matrix(q_star)
    projector = K.T @ np.linalg.solve(K @ K.T, K) if project else np.eye(n)
    _, ki, _, _ = pid.per_cable(n)

    def field(x):
        q, qd, wound, wound_rate, integral = np.split(x, [6, 12, 12 + n, 12 + 2 * n])
        applied = winches.cable_tensions(robot, q, qd, wound, wound_rate)
        target, target_rate, integral_rate = winches.pid_targets(law, q, qd, desired, integral, u)
        projected = projector @ integral_rate
        target_rate = target_rate + ki * (projected - integral_rate)
        drums = winches.drum_acceleration(applied, target, target_rate, u, wound, wound_rate)
        return np.concatenate([qd, robot.forward_dynamics(q, qd, applied), wound_rate, drums, projected])

    x0 = np.concatenate([q_star, rest, ea / (ea + u) * robot.cable_lengths(q_star), np.zeros(2 * n)])
    assert np.abs(field(x0)).max() < 1e-9  # an equilibrium
    steps = 1e-7 * np.maximum(1.0, np.abs(x0))
    columns = [(field(x0 + h * e) - field(x0 - h * e)) / (2 * h) for h, e in zip(steps, np.eye(x0.size),
                                                                                  strict=True)]
    return np.column_stack(columns), K, (ea + u) / x0[12:12 + n]


def spectrum(a):
    """The eigenvalues of a, sorted by real part, then imaginary part."""
    values = np.linalg.eigvals(a)
    return values[np.lexsort((values.imag, values.real))]


def sort(values):
    return values[np.lexsort((values.imag, values.real))]


def test_the_linearised_loop_is_the_oracles_loop_less_its_internal_tension_integrals():
    cfg, robot = elastic_robot("cogiro", 1e5)
    q_star = cfg.trajectory.evaluate(0.0)[0]
    pid = PidGains(kp=0.7, ki=3.0, kd=0.02)
    full, K, stiffness = oracle_loop(robot, pid, q_star)
    values, vectors = np.linalg.eig(full)
    zero = np.abs(values) < 1e-6 * np.abs(values).max()
    assert zero.sum() == robot.n_cables - 6  # one per internal tension (K's null space)
    n = robot.n_cables
    for v in vectors[:, zero].T:  # equilibria: the platform still, the cables in an internal tension
        v = v.real / np.abs(v.real).max()
        assert np.abs(v[:12]).max() < 1e-6
        tension = -stiffness * v[12:12 + n]  # δt = −((EA + t)/L0) δL0 with the platform still
        assert np.abs(K @ tension).max() < 1e-6 * np.abs(tension).max()
    expected = sort(values[~zero])
    actual = spectrum(pid_linearised_loop(robot, q_star, DRUMS, pid))
    assert actual.size == expected.size == 12 + 2 * n + 6
    assert np.abs(actual - expected).max() < 1e-6 * np.abs(expected).max()  # measured: 5e-8


def test_cogiro_on_soft_cables_diverges_by_its_platform_modes_not_by_internal_tensions():
    cfg, robot = elastic_robot("cogiro", 1e5)
    q_star = cfg.trajectory.evaluate(0.0)[0]
    fixed = PidGains()  # k_P = 0.5, k_I = 5 /s, k_D = 0: the gains that diverge there (docs/cables.md)
    plain, *_ = oracle_loop(robot, fixed, q_star)
    projected, *_ = oracle_loop(robot, fixed, q_star, project=True)
    # the internal tensions' integrals are not what grows: integrating only P e changes nothing
    assert np.abs(spectrum(plain) - spectrum(projected)).max() < 1e-6 * np.abs(spectrum(plain)).max()
    values, vectors = np.linalg.eig(plain)
    worst = int(np.argmax(values.real))
    assert values[worst].real > 1.0  # measured: 1.37 /s at 1.76 Hz
    shape = np.abs(vectors[:, worst])
    assert shape[:12].max() > 10 * shape[12 + 2 * robot.n_cables:].max()  # the platform swings
    # P alone is stable, its slowest platform mode barely damped; any integral without k_D
    # takes that margin away, a derivative gives it back
    rates = {ki: pid_decay_rate(robot, q_star, DRUMS, PidGains(kp=0.5, ki=ki)) for ki in (0.0, 0.5, 2.0)}
    assert 0 < rates[0.0] < 0.2 and rates[0.5] < 0 and rates[2.0] < rates[0.5]
    assert pid_decay_rate(robot, q_star, DRUMS, PidGains(kp=0.5, ki=2.0, kd=0.1)) > 1.0


@pytest.mark.compiler
@pytest.mark.parametrize("ea", list(CABLES.values()), ids=list(CABLES))
@pytest.mark.parametrize("name", ["default", "suspended8", "cogiro"])
def test_the_designed_gains_are_stable_along_the_path_and_track(name, ea):
    cfg, robot = elastic_robot(name, ea)
    q_star = cfg.trajectory.evaluate(0.0)[0]
    pid = design_pid_gains(robot, q_star, DRUMS)
    full, *_ = oracle_loop(robot, pid, q_star)  # the oracle's loop, independent of the design's
    values = np.linalg.eigvals(full)
    values = values[np.abs(values) > 1e-6 * np.abs(values).max()]
    assert values.real.max() < -1.0  # measured: −5.9 /s (CoGiRo, Dyneema-like) to −29 /s
    assert pid_decay_rate(robot, q_star, DRUMS, pid) > pid_decay_rate(robot, q_star, DRUMS, PidGains())
    for t in np.linspace(0.0, cfg.trajectory.duration, 5):  # designed at the start, stable on the way
        assert pid_decay_rate(robot, cfg.trajectory.evaluate(t)[0], DRUMS, pid) > 1.0
    plant = Plant(robot, actuators=Actuators(control="length"))
    law = make_controller("pid", robot, robot.params, dataclasses.replace(cfg.gains, pid=pid))
    result = simulate(plant, law, cfg.trajectory, dt=1e-3)
    assert not result.stopped
    assert result.stats["rms_position_error_m"] < 2e-5  # measured: 0.9-8.1 µm
    assert result.stats["max_position_error_m"] < 1e-4
    assert result.applied.min() > 0  # no cable went slack


def test_the_design_keeps_the_gains_given_and_refuses_what_it_cannot_design():
    cfg, robot = elastic_robot("cogiro", 1e5)
    q_star = cfg.trajectory.evaluate(0.0)[0]
    free = design_pid_gains(robot, q_star, DRUMS)
    held = design_pid_gains(robot, q_star, DRUMS, {"kp": 0.5, "integral_limit": 0.002})
    assert held.kp == 0.5 and held.integral_limit == 0.002 and held.kd > 0
    # the optimum over three gains is at least as good as over two, and better than a neighbour
    rate = pid_decay_rate(robot, q_star, DRUMS, free)
    assert rate >= pid_decay_rate(robot, q_star, DRUMS, held) - 1e-9
    for field in ("ki", "kd"):
        for factor in (0.8, 1.25):
            nudged = dataclasses.replace(free, **{field: getattr(free, field) * factor})
            assert pid_decay_rate(robot, q_star, DRUMS, nudged) < rate
    given = PidGains(kp=0.3, ki=2.0, kd=0.05)
    assert design_pid_gains(robot, q_star, DRUMS, dataclasses.asdict(given)) == given
    with pytest.raises(ValueError, match=r"unknown pid gains \['gain'\]"):
        design_pid_gains(robot, q_star, DRUMS, {"gain": 1.0})
    with pytest.raises(ValueError, match="drums.bandwidth_hz must be in"):
        Drums(0.05, 0.01, 0.0, 0.0)
    with pytest.raises(ValueError):  # rigid cables: no stiffness to design on
        design_pid_gains(cfg.robot, q_star, DRUMS)


LENGTH_WINCHES = ('\n[all_cables]\nmodel = "elastic"\naxial_stiffness = 1.0e5\ndamping = 50.0\n\n'
                  '[actuators]\ncontrol = "length"\n')


def test_a_robot_file_on_length_winches_designs_the_pid_gains_it_leaves_out():
    text = resources.files("cablesim.robots").joinpath("cogiro.toml").read_text() + LENGTH_WINCHES
    cfg = robot_file.loads(text)
    q_star = cfg.trajectory.evaluate(0.0)[0]
    assert cfg.gains.pid == design_pid_gains(cfg.robot, q_star, cfg.loop.actuators.drums(8))
    partial = robot_file.loads(text.replace("[actuators]", "[control.pid]\nkp = 0.5\n\n[actuators]"))
    assert partial.gains.pid == design_pid_gains(cfg.robot, q_star, cfg.loop.actuators.drums(8), {"kp": 0.5})
    assert robot_file.loads(robot_file.dump(cfg)).gains.pid == cfg.gains.pid
    stiffer = robot_file.loads(text.replace("axial_stiffness = 1.0e5", "axial_stiffness = 1.0e6"))
    assert stiffer.gains.pid != cfg.gains.pid  # the gains follow the cables
    assert robot_file.load("cogiro").gains.pid == PidGains()  # tension sources: the fixed defaults
