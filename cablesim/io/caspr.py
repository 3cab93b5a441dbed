"""Robots from CASPR's model files: read a body and a cable XML, write a cablesim robot file.

CASPR (github.com/darwinlau/CASPR) describes a cable robot in two XML files: the bodies
(links, their joints and mass properties) and the cables (named cable sets, each cable
with its force limits and attachments). cablesim models one rigid platform on a 6-DOF
joint with straight cables between a base point and a platform point, so this module
reads exactly that: a single ``link_rigid`` on a ``SPATIAL_EULER_XYZ`` joint, with
``cable_ideal`` and ``cable_linear_spring`` (elastic: its ``K`` is the axial stiffness EA)
cables from a base point or a ``base_rotating_pulley`` (a swivel pulley, as robot files
hold them) to a platform point. Anything in the files that would change the model (more
links, another joint, screw-drive pulleys, passive or variable-stiffness cables, a cable over
several segments, an element this reader does not know, lengths in millimetres) is
refused by name with :class:`CasprImportError`, every problem at once and one root cause
once; elements that do not change the model (display settings, the end-effector point,
cable diameters, CASPR's trajectories and operational spaces, the other cable sets) are
listed in the written file's header, so nothing is dropped without a word. Every string
from the files is quoted and escaped there, and the written file is read back and
compared with what was meant (:func:`verify_robot_file`).

* Pulleys (``BaseRotatingPulleyAttachment``): ``fixed_location`` is where the cable from
  the winch first touches the wheel, ``cable_entry_vector`` the direction it runs in; the
  wheel swivels about that line. cablesim's pulley has b = fixed_location and the swivel
  axis pointing back towards the winch, s = −entry/|entry| (the same wrap and leave point
  as CASPR's ``ComputePulleyLeavingLocation``, checked by tests/io/test_caspr.py).
* The joint's range ``q_min`` … ``q_max``: its x, y, z, placed as the home pose is (parent
  location + (x, y, z) + R r_G at R = 1, :attr:`CasprModel.frame`), is the robot file's
  ``[simulation]`` frame (where a run stops, and what ``cablesim excite`` keeps to) and its
  ``[workspace]`` grid. Its angles bound CASPR's α, β, γ, not cablesim's θ, and are not
  mapped; the header says so unless each is a full turn (every orientation either way).
* CASPR writes an "unbounded" cable as ``force_max`` 9999999999: from UNBOUNDED_FORCE_N
  up it is written as a stated limit (:attr:`CasprModel.unbounded_limit`), because the
  closed-form and QP distributions need finite limits.

Conventions, read from CASPR's source (``src/Model/``):

* ``SpatialEulerXYZ``: q = [x, y, z, α, β, γ]. The joint frame's origin sits at
  r_parent + (x, y, z) in the world (``SystemModelBodies.update``, r_OP = R_peᵀ (r_Parent +
  r_rel)), and R = Rx(α)·Ry(β)·Rz(γ) maps body to world (``SphericalEulerXYZ.
  RelRotationMatrix``). cablesim's q = [x, y, z, θ1, θ2, θ3] is the pose of the centre of
  mass C with R = Rz(θ3)·Ry(θ2)·Rx(θ1). A CASPR pose becomes a cablesim pose through the
  rotation matrix (the same matrix, other angles) and c = r_parent + (x, y, z) + R r_G,
  r_G the ``<com_location>`` in the joint frame (:meth:`CasprModel.pose`).
* Attachments (``CableAttachmentPoint``): a platform point given relative to the joint
  (``attachment_reference="joint"``) is at r_A − r_G from C, one given relative to the
  centre of mass (``"com"``) at r_A; base points (link 0) are world coordinates either way.
  cablesim's 7-parameter model needs the anchors relative to C, so joint-relative points
  are shifted (a 10-parameter model could keep the joint as the reference point).
* Inertia (``BodyModelRigid.LoadXmlObj``): I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz,
  Izz]], so the products already are tensor entries, as in cablesim. ``ref="joint"``
  values are about the joint origin and are moved to C as CASPR does,
  I_C = I_O − m (|r_G|² 1 − r_G r_Gᵀ).
* Gravity: 9.81 m/s² along −z (``SystemModel.GRAVITY_CONSTANT``).

The XML is parsed by expat with internal DTD subsets and entity references refused (a
CASPR file has only a ``<!DOCTYPE ... SYSTEM "...">`` line, which is accepted and never
fetched).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import re
import stat
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple
from xml.parsers import expat

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.analysis import workspace
from cablesim.identification.excitation import ANGLE_LIMIT_DEG
from cablesim.io import datafile, inputs, output, robot_file, toml
from cablesim.model import geometry, parameters
from cablesim.model.cables import CableModel, make_model
from cablesim.model.robot import POINT_ANCHOR_AXIS, STANDARD_GRAVITY, CableRobot
from cablesim.model.trajectories import PaperTrajectory

# The first line of every file the importer writes: only such a file may be overwritten.
MARKER = "# Written by `cablesim import caspr`"
JOINT_TYPE = "SPATIAL_EULER_XYZ"
# CASPR's joints of planar and point-mass models, by what cablesim makes of them: the motion
# pattern a robot file takes (motion = "..."), which this importer does not write yet, or why
# none fits as the model stands.
_BY_HAND = ("; write its robot file by hand (cablesim/robots/kntu-planar.toml is one, of CASPR's "
            "KNTU_planar)")
PATTERN_JOINTS = {
    "PLANAR_XZ": "a planar body in the vertical x-z plane: cablesim's 1R2T motion pattern "
                 '(motion = "1R2T"), which robot files take but this importer does not write yet' + _BY_HAND,
    "P_XZ": 'a point mass in the vertical x-z plane: cablesim\'s 2T motion pattern (motion = "2T"), which '
            "robot files take but this importer does not write yet" + _BY_HAND,
    "PLANAR_XY": "a planar body in the horizontal x-y plane, which gravity (−z) does not act in: cablesim's "
                 "planar patterns are vertical (x-z); turn the model into the x-z plane" + _BY_HAND,
    "P_XY": "a point mass in the horizontal x-y plane, which gravity (−z) does not act in: cablesim's planar "
            "patterns are vertical (x-z); turn the model into the x-z plane" + _BY_HAND,
    "PLANAR_YZ": "a planar body in the vertical y-z plane: cablesim's planar patterns are in the x-z plane; "
                 "turn the model by 90° about z" + _BY_HAND,
}
INERTIA_TAGS = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
# The proposed trajectory: the paper's scenario (10 s, a circle at rest at both ends, 5°
# oscillations at 0.5/0.4/0.3 Hz, whole periods), moved to the robot's home and sized to it.
# Its radius is a tenth of the base's smaller horizontal half-width; a circle wider than
# MAX_RADIUS_M takes a multiple of 10 s, so that its peak acceleration stays that of 0.35 m
# in 10 s (0.05 g); radius and amplitude are halved until the cables can produce the
# motion's wrench with a margin of MARGIN_SHARE of the static margin at the centre, and
# the path keeps FRAME_CLEARANCE_SHARE of the radius from the faces of the frame.
TRAJECTORY_DURATION_S = 10.0
RADIUS_SHARE = 0.1
MAX_RADIUS_M = 0.35
AMPLITUDE_DEG = 5.0
MARGIN_SHARE = 0.25
FRAME_CLEARANCE_SHARE = 0.1  # of the radius: the path's least distance from the frame's faces
HALVINGS = 6
# The home pose is the trajectory's centre if its static margin is at least this share of
# the best margin on a grid of the joint's range; otherwise the best grid point is.
HOME_MARGIN_SHARE = 0.25
CENTRE_GRID = 15
# CASPR's "unbounded" force_max (9999999999 in its examples): any limit from here up,
# beyond every real cable of its library (FAST's 1.2e6 N), is taken for that sentinel. The
# distribution of n ≠ 6 cables aims at the middle of finite limits, so it is written as
# UNBOUNDED_WEIGHTS times the platform's weight, and the file says so.
UNBOUNDED_FORCE_N = 1e9
UNBOUNDED_WEIGHTS = 10.0
# Lengths beyond these are taken for millimetres (CASPR's library: FAST's platform anchors
# reach 6.5 m from its centre, its base is 600 m across).
MAX_PLATFORM_RADIUS_M = 20.0
MAX_BASE_EXTENT_M = 2000.0
MAX_LISTED = 12  # trajectories or operational spaces named in the header, at most
# An angle range at least this wide is a full turn (CASPR's files write ±3.1416 or ±3.14159).
FULL_TURN_RAD = 2 * math.pi - 1e-3


class TensionChoice(NamedTuple):
    """How the imported robot distributes its tensions, and why (the file's comment)."""

    method: str
    floor: float  # N, the pretension kept in every cable
    reason: str


class CasprImportError(ValueError):
    """CASPR files that cannot be imported; ``problems`` lists every reason."""

    def __init__(self, source: str, problems: list[str]) -> None:
        self.problems = problems
        listing = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: {len(problems)} problem(s) importing the CASPR model:\n{listing}")


# ------------------------------------------------------------------------ rotations
def caspr_rotation(angles: ArrayLike) -> np.ndarray:
    """R = Rx(α)·Ry(β)·Rz(γ) of CASPR's XYZ Euler angles [α, β, γ] (rad), body to world."""
    a, b, g = (float(v) for v in np.asarray(angles, dtype=float))
    rx = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a)], [0.0, math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0.0, math.sin(b)], [0.0, 1.0, 0.0], [-math.sin(b), 0.0, math.cos(b)]])
    rz = np.array([[math.cos(g), -math.sin(g), 0.0], [math.sin(g), math.cos(g), 0.0], [0.0, 0.0, 1.0]])
    return rx @ ry @ rz


