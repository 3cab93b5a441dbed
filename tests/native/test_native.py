"""The Python/C boundary of cablesim/native: the load-time check of the library's constants
and struct layout against the Python side, and the typed calls' refusal of arrays that
would make C read past them."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from cablesim import checks, failures
from cablesim.io import robot_file
from cablesim.native import calls, structs


@pytest.fixture(scope="module")
def library():
    return structs.lib()


@pytest.mark.compiler
def test_the_library_agrees_with_its_mirror(library):
    """Every constant Python holds is in C's table with the same value, and every field of
    every mirrored struct is at C's offset (check_contract raises otherwise)."""
    structs.check_contract(library)
    layout = structs.python_layout()
    assert {"cs_robot.bound_tol", "cs_law.lambda", "cs_setup.limits", "cs_summary.violations"} <= set(layout)
    assert len(layout) == len(structs.STRUCTS) + sum(len(s._fields_) for s in structs.STRUCTS.values())
    assert structs.python_constants()["CS_EULER_SINGULARITY_COS"][0] == checks.EULER_SINGULARITY_COS


@pytest.mark.compiler
@pytest.mark.parametrize("module, name, value, expected", [
    (checks, "EULER_SINGULARITY_COS", 1e-3,
     "CS_EULER_SINGULARITY_COS is 1e-06 in C but 0.001 in Python (cablesim.checks.EULER_SINGULARITY_COS)"),
    (checks, "WRENCH_RTOL", 1e-8, "CS_WRENCH_RTOL is 1e-09 in C but 1e-08 in Python"),
    (checks, "EXACT_CONDITION_LIMIT", 1e12,
     "CS_EXACT_CONDITION_LIMIT is 10000000000 in C but 1000000000000 in Python"),
    (checks, "STATIONARY_STEP_RTOL", 1e-10, "CS_STATIONARY_STEP_RTOL is 1e-12 in C but 1e-10 in Python"),
    (checks, "DIVERGED_POSITION_ERROR_M", 5.0, "CS_DIVERGED_POSITION_ERROR_M is 10 in C but 5 in Python"),
    (failures, "TOO_FAR", 12, "CS_TOO_FAR is 2 in C but 12 in Python (cablesim.failures.TOO_FAR)"),
    (structs, "MAX_PENDING", 1024, "CS_MAX_PENDING is 4096 in C but 1024 in Python"),
    (structs, "MAX_CABLES", 128, "CS_MAX_CABLES is 64 in C but 128 in Python"),
])
def test_a_constant_changed_on_the_python_side_is_refused_by_name(library, monkeypatch, module, name, value,
                                                                   expected):
    monkeypatch.setattr(module, name, value)
    with pytest.raises(structs.ContractMismatch, match="will not run") as refused:
        structs.check_contract(library)
    assert expected in str(refused.value)


@pytest.mark.compiler
@pytest.mark.parametrize("table, change, expected", [
    ("LAWS", {"adaptive": 2, "slotine-li": 1},
     "CS_ADAPTIVE is 1 in C but 2 in Python (cablesim.native.structs.LAWS['adaptive'])"),
    ("EVENTS", {"cable-break": 3}, "CS_EVENT_CABLE_BREAK is 2 in C but 3 in Python"),
    ("SENSORS", {"lidar": 3}, "CS_SENSOR_LIDAR is 3 in Python (cablesim.native.structs.SENSORS['lidar']) but "
                              "the library has no CS_SENSOR_LIDAR"),
])
def test_a_code_table_out_of_step_with_c_is_refused(library, monkeypatch, table, change, expected):
    monkeypatch.setattr(structs, table, {**getattr(structs, table), **change})
    with pytest.raises(structs.ContractMismatch) as refused:
        structs.check_contract(library)
    assert expected in str(refused.value)


@pytest.mark.compiler
def test_a_constant_only_c_has_is_refused(library, monkeypatch):
    python = structs.python_constants()
    without_qp = {name: value for name, value in python.items() if name != "CS_QP"}
    monkeypatch.setattr(structs, "python_constants", lambda: without_qp)
    with pytest.raises(structs.ContractMismatch, match="CS_QP is 2 in C but has no counterpart in Python"):
        structs.check_contract(library)


