"""The documentation site: built with warnings as errors, complete, linked, and rendered by Chromium.

The site is built once per session into a temporary folder (about a minute: the seven notebooks run),
or taken from ``NNSMC_PIN_DOCS_HTML`` (``.ci/run`` points it at the site its README command built).
The README tests need no build.
"""

from __future__ import annotations

import html.parser
import importlib
import os
import re
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
RESULTS = ROOT / "docs" / "paper" / "results.md"
HEADLINE = "The paper's comparison"

pytestmark = pytest.mark.docs


# The README, against the site --------------------------------------------------------------------


def test_no_page_tells_a_user_to_build_the_package_again_for_an_extra():
    # The tutorials said `pip install ".[notebooks]"`: after the Quickstart's `pip install .` that
    # compiles everything again (about 18 min on a loaded 2-core machine); the installed
    # distribution's name, "nnsmc-pin[notebooks]", adds the extra alone.
    pages = [README, *sorted((ROOT / "docs").rglob("*.md"))]
    rebuild = re.compile(r"pip install (?:--\S+ )*[\"']\.\[")  # not `-e ".[dev]"`, the editable one
    found = [
        f"{page.relative_to(ROOT)}: {match[0]}"
        for page in pages
        for match in rebuild.finditer(page.read_text(encoding="utf-8"))
    ]
    assert not found, found


def table_after(text: str, heading: str) -> dict[str, list[str]]:
    """The first Markdown table under the heading that starts with ``heading``: cells by row name.

    The row name is the first cell's first code span (``pd``); bold marks are dropped.
    """
    match = re.search(rf"^#+ {re.escape(heading)}.*$", text, re.MULTILINE)
    assert match, f"no heading {heading!r}"
    lines = text[match.end() :].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    rows = {}
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        cells = [cell.strip().replace("**", "") for cell in line.strip("|").split("|")]
        rows[re.search(r"`([^`]+)`", cells[0])[1]] = cells[1:]
    return rows


def test_the_readme_headline_table_is_the_sites():
    readme = table_after(README.read_text(encoding="utf-8"), HEADLINE)
    site = table_after(RESULTS.read_text(encoding="utf-8"), HEADLINE)
    assert len(readme) >= 4 and {"pd", "smc", "nnsmc"} <= readme.keys(), readme
    for controller, numbers in readme.items():
        assert controller in site, f"{controller} is in the README's headline table, not in {RESULTS}"
        assert numbers == site[controller], (
            f"{controller}: README {numbers}, {RESULTS.relative_to(ROOT)} {site[controller]}"
        )
        assert all(re.fullmatch(r"[0-9]+\.[0-9]+", number) for number in numbers), numbers


def test_the_readme_is_a_front_page():
    size = len(README.read_bytes())
    assert size <= 12 * 1024, f"README.md is {size} bytes, more than 12 KB: move a section to docs/"
    text = README.read_text(encoding="utf-8")
    command = re.search(
        r"^\.venv/bin/pip install \"nnsmc-pin\[docs\]\" && (.*sphinx-build.*)$", text, re.M
    )
    assert command, "the README gives no command that builds the site"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert command[1] in ci, f".ci/run does not build the site as the README says: {command[1]}"
    for link in re.findall(r"\]\((docs/[^)#]+)", text):
        assert (ROOT / link).is_file(), f"the README links to {link}, which does not exist"


# The built site ----------------------------------------------------------------------------------


@pytest.fixture(scope="session")
def site(tmp_path_factory) -> Path:
    built = os.environ.get("NNSMC_PIN_DOCS_HTML")
    if built:
        path = Path(built).resolve()
        assert (path / "index.html").is_file(), f"NNSMC_PIN_DOCS_HTML={built} holds no built site"
        return path
    for module in ("sphinx", "myst_nb", "furo", "sphinxarg", "sphinx_autodoc_typehints", "mathjax"):
        pytest.importorskip(
            module, reason='the docs extra is not installed: pip install "nnsmc-pin[docs]"'
        )
    out = tmp_path_factory.mktemp("site") / "html"
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    completed = subprocess.run(
        [*command, str(ROOT / "docs"), str(out)], capture_output=True, text=True, timeout=600
    )
    assert completed.returncode == 0, f"the site's build failed:\n{completed.stderr[-5000:]}"
    return out