def euler_angles(rotation: ArrayLike) -> np.ndarray:
    """cablesim's [θ1, θ2, θ3] (rad) with R = Rz(θ3)·Ry(θ2)·Rx(θ1), |θ2| < π/2.

    From R[2, 0] = −sin θ2, R[2, 1] = sin θ1 cos θ2, R[2, 2] = cos θ1 cos θ2,
    R[1, 0] = sin θ3 cos θ2, R[0, 0] = cos θ3 cos θ2. ValueError at cos θ2 = 0, where
    θ1 and θ3 turn about the same axis and only their sum or difference is defined.
    """
    r = np.asarray(rotation, dtype=float)
    cos2 = math.hypot(r[0, 0], r[1, 0])
    if cos2 < checks.EULER_SINGULARITY_COS:  # θ1 and θ3 turn about one axis: not separable
        raise ValueError(
            "the orientation has θ2 = ±90° in cablesim's angles R = Rz(θ3)·Ry(θ2)·Rx(θ1), where "
            "they are singular; turn the platform's body frame or the pose"
        )
    return np.array([math.atan2(r[2, 1], r[2, 2]), math.atan2(-r[2, 0], cos2),
                     math.atan2(r[1, 0], r[0, 0])])


# ------------------------------------------------------------------------ the model
@dataclass(frozen=True)
class CasprCable:
    """One ``cable_ideal`` or ``cable_linear_spring`` as the file gives it."""

    name: str
    reference: str  # attachment_reference: "joint" or "com"
    base_location: np.ndarray  # (3,) link 0, world frame (a pulley's <fixed_location>)
    platform_location: np.ndarray  # (3,) link 1, relative to the joint or the centre of mass
    force_min: float
    force_max: float
    pulley_radius: float = 0.0  # <base_rotating_pulley>: the wheel's radius (m); 0: a point
    cable_entry: np.ndarray | None = None  # its <cable_entry_vector> (the cable's way in)
    # <cable_linear_spring>'s <K> (N): CASPR's spring constant is K/length, so K is EA
    axial_stiffness: float | None = None

    @property
    def model(self) -> CableModel:
        if self.axial_stiffness is None:
            return make_model("rigid", self.name)
        return make_model("elastic", self.name, axial_stiffness=self.axial_stiffness)

    @property
    def pulley_axis(self) -> np.ndarray:
        """cablesim's swivel axis: the unit vector back towards the winch, −entry/|entry|
        (CASPR's cable_entry_vector is the direction the cable runs into the pulley)."""
        if self.cable_entry is None:
            return np.array(POINT_ANCHOR_AXIS)
        return -self.cable_entry / np.linalg.norm(self.cable_entry)


@dataclass(frozen=True)
class CasprModel:
    """What cablesim takes from a CASPR body file and one cable set."""

    bodies_path: str
    cables_path: str
    link_name: str
    mass: float
    com_location: np.ndarray  # (3,) r_G, joint frame
    inertia_reference: str  # "com" or "joint"
    inertia_given: dict[str, float]  # Ixx ... Iyz as in the file
    parent_location: np.ndarray  # (3,) r_parent
    q_initial: np.ndarray  # (6,) CASPR joint coordinates
    q_min: np.ndarray
    q_max: np.ndarray
    cable_set: str
    cable_set_reason: str  # why this set: chosen, or the file's default
    other_cable_sets: tuple[tuple[str, str], ...]  # (id, what it holds or why it would be refused)
    cables: tuple[CasprCable, ...]
    not_imported: tuple[str, ...]  # elements that do not change the model, for the header
    sibling_notes: tuple[str, ...] = ()  # the trajectories and operational spaces beside them

    @property
    def inertia(self) -> np.ndarray:
        """(3, 3) inertia about the centre of mass, body frame."""
        i = self.inertia_given
        tensor = np.array([[i["Ixx"], i["Ixy"], i["Ixz"]],
                           [i["Ixy"], i["Iyy"], i["Iyz"]],
                           [i["Ixz"], i["Iyz"], i["Izz"]]])
        if self.inertia_reference == "joint":
            r = self.com_location
            tensor = tensor - self.mass * (float(r @ r) * np.eye(3) - np.outer(r, r))
        return tensor

    @property
    def params(self) -> np.ndarray:
        """ρ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the centre of mass."""
        i = self.inertia
        return np.array([self.mass, i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])

    @property
    def platform_anchors(self) -> np.ndarray:
        """(n, 3) a_i relative to the centre of mass, body frame."""
        return np.array([c.platform_location - (self.com_location if c.reference == "joint" else 0.0)
                         for c in self.cables])

    @property
    def base_anchors(self) -> np.ndarray:
        """(n, 3) b_i, world frame."""
        return np.array([c.base_location for c in self.cables])

    @property
    def frame(self) -> geometry.Bounds:
        """The box of the centre of mass that the joint's range [q_min, q_max] of x, y, z
        gives at Θ = 0, placed as :meth:`pose` places it (parent location + (x, y, z) +
        com_location), to 15 significant digits as the robot file holds it."""
        low, high = (self.parent_location + q[:3] + self.com_location for q in (self.q_min, self.q_max))
        return tuple((float(f"{lo:.15g}") + 0.0, float(f"{hi:.15g}") + 0.0)  # type: ignore[return-value]
                     for lo, hi in zip(low, high, strict=True))

    @property
    def every_orientation(self) -> bool:
        """Whether the joint's angle ranges are each a full turn: every orientation, in CASPR's
        angles and in cablesim's alike."""
        return bool(np.all(self.q_max[3:] - self.q_min[3:] >= FULL_TURN_RAD))

    def pose(self, q_caspr: ArrayLike) -> np.ndarray:
        """The cablesim pose [c, θ1, θ2, θ3] of a CASPR pose [x, y, z, α, β, γ]."""
        q = np.asarray(q_caspr, dtype=float)
        rotation = caspr_rotation(q[3:])
        centre = self.parent_location + q[:3] + rotation @ self.com_location
        return np.concatenate([centre, euler_angles(rotation)])

    @property
    def tension_max(self) -> np.ndarray:
        """(n,) the upper limits cablesim uses: CASPR's force_max, or for a sentinel of
        "unbounded" (at least UNBOUNDED_FORCE_N) the stated :meth:`unbounded_limit`."""
        return np.array([self.unbounded_limit if c.force_max >= UNBOUNDED_FORCE_N else c.force_max
                         for c in self.cables])

    @property
    def unbounded_limit(self) -> float:
        """The limit written for CASPR's "unbounded" force_max: UNBOUNDED_WEIGHTS times the
        platform's weight (at least twice the largest force_min), to 3 significant digits."""
        limit = max(UNBOUNDED_WEIGHTS * self.mass * STANDARD_GRAVITY,
                    2.0 * max(c.force_min for c in self.cables))
        return float(f"{limit:.3g}")

    @property
    def unbounded_cables(self) -> list[int]:
        return [k for k, c in enumerate(self.cables) if c.force_max >= UNBOUNDED_FORCE_N]

    def robot(self, name: str, distribution: TensionChoice | None = None) -> CableRobot:
        """The robot, its tensions distributed as :attr:`distribution` chooses (or as given)."""
        choice = distribution or self.distribution
        return CableRobot(
            self.platform_anchors, self.base_anchors, self.params, STANDARD_GRAVITY,
            tension_min=[c.force_min for c in self.cables], tension_max=self.tension_max,
            tension_floor=choice.floor, tension_method=choice.method,
            pulley_radii=[c.pulley_radius for c in self.cables],
            pulley_axes=[c.pulley_axis for c in self.cables],
            cable_models=[c.model for c in self.cables], name=name,
        )

    @functools.cached_property
    def distribution(self) -> TensionChoice:
        """The robot file's ``[tensions] method`` (and ``floor``): ``exact`` for 6 cables,
        otherwise ``closed-form``, unless its tensions at home exceed
        :data:`cablesim.checks.TENSIONS_ABOVE_WEIGHT` platform weights. Then CASPR's limits
        are ratings far above the load, which closed-form (the middle of the limits) would
        follow, so the choice is the least tensions (``min-2-norm``) above a floor of the
        weight shared over the cables (where it is above a cable's own lower limit), which
        keeps every cable taut at home."""
        n = len(self.cables)
        if n == 6:
            return TensionChoice("exact", 0.0, "cablesim's choice (exact for 6 cables)")
        closed_form = TensionChoice("closed-form", 0.0, "cablesim's choice (exact for 6 cables)")
        weight = self.mass * STANDARD_GRAVITY
        home, still = self.pose(self.q_initial), np.zeros(6)
        try:
            peak = float(self.robot("home", closed_form).inverse_dynamics(home, still, still).max())
        except ValueError:  # no tensions at home: nothing to compare with the weight
            return closed_form
        if not peak > checks.TENSIONS_ABOVE_WEIGHT * weight:
            return closed_form
        floor = float(f"{weight / n:.3g}")
        if floor <= min(c.force_min for c in self.cables):  # every cable's limit holds it already
            floor = 0.0
        least = TensionChoice("min-2-norm", floor, (
            f"cablesim's choice: closed-form's tensions at home reach {peak:.3g} N, "
            f"{peak / weight:.3g} weights"))
        try:
            self.robot("home", least).inverse_dynamics(home, still, still)
        except ValueError:  # the floor cannot be held at home: the least tensions without one
            return least._replace(floor=0.0)
        return least


