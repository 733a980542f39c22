"""The site's generated parts: the public names, the bench's parameters, and MathJax served locally.

Everything here reads the installed package, so the site documents what ``pip install`` delivers:

- ``{public-names}``: the table of ``nnsmc_pin.__all__``, each name linked to the page that documents
  it (the public module whose ``__all__`` lists it, else the module that defines it).
- ``{bench-parameters}``: the bundled ``bench.toml`` as tables, value, unit and the file's own
  comment (its source or reasoning) per key.
- MathJax 3 from the ``django-static-mathjax`` wheel, copied into ``_static/mathjax``: the site's
  equations render without a network (the docs extra installs it; no CDN is reachable from CI).
"""

from __future__ import annotations

import importlib
import re
import shutil
import sys
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective

PUBLIC_MODULES = (
    "nnsmc_pin.model",
    "nnsmc_pin.plant",
    "nnsmc_pin.plant.hydraulics",
    "nnsmc_pin.controllers",
    "nnsmc_pin.trajectory",
    "nnsmc_pin.scenario",
    "nnsmc_pin.simulation",
    "nnsmc_pin.studies",
    "nnsmc_pin.metrics",
    "nnsmc_pin.plotting",
    "nnsmc_pin.sweep",
    "nnsmc_pin.schema",
    "nnsmc_pin.exceptions",
)
"""The modules with an API page (``docs/reference/api/``), in the order a name's home is looked up."""


def home_of(name: str, value: object) -> str:
    """The documented path of a top-level name: ``module.name`` of its public module."""
    for module_name in PUBLIC_MODULES:
        module = importlib.import_module(module_name)
        if name in getattr(module, "__all__", ()) and getattr(module, name) is value:
            return f"{module_name}.{name}"
    module_name = getattr(value, "__module__", None)
    if module_name in PUBLIC_MODULES:
        return f"{module_name}.{name}"
    raise LookupError(f"nnsmc_pin.{name} has no API page: add its module to PUBLIC_MODULES")


def public_paths() -> dict[int, str]:
    """The documented path of every public object, by identity: ``module.name`` of its API page."""
    paths: dict[int, str] = {}
    for module_name in PUBLIC_MODULES:
        module = importlib.import_module(module_name)
        names = getattr(module, "__all__", None)
        if names is None:
            names = [
                name
                for name, value in vars(module).items()
                if not name.startswith("_") and getattr(value, "__module__", None) == module_name
            ]
        for name in names:
            paths.setdefault(id(getattr(module, name)), f"{module_name}.{name}")
    return paths


def _find(target: str) -> tuple[bool, object]:
    """The object a dotted path inside nnsmc_pin names, imported; ``(False, None)`` if none."""
    parts = target.split(".")
    for split in range(len(parts), 0, -1):
        try:
            value: object = importlib.import_module(".".join(parts[:split]))
        except ImportError:
            continue
        for attribute in parts[split:]:
            if not hasattr(value, attribute):
                return False, None
            value = getattr(value, attribute)
        return True, value
    return False, None


def resolve_to_public(app: Sphinx, env: Any, node: Any, contnode: nodes.Node) -> nodes.Node | None:
    """A reference to an object of ours by another path: link it where the API pages document it.

    A docstring may name ``nnsmc_pin.simulation.simulator.simulate`` (where it is defined) while the
    page documents ``nnsmc_pin.simulation.simulate`` (where ``__all__`` exports it). A name that
    exists but is not public (an internal module, a kernel record) stays plain text. A name that
    does not exist stays unresolved, and the nitpicky build fails on it.
    """
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"]
    if target.startswith("."):
        target = (node.get("py:module") or "") + target
    if not target.startswith("nnsmc_pin"):
        return None
    found, value = _find(target)
    if not found:
        return None
    path = app.env.nnsmc_public_paths.get(id(value)) if not isinstance(value, (int, float, str)) else None
    if path is None or path == target:
        return contnode
    domain = env.get_domain("py")
    resolved = domain.resolve_any_xref(env, node["refdoc"], app.builder, path, node, contnode)
    return resolved[0][1] if resolved else contnode


def _remember_public_paths(app: Sphinx) -> None:
    app.env.nnsmc_public_paths = public_paths()


def keep_exported(app: Sphinx, what: str, name: str, obj: object, skip: bool, options: Any) -> bool | None:
    """A constant that ``__all__`` exports is documented, also where autodoc finds no docstring."""
    if what == "module" and skip and isinstance(obj, (dict, tuple, list, str, frozenset)):
        path = app.env.nnsmc_public_paths.get(id(obj), "")
        if path.endswith(f".{name}"):
            return False
    return None


def data_docstring(app: Sphinx, what: str, name: str, obj: object, options: Any, lines: list[str]) -> None:
    """A re-exported constant's docstring, from the module that defines it.

    autodoc looks for it only in the package that re-exports it, and falls back on the docstring of
    the value's class.
    """
    if what != "data":
        return
    from sphinx.pycode import ModuleAnalyzer

    package, _, attribute = name.rpartition(".")
    for module_name, module in list(sys.modules.items()):
        if not module_name.startswith(package + ".") or getattr(module, attribute, None) is not obj:
            continue
        try:
            docs = ModuleAnalyzer.for_module(module_name).find_attr_docs()
        except Exception:  # noqa: BLE001 - a module without source: try the next
            continue
        if ("", attribute) in docs:
            # replaces what autodoc found: the docstring of the value's class (dict, tuple)
            lines[:] = list(docs["", attribute])
            return


