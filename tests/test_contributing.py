"""CONTRIBUTING.md, the development guide and the tests' own rules, held true against the repository.

Followed to add a controller, CONTRIBUTING.md once named six files where ten were needed, a
function that had been renamed and a style file outside the repository (issue 24). These checks
read the files and the code, so a list that drifts from the code fails here:

* every file CONTRIBUTING.md names exists (a ``<name>`` placeholder: its folder), every
  ``python -c 'from M import F'`` it gives names a function that exists, and each list's count
  in its heading is the number of its steps;
* every registry of the controllers that the tests read, and every table in the tests keyed by
  the registered controllers, is named in CONTRIBUTING.md (so a new controller's author is told
  to extend it);
* the documentation names only files of the repository (no ``../shared``);
* the development guide's layer order is the order of the imports, lazy ones included;
* every ``np.testing.assert_*`` call of the tests says what it compares (``err_msg=``);
* the C++ headers' names are unique, each spec header sits beside its twin, and every include
  is written from ``src/cpp``;
* no module of the package or the kernel is over 15,000 bytes.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

from nnsmc_pin.controllers import registry

ROOT = Path(__file__).resolve().parents[1]
CONTRIBUTING = ROOT / "CONTRIBUTING.md"
DEVELOPMENT = ROOT / "docs" / "guides" / "development.md"
PACKAGE = ROOT / "src" / "nnsmc_pin"
TESTS = ROOT / "tests"

if not CONTRIBUTING.is_file():  # an sdist ships tests/ without the documentation
    pytest.skip("no CONTRIBUTING.md: not a checkout of the repository", allow_module_level=True)

# Where a path that CONTRIBUTING.md names may start: the repository, the package, the C++ tree.
PATH_ROOTS = (ROOT, PACKAGE, ROOT / "src" / "cpp")
# Extensions that make a code span a file name (a span with "/" and one of them is a path).
FILE_SUFFIXES = (".py", ".hpp", ".cpp", ".md", ".toml", ".ipynb", ".txt", ".json")
# Made by the set-up, not part of the repository.
GENERATED = (".venv/", "build/", "dist/", "docs/_build/")
NUMBERS = {"six": 6, "seven": 7, "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12}


def _tests() -> list[Path]:
    return sorted(TESTS.glob("*.py"))


def named_paths(text: str) -> list[str]:
    """The file and folder names a Markdown text gives in code spans and code blocks."""
    spans = re.findall(r"`([^`\n]+)`", re.sub(r"```.*?```", "", text, flags=re.DOTALL))
    blocks = re.findall(r"```[^\n]*\n(.*?)```", text, flags=re.DOTALL)
    words = [word for span in spans for word in span.split()]
    words += [word for block in blocks for word in re.split(r"[\s'\"(),]+", block)]
    paths = []
    for word in words:
        word = word.strip(".,;:")
        if "$" in word or "=" in word or word.startswith(("http", "-", "<")) or "::" in word:
            continue
        if word.startswith(GENERATED) or word.startswith("//"):
            continue
        if "/" not in word and not word.endswith(".md"):
            continue  # a bare header or module name (``smc.hpp``) says no folder
        if word.endswith(FILE_SUFFIXES) or word.endswith("/"):
            paths.append(word)
    return sorted(set(paths))


def resolves(path: str) -> bool:
    """Whether ``path`` exists under one of :data:`PATH_ROOTS`; with a placeholder, its folder."""
    if "<" in path:
        path = path[: path.index("<")].rsplit("/", 1)[0] or "."
    return any((base / path).exists() for base in PATH_ROOTS)


def test_every_file_contributing_names_exists():
    text = CONTRIBUTING.read_text(encoding="utf-8")
    paths = named_paths(text)
    assert len(paths) > 30, f"the path scan finds too little to check: {paths}"
    missing = [path for path in paths if not resolves(path)]
    assert not missing, (
        f"CONTRIBUTING.md names files that do not exist (renamed or moved?): {missing}. Give the "
        "new path, relative to the repository (or to src/nnsmc_pin, src/cpp)."
    )


def test_every_function_contributing_runs_exists():
    """``python -c 'from tests.test_schema import write_reference; ...'`` names a real function."""
    text = CONTRIBUTING.read_text(encoding="utf-8")
    imports = re.findall(r"from ([\w.]+) import (\w+)", text)
    assert ("tests.test_schema", "write_reference") in imports, imports
    for module, name in imports:
        file = ROOT / Path(*module.split(".")).with_suffix(".py")
        if not file.is_file():
            file = PACKAGE.parent / Path(*module.split(".")).with_suffix(".py")
        assert file.is_file(), f"CONTRIBUTING.md imports from {module}, which is no module here"
        defined = {
            node.name
            for node in ast.parse(file.read_text(encoding="utf-8")).body
            if isinstance(node, ast.FunctionDef | ast.ClassDef)
        }
        assert name in defined, f"CONTRIBUTING.md runs {module}.{name}, which {file.name} lacks"


def _defined(file: Path) -> set[str]:
    """The module-level functions, classes and names of a Python file."""
    names = set()
    for node in ast.parse(file.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(target.id for target in targets if isinstance(target, ast.Name))
    return names


def test_every_function_and_test_contributing_names_exists():
    """``name`` in (or of) ``file.py`` is defined there; each ``test_...`` it names is a test."""
    text = " ".join(CONTRIBUTING.read_text(encoding="utf-8").split())
    pairs = re.findall(r"`(\w+)` (?:in|of) `([\w/]+\.py)`", text)
    assert ("measurement_from_table", "src/nnsmc_pin/plant/measurement.py") in pairs, pairs
    missing = [f"{name} in {path}" for name, path in pairs if name not in _defined(ROOT / path)]
    assert not missing, f"CONTRIBUTING.md names functions its files do not define: {missing}"
    tests = set().union(*(_defined(file) for file in _tests()))
    named = set(re.findall(r"`(test_\w+)`", text)) - {"test_contributing"}
    assert named and not named - tests, f"CONTRIBUTING.md names tests that do not exist: {named - tests}"


@pytest.mark.parametrize("heading", ["A controller in both engines", "A scenario key"])
def test_each_list_has_the_count_its_heading_gives(heading):
    text = CONTRIBUTING.read_text(encoding="utf-8")
    match = re.search(rf"^## {heading}: (?:up to )?(\w+) files?\n(.*?)(?=^## |\Z)", text, re.M | re.S)
    assert match, f"CONTRIBUTING.md has no heading '## {heading}: <count> files'"
    steps = re.findall(r"^(\d+)\. ", match[2], re.M)
    assert steps == [str(i) for i in range(1, len(steps) + 1)], steps
    assert NUMBERS.get(match[1]) == len(steps), (
        f"'{heading}: {match[1]} files' over a list of {len(steps)} steps"
    )


# Registries and tables ---------------------------------------------------------------------------


def registry_names() -> list[str]:
    """The registry's module-level constants: ``CONTROLLERS``, ``PAPER_CONTROLLERS``, ..."""
    return [name for name in vars(registry) if name.isupper() and not name.startswith("_")]


