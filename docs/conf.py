"""Sphinx configuration of mjwalker's docs: furo, Markdown pages (MyST), the API from docstrings.

Built, as CI builds it, by ``pip install ".[docs]" -c constraints.txt`` and then
``sphinx-build -W --keep-going -b html docs docs/_build/html``.
"""

import os
import sys
from pathlib import Path

# Importing mjwalker needs no display: offscreen rendering, if anything renders, is Mesa's EGL.
os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import mjwalker

project = "mjwalker"
author = "the mjwalker developers"
copyright = "2026, the mjwalker developers (MIT License)"
release = mjwalker.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
nitpicky = False

# MyST: GitHub-style anchors for headings down to ####, so that [text](page.md#a-heading) links
# work as they do on GitHub.
myst_heading_anchors = 4

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "description"
napoleon_google_docstring = True
napoleon_numpy_docstring = False

html_theme = "furo"
html_title = f"mjwalker {release}"

# Methods that override Gymnasium's (step, reset, render) would otherwise show Gymnasium's own
# docstrings, which are its documentation, not mjwalker's.
autodoc_inherit_docstrings = False


def gymnasium_sections_as_rst(app, what, name, obj, options, lines):
    """Read the environments' docstrings, written in Markdown as Gymnasium's environments write
    theirs (``## Description``, ``## Action Space``, a fenced ``python`` block), as reST: each
    ``## Heading`` a rubric, each fenced block a code block, a blank line before what follows.
    Other docstrings are reST already and are left as they are."""
    if not any(line.startswith("## ") for line in lines):
        return
    rst: list[str] = []
    fence = False
    for line in lines:
        if fence:
            if line.strip() == "```":
                fence = False
                rst.append("")
            else:
                rst.append("   " + line)
        elif line.startswith("## "):
            rst += ["", f".. rubric:: {line[3:].strip()}", ""]
        elif line.startswith("```"):
            fence = True
            rst += ["", f".. code-block:: {line[3:].strip() or 'text'}", ""]
        else:
            rst.append(line)
    lines[:] = rst


def setup(app):
    app.connect("autodoc-process-docstring", gymnasium_sections_as_rst)
