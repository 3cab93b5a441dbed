"""The generated kernels of the motion patterns (cablesim.generated.motion_*): against
their test vectors (SymPy at 30 digits), against the 6-DOF generated kernels restricted to
the pattern (M_r = Eᵀ M E etc., with E and the parameter embedding Π written here, not
read from derive/), over a free motion under gravity (energy is conserved), and for
identifiability (the regressor has full column rank over random states).
"""

from __future__ import annotations

import importlib
import re
from types import ModuleType

import numpy as np
import pytest
from generated_vectors import assert_close, cases, document, expected, inputs, pattern_vectors
from scipy.integrate import solve_ivp

from cablesim.generated import dynamics as dynamics7
from cablesim.generated import dynamics_rho10 as dynamics10
from cablesim.generated import kinematics as kinematics6
from cablesim.generated import newton_euler as newton_euler7
from cablesim.generated import newton_euler_rho10 as newton_euler10
from derive import build, patterns, vectors

pytestmark = pytest.mark.sympy

PACKAGES = {"3T": "motion_3t", "2T": "motion_2t", "1R2T": "motion_1r2t", "2R3T": "motion_2r3t"}
# What each pattern keeps of q = [x, y, z, θ1, θ2, θ3], of a platform anchor (body frame)
# and of a base anchor (world): docs/model.md, "Motion patterns".
POSE = {"3T": (0, 1, 2), "2T": (0, 2), "1R2T": (0, 2, 4), "2R3T": (0, 1, 2, 3, 4)}
PLATFORM = {"3T": (), "2T": (), "1R2T": (0, 2), "2R3T": (2,)}
BASE = {"3T": (0, 1, 2), "2T": (0, 2), "1R2T": (0, 2), "2R3T": (0, 1, 2)}
# (pattern, module) -> the 6-DOF module and ρ₆ of a pattern's ρ.
SIX_DOF = {
    ("3T", "dynamics"): (dynamics7, lambda r: np.array([r[0], 0, 0, 0, 0, 0, 0])),
    ("2T", "dynamics"): (dynamics7, lambda r: np.array([r[0], 0, 0, 0, 0, 0, 0])),
    ("1R2T", "dynamics"): (dynamics7, lambda r: np.array([r[0], 0, r[1], 0, 0, 0, 0])),
    ("1R2T", "dynamics_rho4"): (dynamics10, lambda r: np.array([r[0], r[1], 0, r[2], 0, r[3], 0, 0, 0, 0])),
    ("2R3T", "dynamics"): (dynamics7, lambda r: np.array([r[0], r[1], r[1], 0, 0, 0, 0])),
    ("2R3T", "dynamics_rho3"): (dynamics10, lambda r: np.array([r[0], 0, 0, r[1], r[2], r[2], 0, 0, 0, 0])),
}
CASES = list(SIX_DOF)
# The rows of the 6-DOF Newton-Euler form that 2R3T keeps: force, moment about body x and y
# (the axial moment is zero); its other patterns' Newton-Euler form is the generalised one.
NEWTON_EULER_ROWS = {"2R3T": [0, 1, 2, 3, 4]}
IDS = [f"{p}.{m}" for p, m in CASES]


def _module(pattern: str, name: str) -> ModuleType:
    return importlib.import_module(f"cablesim.generated.{PACKAGES[pattern]}.{name}")


def _embedding(pattern: str) -> np.ndarray:
    e = np.zeros((6, len(POSE[pattern])))
    e[list(POSE[pattern]), range(len(POSE[pattern]))] = 1.0
    return e


def _params(rng: np.random.Generator, module: str) -> np.ndarray:
    """A plausible reduced ρ: m, then first moments m·c (|c| ≤ 0.3 m), inertia last."""
    mass = rng.uniform(2.0, 20.0)
    size = {"dynamics": None, "dynamics_rho4": 4, "dynamics_rho3": 3}[module]
    if size is None:
        return np.array([mass, rng.uniform(0.3, 3.0)])
    return np.array([mass, *(mass * rng.uniform(-0.3, 0.3, size - 2)), rng.uniform(0.3, 3.0)])


