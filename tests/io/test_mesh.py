"""Platform meshes (cablesim.io.mesh, a robot file's [platform] mesh): STL binary and ASCII
and OBJ files written here by hand, read as the vertices they were written from, their
convex hull the shape the interference check uses (the same as [platform] shape with those
vertices: the same clearances at random poses), in the file's units times mesh_scale; every
bad file or field refused naming the file or field and what is wrong."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from cablesim.analysis import kinds
from cablesim.io import robot_file
from cablesim.io.mesh import MeshError, read_mesh_vertices

# constrained8's platform is the box of its anchors: 0.5 × 0.5 × 0.4 m about its centre
CORNERS = np.array([[sx * 0.25, sy * 0.25, sz * 0.2] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
# two triangles on each face of the box, as corner indices (x fastest is not assumed: by coordinates)
FACES = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
TRIANGLES = np.array([[a, b, c] for a, b, c, d in FACES] + [[a, c, d] for a, b, c, d in FACES])


def binary_stl(path, vertices, triangles, header=b"made by hand"):
    rows = [struct.pack("<3f", 0.0, 0.0, 0.0) + struct.pack("<9f", *vertices[t].ravel()) + b"\0\0"
            for t in triangles]
    path.write_bytes(header.ljust(80, b" ") + struct.pack("<I", len(rows)) + b"".join(rows))
    return path


def ascii_stl(path, vertices, triangles):
    lines = ["solid box"]
    for t in triangles:
        lines += ["  facet normal 0 0 0", "    outer loop"]
        lines += [f"      vertex {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices[t]]
        lines += ["    endloop", "  endfacet"]
    path.write_text("\n".join(lines + ["endsolid box\n"]))
    return path


def obj(path, vertices, triangles):
    text = ([f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices]
            + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in triangles])
    path.write_text("# a box\n" + "\n".join(text) + "\n")
    return path


def with_platform(fields: str) -> str:
    text = robot_file.builtin_text("constrained8")
    assert "[platform]" in text
    return text.replace("[platform]", "[platform]\n" + fields + "\n#", 1)


@pytest.mark.parametrize("write", [binary_stl, ascii_stl, obj])
def test_a_mesh_file_gives_its_vertices(tmp_path, write):
    path = write(tmp_path / ("box.obj" if write is obj else "box.stl"), CORNERS, TRIANGLES)
    points = read_mesh_vertices(path)
    expected = np.unique(CORNERS.astype(np.float32 if write is binary_stl else float).astype(float), axis=0)
    np.testing.assert_array_equal(points, expected)


def test_a_binary_stl_whose_header_says_solid_is_read_as_binary(tmp_path):
    path = binary_stl(tmp_path / "box.stl", CORNERS, TRIANGLES, header=b"solid exported by a CAD tool")
    assert len(read_mesh_vertices(path)) == 8


@pytest.mark.compiler
@pytest.mark.parametrize("unit, scale", [("m", None), ("mm", 0.001)])
def test_the_mesh_is_the_shape_its_vertices_give(tmp_path, unit, scale):
    """A robot file's mesh (in m, or in mm with mesh_scale = 0.001) is the platform shape
    that [platform] shape with the same vertices is: the same hull, the same clearances."""
    factor = 1.0 if scale is None else 1 / scale
    binary_stl(tmp_path / "box.stl", factor * CORNERS, TRIANGLES)
    fields = 'mesh = "box.stl"' + ("" if scale is None else f"\nmesh_scale = {scale}")
    from_mesh = robot_file.loads(with_platform(fields), folder=tmp_path)
    from_vertices = robot_file.loads(with_platform("shape = " + json.dumps(CORNERS.tolist())))
    shape, expected = from_mesh.platform_shape, from_vertices.platform_shape
    assert shape is not None and expected is not None
    assert shape.volume == pytest.approx(0.5 * 0.5 * 0.4, rel=1e-6)
    np.testing.assert_allclose(np.sort(shape.vertices, axis=0), np.sort(expected.vertices, axis=0), atol=1e-7)
    robot = from_mesh.robot
    rng = np.random.default_rng(4)
    poses = np.column_stack([rng.uniform(-1.5, 1.5, (200, 2)), rng.uniform(0.5, 2.5, 200),
                             rng.uniform(-0.6, 0.6, (200, 3))])
    ours = kinds.platform_penetration(robot, poses, shape)
    theirs = kinds.platform_penetration(robot, poses, expected)
    assert (theirs > 0).any()  # some cable runs through the box somewhere: the check sees it
    np.testing.assert_allclose(ours, theirs, atol=1e-6)
    # a run's robot.toml is self-contained: the mesh's hull written as the shape
    again = robot_file.loads(robot_file.dump(from_mesh))
    np.testing.assert_array_equal(again.platform_shape.vertices, shape.vertices)


def test_a_concave_mesh_counts_as_its_convex_hull(tmp_path):
    """An L-shaped prism (a notch cut from the box) is checked as the whole box: a cable
    through the notch counts as touching the platform (conservative, documented)."""
    notch = CORNERS.copy()
    notch[7] = [0.0, 0.0, 0.2]  # a corner pushed in: the notch's inner corner, inside the box's hull
    points = np.vstack([CORNERS, notch[7]])
    obj(tmp_path / "l.obj", points, TRIANGLES)
    cfg = robot_file.loads(with_platform('mesh = "l.obj"'), folder=tmp_path)
    assert cfg.platform_shape is not None
    assert cfg.platform_shape.volume == pytest.approx(0.5 * 0.5 * 0.4)
    assert len(cfg.platform_shape.vertices) == 8  # the interior point is no vertex of the hull


@pytest.mark.parametrize("make, message", [
    (lambda d: (d / "box.ply").write_text("ply"), "a platform mesh is an .stl or .obj file, not .ply"),
    (lambda d: None, "box.stl: cannot be read"),
    (lambda d: (d / "box.stl").write_bytes(b"\0" * 84 + b"\1" * 30),
     "neither ASCII STL (it does not start with 'solid') nor binary STL (114 bytes"),
    (lambda d: (d / "box.stl").write_text("solid x\n vertex 1 2\nendsolid\n"),
     "line 2 is no vertex of three numbers: 'vertex 1 2'"),
    (lambda d: (d / "box.stl").write_text("solid x\n vertex 1 2 nan\nendsolid\n"), "vertex 0 is not finite"),
    (lambda d: (d / "box.stl").write_text("solid empty\nendsolid\n"), "has no vertex"),
])
def test_a_bad_mesh_file_is_refused_naming_it(tmp_path, make, message):
    make(tmp_path)
    name = "box.ply" if "ply" in message else "box.stl"
    with pytest.raises(MeshError, match="box") as caught:
        read_mesh_vertices(tmp_path / name)
    assert message in str(caught.value)
    with pytest.raises(robot_file.RobotFileError) as error:
        robot_file.loads(with_platform(f'mesh = "{name}"'), folder=tmp_path)
    assert "platform.mesh: " in str(error.value) and message in str(error.value)


@pytest.mark.parametrize("fields, message", [
    ('mesh = "box.stl"\nshape = ' + json.dumps(CORNERS.tolist()),
     "platform.mesh: give the platform's shape once"),
    ("mesh_scale = 0.001", "platform.mesh_scale: belongs to platform.mesh, which is not given"),
    ('mesh = "box.stl"\nmesh_scale = 0.0', "platform.mesh_scale must be in (0, 1000]"),
    ('mesh = "flat.stl"', "platform.mesh: the vertices span no volume"),
    ('mesh = "box.stl"\nmesh_scale = 0.2', "platform.mesh: cables[0].platform_anchor lies"),  # twice the box
])
def test_bad_mesh_fields_are_refused_by_name(tmp_path, fields, message):
    binary_stl(tmp_path / "box.stl", CORNERS * 10, TRIANGLES)  # in tenths of a metre: 0.1 is the box
    flat = CORNERS.copy()
    flat[:, 2] = 0.0
    binary_stl(tmp_path / "flat.stl", flat, TRIANGLES)
    with pytest.raises(robot_file.RobotFileError) as error:
        robot_file.loads(with_platform(fields), folder=tmp_path)
    assert message in str(error.value)
