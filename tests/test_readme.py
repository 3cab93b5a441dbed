"""The README's Python example runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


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
