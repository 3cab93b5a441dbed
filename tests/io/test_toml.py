"""The TOML writer with comments (cablesim.io.toml): what it writes reads back to the data
without its comments, and no text can break out of a comment or a string."""

from __future__ import annotations

import tomllib
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cablesim.io import toml
from cablesim.io.toml import Comment, Commented


def bare(value: Any) -> Any:
    """The data without its comments, as tomllib reads it back."""
    value = value.value if isinstance(value, Commented) else value
    if isinstance(value, dict):
        return {k: bare(v) for k, v in value.items() if not isinstance(v, Comment)}
    if isinstance(value, list):
        return [bare(v) for v in value]
    return value


SAFE_TEXT = st.text(st.characters(blacklist_categories=("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp")),
                    max_size=20)
SCALARS = st.one_of(st.booleans(), st.integers(-(2**63), 2**63 - 1), st.floats(allow_nan=False),
                    st.text(max_size=10))
INLINE = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=3)
                      | st.dictionaries(st.text(max_size=5), inner, max_size=3), max_leaves=6)


def commented(values: st.SearchStrategy) -> st.SearchStrategy:
    above = st.lists(SAFE_TEXT, max_size=2).map(tuple)
    return values | st.builds(Commented, values, SAFE_TEXT, above)


TABLES = st.dictionaries(st.text(max_size=6), commented(INLINE), max_size=4)
DOCUMENTS = st.dictionaries(
    st.text(min_size=1, max_size=6),
    commented(INLINE) | commented(TABLES) | st.lists(commented(TABLES), min_size=1, max_size=3)
    | st.builds(Comment, st.lists(SAFE_TEXT, max_size=2).map(tuple)),
    max_size=5)


@given(DOCUMENTS, st.lists(SAFE_TEXT, max_size=3))
def test_a_commented_document_reads_back_as_its_data(data, header):
    assert tomllib.loads(toml.toml_text(data, header)) == bare(data)


def test_comments_sit_where_they_were_given():
    text = toml.toml_text({
        "gravity": Commented(9.81, "m/s²"),
        "platform": Commented({"mass": 15.0, "inertia": Commented({"xx": 1.0}, above=("about C",))}, "link"),
        "trajectory": Comment(("No [trajectory]: none fits.",)),
        "cables": [Commented({"base_anchor": [0.0, 0.0, 3.0]}, "1: first")],
    }, ["a header", "", "  indented"])
    assert text == (
        "# a header\n#\n#   indented\n\n"
        "gravity = 9.81                       # m/s²\n\n"
        "[platform]                           # link\nmass = 15.0\n# about C\ninertia = { xx = 1.0 }\n\n"
        "# No [trajectory]: none fits.\n\n"
        "[[cables]]                           # 1: first\nbase_anchor = [0.0, 0.0, 3.0]\n")


@pytest.mark.parametrize("comment", ["two\nlines", "a\rreturn", "del\x7f", "line\u2028separator",
                                     "right-to-left\u202e"])
def test_a_comment_that_would_end_early_or_hide_a_character_is_refused(comment):
    for data, header in (({"a": Commented(1, comment)}, ()), ({"a": Commented(1, above=(comment,))}, ()),
                         ({"a": Comment((comment,))}, ()), ({"a": 1}, (comment,))):
        with pytest.raises(ValueError, match="a comment cannot hold"):
            toml.toml_text(data, header)


def test_a_comment_inside_an_inline_value_is_refused():
    with pytest.raises(TypeError, match="no TOML for Commented"):
        toml.toml_text({"a": [Commented(1, "one")]})


@pytest.mark.parametrize("text", ["\U000e0001 tag", "\U0010ffff", "\U0001f600", "\u200f\u2028\x00\x7f\x85",
                                  'q"b\\s\b\t\n\f\r'])
def test_any_string_is_written_as_one_escaped_line_that_reads_back(text):
    written = toml.string(text)
    assert "\n" not in written and all(not toml._unsafe(c) for c in written)
    assert tomllib.loads(f"s = {written}")["s"] == text