def test_every_registry_the_tests_read_is_listed():
    text = CONTRIBUTING.read_text(encoding="utf-8")
    read = sorted(
        name
        for name in registry_names()
        if any(re.search(rf"\b{name}\b", f.read_text(encoding="utf-8")) for f in _tests())
    )
    assert {"CONTROLLERS", "BASELINES"} <= set(read), read
    unlisted = [name for name in read if f"`{name}`" not in text]
    assert not unlisted, f"the tests read {unlisted} of controllers/registry.py: list them"


@functools.cache
def _registered() -> tuple[frozenset[str], frozenset[str]]:
    """The registered names, and the names of the classes they build."""
    classes = {config.controller_class.__name__ for config in registry.CONTROLLERS.values()}
    return frozenset(registry.CONTROLLERS), frozenset(classes)


def _controller_keys(node: ast.expr) -> set[str] | None:
    """The registered names a literal collection holds, when all its keys or items are such."""
    names, classes = _registered()
    if isinstance(node, ast.Dict):
        items = node.keys
    elif isinstance(node, ast.Set | ast.List | ast.Tuple):
        items = node.elts
    else:
        return None
    keys: set[str] = set()
    for item in items:
        if isinstance(item, ast.Constant) and item.value in names:
            keys.add(item.value)
        elif isinstance(item, ast.Name) and item.id in classes:
            keys.add(item.id)
        else:
            return None
    return keys


@functools.cache
def hand_kept_tables() -> list[tuple[str, str]]:
    """``(file, name)`` of each table in the tests that a new controller may have to extend.

    A module-level dict keyed by registered names or controller classes (a gain table), and any
    collection that holds every baseline (a copy of ``BASELINES``), named by its function.
    """
    baselines = set(registry.BASELINES)
    found = []
    for file in _tests():
        tree = ast.parse(file.read_text(encoding="utf-8"))
        for node in tree.body:
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict):
                keys = _controller_keys(node.value)
                if keys and len(keys) >= 2:
                    found += [
                        (file.name, target.id) for target in node.targets if isinstance(target, ast.Name)
                    ]
        for function in ast.walk(tree):
            if not isinstance(function, ast.FunctionDef):
                continue
            for node in ast.walk(function):
                keys = _controller_keys(node) if isinstance(node, ast.expr) else None
                if keys is not None and keys >= baselines:
                    found.append((file.name, function.name))
    return sorted(set(found))


