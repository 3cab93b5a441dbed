"""What sag does, against closed forms on a platform hanging from vertical catenaries (each
hangs straight: its weight adds to its tension towards the top and stretches it)."""

import math

import numpy as np
import pytest

from cablesim.analysis.sag import sag_effect, sag_slice, without_weight
from cablesim.model.cables import make_model
from tests.model.test_statics import vertical_robot

EA, W, LENGTH, MASS = 2e5, 10.0, 2.0, 12.0  # taut on the weightless lengths: t > w l/2


def hanging():
    return vertical_robot(EA, length=LENGTH, mass=MASS).replace(
        cable_models=make_model("catenary", axial_stiffness=EA, weight_per_metre=W))


def test_on_vertical_catenaries_each_effect_is_its_closed_form():
    t = MASS * 9.81 / 6
    effect = sag_effect(hanging(), np.zeros(6))
    line = LENGTH * EA / (EA + t)  # the elastic line's wound length
    held = (-(EA + t) + math.sqrt((EA + t) ** 2 + 2 * W * EA * LENGTH)) / W  # l = L0 + (t L0 + w L0²/2)/EA
    assert effect.rigid_held and effect.held
    np.testing.assert_allclose(effect.rigid_tensions, t, rtol=1e-12)
    np.testing.assert_allclose(effect.tensions_platform, t, rtol=1e-9)
    np.testing.assert_allclose(effect.tensions_base, t + W * held, rtol=1e-9)
    np.testing.assert_allclose(effect.length_correction, held - line, rtol=1e-7)
    # wound to the line's length, each cable stretches by w L0²/(2 EA) more under its weight
    assert effect.sink == pytest.approx([0.0, 0.0, -W * line**2 / (2 * EA)], rel=1e-7, abs=1e-12)
    assert effect.tilt == pytest.approx(np.zeros(3), abs=1e-10)


def test_the_slice_holds_the_effects_of_its_points_and_refuses_bad_grids():
    robot = hanging()
    cut = sag_slice(robot, ((-0.1, 0.1), (-0.1, 0.1), (0.0, 3.0)), z=0.0, resolution=3)
    t = MASS * 9.81 / 6
    effect = sag_effect(robot, np.zeros(6))
    assert cut.held.sum() == 1 and cut.held[1, 1]  # leaning cables cannot hold the weight elsewhere
    assert cut.tension_rise[1, 1] == pytest.approx(effect.tensions_base.max() / t - 1, rel=1e-12)
    assert cut.sink[1, 1] == pytest.approx(np.linalg.norm(effect.sink), rel=1e-12)
    assert cut.summary()["held"] == 1
    with pytest.raises(ValueError, match="at least 2 points per axis"):
        sag_slice(robot, ((-0.1, 0.1), (-0.1, 0.1), (0.0, 3.0)), z=0.0, resolution=1)


def test_without_weight_keeps_the_stiffness():
    models = without_weight(hanging()).cable_models
    assert all(m.kind == "elastic" and m.axial_stiffness == EA for m in models)
