"""Sphinx configuration of the ivsrc documentation site.

The site is the README (the index page), the pages ``docs/*.md``, an API
reference generated from the docstrings (``docs/api/``) and the notebooks
``notebooks/*.ipynb``, executed at build time. Build it from the repository
root, with ``ivsrc`` and the ``docs`` tools installed::

    python -m sphinx -W --keep-going -n -b html -d docs/_build/doctrees docs docs/_build/html

(``-W``: warnings are errors; ``-n``: every cross-reference must resolve.)

Sphinx reads only its source directory, ``docs/``: the README is pulled in
by MyST's ``include`` directive (``index.md``), and the notebooks are copied
into ``docs/notebooks/`` (git-ignored) when this file is read, then executed
there, so the recordings they write land in ``docs/notebooks/notebook_output/``
(git-ignored too) and are copied next to the notebook pages on the site.
The scripts ``examples/*.py`` are run too, into the gallery ``docs/gallery/``
(git-ignored, sphinx-gallery). The maths is MathJax, copied into the site
(``_static/mathjax/``), so the site needs no network; ``docs/check_links.py``
checks its internal links after the build.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import importlib.util
import inspect
import os
import re
import shutil
from pathlib import Path
from typing import Any

import zmq
from docutils import nodes
from docutils.statemachine import StringList
from jupyter_client.manager import KernelManager
from sphinx.application import Sphinx
from sphinx.errors import PycodeError
from sphinx.pycode import ModuleAnalyzer
from sphinx.util.docutils import SphinxDirective

import ivsrc

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent

# -- Project -----------------------------------------------------------------

project = "ivsrc"
author = "The ivsrc developers"
copyright = "the ivsrc developers"
release = version = ivsrc.__version__

extensions = [
    "myst_nb",  # Markdown pages (myst-parser) and notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # Google-style docstrings
    "sphinx.ext.viewcode",
    "sphinx.ext.mathjax",
    # MathJax 3 shipped by a pip package and copied into _static/mathjax/ (no CDN: the site
    # works offline); it sets mathjax_path to its tex-chtml.js.
    "sphinx-mathjax-offline",
    "sphinx_gallery.gen_gallery",  # examples/*.py, run, with their output and figures
]

# Only pages are sources: the figures are images the pages include, and the
# notebooks' outputs (recordings, sweep tables) are files they write.
exclude_patterns = [
    "_build",
    "figures",
    "notebooks/notebook_output",
    "**/.ipynb_checkpoints",
    # sphinx-gallery's notebook downloads: files to offer, not pages for MyST-NB to read
    "gallery/*.ipynb",
]

# -- HTML --------------------------------------------------------------------

html_theme = "furo"
# Code without a language is shown as it is: terminal output, tables of the
# package layout (a guessed Python lexer would colour their words).
highlight_language = "text"
html_title = f"ivsrc {release}"
html_static_path = ["_static"]
html_css_files = ["ivsrc.css"]

# -- MyST --------------------------------------------------------------------

# ``## Heading`` gets an anchor for ``page.md#heading`` links, down to ###.
myst_heading_anchors = 3
# Maths as control engineers write it: ``$...$`` inline, ``$$...$$`` displayed (the
# paper's equation number as ``\tag{6}``), and amsmath environments (``align``).
myst_enable_extensions = ["dollarmath", "amsmath"]

# -- Examples gallery (sphinx-gallery) ----------------------------------------

# Every script in examples/ is run at build time (with ``__name__ == "__main__"``, in
# its folder, which is on sys.path: they import one another) and shown with what it
# prints and the figures it draws; ``gallery/`` (git-ignored) holds the pages.
sphinx_gallery_conf = {
    "examples_dirs": [str(ROOT / "examples")],
    "gallery_dirs": ["gallery"],
    "filename_pattern": r"\.py$",  # run them all, not only plot_*.py
    "ignore_pattern": r"__init__\.py",
    "download_all_examples": False,
    "write_computation_times": False,
    "show_signature": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "capture_repr": (),  # what a script prints, not the repr of its last expression
    # ``minigallery`` (docs/examples.md) takes file globs; no API backreferences are written.
    "backreferences_dir": "gallery/backreferences",
    "doc_module": (),
}

# -- Notebooks (myst-nb) -----------------------------------------------------

NOTEBOOKS_SRC = ROOT / "notebooks"
NOTEBOOKS_DST = DOCS / "notebooks"  # git-ignored copy, executed in place


#: A notebook's link to a page, as it works in the repository (``notebooks/`` beside ``docs/``),
#: and as it works on the site, where the notebooks are pages in ``docs/notebooks/``.
NOTEBOOK_LINK = ("](../docs/", "](../")


def _copy_notebooks() -> None:
    """Mirror ``notebooks/*.ipynb`` into ``docs/notebooks/``, touching only what changed.

    The links to the pages (``[...](../docs/conventions.md)``, which work in
    JupyterLab and on GitHub) are pointed at the site's pages on the way. An
    unchanged copy keeps its time stamp, so an incremental build does not
    read (and execute) it again.
    """
    NOTEBOOKS_DST.mkdir(exist_ok=True)
    sources = {p.name: p for p in NOTEBOOKS_SRC.glob("*.ipynb")}
    for stale in NOTEBOOKS_DST.glob("*.ipynb"):
        if stale.name not in sources:
            stale.unlink()
    for name, src in sources.items():
        dst = NOTEBOOKS_DST / name
        text = src.read_text(encoding="utf-8").replace(*NOTEBOOK_LINK)
        if not dst.is_file() or dst.read_text(encoding="utf-8") != text:
            dst.write_text(text, encoding="utf-8")
            shutil.copystat(src, dst)


_copy_notebooks()

nb_execution_mode = "force"  # the notebooks are stored without outputs
nb_execution_timeout = 600  # per cell [s]; the notebooks take seconds
nb_execution_raise_on_error = True  # a failing cell fails the build
nb_execution_show_tb = True
# The notebooks run in their folder (``docs/notebooks/``, git-ignored) and
# write their recordings to ``notebook_output/`` there; the pages show them
# in iframes by that relative path, so they are copied to the site below.
nb_execution_in_temp = False
nb_merge_streams = True

# jupyter_client starts a kernel over TCP without CurveZMQ keys unless its manager is told
# otherwise (``transport_encryption`` is "disabled" by default), and the kernel then logs
# "Kernel is running over TCP without encryption" for every notebook. MyST-NB passes no
# settings to the manager it makes, so its default is set here: "auto" gives keys to a
# kernel whose kernelspec declares Curve support (ipykernel's does) and the notebooks'
# traffic is encrypted. Without CurveZMQ in libzmq the default stays as it is.
if zmq.has("curve"):
    KernelManager.transport_encryption.default_value = "auto"

# The kernel draws inline only when MPLBACKEND does not name another backend
# (ipykernel sets it to matplotlib-inline when it is unset); CI exports
# MPLBACKEND=Agg for the test suite, which would leave the pages without
# their plots. Nothing here needs a display: the kernel draws inline and
# this process (autodoc imports) falls back to Agg headless.
os.environ.pop("MPLBACKEND", None)

# -- Autodoc -----------------------------------------------------------------

# A module's members are the public names it defines (its ``__all__`` is the
# star-import list and leaves out some names that ``ivsrc`` exports); names it
# imports are documented where they are defined.
autodoc_default_options = {
    "members": True,
    "show-inheritance": True,
    "ignore-module-all": True,
}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_class_signature = "separated"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_include_init_with_doc = False
napoleon_use_rtype = False

# -n (nitpicky): every cross-reference must resolve. There is no network
# during the build, so no intersphinx inventories: the third-party types
# that appear in signatures are listed here by name, nothing of ivsrc.
nitpick_ignore = [
    ("py:class", name)
    for name in (
        # the standard library
        "abc.ABC",
        "collections.abc.Callable",
        "collections.abc.Iterable",
        "collections.abc.Mapping",
        "collections.abc.Sequence",
        "concurrent.futures.Executor",
        "concurrent.futures._base.Executor",
        "concurrent.futures._base.Future",
        "os.PathLike",
        "pathlib.Path",
        # numpy, Pinocchio, matplotlib, Meshcat
        "numpy.ndarray",
        "np.ndarray",  # as written in annotations autodoc cannot evaluate
        "pin.Model",
        "pinocchio.ModelPool",
        "pinocchio.pinocchio_pywrap_default.GeometryModel",
        "pinocchio.pinocchio_pywrap_default.Model",
        "matplotlib.figure.Figure",
        "Figure",  # matplotlib's, in an annotation autodoc cannot evaluate (TYPE_CHECKING)
        "pandas.DataFrame",
        "DataFrame",  # pandas', in an annotation autodoc cannot evaluate (TYPE_CHECKING)
        "meshcat.visualizer.Visualizer",
    )
]

# -- The README as the index page --------------------------------------------

# The README's links are relative to the repository root. MyST's
# ``relative-docs: docs/`` (index.md) maps ``docs/X.md`` to the page X; the
# other targets of the README are mapped here to what the site has for them.
README_LINKS = {
    "CITATION.cff": "path:../CITATION.cff",  # offered as a download
    "notebooks/README.md": "notebooks.md",
    "examples/": "examples.md",
    "benchmarks/README.md": "benchmarks.md",
}


def _rewrite_readme_links(
    app: Sphinx, relative_path: Path, parent_docname: str, content: list[str]
) -> None:
    """``include-read``: point the README's repository links at the site's pages."""
    if relative_path.name != "README.md" or relative_path.parent != Path(".."):
        return
    text = content[0]
    for target, replacement in README_LINKS.items():
        pattern = re.compile(r"\]\(" + re.escape(target) + r"\)")
        if not pattern.search(text):
            raise ValueError(f"docs/conf.py README_LINKS: the README has no link to {target!r}")
        text = pattern.sub(f"]({replacement})", text)
    content[0] = text


# -- The public names of ``ivsrc`` -------------------------------------------


class IvsrcExports(SphinxDirective):
    """``ivsrc-exports``: a table of ``ivsrc.__all__``, each name linked to its module's entry."""

    def run(self) -> list[nodes.Node]:
        """The table, parsed as reStructuredText."""
        rows = []
        for name in sorted(ivsrc.__all__, key=str.lower):
            obj = getattr(ivsrc, name)
            module = f"ivsrc.{ivsrc._EXPORTS[name]}"
            role = ("py:class" if isinstance(obj, type) else "py:func" if callable(obj)
                    else "py:data")
            where = (f"{module}.{name}" if role == "py:data"
                     else f"{obj.__module__}.{obj.__qualname__}")
            rows.append(f"   * - ``ivsrc.{name}``\n     - :{role}:`{where}`")
        rst = [
            ".. list-table::",
            "   :header-rows: 1",
            "",
            "   * - Name",
            "     - Documented as",
            *rows,
        ]
        container = nodes.container()
        self.state.nested_parse(
            StringList("\n".join(rst).splitlines(), source="ivsrc.__all__"),
            self.content_offset,
            container,
        )
        return container.children


# -- Notebook recordings -----------------------------------------------------


def _copy_recordings(app: Sphinx, exception: Exception | None) -> None:
    """``build-finished``: put the recordings the notebook pages embed where their iframes look.

    Only the recordings a page shows are copied (the others are written by
    the notebooks as files and are tens of MB).
    """
    if exception is not None or app.builder.format != "html":
        return
    pages = Path(app.outdir) / "notebooks"
    shown = {
        name
        for page in pages.glob("*.html")
        for name in re.findall(r'<iframe[^>]*src="notebook_output/([^"/]+\.html)"',
                               page.read_text(encoding="utf-8"))
    }
    (pages / "notebook_output").mkdir(exist_ok=True)
    for name in sorted(shown):
        recording = NOTEBOOKS_DST / "notebook_output" / name
        if not recording.is_file():
            raise FileNotFoundError(f"a notebook page shows {name}, which no notebook wrote")
        shutil.copy2(recording, pages / "notebook_output" / name)


def _public_bases(app: Sphinx, name: str, obj: object, options: Any, bases: list[type]) -> None:
    """``autodoc-process-bases``: show a private base class as its public bases.

    A private base (``_Regulator``) is not documented; the reader is shown
    what it derives from instead, so "Bases:" links only to documented classes.
    """

    def public(base: type) -> list[type]:
        private = base.__name__.startswith("_") or any(
            part.startswith("_") for part in base.__module__.split("."))
        if not private:
            return [base]
        return [b for parent in base.__bases__ if parent is not object for b in public(parent)]

    shown: list[type] = []
    for base in bases:
        shown += [b for b in public(base) if b not in shown]
    bases[:] = shown


def _factory_defaults(
    app: Sphinx, what: str, name: str, obj: object, options: Any, signature: str | None,
    return_annotation: str | None,
) -> tuple[str | None, str | None] | None:
    """``autodoc-process-signature``: a dataclass's ``<factory>`` default as the value it makes.

    ``inspect`` shows a ``field(default_factory=...)`` default as ``<factory>``,
    which is not Python: Sphinx then cannot parse the signature and splits it
    at every comma. It is shown as the value the factory makes (``{}``, ``[0]``).
    """
    if not signature or "<factory>" not in signature:
        return None
    owner: Any = obj if isinstance(obj, type) else None
    if owner is None:  # the dataclass's __init__: look up its class by name
        module, _, qualname = name.rpartition(".__init__")[0].rpartition(".")
        owner = getattr(importlib.import_module(module), qualname, None)
    if not dataclasses.is_dataclass(owner):
        return None
    factories = [
        f.default_factory
        for f in dataclasses.fields(owner)
        if f.init and f.default_factory is not dataclasses.MISSING
    ]
    for factory in factories:
        value = repr(factory())
        try:
            ast.literal_eval(value)
        except (ValueError, SyntaxError):
            value = "..."
        signature = signature.replace("<factory>", value, 1)
    return signature, return_annotation


def _reexported_constant_doc(
    app: Sphinx, what: str, name: str, obj: object, options: Any, lines: list[str]
) -> None:
    """``autodoc-process-docstring``: a constant a module imports gets the comment of its home.

    The command line's choices and defaults live in ``ivsrc._choices`` (which
    loads nothing heavy) and the modules that implement them re-export them
    (``from .._choices import FIGURE_FORMATS as FORMATS``). Documented there
    (``autodata`` in ``docs/api/``), such a constant has no ``#:`` comment of
    its own and would show its type's docstring (``tuple``'s); it shows the
    comment where it is defined instead.
    """
    if what != "data":
        return
    module_name, _, attr = name.rpartition(".")
    if ModuleAnalyzer.for_module(module_name).find_attr_docs().get(("", attr)):
        return  # documented where it is
    tree = ast.parse(inspect.getsource(importlib.import_module(module_name)))
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        for alias in node.names:
            if (alias.asname or alias.name) != attr:
                continue
            home = importlib.util.resolve_name("." * node.level + (node.module or ""),
                                               module_name.rpartition(".")[0])
            comment = ModuleAnalyzer.for_module(home).find_attr_docs().get(("", alias.name))
            if comment:
                lines[:] = list(comment)
                return


def _source_module(app: Sphinx, modname: str, attribute: str) -> str | None:
    """``viewcode-follow-imported``: the module that defines ``attribute``, if it has source.

    viewcode links a documented object to the source of the module its
    ``__module__`` names. A NamedTuple's generated ``__new__`` names
    ``namedtuple_<Name>``, and a few objects name ``builtins``: modules without
    source, which viewcode still lists in ``_modules/index.html``, linked to
    pages it does not write. Such an object is looked up in the module it is
    documented in instead (where it has no source of its own, so no link).
    """
    try:
        obj: Any = importlib.import_module(modname)
        for part in attribute.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError):
        return None
    home = getattr(obj, "__module__", None)
    if not isinstance(home, str):
        return None
    try:
        ModuleAnalyzer.for_module(home)
    except PycodeError:
        return modname
    return home


def setup(app: Sphinx) -> dict[str, Any]:
    """Connect the README's links, the exports table, the bases and the recordings."""
    app.connect("autodoc-process-bases", _public_bases)
    app.connect("autodoc-process-signature", _factory_defaults)
    # before napoleon (priority 500), which would read the type's docstring
    app.connect("autodoc-process-docstring", _reexported_constant_doc, priority=400)
    app.connect("include-read", _rewrite_readme_links)
    app.connect("build-finished", _copy_recordings)
    app.connect("viewcode-follow-imported", _source_module)
    app.add_directive("ivsrc-exports", IvsrcExports)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