def test_every_hand_kept_controller_table_of_the_tests_is_listed():
    text = CONTRIBUTING.read_text(encoding="utf-8")
    tables = hand_kept_tables()
    assert ("test_baselines.py", "UR5_GAINS") in tables, tables  # the scan finds what is there
    unlisted = [
        f"{file}: {name}"
        for file, name in tables
        if f"`{name}`" not in text or f"tests/{file}" not in text
    ]
    assert not unlisted, (
        f"tables the tests keep by controller, which a new controller must extend: {unlisted}. "
        "Name each in CONTRIBUTING.md's list, or derive it from the registry "
        "(ControllerConfig.gain_bounds, as tests/test_controllers.py does)."
    )


def test_the_gain_tables_of_the_tests_come_from_the_registry():
    tables = [name for file, name in hand_kept_tables() if file == "test_controllers.py"]
    assert tables == [], f"tests/test_controllers.py keeps {tables} by hand again"


# The documentation names only files of the repository ---------------------------------------------


def documentation() -> list[Path]:
    files = [ROOT / "README.md", CONTRIBUTING, ROOT / "STYLE.md"]
    return files + sorted((ROOT / "docs").rglob("*.md"))


def test_the_style_guide_is_in_the_repository():
    assert (ROOT / "STYLE.md").is_file()
    assert "../../STYLE.md" in (ROOT / "docs" / "guides" / "style.md").read_text(encoding="utf-8")
    assert "Style: `STYLE.md`" in CONTRIBUTING.read_text(encoding="utf-8")


@pytest.mark.parametrize("page", documentation(), ids=lambda p: str(p.relative_to(ROOT)))
def test_the_documentation_names_only_files_of_the_repository(page):
    text = page.read_text(encoding="utf-8")
    assert "../shared" not in text, f"{page.name} names a folder beside the repository"
    assert "/work/" not in text, f"{page.name} names a path of one machine"
    outside = []
    for relative in re.findall(r"(?<![\w$/])((?:\.\./)+[\w./-]+)", text):
        target = (page.parent / relative).resolve()
        if not target.is_relative_to(ROOT) or not target.exists():
            outside.append(relative)
    assert not outside, f"{page.relative_to(ROOT)} names files outside the repository: {outside}"


def test_the_code_names_only_documents_of_the_repository():
    """``STYLE.md``, ``docs/paper/choices.md``, ... named in docstrings and comments exist."""
    missing = []
    for file in sorted(PACKAGE.rglob("*.py")):
        for name in set(re.findall(r"(?<![\w/.-])([\w/.-]+\.md)\b", file.read_text(encoding="utf-8"))):
            if not ((ROOT / name).is_file() or list((ROOT / "docs").rglob(Path(name).name))):
                missing.append(f"{file.relative_to(ROOT)}: {name}")
    assert not missing, missing


# The layers ---------------------------------------------------------------------------------------


def guide_layers() -> list[set[str]]:
    """The development guide's layer chain: ``model -> plant -> ... -> cli``, peers in a set."""
    text = DEVELOPMENT.read_text(encoding="utf-8")
    bullet = re.search(r"^- Layers import one way.*?(?=^- |\Z)", text, re.M | re.S)
    assert bullet, "docs/guides/development.md has no bullet 'Layers import one way'"
    chain = bullet[0]
    while re.search(r"\([^()]*\)", chain):
        chain = re.sub(r"\([^()]*\)", "", chain)
    chain = chain[: chain.index(".", chain.rindex("->"))]
    chain = chain[chain.index("`model`") :]
    return [set(re.findall(r"`(\w+)`", part)) for part in chain.split("->")]


def imports_by_module() -> dict[str, set[str]]:
    """Each module of the package (dotted) and the package modules it imports anywhere in it."""
    graph = {}
    for file in sorted(PACKAGE.rglob("*.py")):
        parts = file.relative_to(PACKAGE.parent).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        imported = set()
        for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                imported.add(node.module)
            elif isinstance(node, ast.Import):
                imported.update(alias.name for alias in node.names)
        graph[module] = {name for name in imported if name.startswith("nnsmc_pin.")}
    return graph


def top(module: str) -> str:
    """``nnsmc_pin.plant.hydraulics.plant`` -> ``plant``."""
    return module.split(".")[1] if "." in module else ""