@pytest.mark.compiler
def test_a_struct_mirror_that_drifted_is_refused_by_field(library):
    """cs_robot with gravity and method swapped: same size, so only the offsets tell."""
    fields = dict(structs.Robot._fields_)
    order = ["n", "platform_anchors", "base_anchors", "pulleys", "tension_min", "tension_max", "method",
             "gravity", "bound_tol"]

    class Drifted(ctypes.Structure):
        _fields_ = [(name, fields[name]) for name in order]

    assert ctypes.sizeof(Drifted) == ctypes.sizeof(structs.Robot)
    with pytest.raises(structs.ContractMismatch) as refused:
        structs.check_contract(library, {**structs.STRUCTS, "cs_robot": Drifted})
    message = str(refused.value)
    assert "cs_robot.gravity is 48 in C but 56 in Python (the offset of Drifted.gravity)" in message
    assert "cs_robot.method is 56 in C but 48 in Python" in message


@pytest.mark.compiler
def test_a_field_the_mirror_lacks_is_refused(library):
    class Short(ctypes.Structure):
        _fields_ = structs.Limits._fields_[:-1]

    with pytest.raises(structs.ContractMismatch) as refused:
        structs.check_contract(library, {**structs.STRUCTS, "cs_limits": Short})
    assert "cs_limits.keep_going is 32 in C but has no counterpart in Python" in str(refused.value)
    assert "cs_limits is 40 in C but 32 in Python (the size of Short)" in str(refused.value)


@pytest.fixture(scope="module")
def law():
    cfg = robot_file.load()
    gains = cfg.gains
    return cfg, calls.Law("adaptive", cfg.robot, n_params=7, kp=gains.kp, kd=gains.kd, bt_p=np.zeros((6, 12)),
                          gamma_inv=gains.gamma_inv, slotine_lambda=gains.slotine_lambda,
                          slotine_kd=gains.slotine_kd, min_mass=gains.min_mass,
                          min_inertia_eigenvalue=gains.min_inertia_eigenvalue)


@pytest.mark.parametrize("argument, value", [("q", np.zeros(5)), ("qd", np.zeros((6, 1))),
                                             ("desired", np.zeros(17)), ("estimate", np.zeros(10))])
def test_a_law_call_refuses_arrays_c_would_read_past(law, argument, value):
    cfg, c_law = law
    q, qd, qdd = cfg.trajectory.evaluate(0.0)
    inputs = {"q": q, "qd": qd, "desired": np.concatenate([q, qd, qdd]), "estimate": cfg.estimate,
              argument: value}
    with pytest.raises(ValueError, match=f"{argument} must have shape"):
        c_law.command(**inputs)


def test_a_run_refuses_a_record_of_the_wrong_shape(law):
    cfg, c_law = law
    robot = cfg.robot
    plant = calls.PlantStruct(robot, robot.params, robot.tension_min, robot.tension_max, 0.0, np.inf)
    sensors = calls.SensorsStruct("ideal", n_cables=6, estimator="observer", pose_noise_std=np.zeros(6),
                                  resolution=0.0, length_noise_std=0.0, length_offsets=np.zeros(6),
                                  bandwidth=20.0)
    limits = calls.LimitsStruct(6, None, None, np.inf, False)
    q0, qd0, _ = cfg.trajectory.evaluate(0.0)
    with pytest.raises(ValueError, match=r"record\['tensions'\] must be a C-contiguous float64 array "
                                         r"of shape \(11, 6\)"):
        calls.Run(plant, c_law, sensors, [], limits, control_period_steps=0, steps=10, dt=1e-3, seed=0, q0=q0,
                  qd0=qd0, estimate0=cfg.estimate, record={"tensions": np.zeros((10, 6))})


@pytest.mark.compiler
def test_the_library_is_not_handed_out_on_a_mismatch(monkeypatch):
    """lib() runs the check: the loop's functions are never bound to a library that disagrees."""
    monkeypatch.setattr(checks, "WRENCH_RTOL", 1e-8)
    structs.lib.cache_clear()
    try:
        with pytest.raises(structs.ContractMismatch, match="CS_WRENCH_RTOL is 1e-09 in C but 1e-08"):
            structs.lib()
    finally:
        structs.lib.cache_clear()  # bound again, checked again, on the next call
