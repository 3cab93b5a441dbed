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

from cablesim import checks
from cablesim.analysis import workspace as ws
from cablesim.io import caspr, robot_file
from cablesim.model.cables import cable_end
from cablesim.model.parameters import inertia_matrix
from cablesim.model.trajectories import PaperTrajectory
from cablesim.sim import check, scenario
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


Q_MIN, Q_MAX = "-1.5 -1.5 0 -3.1416 -3.1416 -3.1416", "1.5 1.5 2.5 3.1416 3.1416 3.1416"


def bodies_xml(q_initial: str = "0.1 -0.2 1.2 0.3 -0.2 0.5", extra_link: bool = False,
               extra: str = "", joint: str = "SPATIAL_EULER_XYZ", inertia: np.ndarray = INERTIA_O,
               reference: str = "joint", q_min: str = Q_MIN, q_max: str = Q_MAX) -> str:
    i = inertia
    link = f"""
      <link_rigid num="{{num}}" name="{{name}}">
        <joint type="{joint}" q_initial="{q_initial}" q_min="{q_min}"
               q_max="{q_max}"/>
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


def load_text(tmp_path, text: str, name: str = "imported.toml") -> scenario.RobotConfig:
    path = tmp_path / name
    path.write_text(text)
    return robot_file.load(path)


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
    joined = " ".join(line.lstrip("# ") for line in text.splitlines())  # comments wrap
    for fact in ('cable set "original" (the file\'s default_cable_set)',
                 'other cable sets in the file (`--cable-set ID` imports one instead): "with_pulleys" '
                 "(8 cables, 8 over swivel pulleys)",
                 'ref="joint"', "− com_location", "end_location", "display_range"):
        assert fact in joined, fact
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
    cables = cables_xml().replace(cable_xml(2), cable_xml(2, model="cable_passive_linear_spring"), 1)
    cables = cables.replace("<force_max>500.0</force_max>",
                            "<force_max>500.0</force_max><stiffness>1</stiffness>", 1)
    bodies = bodies_xml(joint="S_EULER_XYZ", extra="\n          <damping>0.1</damping>")
    found = problems(*files(bodies=bodies, cables=cables))
    text = "\n".join(found)
    for fact in ("cable model <cable_passive_linear_spring> is not supported", "cable 3",
                 "unsupported element <stiffness>", "cable 1",
                 "type 'S_EULER_XYZ' is not supported", "unsupported element <damping>"):
        assert fact in text, fact
    assert len(found) == 4  # all at once, each once


def spring_cable_xml(k: int, stiffness: str | None) -> str:
    """cable_xml(k) as CASPR's <cable_linear_spring>, with <K> (None: without it)."""
    spring = cable_xml(k, model="cable_linear_spring")
    if stiffness is None:
        return spring
    return spring.replace("<properties>", f"<properties><K>{stiffness}</K>", 1)


def test_linear_spring_cables_are_imported_as_elastic_with_caspr_stiffness(files, tmp_path):
    cables = cables_xml().replace(cable_xml(2), spring_cable_xml(2, "13000"), 1)
    bodies, cables_path = files(cables=cables)
    cfg = load_text(tmp_path, caspr.import_caspr(bodies, cables_path))
    models = cfg.robot.cable_models
    assert [m.kind for m in models] == ["rigid"] * 2 + ["elastic"] + ["rigid"] * 5
    # CASPR's CableModelLinearSpring: the spring constant is K / length. cablesim's elastic
    # cable, stretched by a hair, has the axial stiffness EA / L0 at its anchor.
    q = cfg.trajectory.evaluate(0.0)[0]
    a_world = cfg.robot.rotation_matrix(q) @ cfg.robot.platform_anchors[2] + q[:3]
    b = cfg.robot.base_anchors[2]
    length = float(np.linalg.norm(b - a_world))
    end = cable_end(models[2], a_world, b, length * (1 - 1e-12))
    assert end.axial == pytest.approx(13000 / length, rel=1e-9)


@pytest.mark.parametrize(("stiffness", "message"), [
    (None, "cable 3'/properties: missing element <K>"),
    ("-5", "cable 3'/properties/K: expected an axial stiffness EA in (0, 1e+15] N"),
    ("stiff", "cable 3'/properties/K: expected 1 finite number(s), got 'stiff'"),
])
def test_a_linear_spring_without_a_good_stiffness_is_refused_by_name(files, stiffness, message):
    cables = cables_xml().replace(cable_xml(2), spring_cable_xml(2, stiffness), 1)
    text = "\n".join(problems(*files(cables=cables)))
    assert message in text