# ------------------------------------------------------------------------ XML
def _parse(path: Path) -> ET.Element:
    """The element tree of an XML file. Internal DTD subsets (where entities are declared,
    which can expand without bound) and entity references (expat drops undeclared ones
    silently when a DOCTYPE names an external DTD) are refused."""
    try:
        data = inputs.read_bytes(path, "CASPR model file")
    except inputs.InputRefused as error:
        raise CasprImportError(str(path), [error.reason]) from None
    entity = _UNDECLARED_ENTITY.search(data)
    if entity:
        raise CasprImportError(str(path), [f"uses the XML entity {entity.group().decode(errors='replace')}; "
                                           "CASPR files use none, refused"])
    builder = ET.TreeBuilder()
    parser = expat.ParserCreate()
    parser.buffer_text = True

    def doctype(name: str, system_id: str | None, public_id: str | None, internal: int) -> None:
        if internal:
            raise CasprImportError(str(path), [f"has an internal DTD subset (<!DOCTYPE {name} [...]>); "
                                               "CASPR files have none, refused"])

    parser.StartDoctypeDeclHandler = doctype
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(data, True)
    except expat.ExpatError as error:
        raise CasprImportError(str(path), [f"not well-formed XML: {error}"]) from error
    return builder.close()


# An entity reference other than XML's five predefined ones or a character reference.
_UNDECLARED_ENTITY = re.compile(rb"&(?!(?:lt|gt|amp|quot|apos);|#)[^;\s]*;?")


