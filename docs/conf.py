"""Sphinx configuration of horolab's documentation (``make docs``)."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent / "src"))

import horolab  # noqa: E402

project = "horolab"
author = "the horolab developers"
copyright = "the horolab developers, MIT licence"
version = release = horolab.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax served with the site: no network needed
    "sphinx.ext.intersphinx",
    "numpydoc",
    "myst_parser",
    "sphinxarg.ext",
    "sphinx_gallery.gen_gallery",
    "horolab_cli_pages",
    "horolab_bench_plot",
    "horolab_docstring_check",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "cli_notes/*", "tutorials/*.py", "tutorials/GALLERY_HEADER.rst"]
myst_enable_extensions = ["dollarmath", "amsmath", "deflist", "colon_fence"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]  # BENCHMARKS.md's sections start below level 1

# --- API reference: autodoc + numpydoc, validated --------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc sections carry the types
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
# The docstrings are checked by _ext/horolab_docstring_check.py (numpydoc.validate,
# checks GL08, PR01, PR02): a failure is a warning, and `make docs` uses -W.
numpydoc_validation_checks: set[str] = set()

intersphinx_mapping = {}

# --- tutorials: scripts run by sphinx-gallery at build time ----------------------------
sphinx_gallery_conf = {
    "examples_dirs": ["tutorials"],
    "gallery_dirs": ["auto_tutorials"],
    "filename_pattern": r"/tut_",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "remove_config_comments": True,
    "show_memory": False,
    "min_reported_time": 1,
    "plot_gallery": "True",
    "capture_repr": (),  # show what a tutorial prints, not the repr of its last line
}

# --- HTML ------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"horolab {release}"
html_static_path = []
# the theme's colour mode when the reader has chosen none (without it the theme logs a
# console error on a first visit, which the browser test rightly counts)
html_context = {"default_mode": "auto"}
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