def test_a_linear_spring_over_a_pulley_is_refused_by_name(files):
    pulley = """<base_rotating_pulley><fixed_location>1 1 3</fixed_location>
          <pulley_radius>0.05</pulley_radius><cable_entry_vector>0 0 1</cable_entry_vector>
          </base_rotating_pulley>"""
    spring = cable_xml(2, base=pulley, model="cable_linear_spring").replace("<properties>",
                                                                             "<properties><K>1e4</K>")
    text = "\n".join(problems(*files(cables=cables_xml().replace(cable_xml(2), spring, 1))))
    assert ("cable 3'/attachments: a <cable_linear_spring> over a <base_rotating_pulley> is not "
            "supported") in text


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
    cfg = robot_file.load(out)
    assert cfg.robot.name == "mine" and cfg.robot.n_cables == 8
    assert main(["import", "caspr", str(bodies), str(cables), "--out", str(out)]) == 0  # its own file
    assert robot_file.load(out).robot.name == "Test"
    assert main(["import", "caspr", str(bodies), str(cables), "--cable-set", "no-such-set",
                 "--out", str(out)]) == 2
    assert "no cable set 'no-such-set'" in capsys.readouterr().err
    assert robot_file.load(out).robot.name == "Test"  # a refused import leaves the file as it was
    theirs = tmp_path / "theirs.toml"
    theirs.write_text(robot_file.builtin_text("default"))
    assert main(["import", "caspr", str(bodies), str(cables), "--out", str(theirs)]) == 2
    assert "was not written by `cablesim import caspr`" in capsys.readouterr().err
    assert theirs.read_text() == robot_file.builtin_text("default")


# ------------------------------------------------------------------------ issue 18 and 25
def caspr_pulley_length(r_f: np.ndarray, v_f: np.ndarray, r_b: np.ndarray, radius: float) -> float:
    """The cable length over CASPR's BaseRotatingPulleyAttachment, written from its
    ComputePulleyLeavingLocation: the wheel's centre in the plane of v_F and r_B, the leave
    point, the arc from the entry point r_F, plus the straight segment to r_B."""
    v_fb = r_b - r_f
    n_plane = np.cross(v_f, v_fb)
    n_unit = n_plane / np.linalg.norm(n_plane)
    v_fc = np.cross(n_plane, v_f)
    r_c = r_f + radius * v_fc / np.linalg.norm(v_fc)
    rho = radius / np.linalg.norm(r_b - r_c)
    r_a = r_c + rho**2 * (r_b - r_c) - rho * np.sqrt(1 - rho**2) * np.cross(n_unit, r_b - r_c)
    n1 = (r_f - r_c) / np.linalg.norm(r_f - r_c)
    n2 = (r_a - r_c) / np.linalg.norm(r_a - r_c)
    return float(radius * np.arccos(np.clip(n1 @ n2, -1.0, 1.0)) + np.linalg.norm(r_b - r_a))


# Entry vectors of the cables into their pulleys: up the frame's posts, tilted differently.
ENTRY = np.array([[0.1, 0.0, 1.0], [0.0, 0.2, 1.0], [0.0, 0.0, 1.0], [-0.1, 0.1, 1.0],
                  [0.0, -0.1, 1.0], [0.2, 0.0, 1.0], [0.0, 0.0, 2.0], [-0.1, -0.1, 1.0]])
RADIUS = 0.06


def pulley_cables_xml() -> str:
    return cables_xml().replace('<cable_set id="with_pulleys">', '<cable_set id="unused">').replace(
        "</cables>", '  <cable_set id="tilted">' + "".join(cable_xml(k, base=f"""<base_rotating_pulley>
          <fixed_location>{xyz(BASE[k])}</fixed_location><pulley_radius>{RADIUS!r}</pulley_radius>
          <cable_entry_vector>{xyz(ENTRY[k])}</cable_entry_vector></base_rotating_pulley>""")
            for k in range(8)) + "\n  </cable_set>\n</cables>")


def test_rotating_pulleys_import_with_caspr_cable_lengths(files, tmp_path, rng):
    bodies, cables = files(cables=pulley_cables_xml())
    cfg = load_text(tmp_path, caspr.import_caspr(bodies, cables, "tilted"))
    model = caspr.read_model(bodies, cables, "tilted")
    assert cfg.robot.has_pulleys and np.all(cfg.robot.pulley_radii == RADIUS)
    low, high = np.array([-0.5, -0.5, 0.6, -0.4, -0.4, -0.6]), np.array([0.5, 0.5, 1.8, 0.4, 0.4, 0.6])
    for q_caspr in rng.uniform(low, high, size=(30, 6)):
        points = caspr_platform_points(q_caspr)
        expected = [caspr_pulley_length(BASE[k], ENTRY[k], points[k], RADIUS) for k in range(8)]
        np.testing.assert_allclose(cfg.robot.cable_lengths(model.pose(q_caspr)), expected, rtol=0, atol=1e-12)
    # the arc counts: a point anchor at the fixed location would be shorter by about r·β
    q = model.pose(np.array([0.1, 0.1, 1.0, 0.0, 0.0, 0.0]))
    point = np.linalg.norm(BASE - caspr_platform_points(np.array([0.1, 0.1, 1.0, 0, 0, 0])), axis=1)
    assert np.all(cfg.robot.cable_lengths(q) - point > 0.5 * RADIUS)