class _Reader:
    """Reads elements of one file and collects every problem instead of stopping."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.problems: list[str] = []
        self.not_imported: list[str] = []
        # Set when the bodies file has several links: cables on links other than 0 and 1
        # are then skipped without a problem each (the root cause is reported once).
        self.multi_link = False
        self.skipped_links: set[str] = set()

    def problem(self, where: str, message: str) -> None:
        self.problems.append(f"{where}: {message}")

    def children(self, element: ET.Element, where: str,
                 known: dict[str, str | None]) -> dict[str, ET.Element]:
        """The child elements by tag. ``known`` maps each allowed tag to None (read) or to
        a reason it is not imported (noted in the header); others are problems."""
        found: dict[str, ET.Element] = {}
        for child in element:
            tag = child.tag
            if tag not in known:
                self.problem(where, f"unsupported element <{tag}> (cablesim reads {', '.join(known)})")
            elif tag in found:
                self.problem(where, f"element <{tag}> appears more than once")
            else:
                found[tag] = child
                reason = known[tag]
                if reason is not None:
                    given = toml.string(_text(child)) if _text(child) else "empty"
                    self.not_imported.append(f"{where}/{tag}: {reason} ({given})")
        return found

    def attributes(self, element: ET.Element, where: str, known: dict[str, str | None]) -> None:
        for key, value in element.attrib.items():
            if key not in known:
                self.problem(where, f"unsupported attribute {key}={value!r}")
            elif known[key] is not None:
                self.not_imported.append(f"{where}@{key}: {known[key]} ({toml.string(value)})")

    def required(self, found: dict[str, ET.Element], tag: str, where: str) -> ET.Element | None:
        if tag not in found:
            self.problem(where, f"missing element <{tag}>")
            return None
        return found[tag]

    def numbers(self, text: str | None, count: int, where: str) -> np.ndarray:
        parts = (text or "").split()
        try:
            values = np.array([float(p) for p in parts])
        except ValueError:
            values = np.array([])
        if values.size != count or not np.all(np.isfinite(values)):
            self.problem(where, f"expected {count} finite number(s), got {text!r}")
            return np.full(count, math.nan)
        return values

    def number(self, element: ET.Element | None, where: str) -> float:
        if element is None:
            return math.nan
        return float(self.numbers(_text(element), 1, where)[0])

    def vector(self, element: ET.Element | None, where: str) -> np.ndarray:
        if element is None:
            return np.full(3, math.nan)
        return self.numbers(_text(element), 3, where)


def _text(element: ET.Element) -> str:
    return (element.text or "").strip()


def _element_name(element: ET.Element) -> str:
    return f"<{element.tag}{''.join(f' {k}={v!r}' for k, v in element.attrib.items())}>"


# ------------------------------------------------------------------------ reading
@dataclass
class _Body:
    link_name: str
    mass: float
    com_location: np.ndarray
    inertia_reference: str
    inertia_given: dict[str, float]
    parent_location: np.ndarray
    q_initial: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray


def _read_bodies(path: Path, read: _Reader) -> _Body | None:
    root = _parse(path)
    if root.tag != "bodies_system":
        read.problem("root", f"expected <bodies_system> (a CASPR bodies file), got <{root.tag}>")
        return None
    found = read.children(root, "bodies_system", {"links": None})
    links = read.required(found, "links", "bodies_system")
    if links is None:
        return None
    read.attributes(links, "links", {"display_range": "CASPR's plot range",
                                     "view_angle": "CASPR's plot view"})
    rigid = [link for link in links if link.tag == "link_rigid"]
    others = [link for link in links if link.tag != "link_rigid"]
    for link in others:
        read.problem("links", f"unsupported link type {_element_name(link)}: cablesim models one "
                     "rigid platform")
    read.multi_link = bool(others)
    if len(rigid) != 1:
        names = ", ".join(repr(link.get("name", "?")) for link in rigid)
        read.problem("links", f"the file has {len(rigid)} rigid links ({names}): cablesim models a single "
                     "rigid platform; multi-link bodies are not supported")
        read.multi_link = len(rigid) > 1 or bool(others)
        return None
    link = rigid[0]
    where = f"link_rigid {link.get('name', '?')!r}"
    read.attributes(link, where, {"num": None, "name": None})
    if link.get("num") != "1":
        read.problem(where, f"expected num=\"1\" for the only link, got {link.get('num')!r}")
    parts = read.children(link, where, {"joint": None, "physical": None, "parent": None})

    joint = read.required(parts, "joint", where)
    q_initial = q_min = q_max = np.full(6, math.nan)
    if joint is not None:
        read.attributes(joint, f"{where}/joint", {"type": None, "q_initial": None, "q_min": None,
                                                  "q_max": None})
        kind = str(joint.get("type"))
        if kind in PATTERN_JOINTS:  # its coordinates are not the six read below: the one problem
            read.problem(f"{where}/joint", f"type {kind!r} is not supported: {PATTERN_JOINTS[kind]}")
            return None
        if kind != JOINT_TYPE:
            read.problem(f"{where}/joint", f"type {kind!r} is not supported: cablesim "
                         f"models a free platform, CASPR's {JOINT_TYPE} joint")
        for key in ("q_initial", "q_min", "q_max"):
            if key not in joint.attrib:
                read.problem(f"{where}/joint", f"missing attribute {key} (6 numbers)")
        q_initial, q_min, q_max = (read.numbers(joint.get(key, ""), 6, f"{where}/joint@{key}")
                                   for key in ("q_initial", "q_min", "q_max"))
        for k, axis in enumerate("xyz"):  # the range of x, y, z becomes the robot file's frame
            low, high, home = q_min[k], q_max[k], q_initial[k]
            if not np.all(np.isfinite([low, high, home])):
                continue  # reported above
            if low >= high:
                read.problem(f"{where}/joint@q_min", f"{axis}: q_min {low:g} m is not below q_max {high:g} m "
                             "(the joint's range of x, y, z becomes the robot's frame)")
            elif not low <= home <= high:
                read.problem(f"{where}/joint@q_initial", f"{axis} = {home:g} m is outside the joint's range "
                             f"[{low:g}, {high:g}] m")

    mass, com, reference, inertia = math.nan, np.full(3, math.nan), "com", {}
    physical = read.required(parts, "physical", where)
    if physical is not None:
        pw = f"{where}/physical"
        items = read.children(physical, pw, {
            "mass": None, "com_location": None, "inertia": None,
            "end_location": "CASPR's end-effector point, not used (cablesim tracks the centre of mass)",
        })
        mass = read.number(read.required(items, "mass", pw), f"{pw}/mass")
        if math.isfinite(mass) and mass <= 0:
            read.problem(f"{pw}/mass", f"expected a positive mass (kg), got {mass}")
        com = read.vector(read.required(items, "com_location", pw), f"{pw}/com_location")
        inertia_element = read.required(items, "inertia", pw)
        if inertia_element is not None:
            iw = f"{pw}/inertia"
            read.attributes(inertia_element, iw, {"ref": None})
            reference = inertia_element.get("ref", "")
            if reference not in ("com", "joint"):
                read.problem(iw, f"ref must be \"com\" or \"joint\", got {reference!r}")
            entries = read.children(inertia_element, iw, dict.fromkeys(INERTIA_TAGS))
            inertia = {tag: read.number(read.required(entries, tag, iw), f"{iw}/{tag}")
                       for tag in INERTIA_TAGS}

    parent_location = np.full(3, math.nan)
    parent = read.required(parts, "parent", where)
    if parent is not None:
        items = read.children(parent, f"{where}/parent", {"num": None, "location": None})
        number = read.required(items, "num", f"{where}/parent")
        if number is not None and _text(number) != "0":
            read.problem(f"{where}/parent/num",
                         f"the platform must hang from the base (0), got {_text(number)!r}")
        parent_location = read.vector(read.required(items, "location", f"{where}/parent"),
                                      f"{where}/parent/location")
    return _Body(link.get("name", ""), mass, com, reference, inertia, parent_location,
                 q_initial, q_min, q_max)


# CASPR's other cable models and attachments (SystemModelCables, CableModelBase): known,
# but not what cablesim models (a passive spring has no winch; the others a variable stiffness).
ELASTIC_CABLE = "cable_linear_spring"
OTHER_CABLE_MODELS = ("cable_passive_linear_spring", "cable_vsd_torsion_spring",
                      "cable_vsd_flexure_linear", "cable_vsd_polynomial", "muscle_hill_type",
                      "pneumatic_artificial_muscle")
PULLEY_ATTACHMENTS = ("screw_base_rotating_pulley",)  # refused; base_rotating_pulley is read


def _read_cables(path: Path, read: _Reader, cable_set: str | None
                 ) -> tuple[str, str, tuple[tuple[str, str], ...], list[CasprCable]]:
    root = _parse(path)
    if root.tag != "cables":
        read.problem("root", f"expected <cables> (a CASPR cables file), got <{root.tag}>")
        return "", "", (), []
    read.attributes(root, "cables", {"default_cable_set": None})
    sets = {}
    for child in root:
        if child.tag != "cable_set":
            read.problem("cables", f"unsupported element <{child.tag}> (cablesim reads cable_set)")
        elif child.get("id") in sets:
            read.problem("cables", f"two cable sets have the id {child.get('id')!r}")
        else:
            sets[child.get("id", "")] = child
    default = root.get("default_cable_set")
    if cable_set is not None:
        chosen, reason = cable_set, "chosen with --cable-set"
    elif default:
        chosen, reason = default, "the file's default_cable_set"
    elif len(sets) == 1:
        chosen, reason = next(iter(sets)), "the file's only cable set"
    else:
        read.problem("cables", f"no default_cable_set and {len(sets)} cable sets ({', '.join(sets)}): "
                     "choose one with --cable-set")
        return "", "", (), []
    if chosen not in sets:
        read.problem("cables", f"no cable set {chosen!r} ({reason}); the file has "
                     f"{', '.join(sets) or 'none'}")
        return chosen, reason, (), []
    others = tuple((other, _cable_set_summary(path, read, element, other))
                   for other, element in sets.items() if other != chosen)
    return chosen, reason, others, _read_cable_set(sets[chosen], chosen, read)


def _read_cable_set(element: ET.Element, set_id: str, read: _Reader) -> list[CasprCable]:
    read.attributes(element, f"cable_set {set_id!r}", {"id": None})
    cables = []
    for k, item in enumerate(element):
        name = item.get("name", f"#{k + 1}")
        where = f"cable_set {set_id!r}/{item.tag} {name!r}"
        if item.tag in OTHER_CABLE_MODELS:
            read.problem(where, f"cable model <{item.tag}> is not supported: cablesim models winched "
                         f"cables, ideal (<cable_ideal>) or elastic (<{ELASTIC_CABLE}>)")
            continue
        if item.tag not in ("cable_ideal", ELASTIC_CABLE):
            read.problem(where, f"unsupported element <{item.tag}> (cablesim reads cable_ideal and "
                         f"{ELASTIC_CABLE})")
            continue
        cable = _read_cable(item, where, name, read)
        if cable is not None:
            cables.append(cable)
    return cables


def _cable_set_summary(path: Path, read: _Reader, element: ET.Element, set_id: str) -> str:
    """What a cable set that is not imported holds, read as if it were (its cables, those
    over swivel pulleys), or that it would be refused: the header says whether
    ``--cable-set`` would import it."""
    scratch = _Reader(path)
    scratch.multi_link = read.multi_link
    cables = _read_cable_set(element, set_id, scratch)
    if scratch.problems:
        return f"refused: {len(scratch.problems)} problem(s), listed by importing it"
    if len(cables) < 6:
        return f"{len(cables)} cables, too few for a spatial robot"
    pulleys = sum(c.pulley_radius > 0 for c in cables)
    return f"{len(cables)} cables" + (f", {pulleys} over swivel pulleys" if pulleys else "")


def _read_cable(item: ET.Element, where: str, name: str, read: _Reader) -> CasprCable | None:
    read.attributes(item, where, {"name": None, "attachment_reference": None})
    reference = item.get("attachment_reference", "")
    if reference not in ("joint", "com"):
        read.problem(where, f"attachment_reference must be \"joint\" or \"com\", got {reference!r}")
    parts = read.children(item, where, {"properties": None, "attachments": None})
    force_min = force_max = math.nan
    stiffness = None
    properties = read.required(parts, "properties", where)
    if properties is not None:
        pw = f"{where}/properties"
        known: dict[str, str | None] = {"force_min": None, "force_max": None,
                                        "diameter": "cable diameter, not used (cablesim's cables are lines)"}
        elastic = item.tag == ELASTIC_CABLE
        if elastic:
            known["K"] = None
        items = read.children(properties, pw, known)
        force_min = read.number(read.required(items, "force_min", pw), f"{pw}/force_min")
        force_max = read.number(read.required(items, "force_max", pw), f"{pw}/force_max")
        if elastic:
            stiffness = read.number(read.required(items, "K", pw), f"{pw}/K")
            if math.isfinite(stiffness) and not 0 < stiffness <= checks.MAX_FORCE_N:
                read.problem(f"{pw}/K", f"expected an axial stiffness EA in (0, {checks.MAX_FORCE_N:g}] N "
                             f"(CASPR's spring constant is K/length), got {stiffness:g}")
    attachments = read.required(parts, "attachments", where)
    if attachments is None:
        return None
    before = len(read.problems)
    points: dict[int, np.ndarray] = {}
    radius, entry = 0.0, None
    for child in attachments:
        aw = f"{where}/attachments"
        if child.tag == "base_rotating_pulley":
            if 0 in points:
                read.problem(aw, "two attachments on link 0: cablesim models one straight segment "
                             "from a base point (or a pulley) to a platform point")
                continue
            pw = f"{aw}/base_rotating_pulley"
            items = read.children(child, pw, {"fixed_location": None, "pulley_radius": None,
                                              "cable_entry_vector": None})
            points[0] = read.vector(read.required(items, "fixed_location", pw), f"{pw}/fixed_location")
            radius = read.number(read.required(items, "pulley_radius", pw), f"{pw}/pulley_radius")
            if math.isfinite(radius) and radius < 0:
                read.problem(f"{pw}/pulley_radius", f"expected a radius ≥ 0 (m), got {radius:g}")
            entry = read.vector(read.required(items, "cable_entry_vector", pw), f"{pw}/cable_entry_vector")
            if np.all(np.isfinite(entry)) and not np.any(entry):
                read.problem(f"{pw}/cable_entry_vector", "expected a direction, got [0 0 0]")
            continue
        if child.tag in PULLEY_ATTACHMENTS:
            read.problem(aw, f"<{child.tag}> is not supported: its pulley travels along a screw as the "
                         "cable winds; cablesim's pulleys are fixed swivels (<base_rotating_pulley>)")
            continue
        if child.tag != "attachment":
            read.problem(aw, f"unsupported element <{child.tag}> (cablesim reads attachment, "
                         "base_rotating_pulley)")
            continue
        items = read.children(child, f"{aw}/attachment", {"link": None, "location": None})
        link = _text(items["link"]) if "link" in items else ""
        if read.multi_link and link not in ("0", "1"):
            # The bodies file has several links (reported there once): a cable on another
            # link is a consequence of that, not a problem of its own.
            read.skipped_links.add(link)
            return None
        if link not in ("0", "1"):
            read.problem(f"{aw}/attachment/link", f"expected 0 (base) or 1 (platform), got {link!r}")
        elif int(link) in points:
            read.problem(aw, f"two attachments on link {link}: cablesim models one straight segment "
                         "from a base point to a platform point")
        else:
            points[int(link)] = read.vector(read.required(items, "location", f"{aw}/attachment"),
                                            f"{aw}/attachment/location")
    if len(read.problems) > before:
        return None
    if set(points) != {0, 1}:
        read.problem(f"{where}/attachments", "expected one attachment on link 0 (base) and one on "
                     f"link 1 (platform), got {'links ' + str(sorted(points)) if points else 'none'}")
        return None
    if radius > 0 and stiffness is not None:
        read.problem(f"{where}/attachments", f"a <{ELASTIC_CABLE}> over a <base_rotating_pulley> is not "
                     "supported: cablesim's elastic cables run between point anchors")
        return None
    if radius > 0 and entry is not None and np.all(np.isfinite(entry)) and np.any(entry):
        return CasprCable(name, reference, points[0], points[1], force_min, force_max, radius, entry,
                          axial_stiffness=stiffness)
    return CasprCable(name, reference, points[0], points[1], force_min, force_max,
                      axial_stiffness=stiffness)


def read_model(bodies_path: str | Path, cables_path: str | Path, cable_set: str | None = None) -> CasprModel:
    """The model of a CASPR body file and one cable set (default: the file's default set).
    CasprImportError lists every problem of both files at once."""
    bodies_path, cables_path = Path(bodies_path), Path(cables_path)
    bodies_read, cables_read = _Reader(bodies_path), _Reader(cables_path)
    body = _read_bodies(bodies_path, bodies_read)
    cables_read.multi_link = bodies_read.multi_link
    chosen, reason, others, cables = _read_cables(cables_path, cables_read, cable_set)
    problems = [f"{bodies_path}: {p}" for p in bodies_read.problems]
    problems += [f"{cables_path}: {p}" for p in cables_read.problems]
    if body is not None and not cables_read.problems and len(cables) < 6:
        problems.append(f"{cables_path}: cable set {chosen!r} has {len(cables)} cables; a spatial "
                        "robot needs at least 6")
    if problems or body is None:
        raise CasprImportError(f"{bodies_path.name} + {cables_path.name}", problems)
    model = CasprModel(
        str(bodies_path), str(cables_path), body.link_name, body.mass, body.com_location,
        body.inertia_reference, body.inertia_given, body.parent_location, body.q_initial, body.q_min,
        body.q_max, chosen, reason, others, tuple(cables),
        tuple(bodies_read.not_imported + cables_read.not_imported),
    )
    model = dataclasses.replace(model, sibling_notes=tuple(_sibling_notes(bodies_path)))
    units = _unit_problem(model)
    if units:
        raise CasprImportError(f"{bodies_path.name} + {cables_path.name}", [units])
    frame = np.array(model.frame)
    if np.any(np.abs(frame) > checks.MAX_LENGTH_M) or np.any(frame[:, 0] >= frame[:, 1]):
        raise CasprImportError(f"{bodies_path.name} + {cables_path.name}", [
            f"{bodies_path}: the joint's range of x, y, z at the centre of mass (parent location + q + "
            f"com_location) is {frame.tolist()} m: not a box within ±{checks.MAX_LENGTH_M:g} m with each low "
            "below its high, which the robot file's frame must be"])
    try:
        model.robot("check")
        model.pose(model.q_initial)
    except ValueError as error:
        raise CasprImportError(f"{bodies_path.name} + {cables_path.name}", [str(error)]) from error
    # A robot file holds a rigid body (CableRobot takes any positive definite inertia).
    body_problem = parameters.inertia_problem(model.params, body=True)
    if body_problem:
        raise CasprImportError(f"{bodies_path.name} + {cables_path.name}", [
            f"{bodies_path}: the platform's inertia about its centre of mass (<inertia ref="
            f"\"{model.inertia_reference}\">, moved by the parallel-axis theorem where ref is the joint) "
            f"{body_problem}"])
    return model


def _sibling_notes(bodies_path: Path) -> list[str]:
    """What CASPR's ``<model>_trajectories.xml`` and ``<model>_operational_spaces.xml``
    beside the bodies file hold, by id: cablesim imports neither (a trajectory of joint
    waypoints would need CASPR's splines; operational spaces are CASPR's task outputs)."""
    stem = bodies_path.name.removesuffix("_bodies.xml")
    if stem == bodies_path.name:
        return []
    notes = []
    for suffix, what in (("_trajectories.xml", "trajectories"),
                         ("_operational_spaces.xml", "operational spaces")):
        path = bodies_path.with_name(stem + suffix)
        try:
            if not stat.S_ISREG(os.stat(path).st_mode):
                continue
            root = _parse(path)
        except (OSError, CasprImportError):
            continue
        items = [f"<{e.tag}> {toml.string(e.get('id', ''))}" + (f" ({len(e.findall('.//point'))} points)"
                                                            if e.find(".//point") is not None else "")
                 for e in root.iter() if e.get("id") is not None]
        notes.append(f"{toml.string(path.name)}: CASPR's {what}, "
                     + (", ".join(items[:MAX_LISTED])
                        + (f" and {len(items) - MAX_LISTED} more" if len(items) > MAX_LISTED else "")
                        if items else "none defined")
                     + (" (the [trajectory] below is cablesim's proposal unless `import caspr "
                        "--trajectory ID` made it one of these)" if what == "trajectories" else ""))
    return notes


def _unit_problem(model: CasprModel) -> str | None:
    """Why the model's lengths look like millimetres (CASPR's files are in metres), or None."""
    platform = float(np.max(np.linalg.norm(model.platform_anchors, axis=1)))
    extent = float(np.max(model.base_anchors.max(axis=0) - model.base_anchors.min(axis=0)))
    if platform > MAX_PLATFORM_RADIUS_M or extent > MAX_BASE_EXTENT_M:
        return (f"the platform's anchors reach {platform:.4g} m from its centre of mass and the base is "
                f"{extent:.4g} m across (the largest of CASPR's library: 6.5 m "
                f"and 600 m; this reader's limits {MAX_PLATFORM_RADIUS_M:g} m and {MAX_BASE_EXTENT_M:g} m): "
                "CASPR's files are in metres and these lengths are likely in millimetres; divide every "
                "location (and pulley radius) by 1000")
    return None


# ------------------------------------------------------------------------ writing
def _rounded(value: float) -> float:
    """``value`` to 15 significant digits: the float noise of a shift (0.46919999999999995)
    is dropped, a change below 1e-15 of the value; no −0."""
    return float(f"{float(value):.15g}") + 0.0


def _rounded_list(values: ArrayLike) -> list[float]:
    return [_rounded(v) for v in np.asarray(values, dtype=float)]


def _xml_numbers(values: ArrayLike) -> str:
    """Numbers as the XML writes them (space-separated)."""
    return " ".join(f"{float(v):.15g}" for v in np.asarray(values, dtype=float))


# ------------------------------------------------------------------------ trajectory
@dataclass(frozen=True)
class ProposedTrajectory:
    trajectory: PaperTrajectory
    margin_min_N: float  # dynamic capacity margin along the path
    centre_margin_N: float  # static margin at the centre
    centre_reason: str

    def table(self) -> toml.Commented:
        """[trajectory] as the robot file writes it, with comments."""
        t = self.trajectory
        checked = toml.comment_lines(
            f"{self.centre_reason}. Checked with cablesim.analysis.workspace: along the path the cables "
            f"produce M q̈ + c + g of the true platform with a capacity margin ≥ {self.margin_min_N:.4g} N "
            f"(static margin at the centre {self.centre_margin_N:.4g} N).")
        return toml.Commented({
            "kind": toml.Commented("paper", above=tuple(checked)),
            "duration": toml.Commented(_rounded(t.duration), "s"),
            "center": toml.Commented(_rounded_list(t.center), "m; starts at center + (radius, 0, 0)"),
            "radius": toml.Commented(_rounded(t.radius), "m"),
            "amplitude_deg": _rounded(t.amplitude_deg),
            "frequencies_hz": _rounded_list(t.frequencies_hz),
            "fade_in": toml.Commented(_rounded(t.fade_in), "s"),
        }, "cablesim's proposal, not CASPR's: the paper's scenario")


def proposed_duration(radius: float) -> float:
    """TRAJECTORY_DURATION_S, or the multiple of it (whole periods of the oscillations) that
    keeps a circle of ``radius`` at the peak acceleration of MAX_RADIUS_M in 10 s."""
    return TRAJECTORY_DURATION_S * max(1, math.ceil(math.sqrt(radius / MAX_RADIUS_M) - 1e-9))


def propose_trajectory(robot: CableRobot, home: np.ndarray,
                       bounds: geometry.Bounds | None = None) -> ProposedTrajectory:
    """A default trajectory for ``robot`` around ``home`` (module constants say how), inside
    the dynamic wrench-feasible workspace and ``bounds`` (default: the robot's frame, where the
    centre is also searched); ValueError if none of the sizes tried is."""
    if np.any(np.abs(home[3:]) > 1e-12):
        raise ValueError(f"the home pose is turned (Θ = {home[3:].tolist()} rad); the proposed "
                         "trajectory oscillates about Θ = 0: write a [trajectory] by hand")
    box = np.array(bounds or geometry.default_bounds(robot))
    grid = workspace.wrench_feasible_workspace(robot, resolution=CENTRE_GRID, bounds=bounds)
    best = np.unravel_index(int(np.argmax(grid.margin)), grid.margin.shape)
    best_margin = float(grid.margin[best])
    home_margin = workspace.capacity_margin(robot, home)
    if best_margin <= 0:
        raise ValueError("no pose of the joint's range holds the platform statically: no trajectory proposed")
    if home_margin >= HOME_MARGIN_SHARE * best_margin:
        centre, reason = home[:3], "centred on the home pose (q_initial)"
    else:
        centre = np.array([grid.x[best[0]], grid.y[best[1]], grid.z[best[2]]])
        reason = (f"centred where the static margin is largest on a {CENTRE_GRID}³ grid of the "
                  f"joint's range (at the home pose it is {home_margin:.4g} N)")
    centre_margin = workspace.capacity_margin(robot, np.concatenate([centre, np.zeros(3)]))
    extent = robot.base_anchors.max(axis=0) - robot.base_anchors.min(axis=0)
    radius = RADIUS_SHARE * 0.5 * float(min(extent[0], extent[1]))
    # Smaller motions in order of their total halvings, the radius kept longest.
    sizes = [(radius / 2**i, AMPLITUDE_DEG / 2 ** (k - i)) for k in range(HALVINGS + 1) for i in range(k + 1)]
    for size, amplitude in sizes:
        # Rounded, so that the file holds the numbers that were checked.
        size = float(f"{size:.3g}")
        trajectory = PaperTrajectory(
            duration=proposed_duration(size), radius=size, amplitude_deg=amplitude,
            center=tuple(float(f"{c:.6g}") for c in centre),  # type: ignore[arg-type]
        )
        margins = workspace.trajectory_margins(robot, trajectory, dynamic=True)
        room = FRAME_CLEARANCE_SHARE * size  # for the tracking error, before a run stops at a face
        positions = margins.q[:, :3]
        inside = np.all((positions >= box[:, 0] + room) & (positions <= box[:, 1] - room))
        if inside and margins.margin_min_N >= MARGIN_SHARE * centre_margin:
            return ProposedTrajectory(trajectory, margins.margin_min_N, centre_margin, reason)
    raise ValueError(f"the proposed trajectory leaves the dynamic wrench-feasible workspace or the frame "
                     f"even at radius {sizes[-1][0]:.3g} m and amplitude {sizes[-1][1]:.3g}°: "
                     "write one by hand")


def model_notes(model: CasprModel) -> list[str]:
    """What the header says about the model beyond where each value came from: a
    placeholder platform, the joint's range, CASPR's trajectories and operational spaces."""
    notes = []
    i = model.inertia_given
    isotropic = (i["Ixx"] == i["Iyy"] == i["Izz"]) and not (i["Ixy"] or i["Ixz"] or i["Iyz"])
    if isotropic and math.log2(model.mass).is_integer():
        notes.append(
            f"PLACEHOLDER PLATFORM: CASPR's file gives a mass of {model.mass:g} kg (a power of two) and an "
            f"isotropic inertia of {i['Ixx']:g} kg·m² without products, which looks like a placeholder, not "
            "the real robot's platform; the gains, tensions and margins below follow from it. Put the real "
            "mass and inertia in [platform] before drawing conclusions.")
    notes.append(_joint_range_note(model))
    notes += [f"Not imported: {note}" for note in model.sibling_notes]
    return notes


def _joint_range_note(model: CasprModel) -> str:
    """How the joint's range maps to the frame, the workspace grid and the excitation: its
    positions do, its angles only where they are cablesim's."""
    offset = float(np.linalg.norm(model.com_location))
    turned = (f" Turned by R, the centre of mass moves by (R − 1)·com_location, up to {2 * offset:.3g} m: "
              "near a face, the frame and CASPR's range (of the joint's origin) differ by that much."
              if offset > 0 else "")
    if model.every_orientation:
        angles = ("Its angle ranges are each a full turn, every orientation in CASPR's angles and in "
                  "cablesim's alike, which the frame and the grid allow too (they bound positions only); "
                  f"`cablesim excite` keeps every angle within its own ±{ANGLE_LIMIT_DEG:g}°.")
    else:
        angles = ("Its angle ranges are NOT mapped: they bound CASPR's XYZ Euler angles "
                  "(R = Rx(α)·Ry(β)·Rz(γ)), and the same limits on cablesim's angles "
                  "(R = Rz(θ3)·Ry(θ2)·Rx(θ1)) are another set of orientations. The frame and the grid "
                  "bound positions only and `cablesim excite` keeps every angle within "
                  f"±{ANGLE_LIMIT_DEG:g}°: keep the orientations within the joint's range by hand.")
    return (f"CASPR's joint range q_min = [{_xml_numbers(model.q_min)}], "
            f"q_max = [{_xml_numbers(model.q_max)}] (m, rad): its x, y, z, moved to the centre of mass "
            "as the home pose is (parent location + (x, y, z) + com_location, at Θ = 0), are the "
            "[simulation] frame below (a run stops where the centre of mass leaves it; `cablesim "
            "excite` keeps its motion inside) and the [workspace] grid of `cablesim workspace`."
            f"{turned} {angles} The proposed trajectory's centre was searched within the range.")


