"""Data files: round trip, and every malformed file named by line and column."""

import numpy as np
import pytest

from cablesim.io.datafile import DataFileError, Run, format_run, read_run, record, write_run


def write(tmp_path, text, name="run.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trip_is_bit_exact_for_every_group(tmp_path, rng):
    run = Run(t=np.cumsum(rng.uniform(0.001, 0.1, 50)), poses=rng.normal(size=(50, 6)),
              tensions=rng.uniform(0, 100, (50, 8)), lengths=rng.uniform(1, 3, (50, 8)))
    back = read_run(write_run(tmp_path / "sub" / "run.csv", run, comments=["robot: suspended8"]),
                    n_cables=8)
    for name in ("t", "poses", "tensions", "lengths"):
        np.testing.assert_array_equal(getattr(back, name), getattr(run, name))
    assert (tmp_path / "sub" / "run.csv").read_text().startswith("# robot: suspended8\nt,x,y,z,")


def test_any_subset_after_t_in_any_order(tmp_path):
    path = write(tmp_path, "# lengths only, shuffled\n\nt, l2,l1\n0,2.5,1.5\n1,2.25,1.25\n")
    run = read_run(path, require=["lengths"])
    assert run.poses is None and run.tensions is None and run.n_cables == 2
    np.testing.assert_array_equal(run.lengths, [[1.5, 2.5], [1.25, 2.25]])
    only_time = read_run(write(tmp_path, "t\n0\n1\n", "t.csv"))
    assert only_time.n_cables is None and only_time.n_samples == 2


def test_a_spreadsheet_byte_order_mark_is_not_part_of_the_first_name(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes("t,l1\n0,1.0\n".encode("utf-8-sig"))
    assert read_run(path).lengths.shape == (1, 1)


@pytest.mark.parametrize(
    ("text", "line", "column", "message"),
    [
        ("t,x,y,z,theta1,theta2\n0,0,0,0,0,0\n", 1, "theta3", "needs all six"),
        ("x,t\n0,0\n", 1, None, "first column must be 't'"),
        ("t,l1,l3\n0,1,1\n", 1, "l2", "without gaps"),
        ("t,l1,l1\n0,1,1\n", 1, "l1", "twice"),
        ("t,q1\n0,1\n", 1, "q1", "not a column of the layout"),
        ("t,u1,u2,l1\n0,1,1,1\n", 1, None, "tensions have 2 columns and lengths 1"),
        ("# c\nt,l1,l2\n0,1,2\n1,abc,2\n", 4, "l1", "'abc' is not a finite number"),
        ("t,l1\n0,1\n1,nan\n", 3, "l1", "'nan' is not a finite number"),
        ("t,l1\n0,1\n1,\n", 3, "l1", "'' is not a finite number"),
        ("t,l1\n0,1\n1,3_7.5\n", 3, "l1", "'3_7.5' is not a finite number \\(digits may not be grouped"),
        ("t,l1\n0,1\n1,١٢\n", 3, "l1", "is not a finite number"),
        ("t,l1\n0,1\n1,1e300\n", 3, "l1", r"1e\+300 is beyond the ±1e\+06 m of any run"),
        ("t,u1\n0,1\n1,-2e15\n", 3, "u1", r"beyond the ±1e\+15 N"),
        ("t,l1\n0,1\n1,2,3\n", 3, None, "has 3 fields, the header has 2"),
        ("t,l1\n0.3,1\n0.2,1\n", 3, "t", "does not come after"),
        ("t,l1\n", None, None, "no samples"),
        ("# only a comment\n", None, None, "no header"),
    ],
)
def test_malformed_files_name_the_line_and_column(tmp_path, text, line, column, message):
    path = write(tmp_path, text)
    with pytest.raises(DataFileError, match=message) as info:
        read_run(path)
    assert (info.value.line, info.value.column) == (line, column)
    assert str(info.value).startswith(str(path))


def test_cable_count_and_required_groups_are_checked(tmp_path):
    path = write(tmp_path, "t,l1,l2\n0,1,2\n")
    with pytest.raises(DataFileError, match="has 2 cables .* the robot has 6"):
        read_run(path, n_cables=6)
    with pytest.raises(DataFileError, match=r"no poses columns \(x, y, z"):
        read_run(path, require=["poses"])
    with pytest.raises(DataFileError, match="cannot be read"):
        read_run(tmp_path / "missing.csv")


def test_run_refuses_inconsistent_arrays():
    with pytest.raises(ValueError, match="strictly increasing"):
        Run(t=[0.0, 0.0])
    with pytest.raises(ValueError, match=r"poses must have shape \(2, columns\)"):
        Run(t=[0.0, 1.0], poses=np.zeros((3, 6)))
    with pytest.raises(ValueError, match="poses must have 6 columns"):
        Run(t=[0.0, 1.0], poses=np.zeros((2, 5)))
    with pytest.raises(ValueError, match="the same number; got 6 and 8"):
        Run(t=[0.0, 1.0], tensions=np.zeros((2, 6)), lengths=np.zeros((2, 8)))
    with pytest.raises(ValueError, match="lengths must be finite"):
        Run(t=[0.0], lengths=[[np.nan]])


def test_a_failed_write_keeps_the_previous_file(tmp_path, monkeypatch):
    path = write(tmp_path, "t,l1\n0,1\n")
    run = Run(t=[0.0], lengths=[[2.0]])

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("cablesim.io.output.os.replace", broken)
    with pytest.raises(OSError, match="disk full"):
        write_run(path, run)
    assert path.read_text() == "t,l1\n0,1\n"
    assert [p.name for p in tmp_path.iterdir()] == ["run.csv"]


def test_record_adds_seeded_noise_of_the_given_size():
    t = np.arange(20000.0)
    lengths = np.ones((t.size, 3))
    noisy = record(t, lengths=lengths, noise={"lengths": 1e-3}, seed=4)
    again = record(t, lengths=lengths, noise={"lengths": 1e-3}, seed=4)
    np.testing.assert_array_equal(noisy.lengths, again.lengths)
    assert abs(np.std(noisy.lengths - 1.0) - 1e-3) < 2e-5  # 3σ of the sample std is 1.5e-5
    assert abs(np.mean(noisy.lengths - 1.0)) < 3e-5
    clean = record(t[:2], poses=np.zeros((2, 6)))
    np.testing.assert_array_equal(clean.poses, 0.0)
    with pytest.raises(ValueError, match="no tensions to add it to"):
        record(t[:2], poses=np.zeros((2, 6)), noise={"tensions": 1.0})
    with pytest.raises(ValueError, match="one standard deviation ≥ 0 or one per column"):
        record(t[:2], lengths=np.zeros((2, 1)), noise={"lengths": -1.0})
    with pytest.raises(ValueError, match=r"one per column \(6\)"):
        record(t[:2], poses=np.zeros((2, 6)), noise={"poses": [1.0, 2.0]})
    per_column = record(t, poses=np.zeros((t.size, 6)), noise={"poses": [0.0] * 3 + [1e-2] * 3}, seed=1)
    np.testing.assert_array_equal(per_column.poses[:, :3], 0.0)
    assert abs(np.std(per_column.poses[:, 3:]) - 1e-2) < 2e-4
    assert format_run(clean).splitlines()[0] == "t,x,y,z,theta1,theta2,theta3"
