"""The CASPR importer, on small model files written here in CASPR's format (no network).

The geometry of the test robot is kept as Python numbers, written into the XML, and the
cable lengths the imported robot file gives are compared with lengths computed directly
from those numbers the way CASPR places its points (joint frame at parent location +
(x, y, z), R = Rx·Ry·Rz, a joint-relative point at p + R r_A, a CoM-relative one at
p + R (r_G + r_A)).
"""

from __future__ import annotations

import os
import tomllib

import numpy as np
import pytest

from cablesim import caspr, config
from cablesim import workspace as ws
from cablesim.parameters import inertia_matrix
from tests.conftest import rot_x, rot_y, rot_z, rotation

MASS = 20.0
COM = np.array([0.05, -0.02, 0.1])  # r_G in the joint frame
PARENT = np.array([0.0, 0.0, 0.1])
# About the centre of mass; the file gives it about the joint (ref="joint").
INERTIA_C = np.array([[2.0, 0.1, -0.05], [0.1, 2.5, 0.08], [-0.05, 0.08, 3.0]])
INERTIA_O = INERTIA_C + MASS * (COM @ COM * np.eye(3) - np.outer(COM, COM))
# An 8-cable suspended layout (crossed pairs at the top corners of a 4 m frame); cables 3
# and 6 give their platform point relative to the centre of mass, the others to the joint.
BASE = np.array([[1.9, 2.0, 3.0], [2.0, 1.9, 3.0], [-2.0, 1.9, 3.0], [-1.9, 2.0, 3.0],
                 [-1.9, -2.0, 3.0], [-2.0, -1.9, 3.0], [2.0, -1.9, 3.0], [1.9, -2.0, 3.0]])
PLATFORM = np.array([[-0.25, 0.25, 0.2], [0.25, -0.25, -0.2], [0.25, 0.25, 0.2], [-0.25, -0.25, -0.2],
                     [0.25, -0.25, 0.2], [-0.25, 0.25, -0.2], [-0.25, -0.25, 0.2], [0.25, 0.25, -0.2]])
REFERENCES = ["joint", "joint", "com", "joint", "joint", "com", "joint", "joint"]
FORCE_MAX = [500.0, 500.0, 500.0, 500.0, 600.0, 600.0, 600.0, 600.0]


def num(value: float) -> str:
    return repr(float(value))


def xyz(values) -> str:
    return " ".join(num(v) for v in values)


def bodies_xml(q_initial: str = "0.1 -0.2 1.2 0.3 -0.2 0.5", extra_link: bool = False,
               extra: str = "", joint: str = "SPATIAL_EULER_XYZ", inertia: np.ndarray = INERTIA_O,
               reference: str = "joint") -> str:
    i = inertia
    link = f"""
      <link_rigid num="{{num}}" name="{{name}}">
        <joint type="{joint}" q_initial="{q_initial}" q_min="-1.5 -1.5 0 -3.1416 -3.1416 -3.1416"
               q_max="1.5 1.5 2.5 3.1416 3.1416 3.1416"/>
        <physical>
          <mass>{MASS!r}</mass>
          <com_location>{xyz(COM)}</com_location>
          <end_location>0 0 0</end_location>
          <inertia ref="{reference}">
            <Ixx>{num(i[0, 0])}</Ixx><Iyy>{num(i[1, 1])}</Iyy><Izz>{num(i[2, 2])}</Izz>
            <Ixy>{num(i[0, 1])}</Ixy><Ixz>{num(i[0, 2])}</Ixz><Iyz>{num(i[1, 2])}</Iyz>
          </inertia>{extra}
        </physical>
        <parent><num>0</num><location>{xyz(PARENT)}</location></parent>
      </link_rigid>"""
    links = link.format(num=1, name="Test platform")
    if extra_link:
        links += link.format(num=2, name="Second link")
    return f"""<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "../../../../templates/bodies.dtd">
<bodies_system>
    <links display_range="-3 3 -3 3 0 3" view_angle="-37 32">{links}
    </links>
</bodies_system>
"""


