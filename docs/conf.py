"""Sphinx configuration of psvf's documentation: the Markdown pages of docs/ (MyST) and an API
reference generated from the docstrings (autodoc). Built by scripts/docs, warnings as errors."""
from psvf import __version__

project = "psvf"
author = "the psvf developers"
copyright = "2026, the psvf developers"
release = version = __version__

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
autodoc_typehints = "signature"
napoleon_numpy_docstring = True
napoleon_google_docstring = False

html_theme = "alabaster"
html_title = f"psvf {__version__}"
