"""`cablesim sweep`: spec validation, seeding, rows that do not depend on the cluster,
a real LocalCluster, a scheduler and a worker of their own processes, resume after
SIGKILL, and replay. Every cluster listens on 127.0.0.1 only and is torn down."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from cablesim.cli import main
from cablesim.cli import simulate as simulate_command
from cablesim.experiments import spec as specs
from cablesim.experiments import sweep
from cablesim.experiments.spec import SpecError, load_spec, parse_spec

# Draws that finish, fail the limit, stop and are refused: under g = 1000 m/s² the
# platform weighs 15 kN, the cables give at most 6 × 1 kN and it falls through the floor of
# the robot's frame, 1 m below the path (adaptive); the
# gains derived for Slotine-Li at that weight make dt = 1 ms unstable, and simulate refuses.
STUDY = """
robot = "default"
controllers = ["adaptive", "slotine-li"]
runs = 6
seed = 7
duration = 1.0
[vary]
"platform.mass" = { normal = [15.0, 1.0] }
"gravity" = { choice = [9.81, 9.81, 1000.0] }
"cables.0.base_anchor.2" = { uniform = [2.99, 3.01] }
[fail_if_above]
final_position_error_m = 0.003
"""
DASK = Path(sys.executable).parent / "dask"


def deterministic(rows: list[dict]) -> list[dict]:
    """Rows without the one column that says where a run ran; a column a row does not
    have (a diverged run's metrics) is null in the table."""
    return [{k: v for k, v in row.items() if k not in ("wall_time_s", "replay") and v is not None}
            for row in rows]


def write_spec(folder: Path, text: str = STUDY, name: str = "study.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def spec_of(text: str, tmp_path: Path) -> specs.SweepSpec:
    return load_spec(write_spec(tmp_path, text))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The study spec and its rows computed here, in one process, one run at a time."""
    folder = tmp_path_factory.mktemp("study")
    spec = load_spec(write_spec(folder))
    rows = [sweep.run_row(spec, k) for k in range(spec.total_runs)]
    return folder, spec, rows


# ------------------------------------------------------------------------- the spec
V = "[vary]\n"  # the table of varied fields
N = "= { normal = [1.0, 0.1] }"  # a distribution that is fine
VX = "controllers = ['x']\n[variants.x]\n"  # a variant x, its fields to follow
V_SIGMA = ("controllers = ['slotine-li', 'sl+sigma']\n[variants.'sl+sigma']\nlaw = 'slotine-li'\n"
           "set = { 'control.adaptation.modification' = 'sigma', 'control.adaptation.sigma' = 0.1 }\n")


@pytest.mark.parametrize("text, expected", [
    ("contrllers = ['adaptive']", "contrllers: unknown key at the top level; did you mean 'controllers'?"),
    ("controllers = ['adaptiv']", "unknown controller 'adaptiv'; did you mean 'adaptive'?"),
    ("controllers = ['adaptive', 'adaptive']", "each controller once"),
    ("estimate = 'table3'", "estimate: expected one of table1, table2"),
    ("runs = 0", "runs: expected a whole number"),
    ("seed = -1", "seed: expected a whole number"),
    ("dt = 0.003", "must divide the duration"),
    ("robot = 'nowhere.toml'", "not a readable robot file, nor a built-in robot"),
    (V + "'control.kpp' " + N, "control.kpp: unknown key in [control]; did you mean 'kp'?"),
    (V + "'platform.mas' " + N, "platform.mas: unknown key in [platform]; did you mean 'mass'?"),
    (V + "'cables.7.base_anchor.0' " + N, "cables has 6 entries (0 to 5), not 7"),
    (V + "'platform.inertia' " + N, "vary one of its numbers, e.g. platform.inertia.xx"),
    (V + "'control.kp' " + N, "vary one entry, e.g. control.kp.0"),
    (V + "'platform.0' " + N, "platform is a table, not a list"),
    (V + "'platform.mass.x' " + N, "platform.mass is a number, it has no field x"),
    (V + "'platform..mass' " + N, "names and list numbers joined by dots"),
    (V + "'platform.mass' = { normal = [15.0, -2.0] }", "deviation of a normal distribution must be ≥ 0"),
    (V + "'platform.mass' = { uniform = [16.0, 14.0] }", "needs low ≤ high, got low = 16.0 > high = 14.0"),
    (V + "'platform.mass' = { unifrom = [14.0, 16.0] }", "did you mean 'uniform'?"),
    (V + "'platform.mass' = { normal = [15.0] }", "normal takes [mean, standard deviation]"),
    (V + "'platform.mass' = { normal = [15.0, 1.0], uniform = [1.0, 2.0] }", "one distribution"),
    (V + "'platform.mass' = { choice = [] }", "choice takes"),
    (V + "'control.kp.0' = { normal = [100.0, 1.0], also = ['control.kp.9'] }", "control.kp has 6 entries"),
    (V + "'control.kp.0' = { normal = [100.0, 1.0], also = 'control.kp.1' }", "also: expected a list"),
    (V + "'control.kp.0' = { normal = [100.0, 1.0], also = ['control.kp[0]'] }", "is varied twice"),
    (V + "'platform.mass' = { uniform = [-2.0, -1.0] }", "invalid robot; draw 0: platform.mass"),
    ("[fail_if_above]\nfinal_position_eror_m = 0.01", "did you mean 'final_position_error_m'?"),
    ("[set]\n'platform.mass' = -1.0", "robot with [set]: platform.mass"),
    ("[set]\n'cables.9.base_anchor' = [0.0, 0.0, 3.0]", "set.\"cables.9.base_anchor\": cables has 6 entries"),
    ("[set]\n'platform.mass' = 20.0\n[vary]\n'platform.mass.x' " + N, "platform.mass is a number"),
    (VX + "law = 'slotine-lee'\nset = { 'control.kp.0' = 1.0 }", "variants.\"x\".law: expected one of"),
    ("controllers = ['slotine-li']\n[variants.slotine-li]\nlaw = 'slotine-li'\nset = { 'control.kp.0' = 1 }",
     "'slotine-li' is a law's name; a variant needs its own"),
    (VX + "set = { 'control.kp.0' = 1.0 }", "variants.\"x\".law: missing"),
    (VX + "law = 'slotine-li'", "variants.\"x\".set: a variant sets at least one field"),
    (VX + "law = 'slotine-li'\nsett = { 'control.kp.0' = 1.0 }", "did you mean 'set'?"),
    (VX + "law = 'slotine-li'\nset = { 'control.adaptation.sigma' = -1.0 }",
     "variants.\"x\": control.adaptation.sigma"),
    (VX + "law = 'slotine-li'\nset = { 'control.kpp.0' = 1.0 }", "variants.\"x\".set.\"control.kpp.0\": "),
    ("controllers = ['slotine-li', 'z']", "unknown controller 'z'"),
    (V_SIGMA + "[vary]\n'control.adaptation.sigma' " + N, "is also in the set of variant 'sl+sigma'"),
    ("controllers = ['mpc']", "controllers: mpc: the mpc law solves a QP each control period"),
    ("controllers = ['x']\n[variants.x]\nlaw = 'mpc'\nset = { 'control.rate_hz' = 1000.0, "
     "'control.observer.bandwidth_hz' = 2.0 }", "controllers: x: the mpc law takes no disturbance observer"),
    ("controllers = ['pid']", "controllers: pid: the pid law commands wound lengths"),
])
def test_every_spec_error_names_its_field(tmp_path, text, expected):
    header = "".join(line for key, line in [("runs", "runs = 5\n"), ("dt", "duration = 0.1\n")]
                     if not text.startswith(key))
    with pytest.raises(SpecError) as caught:
        spec_of(header + text, tmp_path)
    assert expected in str(caught.value)


def test_a_draw_outside_the_fields_range_is_reported_before_any_run(tmp_path):
    # N(1, 2) kg: about 30 % of the draws are no mass at all.
    with pytest.raises(SpecError) as caught:
        spec_of("runs = 40\n[vary]\n'platform.mass' = { normal = [1.0, 2.0] }", tmp_path)
    message = str(caught.value)
    assert "makes an invalid robot: platform.mass" in message and "draws are invalid in all" in message
    bad = [int(line.split("draw ")[1].split(" ")[0]) for line in message.splitlines() if "- draw " in line]
    for draw in bad:  # the draws named are the ones that are invalid
        value = specs.Variation("platform.mass", "normal", (1.0, 2.0)).draw(0, draw)
        assert value <= 0


def test_all_problems_at_once(tmp_path):
    with pytest.raises(SpecError) as caught:
        spec_of("runs = -3\nestimate = 'x'\n[vary]\n'platform.mass' = { normal = [1.0, -1.0] }", tmp_path)
    assert len(caught.value.problems) == 3


def test_a_draw_depends_on_the_seed_the_draw_and_the_field_alone(tmp_path):
    one = spec_of("runs = 50\n[vary]\n'platform.mass' = { uniform = [14.0, 16.0] }", tmp_path)
    two = spec_of("runs = 80\nseed = 0\n[vary]\n'gravity' = { normal = [9.81, 0.01] }\n"
                  "'platform.mass' = { uniform = [14.0, 16.0] }", tmp_path)
    masses = [one.values(d)["platform.mass"] for d in range(50)]
    assert masses == [two.values(d)["platform.mass"] for d in range(50)]
    assert len(set(masses)) == 50 and 14.0 <= min(masses) and max(masses) <= 16.0
    other_seed = spec_of("seed = 1\n[vary]\n'platform.mass' = { uniform = [14.0, 16.0] }", tmp_path)
    assert other_seed.values(0) != one.values(0)


def test_set_fixes_fields_of_every_draw(tmp_path):
    spec = spec_of("runs = 2\n[set]\nname = 'heavier'\n'platform.mass' = 20.0\n'control.kp' = [50.0, 50.0, "
                   "50.0, 60.0, 60.0, 60.0]\n[vary]\n'control.kp.2' = { uniform = [40.0, 45.0] }", tmp_path)
    base = spec.base_config()
    assert (base.robot.name, base.robot.params[0]) == ("heavier", 20.0)
    for draw in range(2):
        cfg = spec.config(draw)
        assert cfg.robot.params[0] == 20.0
        assert cfg.gains.kp.tolist() == [50.0, 50.0, spec.values(draw)["control.kp.2"], 60.0, 60.0, 60.0]
    assert spec.describe()["set"]["platform.mass"] == 20.0
    assert spec.digest() != spec_of("runs = 2\n[vary]\n'control.kp.2' = { uniform = [40.0, 45.0] }",
                                    tmp_path).digest()


def test_a_draw_is_its_data_read_as_the_robot_file_of_it_would_be(tmp_path):
    """Draws are read from the spec's data, not written out as TOML and read again: the
    same robot as the text of that data gives, and the data every draw starts from stays."""
    import copy

    from cablesim.io import robot_file, toml

    spec = spec_of("runs = 4\n[set]\n'sensors.kind' = 'pose'\n[vary]\n"
                   "'platform.mass' = { lognormal = [2.7, 0.1] }\n'gravity' = { choice = [9, 9.81] }\n"
                   "'sensors.pose_noise_std.0' = { uniform = [0, 1e-3] }", tmp_path)
    before = copy.deepcopy(spec.robot_data)
    for draw in range(4):
        data = spec.robot_file(draw)
        assert spec.config(draw) == robot_file.loads(toml.toml_text(data))
        assert spec.robot_file(draw) == data
    assert spec.robot_data == before
    assert spec.base_config() == robot_file.loads(toml.toml_text(spec.robot_data))


def test_a_set_value_no_robot_file_field_can_hold_is_named(tmp_path):
    # a TOML date: no robot-file field is one (the text round trip raised TypeError here)
    with pytest.raises(SpecError) as caught:
        spec_of("runs = 1\n[set]\nname = 1979-05-27\n'platform.mass' = 1979-05-27T07:32:00", tmp_path)
    assert caught.value.problems == [
        "robot with [set]: name: expected a string, got date datetime.date(1979, 5, 27)",
        "robot with [set]: platform.mass: expected a number, got datetime "
        "datetime.datetime(1979, 5, 27, 7, 32)"]


def test_also_sets_more_fields_to_the_same_value(tmp_path):
    spec = spec_of("runs = 3\n[vary]\n'control.kp.0' = { uniform = [50.0, 150.0], "
                   "also = ['control.kp.1', 'control.kp[5]'] }", tmp_path)
    for draw in range(3):
        kp = spec.robot_file(draw)["control"]["kp"]
        value = spec.values(draw)["control.kp.0"]
        assert kp == [value, value, 100.0, 100.0, 100.0, value] and 50.0 <= value <= 150.0
        assert np.array_equal(spec.config(draw).gains.kp, kp)


def test_distributions_draw_what_they_say():
    n = 4000
    draws = {name: np.array([specs.Variation("x", name, p).draw(3, d) for d in range(n)])
             for name, p in [("normal", (2.0, 0.5)), ("uniform", (1.0, 3.0)), ("lognormal", (0.0, 0.25)),
                             ("choice", (1.0, 2.0, 5.0))]}
    assert abs(draws["normal"].mean() - 2.0) < 4 * 0.5 / np.sqrt(n)
    assert abs(draws["normal"].std() - 0.5) < 0.03
    assert draws["uniform"].min() >= 1.0 and draws["uniform"].max() <= 3.0
    assert abs(draws["uniform"].mean() - 2.0) < 4 * (2 / np.sqrt(12)) / np.sqrt(n)
    assert abs(np.log(draws["lognormal"]).std() - 0.25) < 0.015
    assert set(draws["choice"]) == {1.0, 2.0, 5.0}


def test_estimate_choices_are_those_of_simulate():
    assert specs.ESTIMATES == simulate_command.ESTIMATES


# -------------------------------------------------------------------------- the runs
@pytest.mark.compiler
def test_rows_of_a_study(study):
    _, spec, rows = study
    assert [row["run"] for row in rows] == list(range(12))
    statuses = {row["status"] for row in rows}
    assert statuses == {"ok", "failed", "stopped", "error"}, statuses
    for row in rows:
        assert (row["draw"], row["controller"]) == spec.run(row["run"])
        assert row["platform.mass"] == spec.values(row["draw"])["platform.mass"]
        if row["status"] in ("stopped", "error"):
            assert row["gravity"] == 1000.0
        if row["status"] == "error":
            assert row.get("final_position_error_m") is None
        if row["status"] == "stopped":
            assert row["cause"] == "the platform left the robot's frame"
            # Falling the 1 m to the floor at g at most, and at least at g − 6 kN / m; the
            # first sample below it at most a step later.
            slowest = 1000.0 - 6 * 1000.0 / row["platform.mass"]
            assert np.sqrt(2 / 1000.0) <= row["failure_time_s"] <= np.sqrt(2 / slowest) + 1e-3
            assert row["duration_s"] == row["failure_time_s"]  # its statistics end there
        elif row["status"] == "error":
            assert row["controller"] == "slotine-li" and "too long for RK4" in row["cause"]
        else:
            assert row["gravity"] == 9.81
            failed = row["final_position_error_m"] > 0.003
            assert row["status"] == ("failed" if failed else "ok")
            assert ("final_position_error_m = " in row["cause"]) == failed
    # The controllers of one draw share its values.
    for a, b in zip(rows[::2], rows[1::2], strict=True):
        assert [a[v.path] for v in spec.vary] == [b[v.path] for v in spec.vary]


def test_rows_do_not_depend_on_batches_or_order(study):
    _, spec, rows = study
    reordered = sweep.run_batch(spec, [7, 3, 11, 0])[0] + sweep.run_batch(spec, [1, 2])[0]
    by_run = {row["run"]: row for row in deterministic(rows)}
    assert deterministic(reordered) == [by_run[k] for k in (7, 3, 11, 0, 1, 2)]


def test_mass_convergence_time():
    times = np.arange(6) * 0.5
    assert sweep.run_metrics(times, np.array([1, 5, 9.4, 10.4, 9.6, 10.1]), 10.0) == \
        {"mass_convergence_time_s": 1.5, "mass_convergence_after_change_s": 1.5}
    assert sweep.run_metrics(times, np.full(6, 10.0), 10.0) == \
        {"mass_convergence_time_s": 0.0, "mass_convergence_after_change_s": 0.0}
    assert sweep.run_metrics(times, np.array([10, 10, 10, 10, 10, 9]), 10.0) == \
        {"mass_convergence_time_s": None, "mass_convergence_after_change_s": None}


def test_mass_convergence_is_also_counted_from_the_last_payload():
    """A payload of 5 kg at t = 1 s (sample 2): m̂ reaches the new 15 kg within 5 % at t =
    2 s, 1 s after the pickup; an estimate already within 5 % of the new mass took 0 s."""
    times = np.arange(8) * 0.5
    mass = np.array([10, 10, 15, 15, 15, 15, 15, 15.0])
    assert sweep.run_metrics(times, np.array([10, 10, 10, 12, 14.5, 15, 15, 15.0]), mass) == \
        {"mass_convergence_time_s": 2.0, "mass_convergence_after_change_s": 1.0}
    assert sweep.run_metrics(times, np.full(8, 14.5), mass) == \
        {"mass_convergence_time_s": 1.0, "mass_convergence_after_change_s": 0.0}


def test_the_sweep_table_says_what_its_convergence_column_is(study):
    from cablesim.cli.sweep import table

    _, spec, rows = study
    result = sweep.SweepResult(spec, rows, adopted=0)
    summary = sweep.summarise(result)
    text = table(summary)
    assert "m̂ conv.* (s)" in text and "converged" in text
    assert ("* m̂ conv.: the median, over the converged runs only (`converged`: of the runs that finished), "
            "of the time m̂ took to stay within 5 % of the plant's mass, counted from the last payload "
            "event (from t = 0 without one)") in text
    for name, c in summary["controllers"].items():
        line = next(row for row in text.splitlines() if row.startswith(name))
        assert f"{c['mass_converged']}/{c['mass_finished']}" in line
        finished = [r for r in rows if r["controller"] == name and r["status"] in ("ok", "failed")]
        assert c["mass_finished"] == len(finished)
        assert c["mass_converged"] == sum(r["mass_convergence_time_s"] is not None for r in finished)


def test_the_plants_mass_has_its_payloads_from_their_step(tmp_path):
    spec = spec_of("runs = 1\nduration = 1.0\n[set]\nevents = [{ kind = 'payload-attach', time = 0.3, "
                   "mass = 4.0 }]", tmp_path)
    times = np.arange(1001) * 1e-3  # 0.3 s is step 300, though 0.3 / 1e-3 = 299.99999999999994
    mass = sweep.plant_mass(spec.config(0).plant, times)
    assert np.all(mass[:300] == 15.0) and np.all(mass[300:] == 19.0)


def test_batches_keep_scheduling_small():
    assert sweep.batch_size(2000, 2) == sweep.MAX_BATCH
    assert sweep.batch_size(40, 2) == 2
    assert sweep.batch_size(3, 8) == 1


def test_an_unreachable_scheduler_is_an_error_before_any_run(tmp_path, capsys):
    spec = write_spec(tmp_path)
    with socket.socket() as probe:  # a port that nothing listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    for address, expected in [(f"tcp://127.0.0.1:{port}", "cannot reach a Dask scheduler at"),
                              ("tcp://127.0.0.1", "expected tcp://HOST:PORT")]:
        start = time.perf_counter()
        assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--scheduler", address]) == 2
        assert expected in capsys.readouterr().err
        assert time.perf_counter() - start < 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]


def test_workers_and_scheduler_exclude_each_other(tmp_path, capsys):
    spec = write_spec(tmp_path)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "2",
                 "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err


# ------------------------------------------------------------------------ on Dask
@pytest.fixture(scope="module")
def two_workers(study):
    """The study swept by the command line on a LocalCluster of two worker processes."""
    folder, _, _ = study
    out = folder / "swept"
    assert main(["sweep", str(folder / "study.toml"), "--out", str(out), "--workers", "2"]) == 0
    return out


@pytest.mark.compiler
@pytest.mark.slow  # about 5 s or more; held by make test-all
def test_a_local_cluster_of_two_workers_gives_the_same_rows(study, two_workers):
    _, spec, rows = study
    table = pq.read_table(two_workers / "rows.parquet").to_pylist()
    assert deterministic(table) == deterministic(rows)
    assert [row["replay"] for row in table] == [sweep.replay_command(spec, k) for k in range(12)]
    summary = json.loads((two_workers / "summary.json").read_text())
    assert summary["timing"]["workers"] == 2
    assert summary["runs"] == {"total": 12, "adopted": 0, "computed": 12}
    for name in spec.controllers:
        mine = [r for r in rows if r["controller"] == name]
        finished = [r["final_position_error_m"] for r in mine if r.get("final_position_error_m") is not None]
        c = summary["controllers"][name]
        assert c["quantiles"]["final_position_error_m"]["median"] == pytest.approx(np.median(finished))
        assert c["failed"] == sum(r["status"] != "ok" for r in mine)
    assert {f["run"] for f in summary["failed_runs"]} == {r["run"] for r in rows if r["status"] != "ok"}
    for name in ("distributions", "failures", "sensitivity"):
        assert (two_workers / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    assert not list(two_workers.parent.glob(".swept.*"))  # no staging, no checkpoint left


def test_one_worker_gives_the_same_rows(study, tmp_path):
    folder, spec, rows = study
    result = sweep.run_sweep(spec, tmp_path / "one", workers=1)
    assert result.timing.workers == 1
    assert deterministic(result.rows) == deterministic(rows)


@pytest.mark.compiler
def test_a_finished_sweep_is_not_run_again_and_more_runs_keep_the_done_ones(study, two_workers, tmp_path):
    folder, spec, rows = study
    again = sweep.run_sweep(spec, two_workers)
    assert (again.adopted, again.computed) == (12, 0)
    fewer = parse_spec({**_toml(folder / "study.toml"), "runs": 4}, "fewer", folder)
    assert fewer.digest() == spec.digest()
    result = sweep.run_sweep(fewer, two_workers)
    assert (result.adopted, result.computed) == (8, 0)
    assert deterministic(result.rows) == deterministic(rows[:8])
    more = parse_spec({**_toml(folder / "study.toml"), "runs": 7}, "more", folder)
    result = sweep.run_sweep(more, two_workers, workers=1)
    assert (result.adopted, result.computed) == (12, 2)
    assert deterministic(result.rows[:12]) == deterministic(rows)
    assert deterministic(result.rows[12:]) == deterministic([sweep.run_row(more, k) for k in (12, 13)])


def _toml(path: Path) -> dict:
    import tomllib

    return tomllib.loads(path.read_text())


@pytest.mark.compiler
def test_replay_writes_a_simulate_folder_whose_summary_is_the_row(study, two_workers, tmp_path, capsys):
    folder, spec, rows = study
    table = pq.read_table(two_workers / "rows.parquet").to_pylist()
    k = next(row["run"] for row in table if row["status"] == "failed")
    out = tmp_path / "replay"
    assert main(["sweep", str(folder / "study.toml"), "--replay", str(k), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    (scenario,) = summary["scenarios"].values()
    row = table[k]
    for key, value in scenario.items():
        if key != "wall_time_s":
            assert row[key] == value, key
    assert summary["sweep_run"]["mass_convergence_time_s"] == row["mass_convergence_time_s"]
    assert summary["sweep_run"]["values"] == {v.path: row[v.path] for v in spec.vary}
    # The draw's robot file runs the same with the plain simulate command.
    plain = tmp_path / "plain"
    assert main(["simulate", "--robot", str(out / "robot.toml"), "--controller", row["controller"],
                 "--duration", "1", "--seed", str(row["seed"]), "--out", str(plain)]) == 0
    (again,) = json.loads((plain / "summary.json").read_text())["scenarios"].values()
    assert {k: v for k, v in again.items() if k != "wall_time_s"} == \
        {k: v for k, v in scenario.items() if k != "wall_time_s"}
    stopped = next(row for row in table if row["status"] == "stopped")
    capsys.readouterr()
    assert main(["sweep", str(folder / "study.toml"), "--replay", str(stopped["run"]),
                 "--out", str(tmp_path / "fell")]) == 1
    cause = f"stopped at t = {stopped['failure_time_s']:.3f} s (left-frame): {stopped['cause']}"
    assert cause in capsys.readouterr().err
    with np.load(next((tmp_path / "fell").glob("*.npz"))) as data:  # the run up to the floor
        assert data["q"][-1, 2] < 0.0 <= data["q"][-2, 2]
    assert main(["sweep", str(folder / "study.toml"), "--replay", "12", "--out", str(tmp_path / "x")]) == 2


@pytest.fixture
def scheduler(tmp_path):
    """`dask scheduler` and one `dask worker`, each its own process on 127.0.0.1."""
    address_file = tmp_path / "scheduler.json"
    processes = []
    try:
        processes.append(subprocess.Popen(
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(address_file)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        deadline = time.monotonic() + 60
        while not address_file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        address = json.loads(address_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        processes.append(subprocess.Popen(
            [str(DASK), "worker", address, "--host", "127.0.0.1", "--nworkers", "1", "--nthreads", "1",
             "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True, cwd=tmp_path))
        yield address
    finally:
        for process in reversed(processes):
            os.killpg(process.pid, signal.SIGTERM)
        for process in processes:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


@pytest.mark.compiler
def test_a_scheduler_and_a_worker_of_their_own(study, scheduler, tmp_path):
    folder, _, rows = study
    out = tmp_path / "remote"
    assert main(["sweep", str(folder / "study.toml"), "--out", str(out), "--scheduler", scheduler]) == 0
    assert deterministic(pq.read_table(out / "rows.parquet").to_pylist()) == deterministic(rows)
    assert json.loads((out / "summary.json").read_text())["timing"]["workers"] == 1


RESUMABLE = """
controllers = ["adaptive", "slotine-li"]
runs = 12
seed = 3
duration = 3.0
[vary]
"platform.mass" = { uniform = [12.0, 18.0] }
"""


@pytest.mark.slow  # starts, kills and resumes a sweep (about 6 s)
def test_a_killed_sweep_resumes_without_redoing_finished_runs(tmp_path):
    spec_path = write_spec(tmp_path, RESUMABLE)
    spec = load_spec(spec_path)
    out = tmp_path / "out"
    checkpoint = sweep.Checkpoint(out, spec.digest()).folder
    log = tmp_path / "killed.log"
    with log.open("w") as stderr:
        killed = subprocess.Popen([sys.executable, "-m", "cablesim", "sweep", str(spec_path), "--out",
                                   str(out), "--workers", "1"], cwd=tmp_path, start_new_session=True,
                                  stdout=subprocess.DEVNULL, stderr=stderr)
    try:
        deadline = time.monotonic() + 120
        while not list(checkpoint.glob("batch-*.json")) and time.monotonic() < deadline:
            assert killed.poll() is None, log.read_text()
            time.sleep(0.02)
    finally:
        os.killpg(killed.pid, signal.SIGKILL)  # the sweep and its cluster, as a power cut would
        killed.wait()
    assert not out.exists()  # nothing half-written
    done = len(sweep.Checkpoint(out, spec.digest()).rows())
    assert 0 < done < spec.total_runs
    assert main(["sweep", str(spec_path), "--out", str(out), "--workers", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    runs = summary["runs"]
    assert runs["adopted"] >= done and runs["computed"] == spec.total_runs - runs["adopted"]
    expected = [sweep.run_row(spec, k) for k in range(spec.total_runs)]
    assert deterministic(pq.read_table(out / "rows.parquet").to_pylist()) == deterministic(expected)
    assert not checkpoint.exists()


def test_two_sweeps_of_one_spec_do_not_write_one_checkpoint(study, tmp_path):
    _, spec, _ = study
    with sweep.Checkpoint(tmp_path / "out", spec.digest()) as held:
        with pytest.raises(ValueError, match="another sweep of this spec is writing"), \
                sweep.Checkpoint(tmp_path / "out", spec.digest()):
            pass
        held.add([{"run": 3}])
    with sweep.Checkpoint(tmp_path / "out", spec.digest()) as again:  # free once the first is done
        assert again.rows() == [{"run": 3}]
        (again.folder / "batch-000000004-cut.json").write_text('[{"run": 4, "sta')  # a machine crash
        assert again.rows() == [{"run": 3}]


@pytest.mark.slow  # two studies' draws (about 6 s)
def test_the_centre_of_mass_study_adapts_the_parameters_its_spec_says():
    """examples/center_of_mass: the same draws in both specs; the 7-parameter spec's laws
    adapt 7 parameters of a model balanced at the reference point, the other's all 10."""
    folder = Path(__file__).resolve().parents[2] / "examples" / "center_of_mass"
    seven, ten = load_spec(folder / "adapt7.toml"), load_spec(folder / "adapt10.toml")
    rows7, _ = sweep.run_batch(seven, [0, 1])
    rows10, _ = sweep.run_batch(ten, [0, 1])
    for row7, row10 in zip(rows7, rows10, strict=True):
        assert [row7[f"platform.center_of_mass.{k}"] for k in range(3)] == \
            [row10[f"platform.center_of_mass.{k}"] for k in range(3)]
        assert len(row7["final_params"]) == 7 and len(row10["final_params"]) == 10


def test_a_field_both_set_and_varied_is_refused(tmp_path):
    with pytest.raises(SpecError) as info:
        spec_of("runs = 2\n[set]\n'platform.mass' = 20.0\n[vary]\n"
                "'platform.mass' = { uniform = [14.0, 16.0] }", tmp_path)
    assert info.value.problems == [
        'vary."platform.mass": platform.mass is also in [set] (platform.mass = 20.0): a field is either set '
        "for every draw or varied, not both"]


def test_a_spec_that_varies_nothing_is_refused_unless_its_noise_differs(tmp_path):
    with pytest.raises(SpecError) as info:
        spec_of("controllers = ['adaptive', 'slotine-li']", tmp_path)  # 100 draws of one robot
    (problem,) = info.value.problems
    assert problem.startswith("vary: nothing is varied and the robot's sensors have no noise, so the 100 "
                              "draws (× 2 controllers) would all be the same run")
    assert spec_of("runs = 1", tmp_path).runs == 1
    noisy = ("runs = 3\n[set]\n'sensors.kind' = 'pose'\n"
             "'sensors.pose_noise_std' = [1e-4, 1e-4, 1e-4, 0, 0, 0]\n'control.rate_hz' = 1000.0")
    spec = spec_of(noisy, tmp_path)  # each draw its own noise seed: a study of the noise
    assert len({spec.noise_seed(d) for d in range(3)}) == 3


def test_a_large_sweep_checks_its_first_draws_up_front_with_progress_and_the_rest_as_they_run(
        tmp_path, monkeypatch):
    checked = []
    monkeypatch.setattr(specs.SweepSpec, "config", lambda self, draw, controller=None: checked.append(draw))
    told: list[float] = []
    text = "runs = 10000000\n[vary]\n'platform.mass' " + N.replace("1.0", "15.0")
    spec = load_spec(write_spec(tmp_path, text), progress=told.append)
    assert spec.runs == 10_000_000 and checked == list(range(specs.CHECKED_DRAWS))
    assert told[-1] == 1.0 and len(told) >= 100 and told == sorted(told)
    monkeypatch.undo()
    # Draw 34 of seed 2 has a negative mass: beyond the draws checked up front it is a row
    # with the reader's problem, within them the spec is refused.
    text = "runs = 40\nseed = 2\n[vary]\n'platform.mass' = { normal = [15.0, 10.0] }"
    monkeypatch.setattr(specs, "CHECKED_DRAWS", 20)
    spec = spec_of(text, tmp_path)
    row = sweep.run_row(spec, 34)  # draw 34, the one controller
    assert row["status"] == "error" and "platform.mass must be in (0, 1e+09] kg" in row["cause"]
    monkeypatch.setattr(specs, "CHECKED_DRAWS", 40)
    with pytest.raises(SpecError, match=r"draw 34 \(platform.mass = -"):
        spec_of(text, tmp_path)


def test_a_sweep_whose_runs_end_before_an_event_or_a_sample_is_refused(tmp_path):
    with pytest.raises(SpecError) as info:
        spec_of("runs = 1\nduration = 1.0\n[set]\n"
                "events = [{ kind = 'payload-attach', time = 5.0, mass = 4.0 }]", tmp_path)
    assert info.value.problems == [
        "duration: 1 s, but the payload pickup at t = 5 s comes after it: every run would end before it "
        "happens; lengthen the duration or move the event"]
    with pytest.raises(SpecError, match="duration: 1 s is not longer than sensors.latency_s = 1 s"):
        spec_of("runs = 1\nduration = 1.0\n[set]\n'sensors.kind' = 'pose'\n'sensors.latency_s' = 1.0",
                tmp_path)


def test_a_trajectory_file_resolves_beside_the_robot_file_that_names_it(tmp_path, monkeypatch):
    """As simulate reads it: the spec's robot file names its trajectory file relative to
    itself, whatever folder the sweep is run from."""
    from tests.io.test_bad_input_io import robot_with_trajectory_file, trajectory_csv

    (tmp_path / "robots" / "exc").mkdir(parents=True)
    trajectory_csv(tmp_path / "robots" / "exc" / "excitation.csv")
    robot_with_trajectory_file(tmp_path / "robots")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    spec = spec_of('robot = "robots/my.toml"\nruns = 2\n[vary]\n"platform.mass" = { uniform = [14, 16] }',
                   tmp_path)
    assert spec.base_config().trajectory.source == str(tmp_path / "robots" / "exc" / "excitation.csv")
    assert spec.config(1).trajectory.duration == pytest.approx(1.0)


def test_a_variant_runs_its_law_with_its_fields_on_the_same_draws(tmp_path):
    """A variant is its law with its own fields set over [set]: its runs are those of the
    law on a robot file that has those fields, draw for draw, with the same noise."""
    spec = spec_of("""
robot = "default"
runs = 2
seed = 5
duration = 0.2
""" + V_SIGMA + """
[set]
"sensors.kind" = "pose"
"sensors.pose_noise_std" = [0.0005, 0.0005, 0.0005, 0.0, 0.0, 0.0]
[vary]
"platform.mass" = { uniform = [14.0, 16.0] }
""", tmp_path)
    assert spec.controllers == ("slotine-li", "sl+sigma") and spec.law("sl+sigma") == "slotine-li"
    plain = spec.robot_file(1)
    with_sigma = spec.robot_file(1, "sl+sigma")
    assert with_sigma["platform"]["mass"] == plain["platform"]["mass"]  # the same draw
    assert with_sigma["control"]["adaptation"] == {"modification": "sigma", "sigma": 0.1}
    assert "adaptation" not in plain.get("control", {})
    # The variant's row is the law's run on a robot file with the fields written into it.
    written = dict(spec.robot_data, control=dict(spec.robot_data.get("control", {}),
                                                 adaptation={"modification": "sigma", "sigma": 0.1}))
    by_hand = spec_of("""
robot = "by_hand.toml"
controllers = ["slotine-li"]
runs = 2
seed = 5
duration = 0.2
[vary]
"platform.mass" = { uniform = [14.0, 16.0] }
""", _robot_file(tmp_path, written))
    row = deterministic([sweep.run_row(spec, 3)])[0]
    expected = deterministic([sweep.run_row(by_hand, 1)])[0]
    assert row["controller"] == "sl+sigma" and row["status"] == "ok"
    assert {k: v for k, v in row.items() if k not in ("run", "controller")} == \
        {k: v for k, v in expected.items() if k not in ("run", "controller")}
    law_alone = deterministic([sweep.run_row(spec, 2)])[0]
    assert row["final_position_error_m"] != law_alone["final_position_error_m"]
    assert spec.describe()["controllers"][1] == {"name": "sl+sigma", "law": "slotine-li",
                                                 "set": {"control.adaptation.modification": "sigma",
                                                         "control.adaptation.sigma": 0.1}}


def _robot_file(folder: Path, data: dict) -> Path:
    """A robot file of ``data`` in ``folder``, which is returned for the spec beside it."""
    from cablesim.io import toml

    (folder / "by_hand.toml").write_text(toml.toml_text(data))
    return folder
