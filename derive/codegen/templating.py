"""The jinja2 environment every backend renders through, and the provenance it stamps."""

from __future__ import annotations

from pathlib import Path

import jinja2
import sympy as sp

TEMPLATE_DIR = Path(__file__).resolve().parent.parent.parent / "templates"
SCRIPT = "python -m derive"


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATE_DIR),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def render(template: str, **context: object) -> str:
    """``templates/<template>`` with the provenance variables (script, template, SymPy version)."""
    return environment().get_template(template).render(
        script=SCRIPT, template=template, sympy_version=sp.__version__, **context
    )
