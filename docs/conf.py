"""Sphinx configuration of the diffdrive-gym docs.

Build (the ``docs`` extra): ``python -m sphinx -W -b html docs docs/_build/html``
(or ``nox -s docs``). Warnings are errors and every internal reference must resolve
(``nitpicky``). The build is offline: no intersphinx, no CDN (math is drawn at build
time by ``_ext/offline_math.py``), and ``_ext/offline_check.py`` fails the build when a
built page would load a remote script, stylesheet or image. The tutorials are executed on
every build (myst-nb); ``DIFFDRIVE_DOCS_EXECUTE=cache`` reuses unchanged notebooks' outputs
locally.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
# The notebooks' kernels inherit this environment: their figures need the inline backend
# (CI exports MPLBACKEND=Agg, under which plt.show() would draw nothing).
os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("OMP_NUM_THREADS", "1")  # torch on 2 cores: see the training guide

import diffdrive_gym  # noqa: E402

project = "diffdrive-gym"
author = "the diffdrive-gym authors"
copyright = "the diffdrive-gym authors, MIT licence"
release = version = diffdrive_gym.__version__

extensions = [
    "myst_nb",  # MyST Markdown pages and executed MyST notebooks (tutorials)
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",  # the code's Google-style docstrings
    "plain_attributes",  # ... but attribute docstrings stay sentences
    "markdown_tables",  # docstrings' Markdown tables as reST tables
    "dataclass_signatures",  # dataclass constructors with evaluated types
    "sphinx.ext.viewcode",
    "offline_math",
    "envpages",  # one page per registered id, written at build time
    "programs",  # diffdrive-zoo command lines from the programs
    "layout",  # the code layout, listed from the code
    "livedemo",
    "offline_check",  # fails the build on any remote script, stylesheet or image
]

source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "_ext", "results/data/**", "**/.ipynb_checkpoints"]
templates_path: list[str] = []

# MyST -------------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist", "fieldlist"]
myst_heading_anchors = 3
myst_dmath_double_inline = True

# Notebooks (tutorials): executed on every build, a failing cell fails the build ---------
nb_execution_mode = os.environ.get("DIFFDRIVE_DOCS_EXECUTE", "force")
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
nb_execution_excludepatterns: list[str] = []
# Drawn math comes from offline_math; sympy's LaTeX reprs use macros mathtext lacks, so
# notebook outputs show their plain-text form.
nb_mime_priority_overrides = [("html", "text/latex", None)]

# Math without MathJax (a CDN) ----------------------------------------------------------
html_math_renderer = "mathtext"

# autodoc ---------------------------------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource",
                           "show-inheritance": True}
autodoc_typehints = "signature"
autodoc_preserve_defaults = False
autodoc_class_signature = "separated"
autodoc_inherit_docstrings = True
autosummary_generate = False
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_attr_annotations = False
# Ray lives in its own venv (it pins an older gymnasium): the RLlib agent's module imports
# it inside its functions, so nothing is mocked.

# Cross references ---------------------------------------------------------------------
nitpicky = True
# No intersphinx (the build is offline and no local inventory of these projects ships
# with their packages), so references to third-party and standard-library types cannot
# resolve; they are ignored by module prefix. Everything of this project must resolve.
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|gymnasium|gym|stable_baselines3|torch|onnx|onnxruntime|ray"
               r"|sympy|numba|scipy|matplotlib|pygame)(\..*)?"),
    (r"py:.*", r"(collections\.abc|typing|os|pathlib|argparse|dataclasses|enum|abc"
               r"|types)\..*"),
    (r"py:.*", r"(NDArray|ArrayLike|Any|Callable|Mapping|Sequence|Iterator|Path|PathLike"
               r"|ndarray|ModelProto|VecEnv|VecEnvWrapper|VecEnvObs|VecEnvStepReturn"
               r"|VecEnvIndices|AutoresetMode|Box|Env|VectorEnv|Generator|TypeVar|T)"),
    (r"py:class", r"(int|float|str|bool|dict|list|tuple|object|bytes|None|type)"),
    # A TypeVar in a signature: no page to link to.
    (r"py:class", r"diffdrive_gym\.validation\.T"),
]

# HTML ---------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"diffdrive-gym {release}"
html_static_path = ["_static"]
html_css_files = ["custom.css"]
html_last_updated_fmt = None
html_show_sourcelink = True
html_theme_options = {
    "navigation_with_keys": True,
    "source_repository": "",
}
pygments_style = "sphinx"
pygments_dark_style = "monokai"

# The live browser page: "module:function" writing the offline page into a directory
# (see _ext/livedemo.py).
live_demo_writer = "diffdrive_zoo.web:write_site"
