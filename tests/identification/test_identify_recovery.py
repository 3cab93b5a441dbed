"""Recovery of the default robot's platform from runs the test simulates itself.

The closed loop (inverse dynamics from Table 1, RK4 at 1 kHz, the plant integrating
M q̈ + c + g = K u) tracks a band-limited Fourier excitation; the run is recorded as a lab
would (poses and the applied tensions at every step), without noise and with 0.1 mm and
0.1 mrad on the poses and 0.5 N on the tensions. Every method must give back the
platform within bounds derived from the standard deviations it reports:

* noiseless: within 1e-6 of each parameter's scale (what the filter and the RK4 step leave);
* noisy: within :data:`SIGMAS` reported σ. The σ assume white equation errors; pose noise
  differentiated twice also sits in the regressor, which makes them optimistic by up to
  ×1.7 (rms of error/σ over eight noise seeds, WLS, for the first moments), hence 5 rather
  than the 3 of a white-noise bound;
* a parameter the run cannot identify is reported NaN, never a value.

The fast tests use a random excitation (seeded, inside the dynamic workspace), the slow
one the excitation ``cablesim excite`` designs for the robot, whose errors it also holds
to the table in README.md's order of magnitude.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cablesim import identify, load
from cablesim.analysis.workspace import require_feasible_path
from cablesim.control.laws import make_controller
from cablesim.identification.dynamics import METHODS, nominal_params, parameter_scales
from cablesim.identification.excitation import UNIT_AMPLITUDE, FourierTrajectory, design_excitation
from cablesim.io import datafile
from cablesim.model.parameters import RHO10, is_physical
from cablesim.sim.simulator import simulate

SIGMAS = 5.0
HOME = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
NOISE = {"poses": [1e-4] * 6, "tensions": 0.5}


def random_excitation(robot, seed: int = 2) -> FourierTrajectory:
    """Five harmonics of 0.1 Hz, two periods, a quarter of the designer's unit excursions."""
    rng = np.random.default_rng(seed)
    period, harmonics = 10.0, 5
    orders = np.arange(2, harmonics + 1)
    unit = np.array(UNIT_AMPLITUDE)[:, None] * (2 * math.pi / period) * orders[None, :] / harmonics
    path = FourierTrajectory(HOME, period, 0.25 * rng.normal(size=(6, 4)) * unit,
                             0.25 * rng.normal(size=(6, 4)) * unit, periods=2)
    require_feasible_path(robot, path)
    return path


def recorded_run(cfg, trajectory):
    """(t, q, applied tensions) of the closed loop tracking ``trajectory``."""
    law = make_controller("inverse-dynamics", cfg.robot, cfg.robot.params, cfg.gains)
    result = simulate(cfg.robot, law, trajectory, duration=trajectory.duration)
    return result.times, result.q, result.applied


def check_recovery(cfg, t, q, u, model: str, noisy: bool, seed: int = 0):
    robot = cfg.robot
    truth = nominal_params(robot, RHO10 if model == "rho10" else robot.model)
    scales = parameter_scales(robot, RHO10 if model == "rho10" else robot.model)
    run = datafile.record(t, poses=q, tensions=u, noise=NOISE if noisy else None, seed=seed)
    results = {}
    for method in METHODS:
        result = identify(robot, run.t, run.poses, run.tensions, model=model, method=method)
        known = result.identifiable
        assert np.all(np.isnan(result.params[~known])) and np.all(np.isfinite(result.params[known]))
        error = np.abs(result.params[known] - truth[known])
        bound = SIGMAS * result.std[known] if noisy else 1e-6 * scales[known]
        bad = error > bound
        assert not np.any(bad), (method, [result.names[k] for k in np.flatnonzero(known)[bad]],
                                 error[bad], bound[bad])
        results[method] = result
    physical = results["physical"].solution
    assert is_physical(physical, tolerance=1e-9 * float(np.max(scales)))
    return results


@pytest.fixture(scope="module")
def random_run():
    cfg = load()
    return (cfg, *recorded_run(cfg, random_excitation(cfg.robot)))


@pytest.mark.compiler
@pytest.mark.parametrize("model", ["rho7", "rho10"])
def test_noiseless_closed_loop_run_gives_back_the_platform(random_run, model):
    cfg, t, q, u = random_run
    results = check_recovery(cfg, t, q, u, model, noisy=False)
    assert all(r.rank == r.params.size for r in results.values())


@pytest.mark.compiler
@pytest.mark.parametrize("model", ["rho7", "rho10"])
def test_noisy_closed_loop_run_within_the_reported_deviations(random_run, model):
    cfg, t, q, u = random_run
    results = check_recovery(cfg, t, q, u, model, noisy=True)
    # Weighting by each degree of freedom's residual helps: WLS knows the parameters better.
    assert np.nansum(results["wls"].std / results["ols"].std < 1) >= 0.7 * results["wls"].std.size


@pytest.mark.slow
def test_designed_excitation_identifies_better_within_the_reported_deviations(random_run):
    cfg, t_random, q_random, u_random = random_run
    designed = design_excitation(cfg.robot, 20.0, HOME).trajectory
    t, q, u = recorded_run(cfg, designed)
    check_recovery(cfg, t, q, u, "rho10", noisy=False)
    ours = check_recovery(cfg, t, q, u, "rho10", noisy=True)
    theirs = check_recovery(cfg, t_random, q_random, u_random, "rho10", noisy=True)
    for method in ("wls", "physical"):
        assert ours[method].rank == 10
        # the mass is as well known from either (gravity excites it), the inertia far better
        assert np.all(ours[method].std <= 1.1 * theirs[method].std)
        assert np.all(ours[method].std[4:] < 0.2 * theirs[method].std[4:])
        # the README's table: inertia to a few tenths of a percent, the mass to 1e-4
        assert ours[method].std[0] < 1e-4 * 15.0 and np.all(ours[method].std[4:7] < 5e-3 * 2.0)