def test_unbounded_force_max_is_imported_as_a_stated_limit(files, tmp_path):
    text = cables_xml().replace("<force_max>600.0</force_max>", "<force_max>9999999999</force_max>")
    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"), cables=text)
    written = caspr.import_caspr(bodies, cables)
    robot = load_text(tmp_path, written).robot
    stated = float(f"{caspr.UNBOUNDED_WEIGHTS * MASS * 9.81:.3g}")  # 10 × 20 kg × g = 1960 N
    np.testing.assert_array_equal(robot.tension_max, [500.0] * 4 + [stated] * 4)
    assert stated == 1960.0
    joined = " ".join(line.lstrip("# ") for line in written.splitlines())
    assert "9999999999 N of cables 5, 6, 7, 8" in joined and '"unbounded"' in joined
    assert "1960 N. Put the real winches' limit here" in joined


def test_a_light_platform_on_rated_limits_gets_the_least_tensions_above_a_floor(files, tmp_path):
    # SEGESTA's case: 50 g on cables rated 0..500 N. Closed-form aims at the middle of the
    # limits, hundreds of platform weights; the importer chooses min-2-norm above weight / n.
    mass = 0.05
    bodies = bodies_xml(q_initial="0 0 1.5 0 0 0", inertia=INERTIA_C * 1e-3, reference="com").replace(
        f"<mass>{MASS!r}</mass>", f"<mass>{mass!r}</mass>")
    cables = cables_xml().replace("<force_min>5.0</force_min>", "<force_min>0.0</force_min>")
    for k in range(1, 8, 2):  # every second cable from the floor: a fully constrained robot
        anchor = f"<location>{xyz(BASE[k])}</location>"
        cables = cables.replace(anchor, f"<location>{xyz(BASE[k] * [1, 1, 0])}</location>")
    written = caspr.import_caspr(*files(bodies, cables))
    cfg = load_text(tmp_path, written)
    weight, n = mass * 9.81, 8
    assert cfg.robot.tension_method == "min-2-norm"
    assert cfg.robot.tension_floor.tolist() == [float(f"{weight / n:.3g}")] * n
    pose, still = np.concatenate([PARENT + [0, 0, 1.5] + COM, np.zeros(3)]), np.zeros(6)
    home = cfg.robot.inverse_dynamics(pose, still, still)
    closed_form = cfg.robot.replace(tension_method="closed-form", tension_floor=0.0)
    middle = closed_form.inverse_dynamics(pose, still, still)
    assert middle.max() > checks.TENSIONS_ABOVE_WEIGHT * weight  # why the importer chose otherwise
    assert home.min() >= weight / n * (1 - 1e-3) and home.max() < 10 * weight
    assert check.check(cfg)["warnings"] == []
    assert "closed-form's tensions at home reach" in written


def test_multi_link_root_cause_is_reported_once(files):
    # CASPR's multi-link models attach cables to every link: each would be a problem of its own
    cables = cables_xml()
    for k in range(3):
        cables = cables.replace("<link>1</link>", f"<link>{k + 2}</link>", 1)
    found = problems(*files(bodies=bodies_xml(extra_link=True), cables=cables))
    assert len(found) == 1 and "multi-link bodies are not supported" in found[0]


@pytest.mark.parametrize("where", ["cable set", "cable name", "link name"])
def test_foreign_strings_cannot_add_lines_to_the_robot_file(files, tmp_path, where):
    evil = "x\ncontrol.kp = 0.01\n[[cables]]\r\nplatform_anchor = [0, 0, 0]\x7f\u2028"
    escaped = (evil.replace("\n", "\\n").replace("\r", "\\r").replace("\x7f", "\\u007f")
               .replace("\u2028", "\\u2028"))
    cables, bodies = cables_xml(), bodies_xml(q_initial="0 0 2.2 0 0 0")
    if where == "cable set":
        cables = cables.replace('<cable_set id="with_pulleys">', '<cable_set id="x&#10;control.kp = 0.01&#10;'
                                '[[cables]]&#13;&#10;platform_anchor = [0, 0, 0]&#127;&#8232;">')
    elif where == "cable name":
        cables = cables.replace('name="cable 2"', 'name="x&#10;control.kp = 0.01&#10;[[cables]]&#13;&#10;'
                                'platform_anchor = [0, 0, 0]&#127;&#8232;"')
    else:
        bodies = bodies.replace('name="Test platform"', 'name="x&#10;control.kp = 0.01&#10;[[cables]]&#13;'
                                '&#10;platform_anchor = [0, 0, 0]&#127;&#8232;"')
    text = caspr.import_caspr(*files(bodies=bodies, cables=cables))
    assert escaped in " ".join(line.lstrip("# ") for line in text.splitlines())  # comments may wrap
    data = tomllib.loads(text)
    assert "control" not in data and len(data["cables"]) == 8
    cfg = load_text(tmp_path, text)
    assert cfg.robot.n_cables == 8 and cfg.gains.kp[0] != 0.01


