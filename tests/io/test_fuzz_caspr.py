"""Property-based fuzzing of the CASPR importer.

A valid pair of CASPR files (tests/io/test_caspr.py's 8-cable model, point attachments and
swivel pulleys) is corrupted: one element deleted, duplicated, renamed or moved, one
element's text or attribute replaced by other text (numbers of any size, NaN, inf, words,
newlines, control characters, quotes), or the bytes cut or overwritten. Each corrupted
pair must either import, and then give a robot file that reads back as TOML and as a
robot file with the cables the import meant and no table of its own making, or be refused
with CasprImportError (every problem a line of text). Any other exception fails.

Example counts come from the hypothesis profile of tests/conftest.py.
"""

from __future__ import annotations

import tempfile
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from hypothesis import event, given
from hypothesis import strategies as st

from cablesim.io import caspr, robot_file
from tests.io.test_caspr import bodies_xml, cables_xml, pulley_cables_xml

# A turned home: the trajectory proposal stops at once, so that each example stays fast;
# one bodies file with a level home keeps the proposal in the fuzzed path too.
BODIES = {"turned": bodies_xml(), "level": bodies_xml(q_initial="0 0 2.2 0 0 0")}
CABLES = {"points": cables_xml(), "pulleys": pulley_cables_xml()}
TABLES = {"name", "description", "source", "gravity", "platform", "tensions", "trajectory", "workspace",
          "simulation", "cables"}

texts = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10**30, max_value=10**30).map(str),
    st.lists(st.floats(-1e3, 1e3), min_size=0, max_size=8).map(lambda v: " ".join(map(repr, v))),
    st.sampled_from(["", " ", "nan", "inf", "-inf", "9999999999", "1e400", "0", "-1", "joint", "com",
                     "SPATIAL_EULER_XYZ", "original", "\n[[cables]]\nx = 1", "a\"b", "*/", "é\u2028\x7f"]),
    st.text(max_size=30),
)
# XML 1.0 cannot hold most control characters: such text is written as what a file could hold.
def _xml_char(c: str) -> bool:
    return c in "\t\n\r" or (ord(c) >= 0x20 and c not in "\ufffe\uffff" and not 0xD800 <= ord(c) <= 0xDFFF)


xml_texts = texts.map(lambda s: "".join(c for c in s if _xml_char(c)))


def _elements(root: ET.Element) -> list[tuple[ET.Element | None, ET.Element]]:
    out: list[tuple[ET.Element | None, ET.Element]] = [(None, root)]
    for parent in root.iter():
        out += [(parent, child) for child in parent]
    return out


@st.composite
def corrupted(draw: st.DrawFn, text: str) -> bytes:
    """``text`` with one corruption."""
    how = draw(st.sampled_from(["delete", "duplicate", "rename", "text", "attribute", "move", "cut",
                                "bytes"]))
    event(how)
    if how in ("cut", "bytes"):
        data = bytearray(text.encode("utf-8"))
        at = draw(st.integers(0, len(data) - 1))
        if how == "cut":
            return bytes(data[:at])
        junk = draw(st.binary(min_size=1, max_size=8))
        return bytes(data[:at] + junk + data[at + len(junk):])
    root = ET.fromstring(text.encode("utf-8"))
    elements = _elements(root)
    parent, element = draw(st.sampled_from(elements))
    if how == "delete" and parent is not None:
        parent.remove(element)
    elif how == "duplicate" and parent is not None:
        parent.append(element)
    elif how == "rename":
        element.tag = draw(st.sampled_from(["attachment", "link", "location", "mass", "cable_ideal", "joint",
                                            "base_rotating_pulley", "link_rigid", "x", "properties"]))
    elif how == "text":
        element.text = draw(xml_texts)
    elif how == "attribute":
        key = draw(st.sampled_from(sorted(element.attrib) + ["id", "name", "q_initial", "ref", "extra"]))
        element.set(key, draw(xml_texts))
    elif how == "move" and parent is not None:
        _, target = draw(st.sampled_from(elements))
        if target is not element and element not in list(target.iter()):
            parent.remove(element)
            target.append(element)
    return ET.tostring(root, encoding="utf-8")


@st.composite
def models(draw: st.DrawFn) -> tuple[bytes, bytes, str | None]:
    bodies = BODIES[draw(st.sampled_from(["turned"] * 4 + ["level"]))]
    cables = CABLES[draw(st.sampled_from(sorted(CABLES)))]
    which = draw(st.sampled_from(["bodies", "cables", "both"]))
    b = draw(corrupted(bodies)) if which in ("bodies", "both") else bodies.encode()
    c = draw(corrupted(cables)) if which in ("cables", "both") else cables.encode()
    cable_set = draw(st.sampled_from([None, "with_pulleys", "tilted", "unused"]))
    return b, c, cable_set


@pytest.mark.slow  # about 5 s or more; held by make test-all
@given(models())
def test_corrupted_caspr_models_import_or_are_refused_cleanly(model):
    bodies, cables, cable_set = model
    with tempfile.TemporaryDirectory() as folder:
        b, c = Path(folder) / "Fuzz_bodies.xml", Path(folder) / "Fuzz_cables.xml"
        b.write_bytes(bodies)
        c.write_bytes(cables)
        try:
            text = caspr.import_caspr(b, c, cable_set)
        except caspr.CasprImportError as error:
            assert error.problems and all(isinstance(p, str) and p for p in error.problems)
            assert len(error.problems) <= 40, error.problems  # one cause, not a line per attachment
            event("refused")
            return
        event("imported")
        data = tomllib.loads(text)
        assert set(data) <= TABLES, set(data) - TABLES
        model_ = caspr.read_model(b, c, cable_set)
        out = caspr.write_robot_file(text, Path(folder) / "robot.toml")
        cfg = robot_file.load(out)
        assert cfg.robot.n_cables == len(model_.cables) == len(data["cables"])
        assert cfg.robot.params[0] == model_.mass
