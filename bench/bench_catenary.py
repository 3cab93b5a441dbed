"""The catenary cable in C (cablesim/native/csrc/catenary.c, statics.c) against the Python
implementation it replaced (tests/catenary_reference.py, tests/statics_reference.py: the
same Newton, same starts), in the same run. Issue 21's targets: one cable's catenary in C
at most 5 µs, forward kinematics with sag, warm, at most 50 µs per pose for 8 cables.

* One cable: random spans of a 4 mm steel rope (EA = 7.3e5 N, w = 0.61 N/m), 2 to 20 m,
  1 % slack to 0.1 % taut, solved cold (no neighbouring solution). In C through ctypes per
  cable (cs_solve_cable_end: the ctypes call is part of the figure), and in C proper as 64
  cables per cs_platform_statics call (each cable's end, its Jacobian and its share of the
  6 × 6 stiffness), divided by 64. The baseline is the Python cable end.
* Forward kinematics with sag: suspended8 on the same ropes along its trajectory (the wound
  lengths that give the rigid tensions at each pose), each pose's equilibrium from the
  previous one (pose and catenaries: warm), sampled at 1 kHz, the rate of the loop's
  sensors, where the target applies, and at 100 Hz, where a pose is up to 170 N of net
  force from the last and Newton takes about 6 steps instead of 2-3. In C through its Python face
  (calls.StaticsStruct.equilibrium, the robot's struct built once) and through
  statics.equilibrium (which builds it per call); the baseline is the Python equilibrium
  from the previous pose.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np

from bench.timing import median_seconds, table
from cablesim.io import robot_file
from cablesim.model import statics
from cablesim.model.cables import make_model
from cablesim.native import calls
from tests import catenary_reference, statics_reference

EA, W = 7.3e5, 0.61  # a 4 mm 7x19 steel wire rope (docs/cables.md)
SPANS, BATCH = 200, 64
ROBOT, RATES_HZ, POSES = "suspended8", (1000, 100), 100
TARGET_CABLE_US, TARGET_FK_US = 5.0, 50.0
REPEATS = 5


class _Batch:
    """BATCH cables as one robot whose anchors are the spans' ends, for cs_platform_statics."""

    def __init__(self, a: np.ndarray, b: np.ndarray, lengths: np.ndarray) -> None:
        self.n_cables, self.platform_anchors, self.base_anchors = len(a), a, b
        self.has_pulleys, self.pulley_axes, self.pulley_radii = False, np.zeros((len(a), 3)), np.zeros(len(a))
        self.tension_min, self.tension_max = np.zeros(len(a)), np.full(len(a), np.inf)
        self.tension_lower, self.gravity, self.tension_method = self.tension_min, 9.81, "qp"
        self.lengths = lengths


