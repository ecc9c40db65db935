"""The house rules of the package: no import cycles, no library module importing a console script,
no long file without a reason, and nothing in the repository pointing outside it."""

from __future__ import annotations

import ast
import subprocess
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "deburr_env"
MODULES = {".".join(p.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__"): p
           for p in PACKAGE.rglob("*.py")}


def _imports(path: Path, top_level_only: bool) -> set[str]:
    """deburr_env modules imported by ``path`` (top level: not inside functions or TYPE_CHECKING blocks)."""
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found |= {f"{node.module}.{a.name}" for a in node.names}
    return {m for m in found if m in MODULES}


def test_no_import_cycles_between_modules_not_even_through_imports_inside_functions():
    # A lazy import inside a function still ties two modules into one: neither can change alone. The
    # last two (benchmark.run <-> ray_backend, export.drl <-> drl_check) were cut in issue 33.
    graph = {m: _imports(p, top_level_only=False) - {m} for m, p in MODULES.items()}
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for n in graph[m]:
            if state.get(n) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(n):] + [m, n]))
            if n not in state:
                visit(n, stack + [m])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [])


def test_no_library_module_imports_a_console_script():
    scripts = {v.split(":")[0] for v in tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
               .values()}
    # The benchmark's command module holds its library functions too (run_benchmark, leaderboard).
    commands = scripts - {"deburr_env.benchmark.run"}
    for m, p in MODULES.items():
        if m in scripts or m.startswith("deburr_env.tools") or m == "deburr_env.perception.offline.cli":
            continue
        bad = _imports(p, top_level_only=False) & commands
        assert not bad, f"{m} imports the console-script module(s) {bad}; move what it needs into a library module"


def _lines_besides_docstring(p: Path) -> int:
    tree = ast.parse(p.read_text())
    n = len(p.read_text().splitlines())
    first = tree.body[0] if tree.body else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
        return n - first.end_lineno
    return n


def test_long_files_say_why_in_their_docstring():
    for m, p in MODULES.items():
        n = _lines_besides_docstring(p)
        if n > 400:
            doc = ast.get_docstring(ast.parse(p.read_text())) or ""
            assert "This file is long because" in doc, f"{p.relative_to(REPO)} has {n} lines of code and no reason"


def test_the_env_is_thin_its_episode_flow_lives_beside_it():
    # Issue 33: the env keeps its reference docstring and its control step; placement, planning, passes
    # and scores live in envs/episode_flow.py, the argument checks in envs/arguments.py.
    env = PACKAGE / "envs" / "sole_deburr.py"
    assert _lines_besides_docstring(env) <= 400, _lines_besides_docstring(env)
    assert "deburr_env.envs.episode_flow" in _imports(env, top_level_only=True)
    for method in ("_place_and_plan", "_plan_checked", "_second_clamping", "episode_scores"):
        assert f"def {method}(" not in env.read_text(), f"{method} belongs to the episode's flow"


def test_nothing_points_outside_the_repository():
    files = subprocess.run(["git", "ls-files", "*.py", "*.md", "*.xml", "*.toml"], cwd=REPO, capture_output=True,
                           text=True).stdout.split()
    shared = "sha" + "red"  # spelled apart, so that this file does not match itself
    needles = (f"../{shared}", f"{shared}/design", f"{shared}/research", f"{shared}/seed", "DES" + "IGN.md")
    for f in files:
        if f == "CHANGELOG.md":
            continue
        text = (REPO / f).read_text()
        for needle in needles:
            assert needle not in text, f"{f} mentions {needle}: the facts belong in docs/"


def test_test_files_have_unique_basenames():
    """pytest imports test files by basename (no packages under tests/): two alike stop the collection."""
    names = [p.name for p in (REPO / "tests").rglob("test_*.py")]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