def test_the_development_guides_layer_order_is_the_imports():
    layers = guide_layers()
    assert len(layers) >= 10 and layers[0] == {"model"} and "cli" in layers[-1], layers
    rank = {name: i for i, peers in enumerate(layers) for name in peers}
    wrong = []
    for module, imported in imports_by_module().items():
        mine = top(module)
        if module == "nnsmc_pin":
            continue  # the public surface re-exports every layer
        for name in imported:
            theirs = top(name)
            if theirs == mine or theirs not in rank:
                continue
            if mine not in rank:
                # beneath every layer, but for the argument types, on the model (the guide says so)
                if not (mine == "arguments" and theirs == "model"):
                    wrong.append(f"{module} (beneath the layers) imports {name}")
            elif rank[theirs] >= rank[mine]:
                wrong.append(f"{module} (layer {mine}) imports {name} (layer {theirs}, not before)")
    assert not wrong, "the imports break docs/guides/development.md's layer order:\n" + "\n".join(
        sorted(wrong)
    )


def test_the_layer_check_can_fail():
    """The graph holds the imports the order rests on, so the check above sees them."""
    graph = imports_by_module()
    assert "nnsmc_pin.metrics" in graph["nnsmc_pin.studies.gain_box"]
    layers = guide_layers()
    rank = {name: i for i, peers in enumerate(layers) for name in peers}
    assert rank["metrics"] < rank["studies"] < rank["plotting"] < rank["sweep"] < rank["cli"]
    assert rank["simulation"] < rank["identification"] < rank["studies"]


# np.testing assertions say what they compare -----------------------------------------------------


def assertions_without_err_msg(path: Path) -> list[int]:
    """Lines of the ``np.testing.assert_*`` calls in ``path`` that give no ``err_msg``."""
    lines = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if not isinstance(node, ast.Call):
            continue
        function = ast.unparse(node.func)
        if not re.fullmatch(r"(np|numpy)\.testing\.assert_\w+|npt\.assert_\w+", function):
            continue
        if function.rsplit(".", 1)[-1] in ("assert_raises", "assert_warns", "assert_no_warnings"):
            continue
        if not any(keyword.arg in ("err_msg", None) for keyword in node.keywords):
            lines.append(node.lineno)
    return lines


def test_every_array_assertion_says_what_it_compares():
    missing = {path.name: lines for path in _tests() if (lines := assertions_without_err_msg(path))}
    assert not missing, (
        f"np.testing assertions without err_msg=, by file and line: {missing}. Say what is "
        "compared (STYLE.md: a failure shows the values and what they are)."
    )


def test_the_assertion_scan_finds_a_missing_err_msg(tmp_path):
    sample = tmp_path / "test_sample.py"
    sample.write_text(
        "import numpy as np\n"
        "np.testing.assert_allclose(1.0, 1.0)\n"
        "np.testing.assert_array_equal([1], [1], err_msg='ones')\n"
        "np.testing.assert_raises(ValueError, int, 'x')\n",
        encoding="utf-8",
    )
    assert assertions_without_err_msg(sample) == [2]


CPP = ROOT / "src" / "cpp"


def test_no_two_headers_share_a_name():
    headers = sorted(CPP.rglob("*.hpp"))
    names = [path.name for path in headers]
    repeated = sorted({name for name in names if names.count(name) > 1})
    assert not repeated, f"header names used twice in src/cpp: {repeated}"


def test_every_spec_header_sits_beside_its_twin():
    orphans = [
        str(path.relative_to(CPP))
        for path in CPP.rglob("*_spec.hpp")
        if not path.with_name(path.name.replace("_spec.hpp", ".hpp")).is_file()
    ]
    assert not orphans, f"spec headers without their implementation beside them: {orphans}"


def test_every_include_of_the_kernel_is_written_from_src_cpp():
    include = re.compile(r'^\s*#include\s+"([^"]+)"', re.MULTILINE)
    relative = [
        f"{path.relative_to(CPP)}: {target}"
        for path in CPP.rglob("*.[ch]pp")
        for target in include.findall(path.read_text())
        if not (CPP / target).is_file()
    ]
    assert not relative, f"includes not written from src/cpp: {relative}"


MODULE_LIMIT = 15_000  # bytes (issue 24): a module past it holds more than one concept


def test_no_module_of_the_package_or_the_kernel_is_over_15_kb():
    sources = [*PACKAGE.rglob("*.py"), *CPP.rglob("*.[ch]pp")]
    large = {
        str(path.relative_to(ROOT)): path.stat().st_size
        for path in sources
        if path.stat().st_size > MODULE_LIMIT
    }
    assert not large, f"modules over {MODULE_LIMIT} bytes (split them by concept): {large}"
