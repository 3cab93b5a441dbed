"""The README's Python example runs as written, its links stay inside the repository, and
its robot library table is what tools/library_table.py prints."""

import re
from pathlib import Path

import pytest

from tools import library_table

README = Path(__file__).resolve().parent.parent / "README.md"


@pytest.mark.compiler
def test_readme_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    assert blocks, "the README has no Python example"
    for block in blocks:
        exec(compile(block, str(README), "exec"), {})


def test_readme_and_docs_point_only_inside_the_repository():
    root = README.parent
    for page in [README, *sorted((root / "docs").glob("*.md"))]:
        text = page.read_text(encoding="utf-8")
        assert "shared/" not in text and "../" not in text, f"{page.name} points outside the repository"
        for target in re.findall(r"\]\(([^)#]+)\)", text):  # Markdown links and images
            if "://" not in target:
                assert (page.parent / target).exists(), f"{page.name} links to missing {target}"


def readme_library_table() -> list[str]:
    """The lines of the README's robot library table, its heading first."""
    lines = README.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| robot | cables |"))
    end = next(i for i in range(start, len(lines)) if not lines[i].startswith("|"))
    return lines[start:end]


def test_the_readme_library_table_has_the_tools_heading_and_robots():
    """One heading and one alignment row (a second, pasted one showed as a row of dashes),
    then one row per robot the tool lists, in its order."""
    table = readme_library_table()
    assert table[:2] == library_table.header()
    assert [line.split(" | ")[0].removeprefix("| ") for line in table[2:]] == library_table.robots()


def test_the_readme_pattern_table_is_what_the_tool_computes():
    """The second table, of the built-in robots of other motion patterns: every row (seconds)."""
    lines = README.read_text(encoding="utf-8").splitlines()
    start = lines.index(library_table.PATTERN_HEADER[0])
    end = next(i for i in range(start, len(lines)) if not lines[i].startswith("|"))
    assert lines[start:end] == library_table.PATTERN_HEADER + [library_table.pattern_row(name)
                                                               for name in library_table.pattern_robots()]


# The quick set recomputes CoGiRo's row (a few seconds), the slow set every row.
QUICK_ROWS = ("cogiro",)


@pytest.mark.compiler
@pytest.mark.parametrize("name", [name if name in QUICK_ROWS else pytest.param(name, marks=pytest.mark.slow)
                                  for name in library_table.robots()])
def test_each_row_of_the_readme_library_table_is_what_the_tool_computes(name):
    line, _, _ = library_table.row(name)
    assert line in readme_library_table()


@pytest.mark.slow
@pytest.mark.compiler
def test_the_tension_table_of_docs_is_what_the_tool_computes_for_suspended8():
    """docs/tensions.md's rows of suspended8 (the C loop's distributions; 10 s), as
    tools/tension_table.py prints them."""
    from tools import tension_table

    page = (README.parent / "docs" / "tensions.md").read_text(encoding="utf-8").splitlines()
    assert tension_table.header()[0] in page
    assert [line for line in page if line.startswith("| suspended8 |")] == tension_table.rows("suspended8")