def _frame_tables(model: CasprModel) -> dict[str, toml.Commented]:
    """[workspace] and [simulation]: the joint's range of x, y, z as the box of each (the header says how)."""
    low, high = ([corner[i] for corner in model.frame] for i in (0, 1))
    return {
        "workspace": toml.Commented({
            "grid_min": toml.Commented(_rounded_list(low), "m, parent location + q_min[0:3] + com_location"),
            "grid_max": toml.Commented(_rounded_list(high), "m, parent location + q_max[0:3] + com_location"),
        }, "CASPR's joint range of x, y, z at the centre of mass"),
        "simulation": toml.Commented({
            "frame_min": toml.Commented(_rounded_list(low), "m"),
            "frame_max": toml.Commented(_rounded_list(high), "m"),
        }, "a run stops where the centre of mass leaves the same box"),
    }


def robot_toml(model: CasprModel, name: str, description: str, source: str,
               trajectory: toml.Commented | toml.Comment, notes: list[str]) -> str:
    """The cablesim robot file of ``model``, with comments saying where each value came from;
    ``trajectory`` is its [trajectory], or the comment that stands for it."""
    bodies, cables = Path(model.bodies_path).name, Path(model.cables_path).name
    header = [
        f"{MARKER.removeprefix('# ')} from CASPR model files; re-import rather than edit",
        "(cablesim overwrites a file that starts with the line above, and no other).",
        f"  bodies: {toml.string(bodies)}, link {toml.string(model.link_name)}",
        f"  cables: {toml.string(cables)}, cable set {toml.string(model.cable_set)} "
        f"({model.cable_set_reason})",
    ]
    if model.other_cable_sets:
        others = ", ".join(f"{toml.string(other)} ({summary})" for other, summary in model.other_cable_sets)
        header += toml.comment_lines(f"other cable sets in the file (`--cable-set ID` imports one instead): "
                                     f"{others}", "  ")
    header += [line for note in (*notes, *model_notes(model)) for line in toml.comment_lines(note)]
    header += [
        "",
        "CASPR's SPATIAL_EULER_XYZ pose [x, y, z, α, β, γ] places the joint frame at",
        "parent location + (x, y, z) with R = Rx(α)·Ry(β)·Rz(γ); cablesim's pose is that of the",
        "centre of mass C with R = Rz(θ3)·Ry(θ2)·Rx(θ1) (the same R, other angles), so",
        "c = parent location + (x, y, z) + R·com_location, with",
        f"  com_location = [{_xml_numbers(model.com_location)}] (joint frame),",
        f"  parent location = [{_xml_numbers(model.parent_location)}].",
        f"Home: CASPR q_initial = [{_xml_numbers(model.q_initial)}]",
        f"  is cablesim q = {toml.value_text(_rounded_list(model.pose(model.q_initial)))} (m, rad).",
    ]
    if model.not_imported:
        header.append("In the files but not part of the model:")
        header += [line for note in model.not_imported for line in toml.comment_lines(note, "  ")]
    inertia_note: tuple[str, ...]
    if model.inertia_reference == "com":
        inertia_note = ('<inertia ref="com"> Ixx Iyy Izz Ixy Ixz Iyz as given: CASPR builds the tensor',
                        "[[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]], products as tensor entries.")
    else:
        given = " ".join(f"{model.inertia_given[t]:.15g}" for t in INERTIA_TAGS)
        inertia_note = (f'<inertia ref="joint"> Ixx Iyy Izz Ixy Ixz Iyz = {given} about the joint',
                        "origin, moved to C as CASPR does: I_C = I_O − m (|r_G|² 1 − r_G r_Gᵀ),",
                        "r_G = com_location; products as tensor entries",
                        "([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]).")
    unbounded: tuple[str, ...] = ()
    if model.unbounded_cables:
        sentinels = sorted({model.cables[k].force_max for k in model.unbounded_cables})
        unbounded = tuple(toml.comment_lines(
            f"CASPR's force_max {', '.join(f'{v:.10g}' for v in sentinels)} N of cables "
            f"{', '.join(str(k + 1) for k in model.unbounded_cables)} is its way of saying "
            f"\"unbounded\" (any limit from {UNBOUNDED_FORCE_N:g} N up is taken so), not a cable's "
            f"strength. cablesim's distributions of more than 6 cables aim at the middle of finite "
            f"limits, so these cables get a stated limit instead: {UNBOUNDED_WEIGHTS:g} times the "
            f"platform's weight, {model.unbounded_limit:g} N. Put the real winches' limit here."))
    lows = [c.force_min for c in model.cables]
    highs = model.tension_max.tolist()
    choice = model.distribution
    cables_tables = []
    for k, (cable, a, b) in enumerate(zip(model.cables, model.platform_anchors, model.base_anchors,
                                          strict=True)):
        shift = " − com_location" if cable.reference == "joint" else ""
        table = {"platform_anchor": toml.Commented(
            _rounded_list(a), f"link 1 [{_xml_numbers(cable.platform_location)}]{shift}")}
        if cable.pulley_radius > 0:
            entry = cable.cable_entry if cable.cable_entry is not None else -cable.pulley_axis
            table |= {
                "base_anchor": toml.Commented(_rounded_list(b), "<base_rotating_pulley> fixed_location"),
                "pulley_radius": toml.Commented(_rounded(cable.pulley_radius), "m, <pulley_radius>"),
                "pulley_axis": toml.Commented(
                    _rounded_list(cable.pulley_axis),
                    f"towards the winch: −<cable_entry_vector> [{_xml_numbers(entry)}]"),
            }
        else:
            table["base_anchor"] = toml.Commented(_rounded_list(b),
                                                  f"link 0 [{_xml_numbers(cable.base_location)}]")
        if cable.axial_stiffness is not None:
            table |= {"model": toml.Commented("elastic", f"<{ELASTIC_CABLE}>"),
                      "axial_stiffness": toml.Commented(cable.axial_stiffness, f"N, <{ELASTIC_CABLE}> <K>")}
        cables_tables.append(toml.Commented(
            table, f"{k + 1}: {toml.string(cable.name)}, attachment_reference=\"{cable.reference}\""))
    return toml.toml_text({
        "name": name,
        "description": description,
        "source": source,
        "gravity": toml.Commented(_rounded(STANDARD_GRAVITY), "m/s², along −z (CASPR's GRAVITY_CONSTANT)"),
        "platform": toml.Commented({
            "mass": toml.Commented(_rounded(model.mass), "kg, <mass>"),
            "inertia": toml.Commented(dict(zip(robot_file.INERTIA_KEYS, _rounded_list(model.params[1:]),
                                               strict=True)), above=inertia_note),
        }, f"{toml.string(bodies)}, <physical> of link {toml.string(model.link_name)}"),
        "tensions": toml.Commented({
            "min": toml.Commented(_rounded(lows[0]) if len(set(lows)) == 1 else _rounded_list(lows), "N",
                                  above=unbounded),
            "max": toml.Commented(_rounded(highs[0]) if len(set(highs)) == 1 else _rounded_list(highs), "N"),
            **({"floor": toml.Commented(choice.floor, "N, the weight shared over the cables: put the "
                                                      "lab's pretension here")}
               if choice.floor > 0 else {}),
            "method": toml.Commented(choice.method, choice.reason),
        }, "<force_min>, <force_max> of each cable"),
        "trajectory": trajectory,
        **_frame_tables(model),
        "cables": cables_tables,
    }, header)


