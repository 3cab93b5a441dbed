"""Geometric calibration: recovery of perturbed anchors and offsets, honest standard
deviations, and the combinations a pose set cannot identify, named."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cablesim import calibrate, load_robot, robot_names
from cablesim.analysis.workspace import capacity_margin_batch, feasible_poses
from cablesim.identification.calibration import with_geometry

PERTURBATION_M = 0.005
OFFSET_M = 0.01


def perturbed(nominal, rng):
    """The true robot: every anchor coordinate off by N(0, 5 mm); offsets N(0, 1 cm)."""
    n = nominal.n_cables
    true = with_geometry(nominal, nominal.platform_anchors + rng.normal(0, PERTURBATION_M, (n, 3)),
                         nominal.base_anchors + rng.normal(0, PERTURBATION_M, (n, 3)))
    return true, rng.normal(0, OFFSET_M, n)


def measure(true, offsets, poses, ref):
    """Encoder readings from the NumPy reference geometry (not the code under test)."""
    return np.array([ref.cable_lengths(q, true.platform_anchors, true.base_anchors)
                     for q in poses]) + offsets


def stacked(result, names=("base_anchors", "platform_anchors", "length_offsets")):
    return np.concatenate([result.estimates[k].ravel() for k in names]), \
        np.concatenate([result.std[k].ravel() for k in names])


# Three robots of different sizes in make test (6, 8 and 10 cables); every robot in the slow set.
FAST_TIER = ("default", "suspended8", "segesta")


@pytest.mark.parametrize("name", [n if n in FAST_TIER else pytest.param(n, marks=pytest.mark.slow)
                                  for n in robot_names() if load_robot(n).pattern.spatial])
def test_noiseless_data_recover_the_anchors_and_offsets(name, rng, ref):
    nominal = load_robot(name)
    true, offsets = perturbed(nominal, rng)
    poses = feasible_poses(nominal, 40, rng, tilt=0.3)
    result = calibrate(nominal, poses, measure(true, offsets, poses, ref))
    np.testing.assert_allclose(result.estimates["base_anchors"], true.base_anchors, rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.estimates["platform_anchors"], true.platform_anchors, rtol=0,
                               atol=1e-9)
    np.testing.assert_allclose(result.estimates["length_offsets"], offsets, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(result.robot.base_anchors, result.estimates["base_anchors"])
    assert result.rank == result.n_parameters == 7 * nominal.n_cables
    assert result.unidentifiable == []
    assert np.all(result.identifiable["base_anchors"])
    before = np.sqrt(np.mean(result.residual_before ** 2))
    assert before > 1e-3 and np.max(np.abs(result.residual_after)) < 1e-12
    json.dumps(result.summary(), allow_nan=False)


@pytest.mark.slow
def test_standard_deviations_match_the_scatter_of_noisy_estimates(rng, ref):
    """0.1 mm length noise, 30 data sets: the errors, in reported standard deviations,
    are standard normal (within 3σ but for the expected few per mille)."""
    nominal = load_robot("default")
    true, offsets = perturbed(nominal, rng)
    poses = feasible_poses(nominal, 40, rng, tilt=0.3)
    clean = measure(true, offsets, poses, ref)
    truth = np.concatenate([true.base_anchors.ravel(), true.platform_anchors.ravel(), offsets])
    z = []
    for _ in range(30):
        result = calibrate(nominal, poses, clean + rng.normal(0, 1e-4, clean.shape))
        estimate, std = stacked(result)
        z.append((estimate - truth) / std)
        assert result.noise == pytest.approx(1e-4, rel=0.2)  # estimated from the residuals
    z = np.array(z)
    assert np.mean(np.abs(z) <= 3) > 0.99
    assert np.max(np.abs(z)) < 5
    assert 0.8 < np.mean(z ** 2) < 1.2  # 1260 values: the mean of z² is 1 ± 0.04 (1σ)


def test_one_orientation_leaves_each_cables_anchors_free_to_move_together(rng, ref):
    nominal = load_robot("suspended8")
    true, offsets = perturbed(nominal, rng)
    poses = feasible_poses(nominal, 30, rng, tilt=0.3)
    poses[:, 3:] = [0.1, 0.0, -0.2]
    result = calibrate(nominal, poses, measure(true, offsets, poses, ref))
    n = nominal.n_cables
    assert result.rank == 7 * n - 3 * n
    expected = [f"cable {i + 1}: b{i + 1} and a{i + 1} moved together along world {axis} "
                "(every pose has the same orientation)" for i in range(n) for axis in "xyz"]
    assert result.unidentifiable == expected
    assert not np.any(result.identifiable["base_anchors"])
    assert np.all(result.identifiable["length_offsets"])
    np.testing.assert_allclose(result.estimates["length_offsets"], offsets, rtol=0, atol=1e-9)
    # What is identified, b − R a, is recovered; the lengths are explained.
    rotation = nominal.rotation_matrix(poses[0])
    np.testing.assert_allclose(result.estimates["base_anchors"] - result.estimates["platform_anchors"]
                               @ rotation.T, true.base_anchors - true.platform_anchors @ rotation.T,
                               rtol=0, atol=1e-9)
    assert np.max(np.abs(result.residual_after)) < 1e-12


def test_a_cable_that_keeps_its_direction_cannot_tell_its_offset_from_its_anchor(rng, ref):
    nominal = load_robot("default")
    home = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    direction = nominal.cable_vectors(home)[0]
    direction /= np.linalg.norm(direction)
    poses = home + np.outer(np.linspace(-0.3, 0.3, 15), np.r_[direction, 0, 0, 0])
    lengths = measure(nominal, np.zeros(6), poses, ref)
    result = calibrate(nominal, poses, lengths, estimate=("base_anchors", "length_offsets"))
    assert "cable 1: offset o1 against b1 along the cable (the cable keeps one direction)" \
        in result.unidentifiable
    assert result.rank < result.n_parameters
    assert not result.identifiable["length_offsets"][0]


@pytest.mark.slow
def test_self_calibration_identifies_all_but_the_world_and_body_frames(rng, ref):
    nominal = load_robot("suspended8")
    true, offsets = perturbed(nominal, rng)
    poses = feasible_poses(nominal, 40, rng, tilt=0.3)
    result = calibrate(nominal, None, measure(true, offsets, poses, ref))
    assert result.self_calibration and result.rank == result.n_parameters - 12
    assert len(result.unidentifiable) == 12
    for frame in ("world frame's origin", "world frame's orientation", "body frame's origin",
                  "body frame's orientation"):
        assert sum(frame in name for name in result.unidentifiable) == 3
    # Quantities independent of the frames: distances between anchors, and the offsets.
    for key, anchors in (("base_anchors", true.base_anchors), ("platform_anchors", true.platform_anchors)):
        found = result.estimates[key]
        np.testing.assert_allclose(np.linalg.norm(found[:, None] - found[None], axis=-1),
                                   np.linalg.norm(anchors[:, None] - anchors[None], axis=-1),
                                   rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.estimates["length_offsets"], offsets, rtol=0, atol=1e-9)
    assert np.all(result.identifiable["length_offsets"])
    assert not np.any(result.identifiable["base_anchors"])
    assert np.max(np.abs(result.residual_after)) < 1e-12


def test_self_calibration_of_a_six_cable_robot_identifies_nothing(rng, ref):
    nominal = load_robot("default")
    poses = feasible_poses(nominal, 20, rng, tilt=0.3)
    result = calibrate(nominal, None, measure(nominal, 0.01 * np.ones(6), poses, ref),
                       estimate=["length_offsets"])
    assert result.rank == 6 * len(poses)
    assert not np.any(result.identifiable["length_offsets"])
    assert len(result.unidentifiable) == 6 and result.unidentifiable[0].startswith("the combination")


def test_bad_input_is_named(rng):
    robot = load_robot("default")
    poses = feasible_poses(robot, 10, rng, tilt=0.3)
    lengths = robot.cable_lengths(poses)
    with pytest.raises(ValueError, match="estimate must name some of base_anchors"):
        calibrate(robot, poses, lengths, estimate=("anchors",))
    with pytest.raises(ValueError, match=r"lengths must have shape \(N, 6\)"):
        calibrate(robot, poses, lengths[:, :5])
    with pytest.raises(ValueError, match=r"poses must have shape \(10, 6\)"):
        calibrate(robot, poses[:9], lengths)
    with pytest.raises(ValueError, match="noise must be a positive standard deviation"):
        calibrate(robot, poses, lengths, noise=-1.0)
    with pytest.raises(ValueError, match="self-calibration needs a start"):
        calibrate(robot, None, lengths * 3.0 + 5.0)


def test_lengths_in_millimetres_and_angles_in_degrees_are_refused_with_the_cause(rng):
    """Issue 25: both wrote a calibrated robot with encoder offsets of hundreds of metres."""
    robot = load_robot("suspended8")
    poses = feasible_poses(robot, 30, rng, tilt=0.3)
    lengths = robot.cable_lengths(poses)
    with pytest.raises(ValueError, match=r"lengths l1 … l8 look like millimetres"):
        calibrate(robot, poses, 1000 * lengths)
    with pytest.raises(ValueError, match=r"lengths l1 … l8 look like millimetres"):
        calibrate(robot, None, 1000 * lengths)
    degrees = poses.copy()
    degrees[:, 3:] = np.degrees(poses[:, 3:])
    with pytest.raises(ValueError, match="angles theta1, theta2, theta3 look like degrees"):
        calibrate(robot, degrees, lengths)
    other = load_robot("constrained8")  # 8 cables too, another frame
    with pytest.raises(ValueError, match="the data do not fit this robot"):
        calibrate(other, poses, lengths)


def test_poses_that_cannot_resolve_the_corrections_are_warned_about(rng, ref):
    """Issue 18: poses in a small box (a few cm, half a degree) gave rank 56 of 56 with σ
    far above the corrections, silently; varied poses give neither warning."""
    nominal = load_robot("suspended8")
    true, offsets = perturbed(nominal, rng)
    home = np.array([0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
    path = home + rng.uniform(-1, 1, (40, 6)) * [0.03, 0.03, 0.03, 0.01, 0.01, 0.01]
    lengths = measure(true, offsets, path, ref) + rng.normal(0, 1e-4, (40, 8))
    result = calibrate(nominal, path, lengths)
    assert result.rank == result.n_parameters
    assert len(result.warnings) == 1 and "corrections are smaller than their own σ" in result.warnings[0]
    assert len(result.weak) == 6 and all(w["std"] > 1e-3 for w in result.weak)
    assert [w["std"] for w in result.weak] == sorted((w["std"] for w in result.weak), reverse=True)
    assert result.summary()["weak_combinations"] == result.weak
    varied = feasible_poses(nominal, 40, rng, tilt=0.3)
    good = calibrate(nominal, varied, measure(true, offsets, varied, ref) + rng.normal(0, 1e-4, (40, 8)))
    assert good.warnings == [] and good.weak == []
    # a stated noise far below the residual is no noise of these data
    doubtful = calibrate(nominal, varied, measure(true, offsets, varied, ref) + rng.normal(0, 1e-4, (40, 8)),
                         noise=1e-6)
    assert any("times the stated noise" in w for w in doubtful.warnings)


def test_a_calibration_of_many_minutes_is_refused_with_the_count_that_fits():
    """Issue 18: self-calibration from 200 poses (1,256 unknowns) ran 680 s."""
    robot = load_robot("suspended8")
    lengths = np.full((200, 8), 2.0)
    with pytest.raises(ValueError, match=r"self-calibration from 200 poses fits 1256 unknowns .* pass at "
                                         r"most \d+ poses"):
        calibrate(robot, None, lengths)


def test_designed_poses_calibrate_better_than_random_ones(rng, ref):
    """Issue 18's pose designer: the D-optimal choice of 20 of 300 feasible poses has a lower
    condition number than 20 random ones, and its estimates land nearer the truth under the
    same encoder noise (errors measured against the true geometry, not the reported σ)."""
    from cablesim.identification.calibration import design_poses

    nominal = load_robot("suspended8")
    design = design_poses(nominal, 20, np.random.default_rng(1), candidates=300)
    assert design.poses.shape == (20, 6) and len({tuple(p) for p in design.poses}) == 20
    assert design.condition_number < 0.6 * design.random_condition_number
    assert np.all(capacity_margin_batch(nominal, design.poses) >= 0)
    true, offsets = perturbed(nominal, rng)
    truth = np.concatenate([true.base_anchors.ravel(), true.platform_anchors.ravel(), offsets])
    random = feasible_poses(nominal, 20, rng, tilt=0.3)
    errors = {}
    for label, poses in (("designed", design.poses), ("random", random)):
        clean = measure(true, offsets, poses, ref)
        squared = [np.mean((stacked(calibrate(nominal, poses, clean + rng.normal(0, 1e-4, clean.shape)))[0]
                            - truth) ** 2) for _ in range(5)]
        errors[label] = float(np.sqrt(np.mean(squared)))
    assert errors["designed"] < 0.8 * errors["random"], errors
    with pytest.raises(ValueError, match="count must be an integer of at least 7 poses"):
        design_poses(nominal, 6, rng)


@pytest.mark.parametrize("share, fits", [(0.9, True), (1.1, False)])
def test_measured_lengths_are_judged_against_the_robot_size_the_plant_uses(rng, share, fits):
    """One size of a robot (cablesim.model.geometry.robot_size: the box of its base anchors
    down to the floor, as the plant's limits take it): lengths that miss the robot's by
    ``share`` × MISFIT_SHARE of it, each encoder's offset removed, fit or do not."""
    from cablesim.identification.plausibility import MISFIT_SHARE, check_lengths
    from cablesim.model.geometry import robot_size

    robot = load_robot("default")  # base anchors 2.5-3 m up: the floor makes the robot 6 times taller
    poses = feasible_poses(robot, 20, rng, tilt=0.1)
    miss = share * MISFIT_SHARE * robot_size(robot.base_anchors)
    lengths = robot.cable_lengths(poses) + miss * np.where(np.arange(20) % 2, 1.0, -1.0)[:, None]
    if fits:
        check_lengths(robot, poses, lengths)
    else:
        with pytest.raises(ValueError, match="the data do not fit this robot"):
            check_lengths(robot, poses, lengths)