class _Links(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.ids: set[str] = set()
        self.title = ""
        self._in_title = False

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        if "id" in attributes:
            self.ids.add(attributes["id"])
        for name in ("href", "src"):
            if attributes.get(name) and tag in ("a", "link", "script", "img", "iframe", "source"):
                self.links.append(attributes[name])
        self._in_title = tag == "title"

    def handle_data(self, data):
        if self._in_title:
            self.title += data

    def handle_endtag(self, tag):
        self._in_title = False


def parse(page: Path) -> _Links:
    parser = _Links()
    parser.feed(page.read_text(encoding="utf-8"))
    return parser


def test_every_internal_link_resolves_to_a_built_page(site):
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 30, [page.name for page in pages]
    parsed = {page: parse(page) for page in pages}
    broken = []
    for page, links in parsed.items():
        for link in links.links:
            parts = urlsplit(link)
            if parts.scheme or link.startswith(("//", "mailto:", "data:", "javascript:")):
                continue  # external: not ours to check (and not reachable from CI)
            target = (page.parent / unquote(parts.path)).resolve() if parts.path else page
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file() or site.resolve() not in target.parents:
                broken.append(f"{page.relative_to(site)}: {link}")
            elif parts.fragment and target.suffix == ".html":
                ids = parsed[target].ids if target in parsed else parse(target).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{page.relative_to(site)}: {link} (no such anchor)")
    assert not broken, "\n".join(broken[:50])


PUBLIC_PACKAGES = (
    ("model", "nnsmc_pin.model"),
    ("plant", "nnsmc_pin.plant"),
    ("plant-hydraulics", "nnsmc_pin.plant.hydraulics"),
    ("controllers", "nnsmc_pin.controllers"),
    ("trajectory", "nnsmc_pin.trajectory"),
    ("scenario", "nnsmc_pin.scenario"),
    ("simulation", "nnsmc_pin.simulation"),
    ("realtime", "nnsmc_pin.realtime"),
    ("studies", "nnsmc_pin.studies"),
    ("plotting", "nnsmc_pin.plotting"),
    ("sweep", "nnsmc_pin.sweep"),
    ("schema", "nnsmc_pin.schema"),
)


@pytest.mark.parametrize("page, package", PUBLIC_PACKAGES, ids=[p for p, _ in PUBLIC_PACKAGES])
def test_every_public_name_has_its_entry(site, page, package):
    ids = parse(site / "reference" / "api" / f"{page}.html").ids
    missing = [
        name for name in importlib.import_module(package).__all__ if f"{package}.{name}" not in ids
    ]
    assert not missing, f"{package}: not documented on reference/api/{page}.html: {missing}"


def test_every_top_level_name_links_to_its_entry(site):
    import nnsmc_pin

    page = (site / "reference" / "api" / "index.html").read_text(encoding="utf-8")
    missing = [
        name
        for name in nnsmc_pin.__all__
        if name != "__version__" and not re.search(rf'href="[^"]+#nnsmc_pin\.[\w.]*\.{name}"', page)
    ]
    assert not missing, f"reference/api/index.html links none of {missing}"


def test_every_command_and_notebook_has_its_page(site):
    from nnsmc_pin.cli import build_parser

    commands = next(a for a in build_parser()._actions if a.dest == "command").choices
    cli = re.sub(r"<[^>]+>", "", (site / "reference" / "cli.html").read_text(encoding="utf-8"))
    assert [name for name in commands if f"nnsmc-pin {name} [-h]" not in cli] == []
    assert "--duration" in cli, "the options are printed as typed (no smart dashes)"
    for notebook in sorted((ROOT / "notebooks").glob("*.ipynb")):
        page = site / "tutorials" / f"{notebook.stem}.html"
        assert page.is_file(), f"{notebook.name} has no tutorial page"
        # executed at the build: its figures are in the page
        assert "_images/" in page.read_text(encoding="utf-8") or notebook.stem in (
            "03_meshcat",
            "05_interactive_tuning",
        ), f"{page.name} shows no figure"


# In the browser -----------------------------------------------------------------------------------

RENDERED = (
    ("index.html", "nnsmc-pin"),
    ("tutorials/02_paper_simulation.html", "02 · The paper's simulation study (Section 4)"),
    ("reference/api/simulation.html", "nnsmc_pin.simulation"),
    ("paper/choices.html", "Choices the paper leaves open"),
)


@pytest.fixture(scope="module")
def chromium():
    from nnsmc_pin.visualization.browser import find_chromium

    pytest.importorskip("PIL")
    if find_chromium() is None:
        pytest.skip("Chromium is not installed (CI installs Debian's chromium): browser test skipped")


@pytest.mark.browser
@pytest.mark.parametrize("page, title", RENDERED, ids=[page for page, _ in RENDERED])
def test_the_page_renders_in_chromium(site, chromium, tmp_path, page, title):
    from nnsmc_pin.visualization.browser import read_png, render_page

    rendered = render_page(site / page, tmp_path / "page.png")
    picture = read_png(rendered.png)
    background = np.median(picture.reshape(-1, 3), axis=0)
    inked = np.mean(np.any(np.abs(picture.astype(int) - background) > 40, axis=2))
    # Text, code and figures ink 5-20 % of a page; a blank or unstyled error page far less.
    assert inked > 0.03, f"{page}: only {inked:.2%} of the screenshot differs from the background"
    found = re.search(r"<title>(.*?)</title>", rendered.dom, re.DOTALL)
    assert found and found[1].startswith(title), f"{page}: title {found and found[1]!r}"
    assert rendered.console == [], f"{page}: console:\n" + "\n".join(rendered.console)
    if page == "reference/api/simulation.html":
        assert 'id="nnsmc_pin.simulation.simulate"' in rendered.dom
    if page in ("index.html", "paper/choices.html"):
        # MathJax replaced each equation's TeX by its SVG, and reported no error
        assert "<mjx-container" in rendered.dom and "<svg" in rendered.dom, (
            f"{page}: no equation rendered"
        )
        assert not re.search(r'<g [^>]*data-mml-node="merror"', rendered.dom), f"{page}: a TeX error"