# ------------------------------------------------------------------------ CASPR's trajectories
# CASPR's joint-space splines (src/Trajectory): each segment between two points is the
# polynomial of this degree that meets q, q̇ (and q̈ for quintic) at both ends.
SPLINE_DEGREES = {"quintic_spline_trajectory": 5, "cubic_spline_trajectory": 3,
                  "linear_spline_trajectory": 1}
TRAJECTORY_SAMPLE_S = 0.01  # the table's step at most (the file trajectory joins it by a C² spline)
MAX_TRAJECTORY_SAMPLES = 1_000_000


@dataclass(frozen=True)
class CasprTrajectory:
    """A joint trajectory of CASPR's ``<model>_trajectories.xml``, sampled as cablesim poses."""

    trajectory_id: str
    kind: str
    path: str
    points: int
    time_definition: str
    step: float
    times: np.ndarray  # (N,) s from 0
    poses: np.ndarray  # (N, 6) cablesim poses [c, θ1, θ2, θ3]

    def run(self) -> datafile.Run:
        return datafile.Run(self.times, self.poses)


def _segment(q0: np.ndarray, v0: np.ndarray, a0: np.ndarray, q1: np.ndarray, v1: np.ndarray,
             a1: np.ndarray, duration: float, degree: int, t: np.ndarray) -> np.ndarray:
    """q at times t (0 ≤ t ≤ duration) of the segment's polynomial, (len(t), 6)."""
    s = (t / duration)[:, None]
    if degree == 1:
        return q0 + (q1 - q0) * s
    v0, v1 = v0 * duration, v1 * duration  # in the segment's own time τ = t / duration
    if degree == 3:
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        return h00 * q0 + h10 * v0 + h01 * q1 + h11 * v1
    a0, a1 = a0 * duration**2, a1 * duration**2
    # The quintic with q, q', q'' given at τ = 0 and 1.
    c3 = 10 * (q1 - q0) - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1
    c4 = -15 * (q1 - q0) + 8 * v0 + 7 * v1 + 1.5 * a0 - a1
    c5 = 6 * (q1 - q0) - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1
    return q0 + v0 * s + 0.5 * a0 * s**2 + c3 * s**3 + c4 * s**4 + c5 * s**5