def test_a_foreign_string_beyond_the_basic_plane_reads_back(files, tmp_path):
    # a format character beyond U+FFFF: escaped as \U000e0001, not as \ue0001 (U+E000 and "1")
    bodies = bodies_xml(q_initial="0 0 2.2 0 0 0").replace('name="Test platform"', 'name="tag&#917505;"')
    text = caspr.import_caspr(*files(bodies=bodies))
    assert "\\U000e0001" in text
    assert load_text(tmp_path, text).description.startswith("tag\U000e0001: 8 cables")


def test_the_written_file_is_read_back_and_compared(files, monkeypatch):
    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"))
    original = caspr.robot_toml

    def injected(*args, **kwargs):
        return original(*args, **kwargs).replace("\n[[cables]]", "\ncontrol.kp = 0.01\n[[cables]]", 1)

    monkeypatch.setattr(caspr, "robot_toml", injected)
    with pytest.raises(ValueError, match="reads back with simulation keys .*control"):
        caspr.import_caspr(bodies, cables)


def test_a_model_in_millimetres_is_refused_naming_the_unit(files):
    cables = cables_xml()
    for k in range(8):
        cables = cables.replace(f"<location>{xyz(BASE[k])}</location>",
                                f"<location>{xyz(1000 * BASE[k])}</location>")
        cables = cables.replace(f"<location>{xyz(PLATFORM[k])}</location>",
                                f"<location>{xyz(1000 * PLATFORM[k])}</location>")
    found = problems(*files(cables=cables))
    assert len(found) == 1 and "millimetres" in found[0] and "4000 m across" in found[0]


@pytest.fixture
def no_hang():
    """Fail instead of blocking forever (a FIFO opened for reading waits for a writer)."""
    import signal

    def expired(*_):
        raise TimeoutError("blocked on a FIFO")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
def test_a_fifo_is_refused_as_input_and_as_output(files, tmp_path, no_hang, capsys):
    from cablesim.cli import main

    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"))
    fifo = tmp_path / "pipe.xml"
    os.mkfifo(fifo)
    found = problems(fifo, cables)
    assert len(found) == 1 and "is a FIFO (named pipe), not a CASPR model file" in found[0]
    assert main(["import", "caspr", str(bodies), str(cables), "--out", str(fifo)]) == 2
    assert "is a FIFO, not a robot file" in capsys.readouterr().err


