"""Robots from CASPR's model files: read a body and a cable XML, write a cablesim robot file.

CASPR (github.com/darwinlau/CASPR) describes a cable robot in two XML files: the bodies
(links, their joints and mass properties) and the cables (named cable sets, each cable
with its force limits and attachments). cablesim models one rigid platform on a 6-DOF
joint with straight cables between a base point and a platform point, so this module
reads exactly that: a single ``link_rigid`` on a ``SPATIAL_EULER_XYZ`` joint, with
``cable_ideal`` cables of two point attachments. Anything in the files that would change
the model (more links, another joint, pulleys, elastic cables, a cable over several
segments, an element this reader does not know) is refused by name with
:class:`CasprImportError`, every problem at once; elements that do not change the model
(display settings, the end-effector point, cable diameters) are listed in the written
file's header, so nothing is dropped without a word.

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

import json
import math
import os
import re
import tempfile
import textwrap
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from xml.parsers import expat

import numpy as np
from numpy.typing import ArrayLike

from cablesim import config, inputs, workspace
from cablesim.robot import STANDARD_GRAVITY, CableRobot
from cablesim.trajectories import PaperTrajectory

# The first line of every file the importer writes: only such a file may be overwritten.
MARKER = "# Written by `cablesim import caspr`"
JOINT_TYPE = "SPATIAL_EULER_XYZ"
INERTIA_TAGS = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
# The proposed trajectory: the paper's scenario (10 s, a circle at rest at both ends, 5°
# oscillations at 0.5/0.4/0.3 Hz, whole periods), moved to the robot's home and sized to it.
# Its radius is a tenth of the base's smaller horizontal half-width, at most 0.35 m (a peak
# acceleration of 0.05 g in 10 s); radius and amplitude are halved until the cables can
# produce the motion's wrench with a margin of MARGIN_SHARE of the static margin at the centre.
TRAJECTORY_DURATION_S = 10.0
RADIUS_SHARE = 0.1
MAX_RADIUS_M = 0.35
AMPLITUDE_DEG = 5.0
MARGIN_SHARE = 0.25
HALVINGS = 6
# The home pose is the trajectory's centre if its static margin is at least this share of
# the best margin on a grid of the joint's range; otherwise the best grid point is.
HOME_MARGIN_SHARE = 0.25
CENTRE_GRID = 15
# |cos θ2| below this: θ1 and θ3 turn about one axis and are not separable (gimbal lock).
GIMBAL_LOCK_COS = 1e-9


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
    if cos2 < GIMBAL_LOCK_COS:
        raise ValueError(
            "the orientation has θ2 = ±90° in cablesim's angles R = Rz(θ3)·Ry(θ2)·Rx(θ1), where "
            "they are singular; turn the platform's body frame or the pose"
        )
    return np.array([math.atan2(r[2, 1], r[2, 2]), math.atan2(-r[2, 0], cos2),
                     math.atan2(r[1, 0], r[0, 0])])


# ------------------------------------------------------------------------ the model
@dataclass(frozen=True)
class CasprCable:
    """One ``cable_ideal`` as the file gives it."""

    name: str
    reference: str  # attachment_reference: "joint" or "com"
    base_location: np.ndarray  # (3,) link 0, world frame
    platform_location: np.ndarray  # (3,) link 1, relative to the joint or the centre of mass
    force_min: float
    force_max: float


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
    other_cable_sets: tuple[str, ...]
    cables: tuple[CasprCable, ...]
    not_imported: tuple[str, ...]  # elements that do not change the model, for the header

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

    def pose(self, q_caspr: ArrayLike) -> np.ndarray:
        """The cablesim pose [c, θ1, θ2, θ3] of a CASPR pose [x, y, z, α, β, γ]."""
        q = np.asarray(q_caspr, dtype=float)
        rotation = caspr_rotation(q[3:])
        centre = self.parent_location + q[:3] + rotation @ self.com_location
        return np.concatenate([centre, euler_angles(rotation)])

    def robot(self, name: str) -> CableRobot:
        return CableRobot(
            self.platform_anchors, self.base_anchors, self.params, STANDARD_GRAVITY,
            tension_min=[c.force_min for c in self.cables],
            tension_max=[c.force_max for c in self.cables], name=name,
        )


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
                    self.not_imported.append(f"{where}/{tag}: {reason} ({_text(child) or 'empty'})")
        return found

    def attributes(self, element: ET.Element, where: str, known: dict[str, str | None]) -> None:
        for key, value in element.attrib.items():
            if key not in known:
                self.problem(where, f"unsupported attribute {key}={value!r}")
            elif known[key] is not None:
                self.not_imported.append(f"{where}@{key}: {known[key]} ({value})")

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
    if len(rigid) != 1:
        names = ", ".join(repr(link.get("name", "?")) for link in rigid)
        read.problem("links", f"the file has {len(rigid)} rigid links ({names}): cablesim models a single "
                     "rigid platform; multi-link bodies are not supported")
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
        if joint.get("type") != JOINT_TYPE:
            read.problem(f"{where}/joint", f"type {joint.get('type')!r} is not supported: cablesim "
                         f"models a free platform, CASPR's {JOINT_TYPE} joint")
        for key in ("q_initial", "q_min", "q_max"):
            if key not in joint.attrib:
                read.problem(f"{where}/joint", f"missing attribute {key} (6 numbers)")
        q_initial, q_min, q_max = (read.numbers(joint.get(key, ""), 6, f"{where}/joint@{key}")
                                   for key in ("q_initial", "q_min", "q_max"))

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
# but not what cablesim simulates.
OTHER_CABLE_MODELS = ("cable_linear_spring", "cable_passive_linear_spring", "cable_vsd_torsion_spring",
                      "cable_vsd_flexure_linear", "cable_vsd_polynomial", "muscle_hill_type",
                      "pneumatic_artificial_muscle")
PULLEY_ATTACHMENTS = ("base_rotating_pulley", "screw_base_rotating_pulley")


def _read_cables(path: Path, read: _Reader, cable_set: str | None
                 ) -> tuple[str, str, tuple[str, ...], list[CasprCable]]:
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
        return "", "", tuple(sets), []
    if chosen not in sets:
        read.problem("cables", f"no cable set {chosen!r} ({reason}); the file has "
                     f"{', '.join(sets) or 'none'}")
        return chosen, reason, tuple(sets), []
    others = tuple(s for s in sets if s != chosen)
    element = sets[chosen]
    read.attributes(element, f"cable_set {chosen!r}", {"id": None})
    cables = []
    for k, item in enumerate(element):
        name = item.get("name", f"#{k + 1}")
        where = f"cable_set {chosen!r}/{item.tag} {name!r}"
        if item.tag in OTHER_CABLE_MODELS:
            read.problem(where, f"cable model <{item.tag}> is not supported: cablesim models ideal "
                         "(inextensible, massless) cables, <cable_ideal>")
            continue
        if item.tag != "cable_ideal":
            read.problem(where, f"unsupported element <{item.tag}> (cablesim reads cable_ideal)")
            continue
        cable = _read_cable(item, where, name, read)
        if cable is not None:
            cables.append(cable)
    return chosen, reason, others, cables


def _read_cable(item: ET.Element, where: str, name: str, read: _Reader) -> CasprCable | None:
    read.attributes(item, where, {"name": None, "attachment_reference": None})
    reference = item.get("attachment_reference", "")
    if reference not in ("joint", "com"):
        read.problem(where, f"attachment_reference must be \"joint\" or \"com\", got {reference!r}")
    parts = read.children(item, where, {"properties": None, "attachments": None})
    force_min = force_max = math.nan
    properties = read.required(parts, "properties", where)
    if properties is not None:
        items = read.children(properties, f"{where}/properties", {
            "force_min": None, "force_max": None,
            "diameter": "cable diameter, not used (cablesim's cables are lines)",
        })
        force_min = read.number(read.required(items, "force_min", f"{where}/properties"),
                                f"{where}/properties/force_min")
        force_max = read.number(read.required(items, "force_max", f"{where}/properties"),
                                f"{where}/properties/force_max")
    attachments = read.required(parts, "attachments", where)
    if attachments is None:
        return None
    before = len(read.problems)
    points: dict[int, np.ndarray] = {}
    for child in attachments:
        aw = f"{where}/attachments"
        if child.tag in PULLEY_ATTACHMENTS:
            read.problem(aw, f"<{child.tag}> is not supported: cablesim models point attachments "
                         "(a pulley moves the cable's exit point)")
            continue
        if child.tag != "attachment":
            read.problem(aw, f"unsupported element <{child.tag}> (cablesim reads attachment)")
            continue
        items = read.children(child, f"{aw}/attachment", {"link": None, "location": None})
        link = _text(items["link"]) if "link" in items else ""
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
    return CasprCable(name, reference, points[0], points[1], force_min, force_max)


def read_model(bodies_path: str | Path, cables_path: str | Path, cable_set: str | None = None) -> CasprModel:
    """The model of a CASPR body file and one cable set (default: the file's default set).
    CasprImportError lists every problem of both files at once."""
    bodies_path, cables_path = Path(bodies_path), Path(cables_path)
    bodies_read, cables_read = _Reader(bodies_path), _Reader(cables_path)
    body = _read_bodies(bodies_path, bodies_read)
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
    try:
        model.robot("check")
        model.pose(model.q_initial)
    except ValueError as error:
        raise CasprImportError(f"{bodies_path.name} + {cables_path.name}", [str(error)]) from error
    return model


# ------------------------------------------------------------------------ writing
def _number(value: float) -> str:
    """A TOML float of ``value`` to 15 significant digits: the float noise of a shift
    (0.46919999999999995) is dropped, a change below 1e-15 of the value."""
    value = float(value)
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    value = float(f"{value:.15g}") + 0.0  # + 0.0: no −0
    return f"{value:.1f}" if value.is_integer() and abs(value) < 1e16 else repr(value)


def _vector(values: ArrayLike) -> str:
    return "[" + ", ".join(_number(v) for v in np.asarray(values, dtype=float)) + "]"


def _string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)  # a JSON string is a valid TOML basic string


def _xml_numbers(values: ArrayLike) -> str:
    """Numbers as the XML writes them (space-separated)."""
    return " ".join(f"{float(v):.15g}" for v in np.asarray(values, dtype=float))


def _comment(text: str, indent: str = "") -> list[str]:
    """``text`` as comment lines of at most 90 characters."""
    return [f"# {line}" for line in textwrap.wrap(text, 88, initial_indent=indent,
                                                   subsequent_indent=indent + "  ")]


def _line(code: str, comment: str) -> str:
    """A line of TOML with its comment from column 37 (or two spaces after the code)."""
    return f"{code:<35}  # {comment}"


# ------------------------------------------------------------------------ trajectory
@dataclass(frozen=True)
class ProposedTrajectory:
    trajectory: PaperTrajectory
    margin_min_N: float  # dynamic capacity margin along the path
    centre_margin_N: float  # static margin at the centre
    centre_reason: str

    def toml_lines(self) -> list[str]:
        t = self.trajectory
        return [
            _line("[trajectory]", "cablesim's proposal, not CASPR's: the paper's scenario"),
            *_comment(f"{self.centre_reason}. Checked with cablesim.workspace: along the path the cables "
                      f"produce M q̈ + c + g of the true platform with a capacity margin ≥ "
                      f"{self.margin_min_N:.4g} N (static margin at the centre "
                      f"{self.centre_margin_N:.4g} N)."),
            f"kind = {_string('paper')}",
            _line(f"duration = {_number(t.duration)}", "s"),
            _line(f"center = {_vector(t.center)}", "m; starts at center + (radius, 0, 0)"),
            _line(f"radius = {_number(t.radius)}", "m"),
            f"amplitude_deg = {_number(t.amplitude_deg)}",
            f"frequencies_hz = {_vector(t.frequencies_hz)}",
            _line(f"fade_in = {_number(t.fade_in)}", "s"),
        ]


def propose_trajectory(robot: CableRobot, home: np.ndarray,
                       bounds: workspace.Bounds | None = None) -> ProposedTrajectory:
    """A default trajectory for ``robot`` around ``home`` (module constants say how), inside
    the dynamic wrench-feasible workspace; ValueError if none of the sizes tried is."""
    if np.any(np.abs(home[3:]) > 1e-12):
        raise ValueError(f"the home pose is turned (Θ = {home[3:].tolist()} rad); the proposed "
                         "trajectory oscillates about Θ = 0: write a [trajectory] by hand")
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
    radius = min(RADIUS_SHARE * 0.5 * float(min(extent[0], extent[1])), MAX_RADIUS_M)
    # Smaller motions in order of their total halvings, the radius kept longest.
    sizes = [(radius / 2**i, AMPLITUDE_DEG / 2 ** (k - i)) for k in range(HALVINGS + 1) for i in range(k + 1)]
    for size, amplitude in sizes:
        # Rounded, so that the file holds the numbers that were checked.
        trajectory = PaperTrajectory(
            duration=TRAJECTORY_DURATION_S, radius=float(f"{size:.3g}"), amplitude_deg=amplitude,
            center=tuple(float(f"{c:.6g}") for c in centre),  # type: ignore[arg-type]
        )
        margins = workspace.trajectory_margins(robot, trajectory, dynamic=True)
        if margins.margin_min_N >= MARGIN_SHARE * centre_margin:
            return ProposedTrajectory(trajectory, margins.margin_min_N, centre_margin, reason)
    raise ValueError(f"the proposed trajectory leaves the dynamic wrench-feasible workspace even at "
                     f"radius {sizes[-1][0]:.3g} m and amplitude {sizes[-1][1]:.3g}°: write one by hand")


def robot_toml(model: CasprModel, name: str, description: str, source: str,
               trajectory_lines: list[str], notes: list[str]) -> str:
    """The cablesim robot file of ``model``, with comments saying where each value came from."""
    bodies, cables = Path(model.bodies_path).name, Path(model.cables_path).name
    lines = [
        f"{MARKER} from CASPR model files; re-import rather than edit",
        "# (cablesim overwrites a file that starts with the line above, and no other).",
        f"#   bodies: {bodies}, link {model.link_name!r}",
        f"#   cables: {cables}, cable set {model.cable_set!r} ({model.cable_set_reason})",
    ]
    if model.other_cable_sets:
        lines.append(f"#   other cable sets in the file, not imported: {', '.join(model.other_cable_sets)}")
    lines += [line for note in notes for line in _comment(note)]
    lines += [
        "#",
        "# CASPR's SPATIAL_EULER_XYZ pose [x, y, z, α, β, γ] places the joint frame at",
        "# parent location + (x, y, z) with R = Rx(α)·Ry(β)·Rz(γ); cablesim's pose is that of the",
        "# centre of mass C with R = Rz(θ3)·Ry(θ2)·Rx(θ1) (the same R, other angles), so",
        "# c = parent location + (x, y, z) + R·com_location, with",
        f"#   com_location = [{_xml_numbers(model.com_location)}] (joint frame),",
        f"#   parent location = [{_xml_numbers(model.parent_location)}].",
        f"# Home: CASPR q_initial = [{_xml_numbers(model.q_initial)}]",
        f"#   is cablesim q = {_vector(model.pose(model.q_initial))} (m, rad).",
    ]
    if model.not_imported:
        lines.append("# In the files but not part of the model:")
        lines += [line for note in model.not_imported for line in _comment(note, "  ")]
    params = model.params
    inertia = ", ".join(f"{key} = {_number(v)}" for key, v in zip(("xx", "yy", "zz", "xy", "xz", "yz"),
                                                                   params[1:], strict=True))
    lines += [
        "",
        f"name = {_string(name)}",
        f"description = {_string(description)}",
        f"source = {_string(source)}",
        _line(f"gravity = {_number(STANDARD_GRAVITY)}", "m/s², along −z (CASPR's GRAVITY_CONSTANT)"),
        "",
        _line("[platform]", f"{bodies}, <physical> of link {model.link_name!r}"),
        _line(f"mass = {_number(model.mass)}", "kg, <mass>"),
    ]
    if model.inertia_reference == "com":
        lines += ['# <inertia ref="com"> Ixx Iyy Izz Ixy Ixz Iyz as given: CASPR builds the tensor',
                  "# [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]], products as tensor entries."]
    else:
        given = " ".join(f"{model.inertia_given[t]:.15g}" for t in INERTIA_TAGS)
        lines += [f'# <inertia ref="joint"> Ixx Iyy Izz Ixy Ixz Iyz = {given} about the joint',
                  "# origin, moved to C as CASPR does: I_C = I_O − m (|r_G|² 1 − r_G r_Gᵀ),",
                  "# r_G = com_location; products as tensor entries",
                  "# ([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])."]
    lines.append(f"inertia = {{ {inertia} }}")
    lows = [c.force_min for c in model.cables]
    highs = [c.force_max for c in model.cables]
    lines += [
        "",
        _line("[tensions]", f"{cables}: <force_min>, <force_max> of each cable"),
        _line(f"min = {_number(lows[0]) if len(set(lows)) == 1 else _vector(lows)}", "N"),
        _line(f"max = {_number(highs[0]) if len(set(highs)) == 1 else _vector(highs)}", "N"),
        _line(f"method = {_string('exact' if len(model.cables) == 6 else 'closed-form')}",
              "cablesim's choice (exact for 6 cables)"),
        "",
        *trajectory_lines,
    ]
    for k, (cable, a, b) in enumerate(zip(model.cables, model.platform_anchors, model.base_anchors,
                                          strict=True)):
        shift = " − com_location" if cable.reference == "joint" else ""
        lines += [
            "",
            _line("[[cables]]", f"{k + 1}: {cable.name!r}, attachment_reference=\"{cable.reference}\""),
            _line(f"platform_anchor = {_vector(a)}",
                  f"link 1 [{_xml_numbers(cable.platform_location)}]{shift}"),
            _line(f"base_anchor = {_vector(b)}", f"link 0 [{_xml_numbers(cable.base_location)}]"),
        ]
    return "\n".join(lines) + "\n"


def import_caspr(bodies_path: str | Path, cables_path: str | Path, cable_set: str | None = None, *,
                 name: str | None = None, description: str | None = None, source: str | None = None,
                 notes: list[str] | None = None) -> str:
    """The cablesim robot file (TOML text) of a CASPR body file and cable set, with a
    proposed trajectory (:func:`propose_trajectory`). ``notes`` are added to the header."""
    model = read_model(bodies_path, cables_path, cable_set)
    stem = Path(bodies_path).stem.removesuffix("_bodies")
    name = name or stem
    description = description or (f"{model.link_name or stem}: {len(model.cables)} cables, "
                                   f"{model.mass:g} kg (imported from CASPR)")
    source = source or f"CASPR model files {Path(bodies_path).name}, {Path(cables_path).name}"
    robot = model.robot(name)
    try:
        trajectory = propose_trajectory(robot, model.pose(model.q_initial), _centre_bounds(model, robot))
        trajectory_lines = trajectory.toml_lines()
    except ValueError as error:
        trajectory_lines = _comment(f"No [trajectory]: {error}.")
    return robot_toml(model, name, description, source, trajectory_lines, notes or [])


def _centre_bounds(model: CasprModel, robot: CableRobot) -> workspace.Bounds:
    """The positions of C that the joint's range [q_min, q_max] allows at Θ = 0, within the
    default workspace box (the base anchors' bounding box)."""
    low = model.parent_location + model.q_min[:3] + model.com_location
    high = model.parent_location + model.q_max[:3] + model.com_location
    box = workspace.default_bounds(robot)
    bounds = tuple((max(float(lo), b[0]), min(float(hi), b[1]))
                   for lo, hi, b in zip(low, high, box, strict=True))
    if any(lo >= hi for lo, hi in bounds):
        return box
    return bounds  # type: ignore[return-value]


def write_robot_file(text: str, out: str | Path) -> Path:
    """Write the robot file ``text`` to ``out`` atomically: into a temporary file beside it,
    read back as a robot file (:func:`cablesim.config.load`), then renamed, so that a
    failure leaves neither a half-written nor an invalid file. An existing file is replaced
    only if this importer wrote it (its first line is :data:`MARKER`); anything else is
    refused with ValueError."""
    target = Path(out)
    if target.is_dir():
        raise ValueError(f"--out {target} is a folder; give the robot file's path, "
                         f"e.g. {target / 'robot.toml'}")
    if target.exists():
        try:
            with open(target, encoding="utf-8") as file:
                first = file.readline()
        except (OSError, UnicodeDecodeError) as error:
            raise ValueError(f"--out {target} exists and cannot be read as a robot file ({error}); "
                             "refusing to overwrite it") from error
        if not first.startswith(MARKER):
            raise ValueError(f"--out {target} exists and was not written by `cablesim import caspr`; "
                             "refusing to overwrite it (remove it or choose another path)")
    target.parent.mkdir(parents=True, exist_ok=True)
    descriptor, staging = tempfile.mkstemp(prefix=f".{target.stem}.partial-", suffix=".toml",
                                           dir=target.parent)
    try:
        with os.fdopen(descriptor, "w", encoding="utf-8") as file:
            file.write(text)
        config.loads(text, str(target), target.stem)  # named as the file it becomes, not the staging file
        os.chmod(staging, 0o644)
        os.replace(staging, target)
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise
    return target
