"""`show` draws a catenary as its curve (cablesim.report.scene): on the lengths that hold the
platform at rest at the pose, the points of statics.cable_shapes, which sag below the chord by
the closed form of a shallow catenary; rigid and elastic cables stay chords."""

import numpy as np
import pytest

from cablesim.io import robot_file
from cablesim.model import statics
from cablesim.model.cables import make_model
from cablesim.report import scene


def paths(robot, q):
    platform = scene._centre(robot, q) + robot.platform_anchors @ robot.rotation_matrix(q).T
    return scene._cable_paths(robot, q, platform, platform + robot.cable_vectors(q))


@pytest.mark.compiler
def test_a_catenary_is_drawn_as_its_curve_and_the_others_as_chords():
    cfg = robot_file.load("cogiro")
    q = cfg.trajectory.evaluate(0.0)[0]
    w = 20.0  # N/m: a heavy rope, so that the sag is far above rounding
    models = [make_model("catenary", axial_stiffness=7.3e5, weight_per_metre=w)] * 4 + \
        [make_model("elastic", axial_stiffness=7.3e5)] * 4
    robot = cfg.robot.replace(cable_models=models)
    drawn = paths(robot, q)
    held = statics.holding_lengths(robot, q)
    expected = statics.cable_shapes(robot, q, held.lengths)
    for i in range(4):
        np.testing.assert_array_equal(drawn[i], expected[i])
        chord = drawn[i][-1] - drawn[i][0]
        span = np.linalg.norm(chord)
        # the largest drop below the chord, q L_h²/(8 H) of a shallow cable, q = w span/L_h per
        # horizontal metre
        H = held.ends[i].horizontal
        horizontal = np.hypot(*chord[:2])
        sag = w * horizontal * span / (8 * H)
        along = (drawn[i][:, :2] - drawn[i][0, :2]) @ chord[:2] / horizontal  # horizontal distance
        below = drawn[i][0, 2] + chord[2] * along / horizontal - drawn[i][:, 2]  # under the chord
        assert below.max() == pytest.approx(sag, rel=0.02)  # (sampled at 50 points, a shallow curve)
    for i in range(4, 8):
        assert len(drawn[i]) == 2  # elastic: its chord
    rigid = paths(cfg.robot, q)
    assert all(len(p) == 2 for p in rigid)