def _pattern_params(rng, pattern: str, module: str) -> np.ndarray:
    rho = _params(rng, module)
    return rho[:1] if pattern in ("3T", "2T") else rho


def _state(rng, pattern: str):
    k = len(POSE[pattern])
    low, high = np.array([-0.5, -0.5, 0.5, -1.2, -1.2, -np.pi]), np.array([0.5, 0.5, 1.5, 1.2, 1.2, np.pi])
    q = rng.uniform(low, high)[list(POSE[pattern])]
    return q, rng.normal(scale=1.5, size=k), rng.normal(scale=3.0, size=k)


def _anchors(rng, pattern: str, n: int):
    """(pattern's platform anchors or None, base anchors, and both as 6-DOF (n, 3) arrays)."""
    a6 = np.zeros((n, 3))
    a6[:, list(PLATFORM[pattern])] = rng.uniform(-0.5, 0.5, (n, len(PLATFORM[pattern])))
    phi = np.sort(rng.uniform(0, 2 * np.pi, n))
    b6 = np.column_stack([2.5 * np.cos(phi), 2.5 * np.sin(phi), rng.uniform(2.5, 3.5, n)])
    b6[:, [k for k in range(3) if k not in BASE[pattern]]] = 0.0
    a = a6[:, list(PLATFORM[pattern])] if PLATFORM[pattern] else None
    return a, b6[:, list(BASE[pattern])], a6, b6


def _geometry(a, b) -> tuple:
    return (b,) if a is None else (a, b)


# ----------------------------------------------------------- the test vectors
VECTOR_CASES = [(p, m, n, k, case) for p, package in PACKAGES.items()
                for m, n, k, case in cases(pattern_vectors(package))]


def test_every_generated_function_has_vectors():
    for pattern, package in PACKAGES.items():
        covered = {(f["module"], f["name"]) for f in document(pattern_vectors(package))["functions"]}
        declared = {(m, f.name) for m, (_, fs) in build.pattern_modules(patterns.PATTERNS[pattern]).items()
                    for f in fs}
        generated = {(m, name) for m in {m for m, _ in declared}
                     for name in _module(pattern, m).__all__ if not name.endswith("_batch")}
        assert covered == declared == generated, pattern


@pytest.mark.parametrize(("pattern", "module", "name", "k", "case"), VECTOR_CASES,
                         ids=[f"{p}.{m}.{n}-{k}" for p, m, n, k, _ in VECTOR_CASES])
def test_numpy_matches_vectors(pattern, module, name, k, case):
    generated = _module(pattern, module)
    values = inputs(case)
    assert_close(getattr(generated, name)(**values), expected(case))
    batched = {key: (v[None] if key not in ("gravity", "platform_anchors", "base_anchors") else v)
               for key, v in values.items()}
    assert_close(getattr(generated, name + "_batch")(**batched)[0], expected(case))


def test_printed_digits_are_exact():
    """Each vector's 30 digits, re-evaluated from the file's inputs at 120 digits."""
    wrong = []
    for pattern, package in PACKAGES.items():
        modules = build.pattern_modules(patterns.PATTERNS[pattern])
        functions = {(m, f.name): f for m, (_, fs) in modules.items() for f in fs}
        for module, name, k, case in cases(pattern_vectors(package)):
            shape, output = vectors._evaluate(functions[module, name], inputs(case),
                                              working_digits=2 * vectors.WORKING_DIGITS)
            assert shape == case["shape"]
            wrong += [f"{pattern} {module}.{name} case {k} cell {j}" for j, (a, b)
                      in enumerate(zip(case["output"], output, strict=True)) if a != b]
    assert not wrong, wrong[:10]
    mantissas = [re.sub(r"[-.]|e.*$", "", v).lstrip("0") for *_, c in VECTOR_CASES for v in c["output"]]
    assert max(len(m) for m in mantissas) == vectors.DIGITS


