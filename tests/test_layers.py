"""The package's floors (docs/development.md, "Layout"): imports run downward
only, with no circle, and only ``bomac._native`` touches the compiled core.

The graph is read from the sources with ``ast`` (every import, at module level
or inside a function), so a lazy import that climbs a floor is caught too.
"""

import ast
import functools
import pathlib
import re

import pytest

import bomac

PACKAGE = pathlib.Path(bomac.__file__).parent

#: The floors, bottom first: a module may import its own floor (without a
#: circle) or a lower one, never a higher one.
FLOORS = (
    ("core door", ("bomac._core", "bomac._native")),
    ("library", ("bomac",)),  # every module not named below
    ("figures", ("bomac.plot",)),
    ("the paper's study", ("bomac.turbofan",)),
    ("case files", ("bomac.casefile",)),
    ("report", ("bomac.report",)),
    ("command line", ("bomac.cli",)),
)


def module_name(path: pathlib.Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@functools.cache  # read once per test run: every test below walks the same tree
def modules() -> dict[str, pathlib.Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports_of(name: str, path: pathlib.Path, known: set[str]) -> set[str]:
    """The bomac modules ``name`` imports (a name imported from a package is
    the submodule when there is one, else the package)."""
    is_package = path.name == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "bomac"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if source.split(".")[0] != "bomac":
                continue
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                found.add(sub if sub in known else source)
    return found - {name}


@functools.cache
def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods) | {"bomac._core"}
    return {name: imports_of(name, path, known) for name, path in mods.items()}


def floor_of(name: str) -> int:
    best, depth = 1, 0
    for level, (_, prefixes) in enumerate(FLOORS):
        for prefix in prefixes:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > depth:
                best, depth = level, len(prefix)
    return best


def test_the_graph_is_read():
    g = graph()
    # Known edges, so a reader that found nothing would fail here.
    assert "bomac._native" in g["bomac.plant"]
    assert "bomac.turbofan.presets" in g["bomac.report.reproduce"]
    assert {"bomac.plot", "bomac.turbofan.presets"} <= g["bomac.report.sections"]


def test_only_the_core_door_imports_the_compiled_core():
    g = graph()
    assert sorted(n for n, deps in g.items() if "bomac._core" in deps) == ["bomac._native"]


@pytest.mark.parametrize("name", sorted(n for n in modules() if n != "bomac"))
def test_no_import_climbs_a_floor(name):
    # The package's face (bomac/__init__.py) hands every floor's names on;
    # nothing below may import it.
    g = graph()
    up = sorted(d for d in g[name] if d == "bomac" or floor_of(d) > floor_of(name))
    assert not up, f"{name} (floor {FLOORS[floor_of(name)][0]!r}) imports {up}"


def test_no_circle():
    g = {n: d for n, d in graph().items() if n != "bomac"}
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for dep in sorted(g.get(node, ())):
            if state.get(dep) == 1:
                raise AssertionError("circle: " + " -> ".join(path[path.index(dep) :] + [dep]))
            if dep not in state:
                visit(dep, path + [dep])
        state[node] = 2

    for node in sorted(g):
        if node not in state:
            visit(node, [node])


#: Code lines (no docstring, blank or comment line) a function may hold; a
#: longer one says why in a comment containing "long:" on its first line.
MAX_FUNCTION_LINES = 80


def code_lines(source: list[str], fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    first = fn.body[0]
    has_doc = isinstance(first, ast.Expr) and isinstance(
        getattr(first, "value", None), ast.Constant
    )
    start = first.end_lineno if has_doc else first.lineno - 1
    body = source[start : fn.end_lineno]
    return sum(1 for line in body if line.strip() and not line.strip().startswith("#"))


def test_no_function_is_longer_than_a_screen_without_a_reason():
    long = []
    for name, path in modules().items():
        source = path.read_text().split("\n")
        for node in ast.walk(ast.parse("\n".join(source))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                reason = "long:" in source[node.lineno - 1]
                if code_lines(source, node) > MAX_FUNCTION_LINES and not reason:
                    long.append(f"{name}.{node.name} ({code_lines(source, node)} lines)")
    assert not long, long


def test_the_length_count_skips_docstrings_and_comments():
    src = 'def f():\n    """Doc.\n\n    More."""\n    # why\n    a = 1\n\n    return a\n'
    fn = ast.parse(src).body[0]
    assert code_lines(src.split("\n"), fn) == 2


RUST_SRC = pathlib.Path(__file__).resolve().parents[1] / "rust" / "src"
RUST_FN = re.compile(r"^(\s*)(?:pub(?:\([a-z]+\))? )?(?:const )?(?:unsafe )?fn (\w+)")


def rust_functions(path: pathlib.Path):
    """(name, first line, code lines, reason given) of each function in a Rust
    file: from its `fn` line to the `}` at its indent; a reason is a comment
    with "long:" in the five lines above it."""
    lines = path.read_text().split("\n")
    for i, line in enumerate(lines):
        m = RUST_FN.match(line)
        if not m or line.rstrip().endswith(";"):
            continue
        end = next(
            (j for j in range(i + 1, len(lines)) if lines[j].rstrip() == m.group(1) + "}"), i
        )
        body = lines[i : end + 1]
        code = sum(1 for x in body if x.strip() and not x.strip().startswith("//"))
        reason = any("long:" in x for x in lines[max(0, i - 5) : i])
        yield m.group(2), i + 1, code, reason


def test_no_rust_function_is_longer_than_a_screen_without_a_reason():
    long = [
        f"{path.relative_to(RUST_SRC)}:{line} {name} ({code} lines)"
        for path in sorted(RUST_SRC.rglob("*.rs"))
        for name, line, code, reason in rust_functions(path)
        if code > MAX_FUNCTION_LINES and not reason
    ]
    assert not long, long


def test_the_rust_length_count_finds_a_long_function(tmp_path):
    src = tmp_path / "a.rs"
    src.write_text("fn f() {\n" + "    let a = 1;\n" * 81 + "}\n// long: why\nfn g() {\n}\n")
    assert [(n, c, r) for n, _, c, r in rust_functions(src)] == [("f", 83, False), ("g", 2, True)]
