"""Sphinx configuration of footsim's documentation: Markdown pages (myst-parser), the API from the
numpydoc docstrings (autodoc + numpydoc), and the examples gallery (sphinx-gallery) run at build time.

    make docs      # sphinx-build -W --keep-going -b html docs build/docs

``FOOTSIM_GALLERY_QUICK=1`` makes the gallery's scripts use small sample counts (the test build).
"""
from __future__ import annotations

import os

project = "footsim"
author = "footsim's authors"
copyright = "footsim's authors; Apache-2.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "examples/GALLERY_HEADER.rst", "gallery/*.ipynb", "gallery/*.py"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

autodoc_typehints = "none"          # the numpydoc sections give the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_xref_param_type = False

sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "reset_modules": ("matplotlib",),
    "capture_repr": (),
    "min_reported_time": 1,
}
os.environ.setdefault("MPLBACKEND", "agg")

html_theme = "pydata_sphinx_theme"
html_title = "footsim"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_static_path: list[str] = []