def cable_xml(k: int, base: str | None = None, model: str = "cable_ideal") -> str:
    base = base or f"""<attachment><link>0</link><location>{xyz(BASE[k])}</location></attachment>"""
    return f"""
    <{model} name="cable {k + 1}" attachment_reference="{REFERENCES[k]}">
      <properties><force_min>5.0</force_min><force_max>{FORCE_MAX[k]!r}</force_max></properties>
      <attachments>
        {base}
        <attachment><link>1</link><location>{xyz(PLATFORM[k])}</location></attachment>
      </attachments>
    </{model}>"""


def cables_xml(extra_sets: str = "") -> str:
    pulleys = "".join(cable_xml(k, base=f"""<base_rotating_pulley>
          <fixed_location>{xyz(BASE[k])}</fixed_location><pulley_radius>0.05</pulley_radius>
          <cable_entry_vector>0 0 1</cable_entry_vector></base_rotating_pulley>""") for k in range(8))
    return f"""<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE cables SYSTEM "../../../../templates/cables.dtd">
<cables default_cable_set="original">
  <cable_set id="original">{''.join(cable_xml(k) for k in range(8))}
  </cable_set>
  <cable_set id="with_pulleys">{pulleys}
  </cable_set>{extra_sets}
</cables>
"""


@pytest.fixture
def files(tmp_path):
    def write(bodies: str | None = None, cables: str | None = None):
        b, c = tmp_path / "Test_bodies.xml", tmp_path / "Test_cables.xml"
        b.write_text(bodies if bodies is not None else bodies_xml())
        c.write_text(cables if cables is not None else cables_xml())
        return b, c
    return write


def load_text(tmp_path, text: str, name: str = "imported.toml") -> config.RobotConfig:
    path = tmp_path / name
    path.write_text(text)
    return config.load(path)


def caspr_platform_points(q_caspr: np.ndarray) -> np.ndarray:
    """World positions of the platform points, placed as CASPR does."""
    p = PARENT + q_caspr[:3]
    r = rot_x(q_caspr[3]) @ rot_y(q_caspr[4]) @ rot_z(q_caspr[5])
    local = np.array([a if ref == "joint" else COM + a for a, ref in zip(PLATFORM, REFERENCES, strict=True)])
    return p + local @ r.T


# ------------------------------------------------------------------------ geometry
def test_cable_lengths_equal_those_of_the_xml_geometry_at_random_rotated_poses(files, tmp_path, rng):
    bodies, cables = files()
    cfg = load_text(tmp_path, caspr.import_caspr(bodies, cables))
    model = caspr.read_model(bodies, cables)
    low = np.array([-0.5, -0.5, 0.6, -1.2, -1.2, -np.pi])
    high = np.array([0.5, 0.5, 1.8, 1.2, 1.2, np.pi])
    for q_caspr in rng.uniform(low, high, size=(50, 6)):
        expected = np.linalg.norm(BASE - caspr_platform_points(q_caspr), axis=1)
        q = model.pose(q_caspr)
        np.testing.assert_allclose(cfg.robot.rotation_matrix(q),
                                   rot_x(q_caspr[3]) @ rot_y(q_caspr[4]) @ rot_z(q_caspr[5]), atol=1e-14)
        np.testing.assert_allclose(cfg.robot.cable_lengths(q), expected, rtol=0, atol=1e-12)