# ------------------------------------------- the 6-DOF model restricted to the pattern
@pytest.mark.parametrize(("pattern", "module"), CASES, ids=IDS)
def test_pattern_is_the_restricted_six_dof_model(pattern, module, rng):
    """M_r = Eᵀ M E, c_r = Eᵀ c, C_r = Eᵀ C E, g_r = Eᵀ g, K_r = Eᵀ K, Y_r = Eᵀ Y Π and the
    energy, from the generated 6-DOF kernels at the embedded state, anchors and ρ."""
    reduced, kinematics = _module(pattern, module), _module(pattern, "kinematics")
    full, embed = SIX_DOF[pattern, module]
    e = _embedding(pattern)
    worst = 0.0
    for n in (4, 7):
        rho = _pattern_params(rng, pattern, module)
        rho6 = embed(rho)
        # Π: column j is ρ₆ of the j-th unit vector (the embedding is linear)
        pi = np.column_stack([embed(np.eye(len(rho))[j]) for j in range(len(rho))])
        a, b, a6, b6 = _anchors(rng, pattern, n)
        for _ in range(3):
            q, qd, qdd = _state(rng, pattern)
            q6, qd6, qdd6 = e @ q, e @ qd, e @ qdd
            gravity = rng.uniform(1.0, 12.0)
            pairs = [
                (reduced.mass_matrix(q, rho), e.T @ full.mass_matrix(q6, rho6) @ e),
                (reduced.coriolis_vector(q, qd, rho), e.T @ full.coriolis_vector(q6, qd6, rho6)),
                (reduced.coriolis_matrix(q, qd, rho), e.T @ full.coriolis_matrix(q6, qd6, rho6) @ e),
                (reduced.gravity_vector(q, rho, gravity), e.T @ full.gravity_vector(q6, rho6, gravity)),
                (reduced.regressor(q, qd, qdd, gravity), e.T @ full.regressor(q6, qd6, qdd6, gravity) @ pi),
                (reduced.slotine_li_regressor(q, qd, qd, qdd, gravity),
                 e.T @ full.slotine_li_regressor(q6, qd6, qd6, qdd6, gravity) @ pi),
                (reduced.mechanical_energy(q, qd, rho, gravity),
                 full.mechanical_energy(q6, qd6, rho6, gravity)),
                (kinematics.cable_vectors(q, *_geometry(a, b)),
                 kinematics6.cable_vectors(q6, a6, b6)[:, list(BASE[pattern])]),
                (kinematics.cable_lengths(q, *_geometry(a, b)), kinematics6.cable_lengths(q6, a6, b6)),
                (kinematics.cable_length_rates(q, qd, *_geometry(a, b)),
                 kinematics6.cable_length_rates(q6, qd6, a6, b6)),
                (kinematics.cable_unit_vectors(q, *_geometry(a, b)),
                 kinematics6.cable_unit_vectors(q6, a6, b6)[:, list(BASE[pattern])]),
            ]
            if module == "dynamics":
                pairs.append((reduced.structure_matrix(q, *_geometry(a, b)),
                              e.T @ dynamics7.structure_matrix(q6, a6, b6)))
            if pattern in NEWTON_EULER_ROWS:
                rows, form = NEWTON_EULER_ROWS[pattern], _module(pattern, module.replace("dynamics",
                                                                                          "newton_euler"))
                six = newton_euler7 if full is dynamics7 else newton_euler10
                pairs += [(form.mass_matrix(q, rho), (six.mass_matrix(q6, rho6) @ e)[rows]),
                          (form.coriolis_vector(q, qd, rho), six.coriolis_vector(q6, qd6, rho6)[rows]),
                          (form.gravity_vector(q, rho, gravity), six.gravity_vector(q6, rho6, gravity)[rows])]
                if module == "dynamics":
                    pairs.append((form.structure_matrix(q, *_geometry(a, b)),
                                  newton_euler7.structure_matrix(q6, a6, b6)[rows]))
            if len(POSE[pattern]) > 3 or pattern == "1R2T":
                pairs += [(kinematics.rotation_matrix(q), kinematics6.rotation_matrix(q6)),
                          (kinematics.angular_velocity(q, qd), kinematics6.angular_velocity(q6, qd6))]
            for ours, theirs in pairs:
                assert ours.shape == theirs.shape
                scale = max(1.0, float(np.abs(theirs).max()))
                worst = max(worst, float(np.abs(ours - theirs).max()) / scale)
    assert worst < 1e-13, worst