def read_trajectory(model: CasprModel, trajectory_id: str) -> CasprTrajectory:
    """Joint trajectory ``trajectory_id`` of the ``<model>_trajectories.xml`` beside the
    bodies file, interpolated in CASPR's joint coordinates as CASPR's splines are, sampled
    every min(time_step, TRAJECTORY_SAMPLE_S) and at every point, and converted to cablesim
    poses (:meth:`CasprModel.pose`). CasprImportError says what is missing or unsupported."""
    bodies = Path(model.bodies_path)
    path = bodies.with_name(bodies.name.removesuffix("_bodies.xml") + "_trajectories.xml")
    where = f"--trajectory {trajectory_id!r}"
    if not path.exists():
        raise CasprImportError(str(path), [f"{where}: no trajectories file beside {bodies.name}"])
    root = _parse(path)
    found = [e for e in root.iter() if e.get("id") == trajectory_id]
    ids = [toml.string(e.get("id", "")) for e in root.iter() if e.get("id") is not None]
    if not found:
        raise CasprImportError(str(path), [f"{where}: no such trajectory; the file has "
                                           f"{', '.join(ids) or 'none'}"])
    element = found[0]
    if element.tag not in SPLINE_DEGREES:
        raise CasprImportError(str(path), [f"{where}: <{element.tag}> is not supported (cablesim reads "
                                           f"{', '.join(SPLINE_DEGREES)})"])
    read = _Reader(path)
    definition = element.get("time_definition", "")
    if definition not in ("relative", "absolute"):
        read.problem(where, f"time_definition must be \"relative\" or \"absolute\", got {definition!r}")
    step = TRAJECTORY_SAMPLE_S
    if element.get("time_step") is not None:
        given = read.numbers(element.get("time_step"), 1, f"{where}@time_step")[0]
        if math.isfinite(given) and given <= 0:
            read.problem(f"{where}@time_step", f"expected a positive step (s), got {given:g}")
        elif math.isfinite(given):
            step = min(step, float(given))
    points_element = element.find("points")
    points = list(points_element) if points_element is not None else []
    if len(points) < 2:
        read.problem(where, f"expected at least 2 <point>s, got {len(points)}")
    knots: list[float] = []
    q: list[np.ndarray] = []
    qd: list[np.ndarray] = []
    qdd: list[np.ndarray] = []
    for k, point in enumerate(points):
        pw = f"{where}/point {k + 1}"
        if point.tag != "point":
            read.problem(pw, f"unsupported element <{point.tag}> (cablesim reads point)")
            continue
        position = point.find("q")
        q.append(read.numbers(None if position is None else _text(position), 6, f"{pw}/q"))
        for tag, into in (("q_dot", qd), ("q_ddot", qdd)):
            child = point.find(tag)
            into.append(np.zeros(6) if child is None else read.numbers(_text(child), 6, f"{pw}/{tag}"))
        time = 0.0 if k == 0 and point.get("time") is None else read.numbers(point.get("time"), 1,
                                                                           f"{pw}@time")[0]
        knots.append(time)
    if read.problems:
        raise CasprImportError(str(path), read.problems)
    times = np.cumsum(knots) if definition == "relative" else np.array(knots) - knots[0]
    if not np.all(np.diff(times) > 0):
        raise CasprImportError(str(path), [f"{where}: the points' times {knots} do not increase"])
    if times[-1] / step > MAX_TRAJECTORY_SAMPLES:
        raise CasprImportError(str(path), [f"{where}: {times[-1]:g} s at {step:g} s is more than "
                                           f"{MAX_TRAJECTORY_SAMPLES:,} samples"])
    degree = SPLINE_DEGREES[element.tag]
    samples, joint = [], []
    for k in range(len(times) - 1):
        duration = float(times[k + 1] - times[k])
        local = np.arange(0.0, duration, step)
        samples.append(times[k] + local)
        joint.append(_segment(q[k], qd[k], qdd[k], q[k + 1], qd[k + 1], qdd[k + 1], duration, degree, local))
    samples.append(times[-1:])
    joint.append(q[-1][None])
    t, qs = np.concatenate(samples), np.concatenate(joint)
    try:
        poses = np.array([model.pose(row) for row in qs])
    except ValueError as error:
        raise CasprImportError(str(path), [f"{where}: {error}"]) from error
    return CasprTrajectory(trajectory_id, element.tag, str(path), len(points), definition, step, t, poses)