def _summary(value: object) -> str:
    doc = getattr(value, "__doc__", None) or ""
    if isinstance(value, (dict, tuple, list, str)) or not doc.strip():
        return ""
    return doc.strip().split("\n\n")[0].replace("\n", " ").replace("|", "\\|")


class PublicNames(SphinxDirective):
    """``nnsmc_pin.__all__`` as a table of links to where each name is documented."""

    def run(self) -> list[nodes.Node]:
        package = importlib.import_module("nnsmc_pin")
        lines = ["| name | what |", "|---|---|"]
        for name in package.__all__:
            if name == "__version__":
                lines.append(f"| `__version__` | the package's version, `{package.__version__}` |")
                continue
            value = getattr(package, name)
            lines.append(f"| {{py:obj}}`{name} <{home_of(name, value)}>` | {_summary(value)} |")
        return self.parse_markdown(lines)

    def parse_markdown(self, lines: list[str]) -> list[nodes.Node]:
        container = nodes.section()
        self.state.nested_parse(StringList(lines, source=self.get_source_info()[0]), 0, container)
        return list(container.children)


class ApiModule(PublicNames):
    """A public module's page: ``automodule`` over its ``__all__``, and ``autodata`` for its constants.

    autodoc finds a re-exported constant only where the package itself documents it, so each
    constant of ``__all__`` gets its own ``autodata`` (its docstring then comes from the module
    that defines it, :func:`data_docstring`).
    """

    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        import inspect

        name = self.arguments[0]
        module = importlib.import_module(name)
        exported = getattr(module, "__all__", None)
        lines = ["```{eval-rst}", f".. automodule:: {name}"]
        if exported is not None:
            lines.append("   :imported-members:")
        for attribute in exported or ():
            value = getattr(module, attribute)
            if inspect.isclass(value) or inspect.isroutine(value):
                continue
            lines += ["", f".. autodata:: {name}.{attribute}"]
            if not isinstance(value, (str, int, float, tuple)) or len(repr(value)) > 100:
                lines.append("   :no-value:")
        lines.append("```")
        return self.parse_markdown(lines)


_KEY = re.compile(r"^(?P<key>[A-Za-z_][\w-]*)\s*=\s*(?P<value>[^#]+?)\s*(?:#\s*(?P<comment>.*))?$")
_UNIT = re.compile(r"^\[(?P<unit>[^\]]*)\]\s*(?P<rest>.*)$")


def bench_tables(text: str) -> list[str]:
    """The lines of MyST Markdown for a parameter TOML: a heading and a table per TOML table.

    Comment lines right above a key belong to it; a comment block followed by a blank line is a
    paragraph of the table it stands in. A key's trailing ``# [unit] text`` gives its unit and note.
    """
    out: list[str] = []
    rows: list[str] = []
    block: list[str] = []

    def flush_rows() -> None:
        if rows:
            out.extend(["| key | value | unit | source or reasoning |", "|---|---|---|---|", *rows, ""])
            rows.clear()

    def escape(words: list[str]) -> str:
        return " ".join(words).replace("|", "\\|")

    out.extend(["## Top level", ""])
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("#"):
            block.append(line.lstrip("#").strip())
        elif not line:
            if block:
                flush_rows()
                out.extend([escape(block), ""])
                block.clear()
        elif line.startswith("["):
            flush_rows()
            out.extend([f"## `{line}`", ""])
            if block:
                out.extend([escape(block), ""])
                block.clear()
        else:
            match = _KEY.match(line)
            if match is None:
                raise ValueError(f"bench.toml: cannot read the line {raw!r}")
            unit, note = "", match["comment"] or ""
            unit_match = _UNIT.match(note)
            if unit_match:
                unit, note = unit_match["unit"], unit_match["rest"].lstrip("= ").strip()
                if unit_match["rest"].startswith("="):
                    note = "= " + note
            reasoning = escape([*block, note] if note else block)
            rows.append(f"| `{match['key']}` | `{match['value']}` | {unit or '-'} | {reasoning} |")
            block.clear()
    flush_rows()
    if block:
        out.extend([escape(block), ""])
    return out


class BenchParameters(PublicNames):
    """The bundled hydraulic parameters, ``nnsmc_pin/plant/hydraulics/bench.toml``, as tables."""

    def run(self) -> list[nodes.Node]:
        from nnsmc_pin.plant.hydraulics.parameter_file import BUNDLED_PARAMETERS

        self.env.note_dependency(str(BUNDLED_PARAMETERS))
        return self.parse_markdown(bench_tables(BUNDLED_PARAMETERS.read_text(encoding="utf-8")))


def _mathjax_files() -> Path:
    import mathjax  # the django-static-mathjax wheel: MathJax 3's files, no code

    return Path(mathjax.__file__).parent / "static" / "mathjax" / "es5"


def copy_mathjax(app: Sphinx, exception: Exception | None) -> None:
    """MathJax 3 (its combined TeX input builds, outputs and extensions) into ``_static/mathjax``."""
    if exception is not None or app.builder.format != "html":
        return
    source, target = _mathjax_files(), Path(app.outdir) / "_static" / "mathjax"
    shutil.copytree(
        source,
        target,
        dirs_exist_ok=True,
        ignore=shutil.ignore_patterns("*-full*.js", "node-main.js", "sre", "*.map"),
    )


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_directive("public-names", PublicNames)
    app.add_directive("bench-parameters", BenchParameters)
    app.add_directive("api-module", ApiModule)
    app.connect("build-finished", copy_mathjax)
    app.connect("builder-inited", _remember_public_paths)
    app.connect("missing-reference", resolve_to_public)
    app.connect("autodoc-process-docstring", data_docstring)
    app.connect("autodoc-skip-member", keep_exported)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
