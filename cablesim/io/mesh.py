"""Platform meshes: the vertices of an STL (binary or ASCII) or Wavefront OBJ file.

A robot file's ``[platform] mesh = "platform.stl"`` gives the platform's shape for the
interference check as a CAD export; the check takes the convex hull of the vertices
(:class:`cablesim.analysis.kinds.ConvexShape`), so a concave notch counts as solid: a cable
that would pass through it is reported as touching the platform (conservative).

STL carries no unit: ``mesh_scale`` (m per file unit, 0.001 for a file in millimetres)
converts it. The vertices are in the body frame, relative to the platform's reference
point, as the anchors are.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from cablesim.io import inputs

MAX_MESH_BYTES = 200_000_000  # 4 million triangles of binary STL
_STL_HEADER = 80
_STL_TRIANGLE = 50  # normal and three vertices (12 float32) and a uint16


class MeshError(ValueError):
    """A mesh file that cannot be read, with the file and the reason."""


def read_mesh_vertices(path: str | Path) -> np.ndarray:
    """The distinct vertices (k, 3) of the mesh file ``path`` in its own units, by its
    suffix: ``.stl`` (binary, told by its size, or ASCII) or ``.obj``.

    Raises :class:`MeshError` naming the file and what is wrong: unreadable, an unknown
    suffix, a truncated binary STL, an ASCII line that is no vertex, a non-finite
    coordinate, or no vertex at all."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".stl", ".obj"):
        raise MeshError(f"{path}: a platform mesh is an .stl or .obj file, not "
                        f"{suffix or 'a file without suffix'}")
    try:
        raw = inputs.read_bytes(path, "mesh file", MAX_MESH_BYTES)
    except inputs.InputRefused as error:
        raise MeshError(f"{path}: {error.reason}") from None
    points = _stl(path, raw) if suffix == ".stl" else _vertex_lines(path, raw, b"v")
    if points.size == 0:
        raise MeshError(f"{path}: has no vertex")
    if not np.isfinite(points).all():
        row = int(np.argmin(np.isfinite(points).all(axis=1)))
        raise MeshError(f"{path}: vertex {row} is not finite: {points[row].tolist()}")
    return np.unique(points, axis=0)


def _stl(path: Path, raw: bytes) -> np.ndarray:
    count = struct.unpack_from("<I", raw, _STL_HEADER)[0] if len(raw) >= _STL_HEADER + 4 else 0
    if count and len(raw) == _STL_HEADER + 4 + _STL_TRIANGLE * count:  # binary, whatever its header says
        record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
        triangles = np.frombuffer(raw, record, count, _STL_HEADER + 4)
        return triangles["vertices"].reshape(-1, 3).astype(float)
    if not raw.lstrip().startswith(b"solid"):
        raise MeshError(f"{path}: neither ASCII STL (it does not start with 'solid') nor binary STL "
                        f"({len(raw)} bytes, where a header saying {count} triangles needs "
                        f"{_STL_HEADER + 4 + _STL_TRIANGLE * count})")
    return _vertex_lines(path, raw, b"vertex")


def _vertex_lines(path: Path, raw: bytes, keyword: bytes) -> np.ndarray:
    """The three numbers after ``keyword`` on every line that starts with it."""
    points = []
    for number, line in enumerate(raw.splitlines(), start=1):
        words = line.split()
        if not words or words[0] != keyword:
            continue
        try:
            points.append([float(w) for w in words[1:4]])
        except ValueError:
            points.append([])
        if len(points[-1]) != 3:
            text = line.decode("utf-8", "replace").strip()
            raise MeshError(f"{path}: line {number} is no vertex of three numbers: {text[:80]!r}")
    return np.array(points, dtype=float).reshape(-1, 3)