def trajectory_file_name(out: str | Path, trajectory_id: str) -> str:
    """The trajectory table's file name beside the robot file ``out``."""
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", trajectory_id)[:60] or "trajectory"
    return f"{Path(out).stem}_{safe}.csv"


def _trajectory_table(robot: CableRobot, trajectory: CasprTrajectory, file_name: str) -> toml.Commented:
    """[trajectory] of CASPR's trajectory as a file trajectory of ``file_name``, with comments."""
    from cablesim.model.trajectories import SampledTrajectory

    margins = workspace.trajectory_margins(robot, SampledTrajectory(trajectory.times, trajectory.poses),
                                           dynamic=True)
    verdict = (f"along it the cables produce M q̈ + c + g of the true platform with a capacity margin ≥ "
               f"{margins.margin_min_N:.4g} N" if margins.inside else
               f"it LEAVES the dynamic wrench-feasible workspace (margin {margins.margin_min_N:.4g} N at "
               f"t = {margins.worst_time:.3g} s): the cables cannot produce its wrench there")
    origin = toml.comment_lines(
        f"From {toml.string(Path(trajectory.path).name)}: {trajectory.points} points over "
        f"{trajectory.times[-1]:g} s (time_definition {toml.string(trajectory.time_definition)}), "
        f"interpolated in CASPR's joint coordinates as its spline does, sampled every "
        f"{trajectory.step:g} s and at every point, converted to cablesim poses and written to "
        f"{toml.string(file_name)} (a C² spline through the samples). Checked with "
        f"cablesim.analysis.workspace: {verdict}.")
    return toml.Commented({"kind": toml.Commented("file", above=tuple(origin)), "file": file_name},
                          f"CASPR's <{trajectory.kind}> {toml.string(trajectory.trajectory_id)}")


def import_caspr(bodies_path: str | Path, cables_path: str | Path, cable_set: str | None = None, *,
                 name: str | None = None, description: str | None = None, source: str | None = None,
                 notes: list[str] | None = None, trajectory: CasprTrajectory | None = None,
                 trajectory_file: str | None = None) -> str:
    """The cablesim robot file (TOML text) of a CASPR body file and cable set, with a
    proposed trajectory (:func:`propose_trajectory`), or CASPR's ``trajectory``
    (:func:`read_trajectory`) as a file trajectory of ``trajectory_file`` (written by the
    caller beside the robot file). ``notes`` are added to the header."""
    model = read_model(bodies_path, cables_path, cable_set)
    stem = Path(bodies_path).stem.removesuffix("_bodies")
    name = name or stem
    description = description or (f"{model.link_name or stem}: {len(model.cables)} cables, "
                                   f"{model.mass:g} kg (imported from CASPR)")
    source = source or f"CASPR model files {Path(bodies_path).name}, {Path(cables_path).name}"
    robot = model.robot(name)
    table: toml.Commented | toml.Comment
    if trajectory is not None:
        table = _trajectory_table(robot, trajectory, trajectory_file or "trajectory.csv")
    else:
        try:
            proposed = propose_trajectory(robot, model.pose(model.q_initial), _centre_bounds(model, robot))
            table = proposed.table()
        except ValueError as error:
            table = toml.Comment(tuple(toml.comment_lines(f"No [trajectory]: {error}.")))
    text = robot_toml(model, name, description, source, table, notes or [])
    verify_robot_file(text, model, name, description, source)
    return text


def verify_robot_file(text: str, model: CasprModel, name: str, description: str, source: str) -> None:
    """Read the written robot file back (TOML) and compare it with what was meant: the
    same tables and keys, the same strings, masses, limits and cables. A foreign string
    that escaped its quotes or its comment would add or change something here. ValueError
    names the first difference (a bug of this writer, not of the input)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"the robot file written for {name!r} is not valid TOML ({error}); "
                         "please report this with the CASPR files") from error
    tables = {"name", "description", "source", "gravity", "platform", "tensions", "workspace", "simulation",
              "cables"}
    if "\n[trajectory]" in text:
        tables.add("trajectory")
    robot = model.robot(name)
    checks_ = [
        ("the tables", set(data), tables),
        ("name", data.get("name"), name), ("description", data.get("description"), description),
        ("source", data.get("source"), source),
        ("platform keys", set(data.get("platform", {})), {"mass", "inertia"}),
        ("inertia keys", set(data.get("platform", {}).get("inertia", {})), set(robot_file.INERTIA_KEYS)),
        ("trajectory keys", set(data.get("trajectory", {})),
         set(robot_file.TRAJECTORY_KEYS[data["trajectory"].get("kind")
                                        if data.get("trajectory", {}).get("kind") in ("paper", "file")
                                        else "paper"]) if "trajectory" in tables else set()),
        ("tensions keys", set(data.get("tensions", {})),
         {"min", "max", "method"} | ({"floor"} if robot.tension_floor.any() else set())),
        ("tensions.method", data.get("tensions", {}).get("method"), robot.tension_method),
        ("workspace keys", set(data.get("workspace", {})), set(robot_file.WORKSPACE_KEYS)),
        ("simulation keys", set(data.get("simulation", {})), {"frame_min", "frame_max"}),
        ("the number of cables", len(data.get("cables", [])), len(model.cables)),
    ]
    for what, got, meant in checks_:
        if got != meant:
            raise ValueError(f"the robot file written for {name!r} reads back with {what} {got!r}, "
                             f"not {meant!r}; please report this with the CASPR files")
    numbers: list[tuple[str, object, np.ndarray | float]] = [
               ("platform.mass", data["platform"]["mass"], model.mass),
               ("tensions.min", data["tensions"]["min"], robot.tension_min),
               ("tensions.max", data["tensions"]["max"], robot.tension_max),
               ("tensions.floor", data["tensions"].get("floor", 0.0), robot.tension_floor)]
    frame = np.array(model.frame)
    for table, low, high in (("workspace", "grid_min", "grid_max"), ("simulation", "frame_min", "frame_max")):
        numbers += [(f"{table}.{low}", data[table][low], frame[:, 0]),
                    (f"{table}.{high}", data[table][high], frame[:, 1])]
    for k, (cable, meant) in enumerate(zip(data["cables"], robot.cable_table(), strict=True)):
        if set(cable) != set(meant):
            raise ValueError(f"the robot file written for {name!r} reads back with cables[{k}] keys "
                             f"{sorted(cable)}, not {sorted(meant)}; please report this with the CASPR files")
        for key, value in meant.items():
            if isinstance(value, str):  # the cable's model
                if cable[key] != value:
                    raise ValueError(f"the robot file written for {name!r} reads back with "
                                     f"cables[{k}].{key} {cable[key]!r}, not {value!r}; please report "
                                     "this with the CASPR files")
            else:
                numbers.append((f"cables[{k}].{key}", cable[key], value))
    for what, got, meant in numbers:
        meant_values = np.asarray(meant, dtype=float)
        got_values = np.asarray(got, dtype=float)  # type: ignore[arg-type]  # TOML numbers or lists
        if not np.allclose(np.broadcast_to(got_values, meant_values.shape), meant_values,
                           rtol=1e-14, atol=0.0):
            raise ValueError(f"the robot file written for {name!r} reads back with {what} = {got!r}, "
                             f"not {meant!r}; please report this with the CASPR files")


def _centre_bounds(model: CasprModel, robot: CableRobot) -> geometry.Bounds:
    """The positions of C that the joint's range allows at Θ = 0 (:attr:`CasprModel.frame`),
    within the default workspace box (the base anchors' bounding box)."""
    box = geometry.default_bounds(robot)
    bounds = tuple((max(lo, b[0]), min(hi, b[1])) for (lo, hi), b in zip(model.frame, box, strict=True))
    if any(lo >= hi for lo, hi in bounds):
        return box
    return bounds  # type: ignore[return-value]


def write_robot_file(text: str, out: str | Path) -> Path:
    """Write the robot file ``text`` to ``out`` atomically (:func:`cablesim.io.output.write_marked_file`):
    read back as a robot file (:func:`cablesim.io.robot_file.loads`, under the name of the file it
    becomes, not the staging file's) before it is renamed into place; an existing file is
    replaced only if this importer wrote it (its first line is :data:`MARKER`); anything
    else is refused with ValueError."""
    return output.write_marked_file(text, out, MARKER, "`cablesim import caspr`", "robot file",
                                    check=lambda staging: robot_file.loads(text, str(out), Path(out).stem,
                                                                       folder=Path(staging).parent),
                                    example="robot.toml")