@pytest.mark.parametrize(("pattern", "module"), CASES, ids=IDS)
def test_energy_is_conserved_in_free_motion_under_gravity(pattern, module, rng):
    """No cable: M q̈ = −c − g from the generated kernels, integrated for 1.5 s at tight
    tolerances from a tumbling start; T + V stays what it was."""
    dyn = _module(pattern, module)
    rho, gravity = _pattern_params(rng, pattern, module), 9.81
    q0, qd0, _ = _state(rng, pattern)
    k = len(q0)

    def rate(_t, x):
        q, qd = x[:k], x[k:]
        qdd = np.linalg.solve(dyn.mass_matrix(q, rho), -dyn.coriolis_vector(q, qd, rho)
                              - dyn.gravity_vector(q, rho, gravity))
        return np.concatenate([qd, qdd])

    solution = solve_ivp(rate, (0.0, 1.5), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-12,
                         atol=1e-12, dense_output=False, t_eval=np.linspace(0, 1.5, 31))
    assert solution.success
    energy = np.array([dyn.mechanical_energy(x[:k], x[k:], rho, gravity).sum() for x in solution.y.T])
    kinetic = dyn.mechanical_energy(q0, qd0, rho, gravity)[0]
    drift = np.abs(energy - energy[0]).max() / max(kinetic, abs(energy[0]))
    assert drift < 1e-9, drift
    # the motion is not trivial: the body falls and (with orientation) turns
    assert solution.y[POSE[pattern].index(2), -1] < q0[POSE[pattern].index(2)] - 5.0


@pytest.mark.parametrize(("pattern", "module"), CASES, ids=IDS)
def test_parameters_are_identifiable(pattern, module, rng):
    """The regressors stacked over random states have full column rank: every parameter of
    the pattern's model is excited by its motion (and none is left over)."""
    dyn = _module(pattern, module)
    rows = []
    for _ in range(12):
        q, qd, qdd = _state(rng, pattern)
        rows.append(dyn.regressor(q, qd, qdd, 9.81))
    stacked = np.vstack(rows)
    singular = np.linalg.svd(stacked, compute_uv=False)
    assert stacked.shape[1] == len(_pattern_params(rng, pattern, module))
    assert singular[-1] > 1e-6 * singular[0], singular


@pytest.mark.parametrize(("pattern", "module"), CASES, ids=IDS)
def test_pattern_data_says_what_the_kernels_take(pattern, module):
    """generated/<pattern>/pattern.py, which the runtime is to read: the axes of the tables
    above, each model's module, and Π of the 6-DOF embedding used here."""
    data = _module(pattern, "pattern")
    assert data.NAME == pattern
    assert (data.POSE_AXES, data.PLATFORM_ANCHOR_AXES, data.BASE_ANCHOR_AXES) == (
        POSE[pattern], PLATFORM[pattern], BASE[pattern])
    model = next(name for name, m in data.MODULES.items() if m == module)
    size = len(data.NAMES[model])
    assert len(data.UNITS[model]) == size and data.NAMES[model][0] == "m"
    _, embed = SIX_DOF[pattern, module]
    np.testing.assert_array_equal(np.array(data.EMBEDDINGS[model]),
                                  np.column_stack([embed(np.eye(size)[j]) for j in range(size)]))
    assert data.BASE_MODELS[model] == ("rho7" if SIX_DOF[pattern, module][0] is dynamics7 else "rho10")
    rho = np.arange(2.0, size + 2.0)  # m = 2 where NAMES says: the translational mass
    assert _module(pattern, module).mass_matrix(np.zeros(len(POSE[pattern])), rho)[0, 0] == 2.0
    expected_newton_euler = module.replace("dynamics", "newton_euler") if pattern == "2R3T" else None
    assert data.NEWTON_EULER_MODULES[model] == expected_newton_euler