def test_out_errors_are_clean_messages(files, tmp_path, capsys):
    from cablesim.cli import main

    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"))
    a_file = tmp_path / "plain.txt"
    a_file.write_text("x")
    for out in (a_file / "robot.toml", a_file / "deeper" / "robot.toml"):
        assert main(["import", "caspr", str(bodies), str(cables), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("cablesim: error: --out") and "Traceback" not in err
        assert "Not a directory" in err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes into read-only folders")
def test_out_in_an_unwritable_folder_is_a_clean_message(files, tmp_path, capsys):
    from cablesim.cli import main

    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"))
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    assert main(["import", "caspr", str(bodies), str(cables), "--out", str(locked / "r.toml")]) == 2
    assert "Permission denied" in capsys.readouterr().err


def test_placeholder_platform_is_marked_in_the_file(files):
    placeholder = bodies_xml(q_initial="0 0 2.2 0 0 0", inertia=np.eye(3), reference="com").replace(
        f"<mass>{MASS!r}</mass>", "<mass>1</mass>")
    assert "PLACEHOLDER PLATFORM" in caspr.import_caspr(*files(bodies=placeholder))
    assert "PLACEHOLDER" not in caspr.import_caspr(*files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0")))


def test_trajectories_and_operational_spaces_are_named_in_the_file(files, tmp_path):
    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"))
    (tmp_path / "Test_trajectories.xml").write_text(
        '<trajectories><joint_trajectories><quintic_spline_trajectory id="lift" time_definition="relative">'
        "<points><point><q>0 0 1 0 0 0</q></point><point time=\"2\"><q>0 0 2 0 0 0</q></point></points>"
        "</quintic_spline_trajectory></joint_trajectories></trajectories>")
    (tmp_path / "Test_operational_spaces.xml").write_text(
        '<operational_spaces><position id="tool"/></operational_spaces>')
    text = " ".join(line.lstrip("# ") for line in caspr.import_caspr(bodies, cables).splitlines())
    assert ('"Test_trajectories.xml": CASPR\'s trajectories, <quintic_spline_trajectory> "lift" '
            "(2 points)") in text
    assert '"Test_operational_spaces.xml": CASPR\'s operational spaces, <position> "tool"' in text


def test_proposed_trajectory_is_sized_to_a_large_frame():
    """A 40 m frame gets a 2 m circle (a tenth of its half-width), slow enough to keep the
    0.05 g of 0.35 m in 10 s: not the 0.35 m of a small robot."""
    from cablesim.model.robot import CableRobot

    robot = CableRobot(PLATFORM, BASE * 10.0, [MASS, 2.0, 2.5, 3.0, 0.0, 0.0, 0.0],
                       tension_min=5.0, tension_max=5000.0)
    proposed = caspr.propose_trajectory(robot, np.array([0.0, 0.0, 22.0, 0.0, 0.0, 0.0]))
    t = proposed.trajectory
    assert t.radius == 2.0 and t.duration == 30.0  # ⌈√(2 / 0.35)⌉ = 3 periods of 10 s
    peak = float(np.abs(t.evaluate(np.linspace(0, t.duration, 3001))[2][:, :2]).max())
    small = PaperTrajectory(duration=10.0, radius=0.35)
    assert peak <= float(np.abs(small.evaluate(np.linspace(0, 10.0, 1001))[2][:, :2]).max())


TRAJECTORY_XML = """<?xml version="1.0" encoding="utf-8"?>
<trajectories><joint_trajectories>
  <quintic_spline_trajectory id="lift" time_definition="relative" time_step="0.05">
    <points>
      <point><q>0 0 1.8 0 0 0</q><q_dot>0 0 0 0 0 0</q_dot><q_ddot>0 0 0 0 0 0</q_ddot></point>
      <point time="2"><q>0.2 0.1 2.2 0.1 -0.05 0.2</q><q_dot>0 0 0 0 0 0</q_dot>
        <q_ddot>0 0 0 0 0 0</q_ddot></point>
      <point time="3"><q>-0.1 0 2.0 0 0 -0.1</q><q_dot>0 0 0 0 0 0</q_dot><q_ddot>0 0 0 0 0 0</q_ddot></point>
    </points>
  </quintic_spline_trajectory>
  <parabolic_blend_trajectory id="blend"/>
</joint_trajectories></trajectories>
"""


def test_caspr_trajectory_is_imported_as_a_file_trajectory(files, tmp_path, capsys):
    """CASPR's quintic segments from rest to rest: q0 + (q1 − q0)(10s³ − 15s⁴ + 6s⁵), placed
    as CASPR places the platform, are what the robot file's trajectory follows."""
    from cablesim.cli import main

    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"))
    (tmp_path / "Test_trajectories.xml").write_text(TRAJECTORY_XML)
    out = tmp_path / "robots" / "test.toml"
    assert main(["import", "caspr", str(bodies), str(cables), "--trajectory", "lift", "--out", str(out)]) == 0
    assert (tmp_path / "robots" / "test_lift.csv").exists()
    cfg = robot_file.load(out)
    model = caspr.read_model(bodies, cables)
    knots = np.array([[0, 0, 1.8, 0, 0, 0], [0.2, 0.1, 2.2, 0.1, -0.05, 0.2], [-0.1, 0, 2.0, 0, 0, -0.1]])
    assert cfg.trajectory.duration == 5.0
    for t, start, end, duration in ((0.7, 0, 1, 2.0), (1.3, 0, 1, 2.0), (3.9, 1, 2, 3.0)):
        s = (t - (0.0 if start == 0 else 2.0)) / duration
        q_caspr = knots[start] + (knots[end] - knots[start]) * (10 * s**3 - 15 * s**4 + 6 * s**5)
        q = cfg.trajectory.evaluate(np.array([t]))[0][0]
        np.testing.assert_allclose(q, model.pose(q_caspr), atol=1e-6)
        np.testing.assert_allclose(cfg.robot.cable_lengths(q), np.linalg.norm(
            BASE - caspr_platform_points(q_caspr), axis=1), atol=1e-6)
    text = " ".join(line.lstrip("# ") for line in out.read_text().splitlines())
    assert "CASPR's <quintic_spline_trajectory> \"lift\"" in text and "sampled every 0.01 s" in text
    # unsupported kinds and unknown ids are refused by name; the robot file stays as it was
    before = out.read_text()
    for trajectory, message in (("blend", "<parabolic_blend_trajectory> is not supported"),
                                ("none", "no such trajectory; the file has \"lift\", \"blend\"")):
        assert main(["import", "caspr", str(bodies), str(cables), "--trajectory", trajectory,
                     "--out", str(out)]) == 2
        assert message in capsys.readouterr().err
    assert out.read_text() == before


def test_trajectory_table_is_not_written_beside_a_refused_robot_file(files, tmp_path, capsys):
    from cablesim.cli import main

    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0"))
    (tmp_path / "Test_trajectories.xml").write_text(TRAJECTORY_XML)
    theirs = tmp_path / "theirs.toml"
    theirs.write_text("name = 'mine'\n")
    assert main(["import", "caspr", str(bodies), str(cables), "--trajectory", "lift",
                 "--out", str(theirs)]) == 2
    assert "was not written by `cablesim import caspr`" in capsys.readouterr().err
    assert not (tmp_path / "theirs_lift.csv").exists() and theirs.read_text() == "name = 'mine'\n"


# ------------------------------------------------------------------------ issue 18: joint limits
# A narrow joint range: x and y within ±5 cm, z within 10 cm of the home.
NARROW_MIN, NARROW_MAX = "-0.05 -0.05 2.15 -3.1416 -3.1416 -3.1416", "0.05 0.05 2.25 3.1416 3.1416 3.1416"
# ... the box of the centre of mass it gives at Θ = 0: parent location + q + com_location
NARROW_FRAME = np.column_stack([PARENT + [-0.05, -0.05, 2.15] + COM, PARENT + [0.05, 0.05, 2.25] + COM])


def narrow_files(files):
    return files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0", q_min=NARROW_MIN, q_max=NARROW_MAX))


def test_joint_range_is_the_frame_and_the_workspace_grid(files, tmp_path):
    from cablesim.report.workspace import write_workspace_report

    cfg = load_text(tmp_path, caspr.import_caspr(*narrow_files(files)))
    np.testing.assert_allclose(cfg.loop.limits.frame, NARROW_FRAME, rtol=0, atol=1e-15)
    np.testing.assert_allclose(cfg.plant.limits.box(cfg.robot), NARROW_FRAME, rtol=0, atol=1e-15)
    np.testing.assert_allclose(cfg.workspace_bounds, NARROW_FRAME, rtol=0, atol=1e-15)
    summary = write_workspace_report(cfg, tmp_path / "ws", resolution=3, trajectory=False, figures=False)
    np.testing.assert_allclose(summary["bounds_m"], NARROW_FRAME, rtol=0, atol=1e-15)
    # the proposal is sized to the range: 0.2 m (a tenth of the base's half-width) halved to fit
    positions = cfg.trajectory.evaluate(np.linspace(0.0, cfg.trajectory.duration, 1001))[0][:, :3]
    assert np.all((positions >= NARROW_FRAME[:, 0]) & (positions <= NARROW_FRAME[:, 1]))
    assert cfg.trajectory.radius == 0.025


@pytest.mark.compiler
def test_a_run_that_leaves_the_joint_range_stops(files, tmp_path, capsys):
    from cablesim.cli import main
    from cablesim.io import datafile

    out = tmp_path / "robot.toml"
    caspr.write_robot_file(caspr.import_caspr(*narrow_files(files)), out)
    home = caspr.read_model(*narrow_files(files)).pose(np.array([0.0, 0.0, 2.2, 0.0, 0.0, 0.0]))
    away = home + [0.3, 0.0, 0.0, 0.0, 0.0, 0.0]  # 30 cm along x: inside the base's box, not the range
    datafile.write_run(tmp_path / "away.csv", datafile.Run(np.array([0.0, 2.0]), np.array([home, away])))
    run = tmp_path / "run"
    assert main(["simulate", "--robot", str(out), "--controller", "inverse-dynamics", "--estimate", "table1",
                 "--trajectory", str(tmp_path / "away.csv"), "--no-figures", "--out", str(run)]) == 1
    assert "(left-frame): the platform left the robot's frame: x = " in capsys.readouterr().err
    with np.load(run / "inverse_dynamics_exact.npz") as data:
        assert data["q"][-1, 0] > NARROW_FRAME[0, 1] >= data["q"][-2, 0]


def test_excite_keeps_its_motion_in_the_joint_range(files, tmp_path, monkeypatch):
    """The frame a designed motion keeps to is the file's: in the base anchors' box (4 m
    across), the same design moves the platform beyond the 10 cm of the joint's range."""
    from cablesim.cli import main
    from cablesim.identification import excitation
    from cablesim.io.datafile import read_trajectory

    monkeypatch.setattr(excitation, "MAX_ITERATIONS", 3)
    out = tmp_path / "robot.toml"
    caspr.write_robot_file(caspr.import_caspr(*narrow_files(files)), out)
    cfg = robot_file.load(out)
    home = ",".join(f"{v:g}" for v in NARROW_FRAME.mean(axis=1)) + ",0,0,0"
    assert main(["excite", "--robot", str(out), "--duration", "10", "--home", home, "--no-figures",
                 "--out", str(tmp_path / "exc")]) == 0
    positions = read_trajectory(tmp_path / "exc" / "excitation.csv").poses[:, :3]
    assert np.all((positions >= NARROW_FRAME[:, 0]) & (positions <= NARROW_FRAME[:, 1]))
    unbounded = excitation.design_excitation(cfg.robot, 10.0, np.array([*NARROW_FRAME.mean(axis=1), 0, 0, 0]))
    q = unbounded.trajectory.evaluate(np.linspace(0.0, 10.0, 2001))[0][:, :3]
    assert np.any((q < NARROW_FRAME[:, 0]) | (q > NARROW_FRAME[:, 1]))


@pytest.mark.parametrize("q_min, q_max, mapped", [
    (Q_MIN, Q_MAX, "Its angle ranges are each a full turn"),
    ("-1.5 -1.5 0 -0.5 -0.5 -3.1416", "1.5 1.5 2.5 0.5 0.5 3.1416", "Its angle ranges are NOT mapped"),
])
def test_the_file_says_how_the_joint_range_maps(files, q_min, q_max, mapped):
    bodies, cables = files(bodies=bodies_xml(q_initial="0 0 2.2 0 0 0", q_min=q_min, q_max=q_max))
    text = " ".join(line.lstrip("# ") for line in caspr.import_caspr(bodies, cables).splitlines())
    assert f"CASPR's joint range q_min = [{q_min}], q_max = [{q_max}] (m, rad): its x, y, z" in text
    assert "are the [simulation] frame below" in text and mapped in text
    turned = 2 * np.linalg.norm(COM)  # the centre of mass off the joint moves as the platform turns
    assert f"up to {turned:.3g} m: near a face, the frame and CASPR's range" in text


def test_a_joint_range_that_is_no_box_or_misses_the_home_is_refused(files):
    found = problems(*files(bodies=bodies_xml(q_min="-1.5 2 0 -3.1416 -3.1416 -3.1416")))
    assert len(found) == 1 and "joint@q_min: y: q_min 2 m is not below q_max 1.5 m" in found[0]
    found = problems(*files(bodies=bodies_xml(q_initial="0 0 3 0 0 0")))
    assert len(found) == 1 and "joint@q_initial: z = 3 m is outside the joint's range [0, 2.5] m" in found[0]
    found = problems(*files(bodies=bodies_xml(q_min="-1.5 -1.5 -2e6 -3.1416 -3.1416 -3.1416")))
    assert len(found) == 1 and "not a box within ±1e+06 m" in found[0]


# ------------------------------------------------------------------------ issue 18: CAROCA's pulleys
# CASPR's CAROCA model as its files give it: data/model_config/models/SCDM/spatial_manipulators/
# CAROCA/CAROCA_bodies.xml and CAROCA_cables.xml of github.com/darwinlau/CASPR (commit
# a6971eeb65c4, BSD 3-Clause licence, (c) 2017 Darwin Lau), written here with the same elements
# in the same order: the platform's numbers, a commented-out second link, and three cable
# sets of which "with_rotating_pulleys" runs every cable over a swivel pulley of radius
# 0.045 m entered along +z (cables 1-8 as the file numbers them; only the numbers are copied).
CAROCA_BASE = np.array([[1.659, -2.850, 3.221], [1.350, -3.159, 3.221], [-1.350, -3.159, 3.221],
                        [-1.659, -2.850, 3.221], [-1.659, 2.850, 3.221], [-1.350, 3.159, 3.221],
                        [1.359, 3.159, 3.221], [1.659, 2.850, 3.221]])
CAROCA_PLATFORM = np.array([[0.16, 0.14, 0.105], [-0.13, -0.21, -0.105], [0.13, -0.21, 0.105],
                            [-0.16, 0.14, -0.105], [-0.16, -0.14, 0.105], [0.13, 0.21, -0.105],
                            [-0.13, 0.21, 0.105], [0.16, -0.14, -0.105]])
GAZEBO_BASE = np.array([[-3.5, -2.0, 3.5]] * 2 + [[3.5, -2.0, 3.5]] * 2 + [[-3.5, 2.0, 3.5]] * 2
                       + [[3.5, 2.0, 3.5]] * 2)
GAZEBO_PLATFORM = np.array([[0.6, -0.3, -0.2], [-0.6, 0.3, 0.2], [-0.6, -0.3, 0.2], [0.6, 0.3, -0.2],
                            [-0.6, -0.3, -0.2], [0.6, 0.3, 0.2], [0.6, -0.3, 0.2], [-0.6, 0.3, -0.2]])
CAROCA_PULLEY_RADIUS = 0.045
CAROCA_ENTRY = np.array([0.0, 0.0, 1.0])

CAROCA_BODIES = """<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE bodies_system SYSTEM "../../../../templates/bodies.dtd">
<!-- Template generated XML file for rigid bodies in CASPR -->
<bodies_system>
    <links display_range="-4 4 -4 4 0 3.5" view_angle="-37 32">
        <!-- <link_rigid num="1" name="Small Platform">
            <joint type="SPATIAL_EULER_XYZ" q_initial="0 0 1 0 0 0"/>
            <physical><mass>30</mass></physical>
        </link_rigid> -->
        <link_rigid num="1" name="Large Platform (Gazebo sim)">
            <joint type="SPATIAL_EULER_XYZ" q_initial="0 0 1 0 0 0"
                   q_min="-3.5 -3.5 0 -3.1416 -3.1416 -3.1416" q_max="3.5 3.5 3.5 3.1416 3.1416 3.1416"/>
            <physical>
                <mass>150</mass>
                <com_location>0 0 0</com_location>
                <end_location>0 0 0</end_location>
                <inertia ref="com">
                    <Ixx>6.5</Ixx>
                    <Iyy>20</Iyy>
                    <Izz>22.5</Izz>
                    <Ixy>0.0</Ixy>
                    <Ixz>0.0</Ixz>
                    <Iyz>0.0</Iyz>
                </inertia>
            </physical>
            <parent>
                <num>0</num>
                <location>0 0 0</location>
            </parent>
        </link_rigid>
    </links>
</bodies_system>"""


def caroca_cable(k: int, base: str, platform: np.ndarray) -> str:
    return f"""
      <cable_ideal name="{k + 1}" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>1000</force_max>
      </properties>
      <attachments>
        {base}
        <attachment>
          <link>1</link>
          <location>{xyz(platform[k])}</location>
        </attachment>
      </attachments>
    </cable_ideal>
    """


def caroca_cables_xml() -> str:
    def point(b: np.ndarray) -> str:
        return (f"<attachment>\n          <link>0</link>\n          <location>{xyz(b)}</location>\n"
                "        </attachment>")

    def pulley(b: np.ndarray) -> str:
        return (f"<base_rotating_pulley>\n          <fixed_location>{xyz(b)}</fixed_location>\n"
                f"          <pulley_radius>{CAROCA_PULLEY_RADIUS!r}</pulley_radius>\n"
                f"          <cable_entry_vector>{xyz(CAROCA_ENTRY)}</cable_entry_vector>\n"
                "        </base_rotating_pulley>")

    layouts = (("original", point, CAROCA_BASE, CAROCA_PLATFORM),
               ("with_rotating_pulleys", pulley, CAROCA_BASE, CAROCA_PLATFORM),
               ("gazebo_sim", point, GAZEBO_BASE, GAZEBO_PLATFORM))
    sets = {name: [caroca_cable(k, attach(b), platform) for k, b in enumerate(base)]
            for name, attach, base, platform in layouts}
    body = "".join(f'\n  <cable_set id="{name}">\n{"".join(cables)}\n  </cable_set>\n  '
                   for name, cables in sets.items())
    return f"""<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE cables SYSTEM "../../../../templates/cables.dtd">
<!-- Template generated XML file for cables in CASPR -->
<cables default_cable_set="original">
  <!-- Use cable set tags for each possible set of cable attachments -->{body}
</cables>"""


@pytest.mark.compiler
def test_caroca_with_rotating_pulleys_imports_checks_and_runs(tmp_path, rng, capsys):
    from cablesim.cli import main
    from cablesim.sim.check import check

    bodies, cables = tmp_path / "CAROCA_bodies.xml", tmp_path / "CAROCA_cables.xml"
    bodies.write_text(CAROCA_BODIES)
    cables.write_text(caroca_cables_xml())
    out = tmp_path / "caroca_pulleys.toml"
    assert main(["import", "caspr", str(bodies), str(cables), "--cable-set", "with_rotating_pulleys",
                 "--out", str(out)]) == 0
    cfg = robot_file.load(out)
    robot, model = cfg.robot, caspr.read_model(bodies, cables, "with_rotating_pulleys")
    np.testing.assert_array_equal(robot.base_anchors, CAROCA_BASE)
    np.testing.assert_array_equal(robot.pulley_radii, CAROCA_PULLEY_RADIUS)
    np.testing.assert_array_equal(robot.pulley_axes, np.tile(-CAROCA_ENTRY, (8, 1)))  # towards the winch
    # the lengths CASPR's BaseRotatingPulleyAttachment gives, at poses of the joint's range
    low, high = np.array([-0.5, -0.5, 0.5, -0.3, -0.3, -0.5]), np.array([0.5, 0.5, 1.5, 0.3, 0.3, 0.5])
    for q_caspr in rng.uniform(low, high, size=(20, 6)):
        points = q_caspr[:3] + CAROCA_PLATFORM @ caspr.caspr_rotation(q_caspr[3:]).T  # com, parent at 0
        expected = [caspr_pulley_length(CAROCA_BASE[k], CAROCA_ENTRY, points[k], CAROCA_PULLEY_RADIUS)
                    for k in range(8)]
        np.testing.assert_allclose(robot.cable_lengths(model.pose(q_caspr)), expected, rtol=0, atol=1e-12)
    facts = check(cfg)
    assert facts["home_feasible"] and facts["path_feasible"]
    run = tmp_path / "run"
    assert main(["simulate", "--robot", str(out), "--controller", "adaptive", "--duration", "2",
                 "--no-figures", "--out", str(run)]) == 0
    capsys.readouterr()
    # the default set's file says the pulley set is there and imports
    text = " ".join(line.lstrip("# ") for line in caspr.import_caspr(bodies, cables).splitlines())
    assert ('other cable sets in the file (`--cable-set ID` imports one instead): "with_rotating_pulleys" '
            '(8 cables, 8 over swivel pulleys), "gazebo_sim" (8 cables)') in text


@pytest.mark.parametrize("joint, pattern", [("PLANAR_XZ", "1R2T"), ("P_XZ", "2T"), ("PLANAR_XY", "x-z "),
                                            ("P_XY", "x-z plane"), ("PLANAR_YZ", "90° about z")])
def test_planar_and_point_mass_joints_are_refused_naming_the_pattern(files, joint, pattern):
    """CASPR's planar and point-mass joints have 2 or 3 coordinates: the one problem says which
    motion pattern they are (or why none fits) and how to write the robot file instead."""
    bodies = bodies_xml(joint=joint).replace('q_initial="0.1 -0.2 1.2 0.3 -0.2 0.5"',
                                             'q_initial="0.1 1.2 0.3"')
    found = problems(*files(bodies=bodies))
    assert len(found) == 1 and f"type {joint!r} is not supported" in found[0] and pattern in found[0]
    assert "kntu-planar.toml" in found[0]
