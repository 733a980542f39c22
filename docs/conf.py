"""Sphinx configuration of the nnsmc-pin site.

Build (the README's command): ``sphinx-build -W --keep-going -b html docs docs/_build/html`` with the
``docs`` extra installed. The API is read from the *installed* package (nothing here puts ``src/`` on
the path), and the notebooks are executed on it at every build (they are committed without outputs).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from nbclient import NotebookClient

import nnsmc_pin

sys.path.insert(0, str(Path(__file__).parent / "_ext"))
# sphinx-autodoc-typehints 3.6 calls an API that Sphinx 10 removes; one line per docstring otherwise.
warnings.filterwarnings("ignore", message=".*_RstSnippetParser.set_application.*")

project = "nnsmc-pin"
author = "nnsmc-pin developers"
copyright = "nnsmc-pin developers"
release = version = nnsmc_pin.__version__

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx_autodoc_typehints",
    "sphinx.ext.mathjax",
    "sphinxarg.ext",
    "sphinx_copybutton",
    "nnsmc_docs",
]

# Options and code are typed as they are: "--duration" stays two hyphens, "paper's" a straight quote.
smartquotes = False
# A fence without a language is output (tables the commands print), not Python.
highlight_language = "text"
exclude_patterns = ["_build", "figures", "Thumbs.db", ".DS_Store"]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}

# MyST: $...$ and $$...$$ math, ::: fences, heading anchors for the README's links into pages.
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 4

# The notebooks: executed at every build, on the installed package (43 s of the build on 2 cores).
nb_execution_mode = "force"
# A cell's limit [s]: the slowest cell takes seconds. It bounds a lost reply too (nbclient may miss a
# cell's reply until its timeout, jupyter/nbclient#312; notebook 05 no longer gives it the cause).
nb_execution_timeout = 180
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_execution_in_temp = True
nb_merge_streams = True
# ipykernel >= 7 logs "[IPKernelApp] WARNING | Kernel is running over TCP without encryption" at
# every kernel's start: six WARNING lines in a build that succeeds. The kernels serve this build on
# localhost, so their own log keeps its errors only (a cell's warnings are its output, kept). myst-nb
# passes nbclient no kernel arguments, so they are set as nbclient's default. (IPC transport instead
# left the kernel unreachable: its socket path is relative, and the kernel runs in a temporary folder.)
NotebookClient.extra_arguments.default_value = ["--IPKernelApp.log_level=ERROR"]
# The tuning notebook's sliders need a live kernel; the site shows their last figure instead, and
# loads no widget JavaScript (which would come from a CDN).
nb_ipywidgets_js: dict[str, dict[str, str]] = {}
nb_mime_priority_overrides = [("html", "application/vnd.jupyter.widget-view+json", None)]

# The API: Google docstrings, type hints in the descriptions, members in source order.
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "description"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
# "Attributes:" as fields: autodoc documents the attributes themselves (NamedTuple fields) once.
napoleon_use_ivar = True
typehints_use_signature = False
typehints_document_rtype = True
always_use_bars_union = True

# Every cross-reference into nnsmc_pin must resolve: a renamed function breaks the build. Names of
# other projects (numpy, pinocchio, the standard library) are not ours to check, and no inventory of
# theirs can be fetched here.
nitpicky = True
nitpick_ignore_regex = [(r"py:.*", r"(?!nnsmc_pin\b).*")]

# MathJax 3 from the docs extra (nnsmc_docs copies it into _static/mathjax), SVG output: no web
# fonts to load, so the equations render from file:// too (Chromium refuses fonts across file URLs).
mathjax_path = "mathjax/tex-svg.js"

html_theme = "furo"
html_title = f"nnsmc-pin {release}"
html_static_path: list[str] = []
# CONTRIBUTING.md shows a class template ("class <Name>Spec"): Pygments highlights it in relaxed mode.
suppress_warnings = ["misc.highlighting_failure"]
copybutton_prompt_text = r"\$ "
copybutton_prompt_is_regexp = True