def test_platform_is_moved_to_the_centre_of_mass(files, tmp_path):
    bodies, cables = files()
    cfg = load_text(tmp_path, caspr.import_caspr(bodies, cables))
    robot = cfg.robot
    assert robot.params[0] == MASS
    # ref="joint": the parallel-axis theorem undone; products stay tensor entries.
    np.testing.assert_allclose(inertia_matrix(robot.params), INERTIA_C, rtol=0, atol=1e-12)
    for k, ref in enumerate(REFERENCES):
        expected = PLATFORM[k] - COM if ref == "joint" else PLATFORM[k]
        np.testing.assert_allclose(robot.platform_anchors[k], expected, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(robot.base_anchors, BASE)
    np.testing.assert_array_equal(robot.tension_min, 5.0)
    np.testing.assert_array_equal(robot.tension_max, FORCE_MAX)
    assert robot.tension_method == "closed-form"


def test_inertia_given_about_the_centre_of_mass_is_taken_as_given(files, tmp_path):
    bodies, cables = files(bodies=bodies_xml(inertia=INERTIA_C, reference="com"))
    cfg = load_text(tmp_path, caspr.import_caspr(bodies, cables))
    np.testing.assert_array_equal(inertia_matrix(cfg.robot.params), INERTIA_C)


def test_home_pose_is_the_centre_of_mass_of_q_initial(files):
    bodies, cables = files()
    model = caspr.read_model(bodies, cables)
    q_caspr = np.array([0.1, -0.2, 1.2, 0.3, -0.2, 0.5])
    r = rot_x(0.3) @ rot_y(-0.2) @ rot_z(0.5)
    home = model.pose(model.q_initial)
    np.testing.assert_allclose(home[:3], PARENT + q_caspr[:3] + r @ COM, atol=1e-15)
    np.testing.assert_allclose(rotation(home), r, atol=1e-15)


# ------------------------------------------------------------------------ Euler angles
def test_caspr_rotation_is_rx_ry_rz(rng):
    for angles in rng.uniform(-np.pi, np.pi, size=(20, 3)):
        np.testing.assert_allclose(caspr.caspr_rotation(angles),
                                   rot_x(angles[0]) @ rot_y(angles[1]) @ rot_z(angles[2]), atol=1e-15)


def test_euler_conversion_gives_the_same_rotation_matrix(rng):
    for angles in rng.uniform(-np.pi, np.pi, size=(200, 3)):
        r = caspr.caspr_rotation(angles)
        theta = caspr.euler_angles(r)
        assert abs(theta[1]) < np.pi / 2
        np.testing.assert_allclose(rotation(np.concatenate([np.zeros(3), theta])), r, atol=1e-14)


def test_euler_conversion_differs_from_reusing_the_angles():
    """XYZ and ZYX angles of the same rotation differ: copying them would be wrong."""
    angles = np.array([0.4, 0.3, 0.2])
    theta = caspr.euler_angles(caspr.caspr_rotation(angles))
    assert np.max(np.abs(theta - angles)) > 0.05


def test_euler_conversion_refuses_gimbal_lock():
    with pytest.raises(ValueError, match="θ2 = ±90°"):
        caspr.euler_angles(caspr.caspr_rotation([0.0, np.pi / 2, 0.0]))


# ------------------------------------------------------------------------ the written file
def test_written_file_says_where_values_came_from(files, tmp_path):
    bodies, cables = files()
    text = caspr.import_caspr(bodies, cables)
    assert text.startswith(caspr.MARKER)
    data = tomllib.loads(text)
    assert data["name"] == "Test" and "Test_bodies.xml" in data["source"]
    for fact in ('cable set "original" (the file\'s default_cable_set)',
                 'other cable sets in the file, not imported: "with_pulleys"',
                 'ref="joint"', "− com_location", "end_location", "display_range"):
        assert fact in text, fact
    # The home pose is turned, so no trajectory is proposed, and the file says why.
    assert "\n[trajectory]" not in text and "\n# No [trajectory]: the home pose is turned" in text


@pytest.mark.parametrize("height", [2.2, 1.0])  # a home with a good margin; one with a poor margin
def test_proposed_trajectory_stays_in_the_dynamic_workspace(files, tmp_path, height):
    bodies, cables = files(bodies=bodies_xml(q_initial=f"0 0 {height} 0 0 0"))
    cfg = load_text(tmp_path, caspr.import_caspr(bodies, cables))
    model = caspr.read_model(bodies, cables)
    home = model.pose(model.q_initial)
    centre = np.concatenate([cfg.trajectory.center, np.zeros(3)])
    home_margin, centre_margin = ws.capacity_margin(cfg.robot, home), ws.capacity_margin(cfg.robot, centre)
    if height == 2.2:
        np.testing.assert_allclose(centre, home, atol=1e-6)
    else:  # moved to where the platform is held best
        assert centre_margin > 4 * home_margin > 0
    check = ws.trajectory_margins(cfg.robot, cfg.trajectory, dynamic=True)
    assert check.inside and check.margin_min_N >= caspr.MARGIN_SHARE * centre_margin * (1 - 1e-6)


def test_cable_set_is_chosen_by_name(files, tmp_path):
    extra = "\n  <cable_set id=\"second\">" + "".join(cable_xml(k) for k in range(8)) + "\n  </cable_set>"
    bodies, cables = files(cables=cables_xml(extra).replace(
        "<location>1.9 2.0 3.0</location>", "<location>1.9 2.0 3.5</location>", 1))
    default = caspr.read_model(bodies, cables)
    second = caspr.read_model(bodies, cables, cable_set="second")
    assert default.cable_set == "original" and second.cable_set == "second"
    assert second.cable_set_reason == "chosen with --cable-set"
    assert default.base_anchors[0, 2] == 3.5 and second.base_anchors[0, 2] == 3.0
    with pytest.raises(caspr.CasprImportError, match="no cable set 'third'.*original, with_pulleys, second"):
        caspr.read_model(bodies, cables, cable_set="third")


# ------------------------------------------------------------------------ refused input
def problems(bodies, cables, cable_set=None) -> list[str]:
    with pytest.raises(caspr.CasprImportError) as info:
        caspr.read_model(bodies, cables, cable_set)
    return info.value.problems


def test_screw_drive_pulleys_are_refused_naming_the_element_and_cable(files):
    screw = cables_xml().replace("base_rotating_pulley", "screw_base_rotating_pulley")
    found = problems(*files(cables=screw), cable_set="with_pulleys")
    assert len(found) == 8
    assert "cable_ideal 'cable 1'" in found[0] and "<screw_base_rotating_pulley> is not supported" in found[0]


def test_multi_link_body_is_refused_naming_the_links(files):
    found = problems(*files(bodies=bodies_xml(extra_link=True)))
    assert any("2 rigid links ('Test platform', 'Second link')" in p and "multi-link" in p for p in found)


def test_other_cable_models_and_unknown_elements_are_refused_by_name(files):
    cables = cables_xml().replace(cable_xml(2), cable_xml(2, model="cable_linear_spring"), 1)
    cables = cables.replace("<force_max>500.0</force_max>",
                            "<force_max>500.0</force_max><stiffness>1</stiffness>", 1)
    bodies = bodies_xml(joint="S_EULER_XYZ", extra="\n          <damping>0.1</damping>")
    found = problems(*files(bodies=bodies, cables=cables))
    text = "\n".join(found)
    for fact in ("cable model <cable_linear_spring> is not supported", "cable 3",
                 "unsupported element <stiffness>", "cable 1",
                 "type 'S_EULER_XYZ' is not supported", "unsupported element <damping>"):
        assert fact in text, fact
    assert len(found) == 4  # all at once, each once


def test_bad_numbers_and_missing_fields_are_named(files):
    bodies = bodies_xml().replace(f"<mass>{num(MASS)}</mass>", "<mass>heavy</mass>")
    cables = cables_xml().replace("<force_min>5.0</force_min>", "", 1).replace(
        "<link>1</link>", "<link>2</link>", 1)
    text = "\n".join(problems(*files(bodies=bodies, cables=cables)))
    assert "physical/mass: expected 1 finite number(s), got 'heavy'" in text
    assert "cable 1'/properties: missing element <force_min>" in text
    assert "attachment/link: expected 0 (base) or 1 (platform), got '2'" in text


@pytest.mark.parametrize(("declaration", "name", "message"), [
    ('<!DOCTYPE cables [<!ENTITY lol "lol">]>', "cable 1", "internal DTD subset"),
    ('<!DOCTYPE cables SYSTEM "x.dtd">', "cable &lol;", "uses the XML entity &lol;"),
])
def test_entities_and_internal_dtds_are_refused(files, declaration, name, message):
    cables = cables_xml().replace('<!DOCTYPE cables SYSTEM "../../../../templates/cables.dtd">', declaration)
    cables = cables.replace('name="cable 1"', f'name="{name}"')
    with pytest.raises(caspr.CasprImportError, match=message):
        caspr.read_model(*files(cables=cables))


def test_not_xml_is_reported_with_its_file(files):
    bodies, cables = files(cables="<cables><cable_set></cables>")
    with pytest.raises(caspr.CasprImportError, match="(?s)Test_cables.xml.*not well-formed XML"):
        caspr.read_model(bodies, cables)


# ------------------------------------------------------------------------ writing the file
def test_write_refuses_a_file_not_written_by_cablesim(tmp_path):
    target = tmp_path / "robot.toml"
    target.write_text("# my own robot\nname = 'mine'\n")
    with pytest.raises(ValueError, match="was not written by `cablesim import caspr`; refusing"):
        caspr.write_robot_file(f"{caspr.MARKER}\n", target)
    assert target.read_text() == "# my own robot\nname = 'mine'\n"


def test_write_replaces_its_own_file_atomically(files, tmp_path, monkeypatch):
    text = caspr.import_caspr(*files())
    target = tmp_path / "out" / "robot.toml"
    caspr.write_robot_file(text, target)
    assert target.read_text() == text
    caspr.write_robot_file(text.replace('"Test"', '"Again"', 1), target)  # its own: replaced
    assert '"Again"' in target.read_text()

    def failing_replace(*_):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(ValueError, match="cannot write the robot file \\(disk full\\)"):
        caspr.write_robot_file(text, target)
    assert '"Again"' in target.read_text()  # the old file untouched, no temporary left behind
    assert sorted(p.name for p in target.parent.iterdir()) == ["robot.toml"]


def test_write_refuses_a_folder(tmp_path):
    with pytest.raises(ValueError, match="is a folder"):
        caspr.write_robot_file(f"{caspr.MARKER}\n", tmp_path)


# ------------------------------------------------------------------------ the command
def test_import_command_writes_a_robot_file_and_refuses_what_it_did_not_write(files, tmp_path, capsys):
    from cablesim.cli import main

    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"))
    out = tmp_path / "robots" / "mine.toml"
    assert main(["import", "caspr", str(bodies), str(cables), "--name", "mine", "--out", str(out)]) == 0
    assert "Wrote" in capsys.readouterr().out
    cfg = config.load(out)
    assert cfg.robot.name == "mine" and cfg.robot.n_cables == 8
    assert main(["import", "caspr", str(bodies), str(cables), "--out", str(out)]) == 0  # its own file
    assert config.load(out).robot.name == "Test"
    assert main(["import", "caspr", str(bodies), str(cables), "--cable-set", "no-such-set",
                 "--out", str(out)]) == 2
    assert "no cable set 'no-such-set'" in capsys.readouterr().err
    assert config.load(out).robot.name == "Test"  # a refused import leaves the file as it was
    theirs = tmp_path / "theirs.toml"
    theirs.write_text(config.builtin_text("default"))
    assert main(["import", "caspr", str(bodies), str(cables), "--out", str(theirs)]) == 2
    assert "was not written by `cablesim import caspr`" in capsys.readouterr().err
    assert theirs.read_text() == config.builtin_text("default")
