"""Sphinx configuration of the patterngen documentation (``make docs``).

Stack: Sphinx + numpydoc (the docstrings are numpydoc) + sphinx-gallery (the examples in
``examples/`` are executed at build time and their figures embedded) + the PyData theme
(the theme of numpy, scipy, matplotlib and python-control, so the pages look like the
libraries a control engineer already reads). Nothing here needs the network at build time:
no intersphinx, no math renderer (formulas are written with Unicode, as in the code).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # for _cli_reference

import patterngen  # noqa: E402

project = "patterngen"
author = "patterngen developers"
copyright = "patterngen developers, BSD 3-Clause"
release = version = patterngen.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}

exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py", "**.zip"]
templates_path = ["_templates"]
default_role = "code"  # `x` in a docstring is code, as numpydoc docstrings mean it

# -- API reference ----------------------------------------------------------------------
autosummary_generate = True
autodoc_typehints = "none"  # the numpydoc "Parameters" sections carry the types and shapes
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- the gallery: every examples/plot_*.py is executed, its figures kept ----------------
sphinx_gallery_conf = {
    "examples_dirs": str(HERE.parent / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "min_reported_time": 0,
    "reset_modules": ("matplotlib",),
    "capture_repr": (),
    "abort_on_example_error": True,  # a broken example fails the build (and CI)
    "show_signature": False,
}

# -- HTML -------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"patterngen {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"**": ["sidebar-nav-bs"], "index": []}
html_show_sourcelink = False


def _write_cli_reference(app) -> None:
    """docs/_generated/cli_help.rst: every subcommand's --help, from the parser itself."""
    from _cli_reference import write_cli_help

    os.environ["COLUMNS"] = "92"  # argparse wraps help text to this width
    write_cli_help(HERE / "_generated" / "cli_help.rst")


def setup(app):
    app.connect("builder-inited", _write_cli_reference)
