"""The strict reader (cablesim.io.strict): robot files and sweep specs say what is wrong in
the same words, every problem at once, each with its TOML path."""

from __future__ import annotations

import math
import tomllib

import pytest

from cablesim.experiments.spec import SpecError, load_spec
from cablesim.io import robot_file, strict, toml


def robot_problems(**changes: object) -> list[str]:
    """The problems of the default robot with top-level keys changed, and tensions.method."""
    data = tomllib.loads(robot_file.builtin_text("default"))
    data["tensions"]["method"] = changes.pop("method", data["tensions"]["method"])
    with pytest.raises(robot_file.RobotFileError) as info:
        robot_file.loads(toml.toml_text(data | changes))
    return info.value.problems


def spec_problems(tmp_path, text: str) -> list[str]:
    path = tmp_path / "spec.toml"
    path.write_text("runs = 1\n" + text, encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    return info.value.problems


@pytest.mark.parametrize(("robot_change", "robot_problem", "spec_text", "spec_problem"), [
    ({"gravty": 9.81}, "gravty: unknown key at the top level; did you mean 'gravity'?",
     "contrllers = ['adaptive']", "contrllers: unknown key at the top level; did you mean 'controllers'?"),
    ({"gravity": "x"}, "gravity: expected a number, got a string 'x'",
     "dt = 'x'", "dt: expected a number, got a string 'x'"),
    ({"gravity": math.nan}, "gravity must be finite, but has nan",
     "dt = nan", "dt must be finite, but has nan"),
    ({"sensors": 3}, "sensors: expected a table, got an integer 3",
     "vary = 3", "vary: expected a table, got an integer 3"),
    ({"method": 3}, "tensions.method: expected a string, got an integer 3",
     "estimate = 3", "estimate: expected a string, got an integer 3"),
])
def test_robot_files_and_sweep_specs_say_the_same_problem_in_the_same_words(
        tmp_path, robot_change, robot_problem, spec_text, spec_problem):
    assert robot_problem in robot_problems(**robot_change)
    assert spec_problem in spec_problems(tmp_path, spec_text)


def test_both_errors_are_the_strict_readers_with_every_problem_listed(tmp_path):
    assert issubclass(robot_file.RobotFileError, strict.FileProblems)
    assert issubclass(SpecError, strict.FileProblems)
    found = spec_problems(tmp_path, "dt = -1.0\nseed = -3\n[fail_if_above]\nspeed = 1.0\nmax_tension_N = inf")
    assert found == ["seed: expected a whole number in [0, 9223372036854775807], got -3",
                     "dt must be in (0, 1e+09] s, got -1 s",
                     "fail_if_above.speed: unknown key in [fail_if_above]; expected one of "
                     "rms_position_error_m, max_position_error_m, final_position_error_m, "
                     "rms_orientation_error_rad, final_orientation_error_rad, max_tension_N, clamped_steps, "
                     "infeasible_steps, mass_convergence_time_s, mass_convergence_after_change_s",
                     "fail_if_above.max_tension_N must be in (-inf, inf), got inf"]


def test_the_reader_collects_instead_of_stopping():
    read = strict.Reader()
    data = {"n": 2.5, "k": True, "x": "a", "v": [1, 2], "t": {"a": 1, "bb": 2}}
    assert read.integer(data, "n", "n", None, 0, 10) is None
    assert read.integer(data, "k", "k", None, 0, 10) is None  # a boolean is no number
    assert read.integer({}, "m", "m", 4, 0, 10) == 4
    assert read.text(data, "x", "x", strict.REQUIRED, choices=("b", "c")) is None
    assert read.numbers(data, "v", "v", 3, strict.REQUIRED, -math.inf, math.inf) is None
    assert read.table(data, "t", "t", ("a", "b")) == {"a": 1, "bb": 2}
    assert read.number(data, "n", "n", strict.REQUIRED, 0.0, 2.0, unit="m") is None
    assert read.problems == [
        "n: expected a whole number in [0, 10], got 2.5", "k: expected a whole number in [0, 10], got True",
        "x: expected one of b, c, got 'a'", "v: expected a list of 3 numbers, got a list [1, 2]",
        "t.bb: unknown key in [t]; did you mean 'b'?", "n must be in [0, 2] m, got 2.5 m"]