def spans(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, L0) of SPANS random spans."""
    a = rng.uniform(-0.3, 0.3, (SPANS, 3))
    direction = rng.normal(size=(SPANS, 3))
    b = a + direction / np.linalg.norm(direction, axis=1)[:, None] * rng.uniform(2.0, 20.0, (SPANS, 1))
    return a, b, np.linalg.norm(b - a, axis=1) * rng.uniform(0.999, 1.01, SPANS)


def per_call_us(solve: Callable[[int], object], count: int) -> float:
    """Median µs of one call of solve(k), cycling k through range(count)."""
    k = itertools.count()
    return 1e6 * median_seconds(lambda: solve(next(k) % count), repeat=REPEATS, min_time=0.05)


def cable_rows(rng: np.random.Generator) -> list[list[str]]:
    a, b, L0 = spans(rng)
    model = make_model("catenary", axial_stiffness=EA, weight_per_metre=W)
    batch = _Batch(a[:BATCH], b[:BATCH], L0[:BATCH])
    struct = calls.StaticsStruct(batch, np.full(BATCH, EA), np.full(BATCH, W), 0.0, np.zeros(3))
    assert struct.platform(np.zeros(6), batch.lengths)[0] == 0  # every span solved
    c_us = per_call_us(lambda k: calls.cable_end(EA, W, a[k], b[k], float(L0[k])), SPANS)
    batch_us = 1e6 * median_seconds(lambda: struct.platform(np.zeros(6), batch.lengths),
                                    repeat=REPEATS, min_time=0.05) / BATCH
    python_us = per_call_us(lambda k: catenary_reference.cable_end(model, a[k], b[k], float(L0[k])), SPANS)
    return [
        ["one catenary cable end, Python (baseline)", f"{python_us:.1f}", "1.0", "", ""],
        ["the same in C, one ctypes call per cable", f"{c_us:.2f}", f"{python_us / c_us:.0f}",
         f"≤ {TARGET_CABLE_US:g}", "yes" if c_us <= TARGET_CABLE_US else "NO"],
        [f"the same in C, {BATCH} cables per cs_platform_statics call", f"{batch_us:.2f}",
         f"{python_us / batch_us:.0f}", f"≤ {TARGET_CABLE_US:g}",
         "yes" if batch_us <= TARGET_CABLE_US else "NO"],
    ]


def fk_rows(rate_hz: float) -> list[list[str]]:
    cfg = robot_file.load(ROBOT)
    robot = cfg.robot.replace(cable_models=make_model("catenary", axial_stiffness=EA, weight_per_metre=W))
    path = cfg.trajectory.evaluate(np.arange(POSES) / rate_hz)[0]
    rest = np.zeros(6)
    wound = np.array([statics.unstretched_lengths(robot, q, robot.inverse_dynamics(q, rest, rest))
                      for q in path])
    first = statics.equilibrium(robot, wound[0], path[0])
    models = robot.cable_models
    struct = calls.StaticsStruct(robot, [m.axial_stiffness for m in models],
                                 [m.weight_per_metre for m in models], float(robot.params[0]),
                                 robot.center_of_mass)

    def c_path() -> None:
        q, starts = first.q, np.array([[e.horizontal, e.vertical] for e in first.ends])
        for lengths in wound[1:]:
            status, q, ends, *_ = struct.equilibrium(lengths, q, starts)
            assert status == 0
            starts = np.array([[e.horizontal, e.vertical] for e in ends])

    def api_path() -> None:
        found = first
        for lengths in wound[1:]:
            found = statics.equilibrium(robot, lengths, found.q, previous=found)

    def python_path() -> None:
        q = first.q
        for lengths in wound[1:]:
            q = statics_reference.equilibrium(robot, lengths, q).q

    per_pose = POSES - 1
    c_us = 1e6 * median_seconds(c_path, repeat=REPEATS, min_time=0.0) / per_pose
    api_us = 1e6 * median_seconds(api_path, repeat=REPEATS, min_time=0.0) / per_pose
    python_us = 1e6 * median_seconds(python_path, repeat=3, min_time=0.0) / per_pose
    what = f"forward kinematics with sag, warm at {rate_hz:g} Hz, {ROBOT} ({robot.n_cables} cables), per pose"
    return [
        [f"{what}: Python (baseline)", f"{python_us:.0f}", "1.0", "", ""],
        [f"{what}: C (calls.StaticsStruct.equilibrium)", f"{c_us:.1f}", f"{python_us / c_us:.0f}",
         *((f"≤ {TARGET_FK_US:g}", "yes" if c_us <= TARGET_FK_US else "NO") if rate_hz == RATES_HZ[0]
           else ("", ""))],
        [f"{what}: statics.equilibrium", f"{api_us:.1f}", f"{python_us / api_us:.0f}", "", ""],
    ]


def run() -> str:
    rows = cable_rows(np.random.default_rng(21)) + [row for rate in RATES_HZ for row in fk_rows(rate)]
    return ("## The catenary cable in C\n\n"
            + table(["what", "median (µs)", "speed-up", "target (µs)", "met"], rows))


if __name__ == "__main__":
    print(run())
