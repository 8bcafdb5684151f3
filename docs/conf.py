"""Sphinx configuration of the delta_pin documentation.

Build (warnings are errors; what the README's test command and CI run)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Pages are MyST Markdown; the tutorials are the executed ``examples/plot_*.py`` (sphinx-gallery, written to
``docs/tutorials/``, generated and not committed); the API reference is autodoc on the installed package.
Intersphinx (links into NumPy's, SciPy's and Pinocchio's documentation) needs the network, so it is off unless
``DELTA_PIN_DOCS_INTERSPHINX=1`` is set or the build runs on Read the Docs: a ``-W`` build never needs it.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))  # the project's own extensions (the command-line reference, the API's)

from delta_pin import __version__  # noqa: E402  # after the path: the installed package, not a copy of it

project = "delta_pin"
author = "delta_pin contributors"
copyright = "delta_pin contributors"
version = release = __version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx.ext.intersphinx",
    "sphinx_gallery.gen_gallery",
    "cli_reference",
    "api_reference",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
# _build: the output; the figure folders (docs/cycle, docs/design, ...) hold only the PNG/JSON files the pages show;
# sg_execution_times.rst: sphinx-gallery's site-wide copy of tutorials/sg_execution_times (a second "Computation
# times" page in every search)
exclude_patterns = ["_build", "cycle", "design", "identify", "calibration", "conveyor", "sg_execution_times.rst"]
nitpicky = True

# ---------------------------------------------------------------------------------------------------------- MyST
myst_enable_extensions = ["colon_fence", "deflist", "dollarmath", "amsmath", "attrs_inline", "fieldlist"]
myst_heading_anchors = 3  # [text](page.md#a-heading) links resolve
myst_dmath_double_inline = True

# ------------------------------------------------------------------------------------------------------- the API
autodoc_typehints = "description"  # the types beside each parameter's words, not in a 200-character signature
autodoc_typehints_description_target = "documented"
autodoc_member_order = "bysource"
autodoc_preserve_defaults = True  # defaults as written (DEFAULT_BOUNDS), not their repr
autosummary_generate = False  # the API pages list what they document; no stub pages are generated
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_attr_annotations = True

# ----------------------------------------------------------------------------------------------------- the theme
html_theme = "furo"
html_title = f"delta_pin {release}"
html_static_path = ["_static"]
html_css_files = ["delta_pin.css"]
html_last_updated_fmt = None
html_copy_source = False
html_show_sourcelink = False

# Files a tutorial writes for the site to serve as they are (e.g. a viewer page shown in an <iframe>): an example
# writes them into the directory named by the environment variable DELTA_PIN_DOCS_EXTRA, which the build copies
# to the root of the HTML output (html_extra_path). A file extra/viewer.html is then /viewer.html, and a tutorial
# page (tutorials/plot_01_x.html) embeds it as <iframe src="../viewer.html">. The examples run in this process or
# in the gallery's workers, which inherit this environment.
EXTRA = DOCS / "_build" / "extra"
EXTRA.mkdir(parents=True, exist_ok=True)
os.environ["DELTA_PIN_DOCS_EXTRA"] = str(EXTRA)
html_extra_path = [str(EXTRA)]

# ------------------------------------------------------------------------------------------------- the tutorials
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "tutorials",
    "filename_pattern": "/plot_",  # every plot_*.py is executed; its figures and printed numbers are the page's
    "ignore_pattern": r"/_",
    "within_subsection_order": "FileNameSortKey",
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "abort_on_example_error": True,  # an example that raises fails the build, it is not shown as a traceback
    "only_warn_on_example_error": False,
    "min_reported_time": 0,  # every example's run time is shown on its page and in the summary
    "write_computation_times": True,
    "show_memory": False,
    "remove_config_comments": True,
    "download_all_examples": False,
    "parallel": 2,  # the two cores the build is timed on; each example runs in its own worker
    "default_thumb_file": str(DOCS / "delta.png"),
    "reference_url": {"delta_pin": None},  # names in the tutorials' code link to their API entries (this site's)
}

# ---------------------------------------------------------------------------------------------------- intersphinx
# Pinocchio publishes Doxygen pages, not a Sphinx inventory; DELTA_PIN_DOCS_PINOCCHIO_INV names one (a URL or a
# file, e.g. made with sphobjinv) when there is one to use.
_INTERSPHINX = os.environ.get("DELTA_PIN_DOCS_INTERSPHINX") == "1" or os.environ.get("READTHEDOCS") == "True"
intersphinx_mapping = {}
if _INTERSPHINX:
    intersphinx_mapping = {
        "numpy": ("https://numpy.org/doc/stable/", None),
        "scipy": ("https://docs.scipy.org/doc/scipy/", None),
    }
    if pinocchio_inv := os.environ.get("DELTA_PIN_DOCS_PINOCCHIO_INV"):
        intersphinx_mapping["pinocchio"] = (
            "https://gepettoweb.laas.fr/doc/stack-of-tasks/pinocchio/master/doxygen-html/", pinocchio_inv)
